"""Pause and step over ROS: the frozen /clock while paused, ~/step by step_periods physics
periods (bounded, sliced), and the simulation state services of simulation_interfaces with the
result codes their .srv files document (rclpy clients; the installed simulation_interfaces: the
real one with a sourced ROS or the overlay, else the venv's own build). The entity services are
in test_entities.py, the fleet's in test_fleet_spawn.py."""

from __future__ import annotations

import re
import signal

import pytest
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from simcheck import finish
from std_srvs.srv import SetBool, Trigger

from vibro_ros.model.stepper import Stepper
from vibro_ros.ros import convert
from vibro_ros.config import MAX_STEPS
from vibro_ros.ros.standard import simulation_interfaces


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
    # A request is bounded: step_periods above the limit is refused like any bad value.
    assert not sim.set_parameters([Parameter("step_periods", value=MAX_STEPS + 1)])[0].successful


def interfaces():
    modules = simulation_interfaces()
    if modules is None:
        pytest.skip("simulation_interfaces is not installed (scripts/bootstrap.sh builds it into "
                    "the venv; a full ROS 2 install has it)")
    return modules


def test_simulator_features_list_what_is_implemented(make_sim, probe, call_service):
    si = interfaces()
    make_sim()
    f = si.msg.SimulatorFeatures
    got = call_service(probe, si.srv.GetSimulatorFeatures, "/vibro_sim/get_simulator_features",
                       si.srv.GetSimulatorFeatures.Request()).features
    assert sorted(got.features) == sorted([
        f.ENTITY_TAGS, f.ENTITY_CATEGORIES, f.ENTITY_STATE_GETTING, f.ENTITY_STATE_SETTING,
        f.ENTITY_INFO_GETTING, f.SIMULATION_RESET, f.SIMULATION_RESET_STATE,
        f.SIMULATION_STATE_GETTING, f.SIMULATION_STATE_SETTING, f.SIMULATION_STATE_PAUSE,
        f.STEP_SIMULATION_SINGLE, f.STEP_SIMULATION_MULTIPLE, f.STEP_SIMULATION_ACTION])
    assert list(got.spawn_formats) == []          # a lone sim spawns nothing
    # Every service a listed feature names is offered (and none of the spawning ones).
    services = dict(probe.get_service_names_and_types())
    for name in ("get_simulation_state", "set_simulation_state", "reset_simulation",
                 "step_simulation", "get_entities", "get_entity_state", "set_entity_state",
                 "get_entity_info"):
        assert f"/vibro_sim/{name}" in services, name
    assert "/vibro_sim/spawn_entity" not in services


