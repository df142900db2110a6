"""Names and arguments from outside that used to give tracebacks: a node name or namespace of
300 characters, fleet prefixes that cannot start a namespace, a FIFO with no reader as the
CSV output, a saturated cmd_vel of 1e308 printed with all its digits. One line, exit 2."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from vibro_ros.cli import check_writable
from vibro_ros.control import ControlRanges, Planner, SpeedMap
from vibro_ros.exceptions import ConfigError
from vibro_ros.ros import fleet
from vibro_ros.sweep import natural_frequencies

LONG = "n" * 300
BIN = Path(sys.executable).parent


@pytest.mark.parametrize("program", ["vibro-sim", "vibro-drive", "vibro-record"])
@pytest.mark.parametrize("remap", [f"__node:={LONG}", f"__ns:=/{LONG}"])
def test_a_300_character_node_name_or_namespace_is_one_line(program, remap, ros_env, tmp_path):
    if not (BIN / program).is_file():
        pytest.skip(f"{program} is not installed here")
    args = ["-o", str(tmp_path / "bag")] if program == "vibro-record" else ["--duration", "1"]
    done = subprocess.run([str(BIN / program), *args, "--ros-args", "-r", remap], env=ros_env,
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert len(lines) == 1 and "the node cannot be created" in lines[0]
    assert not (tmp_path / "bag").exists()


@pytest.mark.parametrize("prefix", ["robot-", "", "1robot", "/abs", "r" * 101])
def test_a_fleet_prefix_that_cannot_start_a_namespace_is_refused(prefix, capsys):
    with pytest.raises(SystemExit) as exit_:
        fleet.main(["fleet", "--robots", "2", "--prefix", prefix])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--prefix" in err and "Traceback" not in err
    assert fleet.prefix_error("robot_", 2) == "" and fleet.prefix_error("_r2", 100) == ""


def test_a_fifo_without_a_reader_is_refused_at_once(tmp_path):
    fifo = tmp_path / "rows.csv"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="is a FIFO with no reader"):
        check_writable(fifo, "--output")
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)    # with a reader it is taken
    try:
        check_writable(fifo, "--output")
    finally:
        os.close(reader)


def test_a_saturated_command_of_1e308_is_printed_short(default_params):
    omega2 = 2 * math.pi * natural_frequencies(default_params)[1]
    ranges = ControlRanges((0.9 * omega2,), (math.radians(30.0),), (math.pi / 2,), 600.0,
                           (default_params.m1 + default_params.foot_mass) * default_params.g, 9)
    plan = Planner(SpeedMap.compute(default_params, ranges)).plan(1e308)
    assert plan.saturated and "speed 1e+308 m/s is out of reach" in plan.reason
    assert len(plan.reason) < 200
