"""The tools' shared checks (vibro_ros/cli.py): strict JSON, up-front writability, seconds."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vibro_ros.cli import check_writable, json_text, positive_seconds
from vibro_ros.exceptions import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_every_program_on_the_path_has_the_vibro_prefix():
    """pip puts the console scripts on the venv's PATH: none may take a generic name (`play`
    would shadow SoX's); the ROS names are for `ros2 run` (test/ros/test_package_build.py)."""
    from importlib.metadata import distribution
    names = {ep.name for ep in distribution("vibro_ros").entry_points
             if ep.group == "console_scripts"}
    assert {"vibro-sim", "vibro-drive", "vibro-fleet", "vibro-speed-controller", "vibro-record",
            "vibro-play", "vibro-recover", "vibro-run"} <= names
    assert all(name.startswith("vibro-") for name in names), sorted(names)
    bin_dir = Path(sys.executable).parent
    assert all((bin_dir / name).is_file() for name in names)
    assert not any((bin_dir / n).exists() for n in ("sim", "drive", "play", "speed_controller"))


def strict(text: str):
    def refuse(token):
        raise ValueError(f"{token} is not JSON")
    return json.loads(text, parse_constant=refuse)


def test_json_text_has_no_nan():
    value = {"a": math.nan, "b": [np.float64(1.5), -math.inf], "c": np.array([1.0, np.nan]),
             "d": {"e": np.int64(3)}, "f": "nan"}
    assert strict(json_text(value)) == {"a": None, "b": [1.5, None], "c": [1.0, None],
                                        "d": {"e": 3}, "f": "nan"}


def test_analyze_json_of_a_refused_scenario_is_strict():
    """config/paper.yaml has a mode without a frequency: null, not the invalid token NaN."""
    out = subprocess.run([sys.executable, "-m", "vibro_ros.analyze", "config/paper.yaml", "--json"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 1, out.stderr
    data = strict(out.stdout)
    assert data["ok"] is False and data["modes"][0]["frequency_hz"] is None


def test_check_writable_touches_nothing(tmp_path):
    existing = tmp_path / "keep.csv"
    existing.write_text("old")
    check_writable(existing, "--csv")
    check_writable(tmp_path / "new.csv", "--csv")
    assert existing.read_text() == "old" and not (tmp_path / "new.csv").exists()
    with pytest.raises(ConfigError, match="--csv .* is a directory"):
        check_writable(tmp_path, "--csv")
    with pytest.raises(ConfigError, match="the directory .*missing.* does not exist"):
        check_writable(tmp_path / "missing" / "x.csv", "--csv")


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, True])
def test_positive_seconds_refuses(value):
    with pytest.raises(ConfigError, match="--period must be a finite number of seconds > 0"):
        positive_seconds(value, "--period")