def test_simulation_state_semantics_and_result_codes(make_sim, probe, call_service):
    si = interfaces()
    msg, srv = si.msg, si.srv
    states, result = msg.SimulationState, msg.Result
    sim = make_sim()
    sim.advance(0.1)

    def get() -> int:
        return call_service(probe, srv.GetSimulationState, "/vibro_sim/get_simulation_state",
                            srv.GetSimulationState.Request()).state.state

    def set_to(state: int) -> int:
        request = srv.SetSimulationState.Request()
        request.state.state = state
        return call_service(probe, srv.SetSimulationState, "/vibro_sim/set_simulation_state",
                            request).result.result

    def step(steps: int):
        return call_service(probe, srv.StepSimulation, "/vibro_sim/step_simulation",
                            srv.StepSimulation.Request(steps=steps)).result

    codes = srv.SetSimulationState.Response
    assert get() == states.STATE_PLAYING
    refused = step(10)           # StepSimulation.srv: not paused -> RESULT_OPERATION_FAILED
    assert refused.result == result.RESULT_OPERATION_FAILED and "pause" in refused.error_message
    assert set_to(states.STATE_PAUSED) == result.RESULT_OK and sim.paused
    assert set_to(states.STATE_PAUSED) == codes.ALREADY_IN_TARGET_STATE
    assert get() == states.STATE_PAUSED
    assert step(10).result == result.RESULT_OK and sim.stats.steps == 110
    too_many = step(MAX_STEPS + 1)
    assert too_many.result == result.RESULT_FEATURE_UNSUPPORTED and sim.stats.steps == 110
    assert str(MAX_STEPS) in too_many.error_message
    # STOPPED: paused and reset to rest, reported as STOPPED (not PAUSED), not steppable.
    assert set_to(states.STATE_STOPPED) == result.RESULT_OK
    assert get() == states.STATE_STOPPED and sim.paused and sim.stepper.state.x == 0.0
    assert sim.stats.steps == 110                # time does not go back
    assert set_to(states.STATE_STOPPED) == codes.ALREADY_IN_TARGET_STATE
    assert set_to(states.STATE_PAUSED) == codes.INCORRECT_TRANSITION
    assert step(1).result == result.RESULT_OPERATION_FAILED
    assert set_to(states.STATE_PLAYING) == result.RESULT_OK and not sim.paused
    assert get() == states.STATE_PLAYING
    # In-process there is no process to end; loading states are not ours.
    assert set_to(states.STATE_QUITTING) == result.RESULT_FEATURE_UNSUPPORTED
    assert set_to(states.STATE_NO_WORLD) == result.RESULT_FEATURE_UNSUPPORTED
    # ~/pause false ends a stop as playing does.
    assert set_to(states.STATE_STOPPED) == result.RESULT_OK
    pause(call_service, probe, False)
    pause(call_service, probe, True)
    assert get() == states.STATE_PAUSED


def test_reset_simulation_scopes(make_sim, probe, call_service):
    si = interfaces()
    req, result = si.srv.ResetSimulation.Request, si.msg.Result
    sim = make_sim()

    def reset(scope: int):
        return call_service(probe, si.srv.ResetSimulation, "/vibro_sim/reset_simulation",
                            req(scope=scope)).result

    for scope in (req.SCOPE_DEFAULT, req.SCOPE_ALL, req.SCOPE_STATE):
        sim.advance(0.05)
        assert sim.stepper.state.x != 0.0
        done = reset(scope)
        assert done.result == result.RESULT_OK, scope
        assert sim.stepper.state.x == 0.0
    assert sim.stats.steps == 150 and sim.stats.resets == 3    # time runs on
    sim.advance(0.05)
    for scope in (req.SCOPE_TIME, req.SCOPE_TIME | req.SCOPE_STATE, req.SCOPE_SPAWNED, 8):
        assert reset(scope).result == result.RESULT_FEATURE_UNSUPPORTED, scope
    assert sim.stepper.state.x != 0.0 and sim.stats.resets == 3


