"""The sample log in bags/: the sim records it, the script reproduces it; it is small, opens
in both independent readers, and rosbag2 can read its metadata record."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

from bagcheck import read_mcap_ros2, read_rosbags
from rosbag2check import rosbag2_file_metadata

from vibro_ros.recording.metadata import read_metadata


REPO_ROOT = Path(__file__).resolve().parents[2]
SAMPLE = REPO_ROOT / "bags" / "default_10s"
SIM_TOPICS = {"/odom", "/tf", "/contact", "/friction_state", "/contact_mode", "/robot_markers",
              "/clock", "/diagnostics", "/robot_description", "/joint_states", "/imu"}
WALL_TIME_TOPICS = {"/diagnostics"}  # their values hold wall-time figures of the run


def load_script():
    spec = importlib.util.spec_from_file_location("make_sample", REPO_ROOT / "bags" / "make_sample.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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


def test_sample_script_reproduces_the_committed_log(tmp_path, ros_context):
    info = read_metadata(SAMPLE)
    assert sum(f.stat().st_size for f in SAMPLE.iterdir()) < 2_000_000
    assert info.duration == 10_000_000_000 and info.starting_time == 0  # robot_description at 0
    assert {t.name for t in info.topics} == SIM_TOPICS
    assert info.custom_data["recorded_by"] == "/vibro_sim"
    load_script().make_sample(tmp_path / "again", context=ros_context)
    old, new = read_mcap_ros2(SAMPLE), read_mcap_ros2(tmp_path / "again")
    assert [(r["topic"], r["log_time"], r["publish_time"]) for r in old] == \
        [(r["topic"], r["log_time"], r["publish_time"]) for r in new]
    for a, b in zip(old, new):
        if a["topic"] not in WALL_TIME_TOPICS:
            close(a["value"], b["value"], a["topic"])
    assert len(read_rosbags(SAMPLE)) == info.message_count == 12011


def test_rosbag2_reads_the_sample_files_metadata_record():
    info = read_metadata(SAMPLE)
    (file,) = info.files
    meta = rosbag2_file_metadata(SAMPLE / file.path)
    assert meta["message_count"] == info.message_count and meta["ros_distro"] == "jazzy"
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics"]} == \
        {t.name: t.message_count for t in info.topics}
