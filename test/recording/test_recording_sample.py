"""The sample log in bags/: the script reproduces it; it is small and opens in both readers."""

from __future__ import annotations

import math
from pathlib import Path

from bagcheck import read_mcap_ros2, read_rosbags

from vibro_ros.recording.metadata import read_metadata
from vibro_ros.recording.sample import DEFAULT_OUTPUT, make_sample

SIM_TOPICS = {"/odom", "/tf", "/contact", "/friction_state", "/contact_mode", "/robot_markers", "/clock"}


def close(a, b, path="") -> None:
    """Equal, floats to 1e-9 (the model's arithmetic may round differently on another CPU)."""
    if isinstance(a, float) or isinstance(b, float):
        assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12), (path, a, b)
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for key in a:
            close(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            close(x, y, f"{path}[{i}]")
    else:
        assert a == b, (path, a, b)


def test_sample_script_reproduces_the_committed_log(tmp_path):
    committed = Path(DEFAULT_OUTPUT)
    info = read_metadata(committed)
    assert sum(f.stat().st_size for f in committed.iterdir()) < 2_000_000
    assert info.duration == 9_990_000_000 and info.starting_time == 10_000_000
    assert {t.name for t in info.topics} == SIM_TOPICS
    make_sample(tmp_path / "again")
    old, new = read_mcap_ros2(committed), read_mcap_ros2(tmp_path / "again")
    assert [(r["topic"], r["log_time"], r["publish_time"]) for r in old] == \
        [(r["topic"], r["log_time"], r["publish_time"]) for r in new]
    for a, b in zip(old, new):
        close(a["value"], b["value"], a["topic"])
    assert len(read_rosbags(committed)) == info.message_count == 7000