def test_simulate_steps_gives_feedback_serves_others_and_cancels(make_sim, probe, executor,
                                                                spin_until, call_service):
    si = interfaces()
    from rclpy.action import ActionClient
    from action_msgs.msg import GoalStatus
    sim = make_sim()
    pause(call_service, probe, True)
    client = ActionClient(probe, si.action.SimulateSteps, "/vibro_sim/simulate_steps")
    try:
        assert spin_until(executor, client.server_is_ready)
        short = client.send_goal_async(si.action.SimulateSteps.Goal(steps=250))
        assert spin_until(executor, short.done) and short.result().accepted
        finished = short.result().get_result_async()
        assert spin_until(executor, finished.done)
        assert finished.result().status == GoalStatus.STATUS_SUCCEEDED
        assert finished.result().result.result.result == si.msg.Result.RESULT_OK
        assert sim.stats.steps == 250
        feedback = []
        goal = client.send_goal_async(si.action.SimulateSteps.Goal(steps=MAX_STEPS),
                                      feedback_callback=lambda m: feedback.append(m.feedback))
        assert spin_until(executor, goal.done) and goal.result().accepted
        assert spin_until(executor, lambda: sim.stats.steps > 250)
        # While it steps, the node answers services and parameter requests.
        state = call_service(probe, si.srv.GetSimulationState, "/vibro_sim/get_simulation_state",
                             si.srv.GetSimulationState.Request())
        assert state.state.state == si.msg.SimulationState.STATE_PAUSED
        assert sim.stats.steps < 250 + MAX_STEPS
        assert spin_until(executor, lambda: feedback)
        cancel = goal.result().cancel_goal_async()
        assert spin_until(executor, cancel.done)
        outcome = goal.result().get_result_async()
        assert spin_until(executor, outcome.done)
        assert outcome.result().status == GoalStatus.STATUS_CANCELED
        assert outcome.result().result.result.result == si.msg.Result.RESULT_OPERATION_FAILED
        assert "canceled after" in outcome.result().result.result.error_message
        assert 250 < sim.stats.steps < 250 + MAX_STEPS and sim.paused
        done = [f.completed_steps for f in feedback]
        assert done == sorted(done) and all(f.completed_steps + f.remaining_steps == MAX_STEPS
                                            for f in feedback)
        # A goal while playing is refused with the result StepSimulation.srv gives.
        pause(call_service, probe, False)
        playing = client.send_goal_async(si.action.SimulateSteps.Goal(steps=5))
        assert spin_until(executor, playing.done)
        refused = playing.result().get_result_async()
        assert spin_until(executor, refused.done)
        assert refused.result().status == GoalStatus.STATUS_ABORTED
        assert refused.result().result.result.result == si.msg.Result.RESULT_OPERATION_FAILED
    finally:
        client.destroy()


def test_a_stop_signal_ends_the_sim_in_the_middle_of_a_long_step(sim_process, probe, executor,
                                                                 spin_until, wait_matched,
                                                                 call_service):
    # ~/step of the most periods a request may ask for (1000 s of sim time) takes many
    # seconds; the node serves while it steps, so the first SIGINT ends it at once, mid-step.
    proc = sim_process("--ros-args", "-p", "status_period:=0.0",
                       "-p", f"step_periods:={MAX_STEPS}")
    sub = probe.listen("/clock", Clock)
    assert wait_matched(executor, sub, timeout=60.0)
    pauser = probe.create_client(SetBool, "/vibro_sim/pause")
    assert spin_until(executor, pauser.service_is_ready, timeout=60.0)
    for _ in range(3):   # a response can be lost while a fresh process's discovery completes
        paused = pauser.call_async(SetBool.Request(data=True))
        if spin_until(executor, paused.done, timeout=20.0):
            break
    assert paused.done() and paused.result().success
    client = probe.create_client(Trigger, "/vibro_sim/step")
    assert spin_until(executor, client.service_is_ready)
    client.call_async(Trigger.Request())
    clock = probe.received["/clock"]
    paused_at = convert.stamp_to_ns(clock[-1].clock)
    assert spin_until(executor, lambda: convert.stamp_to_ns(clock[-1].clock) > paused_at + 10**9,
                      timeout=60.0)                          # stepping: time moves on
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out
    stopped = float(re.search(r"stopped at sim time ([0-9.]+) s", out).group(1))
    assert stopped < MAX_STEPS / 1000.0                      # it did not finish the step first


@pytest.mark.parametrize("clients, calls", [(1, 100), (4, 500)])
def test_a_burst_of_service_calls_is_answered_in_full(make_sim, probe, executor, spin_until,
                                                      clients, calls):
    si = interfaces()
    make_sim()
    # Callers with rclpy's default client QoS; the service's depth (SERVICE_QOS) holds the
    # burst (with rclpy's default service depth, 10, 10 of 100 and 10 of 2000 were answered).
    made = [probe.create_client(si.srv.GetSimulationState, "/vibro_sim/get_simulation_state")
            for _ in range(clients)]
    try:
        for client in made:
            assert spin_until(executor, client.service_is_ready)
        futures = [client.call_async(si.srv.GetSimulationState.Request())
                   for client in made for _ in range(calls)]
        assert spin_until(executor, lambda: all(f.done() for f in futures), timeout=60.0), \
            f"{sum(f.done() for f in futures)} of {len(futures)} answered"
        assert {f.result().state.state for f in futures} == {
            si.msg.SimulationState.STATE_PLAYING}
    finally:
        for client in made:
            probe.destroy_client(client)


