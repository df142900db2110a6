"""The excitation lease: a commander that drives the sim's generator over
parameters holds a lease it must renew; when it is gone the sim turns the generator off after
``excitation_lease`` of sim time, and says so in its diagnostics. In-process in sim time, and
with a speed controller process killed while the robot walks."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from simcheck import diagnostics_values, finish

from vibro_ros.control import ControlRanges, SpeedMap
from vibro_ros.ros import reports
from vibro_ros.sweep import natural_frequencies

START_TIMEOUT = 60.0   # [s] wall


def controller_command() -> list[str]:
    """The installed speed controller next to this interpreter, else ``python -m``."""
    script = Path(sys.executable).parent / "vibro-speed-controller"
    return [str(script)] if script.is_file() else [sys.executable, "-m",
                                                   "vibro_ros.ros.speed_controller"]


def values_of(sim) -> tuple[int, dict[str, str]]:
    status = reports.diagnostic_status(sim.stats, sim._diag_window,
                                       sim.stats.window(sim.distance), sim.settings,
                                       sim.condition(), name="sim", hardware_id="x")
    return status.level, {kv.key: kv.value for kv in status.values} | {"message": status.message}


def gait(sim) -> tuple[float, float]:
    return (sim.get_parameter("excitation.x.amplitude").value,
            sim.get_parameter("excitation.y.amplitude").value)


def test_a_lease_not_renewed_turns_the_generator_off(make_sim):
    sim = make_sim(excitation_lease=1.0)
    assert values_of(sim)[1]["excitation_lease_remaining"] == ""   # none held before a set
    assert sim.set_parameters_atomically([Parameter("excitation.x.amplitude", value=80.0)]).successful
    sim.advance(0.99)
    assert gait(sim) == (80.0, 100.0)
    level, values = values_of(sim)
    assert float(values["excitation_lease_remaining"]) == pytest.approx(0.01, abs=0.011)
    sim.advance(0.02)                      # past the deadline (checked at publish instants)
    assert gait(sim) == (0.0, 0.0) and sim.get_parameter("excitation_lease").value == 0.0
    level, values = values_of(sim)
    assert level >= DiagnosticStatus.WARN and values["excitation_lease_expiries"] == "1"
    assert "excitation lease expired at sim time 1.000 s: generator off" in values["message"]
    x = sim.distance
    sim.advance(3.0)
    assert abs(sim.distance - x) < 0.05    # the robot settles where it stood
    # a commander setting the excitation again takes the lease back (and the warning goes)
    assert sim.set_parameters_atomically([Parameter("excitation.x.amplitude", value=80.0),
                                          Parameter("excitation_lease", value=1.0)]).successful
    assert "expired" not in values_of(sim)[1]["message"]


def test_a_renewed_lease_holds(make_sim):
    sim = make_sim(excitation_lease=0.5)
    for _ in range(10):                    # renewals every 0.3 s: 3 s of walking, no expiry
        assert sim.set_parameters_atomically([Parameter("excitation_lease", value=0.5)]).successful
        sim.advance(0.3)
    assert gait(sim) == (100.0, 100.0) and sim.lease.expiries == 0


def test_no_lease_by_default(make_sim):
    sim = make_sim()
    sim.set_parameters([Parameter("excitation.x.amplitude", value=80.0)])
    sim.advance(5.0)
    assert gait(sim) == (80.0, 100.0) and sim.lease.expiries == 0


@pytest.fixture
def map_csv(default_params, tmp_path):
    omega2 = 2 * math.pi * natural_frequencies(default_params)[1]
    ranges = ControlRanges((0.9 * omega2,), (math.radians(30.0),), (math.pi / 2,), 600.0,
                           (default_params.m1 + default_params.foot_mass) * default_params.g, 9)
    path = tmp_path / "map.csv"
    SpeedMap.compute(default_params, ranges).save(path)
    return path


def test_killing_the_speed_controller_stops_the_robot(sim_process, ros_env, map_csv, executor,
                                                      probe, spin_until, wait_matched):
    """It walked on at the controller's gait for ever (9.18 -> 9.89 m in 10 s)."""
    sim = sim_process("--ros-args", "-p", "status_period:=0.0", "-p",
                      "excitation.x.amplitude:=0.0", "-p", "excitation.y.amplitude:=0.0")
    controller = subprocess.Popen(
        [*controller_command(), "--ros-args", "-p",
         "use_sim_time:=true", "-p", f"speed_map:={map_csv}", "-p", "excitation_lease:=1.0"],
        env=ros_env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        diagnostics = probe.listen("/diagnostics", DiagnosticArray)
        cmd_vel = probe.create_publisher(Twist, "cmd_vel", QoSProfile(depth=10))
        assert wait_matched(executor, diagnostics, timeout=START_TIMEOUT)
        assert wait_matched(executor, cmd_vel, timeout=START_TIMEOUT)
        forward = Twist()
        forward.linear.x = 0.1

        def sim_values() -> dict[str, str]:
            mine = [m for m in probe.received["/diagnostics"]
                    if m.status[0].name.endswith("vibro_sim: simulation")]
            return diagnostics_values(mine[-1]) if mine else {}

        def walking() -> bool:
            cmd_vel.publish(forward)
            v = sim_values()
            return bool(v) and float(v["distance"]) > 0.2 and v["excitation_lease"] == "1"
        assert spin_until(executor, walking, timeout=START_TIMEOUT), sim_values()
        controller.send_signal(signal.SIGKILL)          # the commander is gone, mid-walk
        controller.wait(timeout=30)

        def expired() -> bool:
            return sim_values().get("excitation_lease_expiries") == "1"
        assert spin_until(executor, expired, timeout=START_TIMEOUT), sim_values()
        stopped_at, t0 = float(sim_values()["distance"]), float(sim_values()["sim_time"])
        assert spin_until(executor, lambda: float(sim_values()["sim_time"]) > t0 + 3.0,
                          timeout=START_TIMEOUT)
        assert float(sim_values()["distance"]) - stopped_at < 0.05   # it walked 0.7 m before
    finally:
        if controller.poll() is None:
            controller.kill()
        controller.communicate()
        rc, out = finish(sim, signal.SIGINT)
    assert rc == 0 and "excitation lease ran out" in out, out
