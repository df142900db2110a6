"""The sim's fault state (vibro_ros/ros/stepping.py) in-process: a failing model keeps sim
time, /clock and the last state publishing, reports ERROR with the reason, and auto_reset
resets and goes on. Over-ROS attacks from another process are in test_faults.py."""

from __future__ import annotations

import dataclasses
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from simcheck import diagnostics_values
from std_srvs.srv import Trigger

from vibro_ros.exceptions import SimulationError
from vibro_ros.ros import convert
from vibro_ros.model import Outcome
from vibro_ros.ros.stepping import CHUNK_STEPS, is_finite


def inject(monkeypatch, sim, at: float, error=None, once: bool = False):
    """Make the sim's model fail from model time ``at`` [s] on (``once``: one time only);
    ``error`` None returns a NaN state instead of raising."""
    real_step = sim.stepper.step
    fired = []

    def step(force, *, record=True):
        if sim.stepper.time >= at - 1e-9 and not (once and fired):
            fired.append(sim.stepper.time)
            if error is not None:
                raise error
            return dataclasses.replace(real_step(force), x=math.nan)
        return real_step(force, record=record)

    monkeypatch.setattr(sim.stepper, "step", step)
    return fired


def listen(executor, wait_matched, probe):
    for topic, msg_type in (("/diagnostics", DiagnosticArray), ("odom", Odometry),
                            ("/clock", Clock)):
        assert wait_matched(executor, probe.listen(topic, msg_type))


def stamps(msgs) -> list[float]:
    return [convert.stamp_to_ns(m.clock if isinstance(m, Clock) else m.header.stamp) * 1e-9
            for m in msgs]


def test_a_failed_model_keeps_clock_and_the_last_state_publishing_until_reset(
        make_sim, probe, executor, spin_until, wait_matched, call_service, monkeypatch):
    sim = make_sim()
    listen(executor, wait_matched, probe)
    inject(monkeypatch, sim, 0.523, SimulationError("the suspension bottomed out (injected)"))
    sim.advance(1.0)
    assert sim.fault == Outcome("model_failure", 0.523, "the suspension bottomed out (injected)")
    assert sim.stats.steps == 1000 and sim.stats.model_failures == 1   # sim time ran on
    sim.diagnostics_callback()
    assert spin_until(executor, lambda: len(probe.received["/clock"]) == 100
                      and len(probe.received["odom"]) == 100 and probe.received["/diagnostics"])
    assert stamps(probe.received["/clock"])[-1] == pytest.approx(1.0)
    odom = probe.received["odom"]
    assert stamps(odom)[-1] == pytest.approx(1.0)
    frozen = [m.pose.pose.position.x for m in odom[52:]]       # 0.52 s: the last good state
    assert frozen == [odom[51].pose.pose.position.x] * len(frozen)
    status = probe.received["/diagnostics"][-1].status[0]
    assert status.level == DiagnosticStatus.ERROR and "bottomed out (injected)" in status.message
    values = diagnostics_values(probe.received["/diagnostics"][-1])
    assert values["model_failures"] == "1" and "model_failure at sim time 0.523" in values["fault"]
    monkeypatch.undo()
    response = call_service(probe, Trigger, "/vibro_sim/reset", Trigger.Request())
    assert response.success and "cleared the failure" in response.message
    assert sim.fault is None
    sim.advance(0.1)
    assert sim.stats.steps == 1100 and sim.stepper.time == pytest.approx(0.1)


def test_auto_reset_resets_and_goes_on_counted(make_sim, probe, executor, spin_until,
                                               wait_matched, monkeypatch):
    sim = make_sim(auto_reset=True)
    listen(executor, wait_matched, probe)
    fired = inject(monkeypatch, sim, 0.3, SimulationError("touchdown (injected)"), once=True)
    sim.advance(1.0)
    assert fired and sim.fault is None
    assert sim.stats.model_failures == 1 and sim.stats.auto_resets == 1
    assert sim.stats.steps == 1000
    assert sim.stepper.time == pytest.approx(0.7)             # stepping from rest since 0.3 s
    sim.diagnostics_callback()
    assert spin_until(executor, lambda: probe.received["/diagnostics"])
    values = diagnostics_values(probe.received["/diagnostics"][-1])
    assert values["auto_resets"] == "1" and values["auto_reset"] == "True"


def test_a_non_finite_state_is_a_model_failure_never_a_crash(make_sim, probe, executor,
                                                             spin_until, wait_matched,
                                                             monkeypatch):
    sim = make_sim()
    listen(executor, wait_matched, probe)
    inject(monkeypatch, sim, 0.2)                              # NaN instead of a state
    sim.advance(0.5)
    assert sim.fault.kind == "non_finite" and "not finite" in sim.fault.message
    assert is_finite(sim.loop.last_state) and sim.stats.steps == 500
    assert spin_until(executor, lambda: len(probe.received["odom"]) == 50)
    assert all(math.isfinite(m.pose.pose.position.x) for m in probe.received["odom"])


def test_work_per_call_is_bounded_by_the_deadline(make_sim):
    sim = make_sim(publish_rate=0.001)     # one publish instant per 1000 s of sim time
    sim.loop.advance_to(10**7, deadline=0.0)                  # already past: one chunk at most
    assert sim.stats.steps <= CHUNK_STEPS
