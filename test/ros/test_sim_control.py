"""Pause and step over ROS: the frozen /clock while paused, ~/step by step_periods physics
periods, and the standard simulation_interfaces services where that package is installed."""

from __future__ import annotations

import pytest
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger

from vibro_ros.model.stepper import Stepper
from vibro_ros.ros import convert
from vibro_ros.ros.sim_control import simulation_interfaces


def pause(call_service, probe, paused: bool) -> None:
    assert call_service(probe, SetBool, "/vibro_sim/pause", SetBool.Request(data=paused)).success


def test_a_paused_sim_keeps_publishing_its_frozen_clock(make_sim, probe, executor, spin_until,
                                                       call_service):
    sim = make_sim()
    sim.advance(0.25)
    pause(call_service, probe, True)
    # A node that joins while the sim is paused still learns the time.
    probe.listen("/clock", Clock)
    assert spin_until(executor, lambda: len(probe.received["/clock"]) >= 3)
    assert {convert.stamp_to_ns(m.clock) for m in probe.received["/clock"]} == {250_000_000}
    assert sim.sim_time == 0.25


def test_step_advances_a_paused_sim_by_step_periods(make_sim, probe, executor, spin_until,
                                                    wait_matched, call_service, default_params):
    sim = make_sim()
    sub = probe.listen("odom", Odometry)
    assert wait_matched(executor, sub)
    refused = call_service(probe, Trigger, "/vibro_sim/step", Trigger.Request())
    assert not refused.success and "pause it first" in refused.message
    pause(call_service, probe, True)
    assert sim.set_parameters([Parameter("step_periods", value=250)])[0].successful
    for _ in range(2):
        done = call_service(probe, Trigger, "/vibro_sim/step", Trigger.Request())
        assert done.success, done.message
    assert sim.stats.steps == 500 and sim.paused
    assert spin_until(executor, lambda: len(probe.received["odom"]) == 50)
    stamps = [convert.stamp_to_ns(m.header.stamp) for m in probe.received["odom"]]
    assert stamps == [10_000_000 * (k + 1) for k in range(50)]
    # Stepping is the model's own stepping: the same state as 500 plain steps.
    reference = Stepper(default_params, period=0.001)
    for _ in range(500):
        state = reference.step((0.0, 0.0))
    assert probe.received["odom"][-1].pose.pose.position.x == state.x
    assert not sim.set_parameters([Parameter("step_periods", value=0)])[0].successful


def test_simulation_interfaces_services(make_sim, probe, executor, spin_until, call_service):
    modules = simulation_interfaces()
    if modules is None:
        pytest.skip("simulation_interfaces is not installed (a full ROS 2 install has it)")
    msg, srv = modules
    sim = make_sim()
    sim.advance(0.1)
    state = call_service(probe, srv.GetSimulationState, "/vibro_sim/get_simulation_state",
                         srv.GetSimulationState.Request())
    assert state.state.state == msg.SimulationState.STATE_PLAYING
    step = call_service(probe, srv.StepSimulation, "/vibro_sim/step_simulation",
                        srv.StepSimulation.Request(steps=10))
    assert step.result.result == msg.Result.RESULT_OPERATION_FAILED
    request = srv.SetSimulationState.Request()
    request.state.state = msg.SimulationState.STATE_PAUSED
    done = call_service(probe, srv.SetSimulationState, "/vibro_sim/set_simulation_state", request)
    assert done.result.result == msg.Result.RESULT_OK and sim.paused
    step = call_service(probe, srv.StepSimulation, "/vibro_sim/step_simulation",
                        srv.StepSimulation.Request(steps=10))
    assert step.result.result == msg.Result.RESULT_OK and sim.stats.steps == 110
    reset = call_service(probe, srv.ResetSimulation, "/vibro_sim/reset_simulation",
                         srv.ResetSimulation.Request())
    assert reset.result.result == msg.Result.RESULT_OK and sim.stepper.state.x == 0.0
    assert sim.stats.steps == 110  # time runs on