def test_a_long_step_simulation_leaves_services_and_parameters_answered(make_sim, probe, executor,
                                                                      spin_until, call_service):
    si = interfaces()
    from rcl_interfaces.srv import GetParameters
    sim = make_sim()
    pause(call_service, probe, True)
    steps = 200_000
    client = probe.create_client(si.srv.StepSimulation, "/vibro_sim/step_simulation")
    try:
        assert spin_until(executor, client.service_is_ready)
        stepping = client.call_async(si.srv.StepSimulation.Request(steps=steps))
        assert spin_until(executor, lambda: sim.stats.steps > 0)
        state = call_service(probe, si.srv.GetSimulationState, "/vibro_sim/get_simulation_state",
                             si.srv.GetSimulationState.Request())
        params = call_service(probe, GetParameters, "/vibro_sim/get_parameters",
                              GetParameters.Request(names=["step_periods"]))
        # Both answered while the step was still on its way.
        assert not stepping.done() and sim.stats.steps < steps
        assert state.state.state == si.msg.SimulationState.STATE_PAUSED
        assert params.values[0].integer_value == 1
        assert spin_until(executor, stepping.done, timeout=120.0)
        assert stepping.result().result.result == si.msg.Result.RESULT_OK
        assert sim.stats.steps == steps and sim.paused
    finally:
        probe.destroy_client(client)


def test_stepping_under_the_events_executor(ros_context):
    # rclpy's EventsExecutor runs no coroutine service callbacks (a ~/step crashed it with
    # TypeError): with control.synchronous() (main's --executor events) the stepping services
    # work to their end, and the SimulateSteps action still steps a slice at a time.
    si = interfaces()
    import time
    from action_msgs.msg import GoalStatus
    from rclpy.action import ActionClient
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from simcheck import sim_overrides
    from vibro_ros.ros.sim_node import VibroSim
    sim = VibroSim(context=ros_context, run_timer=False,
                   parameter_overrides=sim_overrides(status_period=0.0, step_periods=2000))
    sim.control.synchronous()
    client_node = Node("events_client", context=ros_context)
    executor = EventsExecutor(context=ros_context)
    for node in (sim, client_node):
        executor.add_node(node)

    def spin(predicate, timeout=30.0) -> bool:
        deadline = time.monotonic() + timeout
        while not predicate() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        return predicate()

    try:
        sim.pause_callback(SetBool.Request(data=True), SetBool.Response())
        step = client_node.create_client(Trigger, "/vibro_sim/step")
        assert spin(step.service_is_ready)
        done = step.call_async(Trigger.Request())
        assert spin(done.done) and done.result().success and sim.stats.steps == 2000
        stepping = client_node.create_client(si.srv.StepSimulation, "/vibro_sim/step_simulation")
        assert spin(stepping.service_is_ready)
        done = stepping.call_async(si.srv.StepSimulation.Request(steps=500))
        assert spin(done.done) and done.result().result.result == si.msg.Result.RESULT_OK
        assert sim.stats.steps == 2500
        action = ActionClient(client_node, si.action.SimulateSteps, "/vibro_sim/simulate_steps")
        assert spin(action.server_is_ready)
        feedback = []
        goal = action.send_goal_async(si.action.SimulateSteps.Goal(steps=MAX_STEPS),
                                      feedback_callback=lambda m: feedback.append(m))
        assert spin(goal.done) and spin(lambda: feedback)
        cancel = goal.result().cancel_goal_async()
        assert spin(cancel.done)
        result = goal.result().get_result_async()
        assert spin(result.done) and result.result().status == GoalStatus.STATUS_CANCELED
        assert 2500 < sim.stats.steps < 2500 + MAX_STEPS
    finally:
        executor.shutdown()
        sim.close()
        sim.destroy_node()
        client_node.destroy_node()
