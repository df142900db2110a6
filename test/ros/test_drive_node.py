"""The example driver node: its force law, parameters and command line."""

from __future__ import annotations

import math
import re
import subprocess
import sys

import pytest
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from vibro_ros.ros import convert
from vibro_ros.ros.drive_node import DRIVE_DEFAULTS, Drive, main


@pytest.fixture
def drive(ros_context, executor):
    node = Drive(context=ros_context)
    executor.add_node(node)
    yield node
    executor.remove_node(node)
    node.destroy_node()


def test_force_follows_the_parameters(drive):
    assert drive.force(0.0) == (0.0, 0.0)
    t = 0.0123
    assert drive.force(t) == pytest.approx((100.0 * math.sin(30.0 * t), 100.0 * math.sin(30.0 * t)))
    results = drive.set_parameters([Parameter("x.amplitude", value=50), Parameter("x.offset", value=-5.0),
                                    Parameter("y.phase", value=math.pi / 2)])
    assert all(r.successful for r in results)
    assert drive.force(t) == pytest.approx((50.0 * math.sin(30.0 * t) - 5.0, 100.0 * math.cos(30.0 * t)))


def test_bad_parameters_are_refused(drive):
    assert not drive.set_parameters([Parameter("x.amplitude", value=math.nan)])[0].successful
    assert not drive.set_parameters([Parameter("y.omega", value=-1.0)])[0].successful
    assert not drive.set_parameters([Parameter("rate", value=10.0)])[0].successful  # read-only
    assert drive.force(0.1) == pytest.approx((100.0 * math.sin(3.0),) * 2)


def test_a_set_refused_after_its_validation_leaves_the_forces_as_they_were(drive):
    # rclpy asks every on-set callback; one refusing makes the whole set refused, so the
    # drive may take new forces only once the set is accepted (post-set), never while
    # validating it.
    # (rclpy asks the newest callback first: the drive's own is made the newest, so it runs
    # before the refusing one, as it would before any callback a user adds later to run last)
    drive.remove_on_set_parameters_callback(drive.parameters_callback)
    drive.add_on_set_parameters_callback(
        lambda changes: SetParametersResult(successful=False, reason="refused by another callback"))
    drive.add_on_set_parameters_callback(drive.parameters_callback)
    result = drive.set_parameters([Parameter("x.amplitude", value=50.0)])[0]
    assert not result.successful
    assert drive.get_parameter("x.amplitude").value == 100.0
    assert drive.force(0.1) == pytest.approx((100.0 * math.sin(3.0),) * 2)


def test_publishes_wrench_commands_the_sim_accepts(drive, probe, executor, spin_until, wait_matched):
    sub = probe.listen("wrench", WrenchStamped)
    assert wait_matched(executor, sub)
    assert spin_until(executor, lambda: len(probe.received["wrench"]) >= 5)
    for msg in probe.received["wrench"]:
        force, reason = convert.wrench_to_force(msg, max_force=1000.0)
        assert reason == "" and msg.header.frame_id == "base_link"
    assert drive.published >= 5


def test_help_lists_the_parameters(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["drive", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert all(name in out for name in DRIVE_DEFAULTS) and "use_sim_time" in out


def test_drive_logs_what_it_publishes_and_a_summary(ros_env):
    done = subprocess.run([sys.executable, "-m", "vibro_ros.ros.drive_node", "--duration", "0.3",
                           "--ros-args", "-p", "y.amplitude:=20.0"], env=ros_env, text=True,
                          capture_output=True, timeout=60)
    assert done.returncode == 0, done.stderr
    log = done.stdout + done.stderr
    assert "Fx = 100*sin(30*t + 0) + 0 N, Fy = 20*sin(30*t + 0) + 0 N" in log
    assert re.search(r"published \d+ wrench commands over 0\.\d\d s", log), log


def test_an_integer_for_a_float_parameter_is_taken_as_that_float(ros_env):
    """``-p x.amplitude:=80`` exited 2 (rclpy typed it INTEGER for a DOUBLE parameter), while
    ``ros2 param set /drive x.amplitude 80`` worked."""
    done = subprocess.run([sys.executable, "-m", "vibro_ros.ros.drive_node", "--duration", "0.3",
                           "--ros-args", "-p", "x.amplitude:=80", "-p", "rate:=50"],
                          env=ros_env, text=True, capture_output=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    log = done.stdout + done.stderr
    assert "at 50 Hz" in log and "Fx = 80*sin(30*t + 0) + 0 N" in log, log


@pytest.mark.parametrize("override", ["x.omega:=1.0e308", "y.phase:=1.0e300"])
def test_an_omega_or_phase_beyond_the_sims_range_is_one_line_and_exit_2(ros_env, override):
    """The driver's ranges are the sim's generator's (finite): 1e308 rad/s would overflow
    omega*t into a math domain error."""
    done = subprocess.run([sys.executable, "-m", "vibro_ros.ros.drive_node", "--duration", "0.3",
                           "--ros-args", "-p", override], env=ros_env, text=True,
                          capture_output=True, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "Traceback" not in done.stderr and override.split(":=")[0] in done.stderr
    assert len([line for line in done.stderr.splitlines() if line.strip()]) == 1, done.stderr


@pytest.mark.parametrize("override, message", [
    ("x.amplitude:=.nan", "must be finite numbers: x.amplitude = nan"),
    ("y.offset:=1.0e308", "exceeds max_force 1000 N"),
    ("x.amplitude:=995.0", "exceeds max_force 1000 N"),   # with y's 100 N: 1000.01 N
])
def test_a_force_the_sim_would_refuse_is_one_line_and_exit_2(ros_env, override, message):
    """drive took x.amplitude:=.nan and 1e308 and published 665 NaN wrenches
    in 8 s without a warning (the sim refused every one)."""
    done = subprocess.run([sys.executable, "-m", "vibro_ros.ros.drive_node", "--duration", "0.3",
                           "--ros-args", "-p", override], env=ros_env, text=True,
                          capture_output=True, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in done.stderr


def test_a_force_the_sim_would_refuse_is_refused_at_run_time(drive):
    for name, value in (("x.offset", math.inf), ("x.amplitude", 1e308), ("y.offset", 995.0)):
        result = drive.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and name in result.reason or "max_force" in result.reason
    assert drive.force(0.0) == (0.0, 0.0)          # the defaults stay
    assert drive.set_parameters([Parameter("x.amplitude", value=600.0)])[0].successful
