"""The commands that used to stop the sim, sent over DDS to a sim in another
process: /clock, the state topics and diagnostics never stop; a model failure is reported as
ERROR with its reason, ~/reset or auto_reset brings the robot back."""

from __future__ import annotations

import math
import signal

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from simcheck import REPO_ROOT, diagnostics_values, finish
from std_srvs.srv import Trigger

from vibro_ros.model.lanes import KINDS
from vibro_ros.ros import convert

START_TIMEOUT = 30.0   # [s] wall: interpreter start, imports and DDS discovery on a busy box
MASSLESS = str(REPO_ROOT / "config" / "massless.yaml")   # the paper's massless feet


def clock_now(probe) -> float:
    msgs = probe.received["/clock"]
    return convert.stamp_to_ns(msgs[-1].clock) * 1e-9 if msgs else 0.0


def start(executor, spin_until, probe, sim_process, *args):
    proc = sim_process(*args)
    for topic, msg_type in (("/clock", Clock), ("odom", Odometry),
                            ("/diagnostics", DiagnosticArray)):
        probe.listen(topic, msg_type)
    assert spin_until(executor, lambda: probe.received["/clock"] and probe.received["odom"],
                      timeout=START_TIMEOUT), "the sim did not start publishing"
    return proc


def failed(probe) -> bool:
    """Whether a diagnostics report counts a model failure."""
    return any(diagnostics_values(m)["model_failures"] != "0" for m in probe.received["/diagnostics"])


def push(executor, spin_until, probe, force, seconds: float, rate: float = 20.0, until=None):
    """Publish the wrench ``force`` (forward, up) [N] at ``rate`` Hz of sim time for
    ``seconds`` of sim time (or until ``until()``), as ``ros2 topic pub -r 20 /wrench ...``
    does on a node with use_sim_time (sim time: a loaded machine that slows the sim slows
    the commands with it, so the watchdog never sees a gap the test made); ``force`` may
    also be a function of the sim time [s] since the push began (a command program)."""
    pub = probe.create_publisher(WrenchStamped, "wrench", 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
    begin = clock_now(probe)
    end = begin + seconds
    program = force if callable(force) else (lambda _t: force)
    last = -math.inf
    while clock_now(probe) < end and not (until is not None and until()):
        now = clock_now(probe)
        if now - last >= 1.0 / rate:
            pub.publish(convert.force_to_wrench(program(now - begin), 0))
            last = now
        executor.spin_once(timeout_sec=0.01)


def bang_bang(amplitude: float, half_period: float):
    """A bang-bang command: +amplitude forward, then -amplitude, each for ``half_period`` [s]."""
    return lambda t: (amplitude if int(t / half_period) % 2 == 0 else -amplitude, 0.0)


def last_report(executor, spin_until, probe, after: float) -> dict[str, str]:
    """Values of the first diagnostics report stamped after sim time ``after``."""
    def newer():
        msgs = probe.received["/diagnostics"]
        return msgs and convert.stamp_to_ns(msgs[-1].header.stamp) * 1e-9 > after
    assert spin_until(executor, newer, timeout=START_TIMEOUT), "no diagnostics report"
    msg = probe.received["/diagnostics"][-1]
    return {"level": msg.status[0].level, "message": msg.status[0].message,
            **diagnostics_values(msg)}


def test_a_failed_model_keeps_publishing_and_resets_on_request(executor, probe, spin_until,
                                                                sim_process, call_service):
    # 300 N backward on the massless-feet model: its slip law is indeterminate within 0.3 s
    # (Painleve; the model with feet of mass, the device, has no such state).
    proc = start(executor, spin_until, probe, sim_process, "--ros-args", "--params-file",
                 MASSLESS, "-p", "status_period:=0.0")
    push(executor, spin_until, probe, (-300.0, 0.0), 20.0, until=lambda: failed(probe))
    report = last_report(executor, spin_until, probe, clock_now(probe))
    assert report["level"] == DiagnosticStatus.ERROR and report["model_failures"] == "1"
    # the model's own outcome kind and reason, at the node's sim time
    assert report["message"].startswith(report["fault"])   # (then any other problems)
    assert report["fault"].split(" at sim time ")[0] in KINDS, report["fault"]
    # /clock and odom go on, odom holding the last state.
    t = clock_now(probe)
    n_odom = len(probe.received["odom"])
    assert spin_until(executor, lambda: clock_now(probe) > t + 1.0, timeout=START_TIMEOUT)
    odom = probe.received["odom"][n_odom:]
    assert len(odom) >= 90 and len({m.pose.pose.position.x for m in odom}) == 1
    response = call_service(probe, Trigger, "/vibro_sim/reset", Trigger.Request())
    assert response.success and "cleared the failure" in response.message
    report = last_report(executor, spin_until, probe, clock_now(probe))
    assert report["level"] != DiagnosticStatus.ERROR and report["fault"] == ""
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out


def test_auto_reset_goes_on_by_itself_counted(executor, probe, spin_until, sim_process):
    proc = start(executor, spin_until, probe, sim_process, "--ros-args", "--params-file",
                 MASSLESS, "-p", "auto_reset:=true", "-p", "status_period:=0.0")
    push(executor, spin_until, probe, (-300.0, 0.0), 20.0, until=lambda: failed(probe))
    report = last_report(executor, spin_until, probe, clock_now(probe))
    failures = int(report["model_failures"])
    assert failures >= 1 and report["auto_resets"] == str(failures)
    assert report["fault"] == "" and report["level"] != DiagnosticStatus.ERROR
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "auto_reset: back to rest" in out, out


# The other commands that stopped the device. On the default device they must not fail at
# all; on whatever model runs, time and topics never stop and diagnostics tell the
# truth about it.
GENERATOR_OFF = ["-p", "excitation.x.amplitude:=0.0", "-p", "excitation.y.amplitude:=0.0"]
FORMER_FAILURES = {
    "200 N forward, default": ([], (200.0, 0.0)),
    "-200 N, default": ([], (-200.0, 0.0)),
    "200 N with foot_mass 0.5": (["-p", "foot_mass:=0.5"], (200.0, 0.0)),
    "300 N constant, default": ([], (300.0, 0.0)),
    "300 N constant, generator off": (GENERATOR_OFF, (300.0, 0.0)),
    "200 N bang-bang at 2 Hz, default": ([], bang_bang(200.0, 0.25)),
    "200 N bang-bang at 10 Hz, default": ([], bang_bang(200.0, 0.05)),
}


@pytest.mark.parametrize("name", FORMER_FAILURES)
def test_former_failures_never_stop_time_or_topics(executor, probe, spin_until, sim_process, name):
    extra, force = FORMER_FAILURES[name]
    proc = start(executor, spin_until, probe, sim_process, "--ros-args", "-p",
                 "status_period:=0.0", *extra)
    push(executor, spin_until, probe, force, 2.0)
    t = clock_now(probe)
    n = len(probe.received["odom"])
    assert spin_until(executor, lambda: clock_now(probe) > t + 1.0, timeout=START_TIMEOUT)
    assert len(probe.received["odom"]) - n >= 90           # odom at 100 Hz all along
    report = last_report(executor, spin_until, probe, clock_now(probe))
    # The device (feet of mass, its stops and floor) is defined for every command it accepts.
    assert report["model_failures"] == "0", report
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out
