"""The fleet's world over the standard services (rclpy clients, the installed
simulation_interfaces): spawning robots from scenario files into the running fleet and
deleting them leaves the clock and the other robots' motion bit for bit as in a fleet that
never had them; the result codes of SpawnEntity, DeleteEntity and GetSpawnables; the fleet's
own state (a paused fleet's time stands still, stepping steps every robot, STOPPED despawns)."""

from __future__ import annotations

import os

from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from vibro_ros.ros import convert, parameters

TAG = f"s{os.getpid()}"
FLEET = "/vibro_fleet"


def spawn(si, call_service, probe, name: str, uri: str = "default", x: float = 0.0, **fields):
    request = si.srv.SpawnEntity.Request(name=name, uri=uri, **fields)
    request.initial_pose.pose.position.x = x
    return call_service(probe, si.srv.SpawnEntity, f"{FLEET}/spawn_entity", request)


def delete(si, call_service, probe, name: str):
    return call_service(probe, si.srv.DeleteEntity, f"{FLEET}/delete_entity",
                        si.srv.DeleteEntity.Request(entity=name)).result


def content(msgs) -> list[tuple]:
    """Odometry without its frame names (the reference robots have other namespaces)."""
    return [(convert.stamp_to_ns(m.header.stamp), m.pose.pose, m.twist.twist) for m in msgs]


def test_spawning_and_deleting_leave_the_clock_and_the_others_bit_for_bit(
        si, fleet, probe, executor, spin_until, wait_matched, call_service):
    ok = si.msg.Result.RESULT_OK
    got = probe.received
    # The reference: two robots, 0.4 s, nobody spawned.
    ref_names = [f"/{TAG}a{i}" for i in (1, 2)]
    clock_sub = probe.listen("/clock", Clock)
    ref_subs = [probe.listen(f"{ns}/odom", Odometry) for ns in ref_names]
    reference = fleet(2, f"{TAG}a")
    for sub in ref_subs + [clock_sub]:
        assert wait_matched(executor, sub)
    reference.advance_to(400)
    assert spin_until(executor, lambda: len(got["/clock"]) == 40 and all(
        len(got[f"{ns}/odom"]) == 40 for ns in ref_names))
    ref_clock = [convert.stamp_to_ns(m.clock) for m in got["/clock"]]
    got["/clock"].clear()
    ref_odom = [content(got[f"{ns}/odom"]) for ns in ref_names]
    fleet.destroy(reference)
    assert spin_until(executor, lambda: probe.count_publishers("/clock") == 0)

    # The same fleet, with five robots spawned at 0.1 s and two of them deleted at 0.25 s.
    names = [f"/{TAG}b{i}" for i in (1, 2)]
    spawned = [f"{TAG}n{i}" for i in range(1, 6)]
    subs = [probe.listen(f"{ns}/odom", Odometry) for ns in names]
    f = fleet(2, f"{TAG}b")
    for sub in subs + [clock_sub]:
        assert wait_matched(executor, sub)
    f.advance_to(100)
    for i, name in enumerate(spawned):
        x = 2.0 if i == 2 else 0.0
        done = spawn(si, call_service, probe, name, x=x)
        assert done.result.result == ok, done.result.error_message
        assert done.entity_name == name
        assert wait_matched(executor, probe.listen(f"/{name}/odom", Odometry))
    assert len(f.robots) == 7
    f.advance_to(250)
    for name in (spawned[1], spawned[3]):
        assert delete(si, call_service, probe, name).result == ok
    assert len(f.robots) == 5
    f.advance_to(400)
    assert spin_until(executor, lambda: len(got["/clock"]) == 40 and all(
        len(got[f"{ns}/odom"]) == 40 for ns in names) and all(
        len(got[f"/{name}/odom"]) == (15 if name in spawned[1:4:2] else 30) for name in spawned))
    assert [convert.stamp_to_ns(m.clock) for m in got["/clock"]] == ref_clock
    for ns, ref in zip(names, ref_odom):
        assert content(got[f"{ns}/odom"]) == ref, ns
    # A spawned robot is a robot started at rest on the fleet's clock: it moves as the
    # reference robot did from 0, its stamps are the clock's from its spawn on.
    first = got[f"/{spawned[0]}/odom"]
    assert [convert.stamp_to_ns(m.header.stamp) for m in first] == ref_clock[10:]
    assert [m.pose.pose.position.x for m in first] == [
        p.position.x for _, p, _ in ref_odom[0][:30]]
    assert [m.pose.pose.position.x for m in got[f"/{spawned[2]}/odom"]] == [
        2.0 + p.position.x for _, p, _ in ref_odom[0][:30]]
    assert len(got[f"/{spawned[1]}/odom"]) == 15            # deleted at 0.25 s
    entities = call_service(probe, si.srv.GetEntities, f"{FLEET}/get_entities",
                            si.srv.GetEntities.Request())
    assert sorted(entities.entities) == sorted([n.strip("/") for n in names]
                                               + [spawned[0], spawned[2], spawned[4]])


def test_spawn_delete_and_spawnables_result_codes(si, fleet, probe, call_service, tmp_path):
    f = fleet(1, f"{TAG}c")
    codes, result = si.srv.SpawnEntity.Response, si.msg.Result
    features = call_service(probe, si.srv.GetSimulatorFeatures, f"{FLEET}/get_simulator_features",
                            si.srv.GetSimulatorFeatures.Request()).features
    sf = si.msg.SimulatorFeatures
    assert {sf.SPAWNING, sf.DELETING, sf.SPAWNABLES, sf.SIMULATION_RESET_SPAWNED} <= set(
        features.features)
    assert sf.SPAWNING_RESOURCE_STRING not in features.features
    spawnables = call_service(probe, si.srv.GetSpawnables, f"{FLEET}/get_spawnables",
                              si.srv.GetSpawnables.Request())
    installed = sorted(parameters.default_scenario_path().parent.glob("*.yaml"))
    assert [s.uri for s in spawnables.spawnables] == [p.resolve().as_uri() for p in installed]
    assert all(s.description for s in spawnables.spawnables)

    def code(name, uri="default", **fields):
        return spawn(si, call_service, probe, name, uri, **fields).result.result

    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("/**/vibro_sim:\n  ros__parameters:\n    m1: -3.0\n")
    assert code(f"{TAG}ok", spawnables.spawnables[0].uri) == result.RESULT_OK
    assert code(f"{TAG}ok") == codes.NAME_NOT_UNIQUE
    renamed = spawn(si, call_service, probe, f"{TAG}ok", allow_renaming=True)
    assert renamed.result.result == result.RESULT_OK and renamed.entity_name == f"{TAG}ok1"
    assert code("") == codes.NAME_INVALID
    assert code("1-bad name") == codes.NAME_INVALID
    assert code(f"{TAG}x", "") == codes.NO_RESOURCE
    assert code(f"{TAG}x", "", resource_string="m1: 3") == result.RESULT_FEATURE_UNSUPPORTED
    assert code(f"{TAG}x", "robot.urdf") == codes.UNSUPPORTED_FORMAT
    assert code(f"{TAG}x", str(tmp_path / "missing.yaml")) == result.RESULT_NOT_FOUND
    assert code(f"{TAG}x", str(bad_yaml)) == codes.RESOURCE_PARSE_ERROR
    assert code(f"{TAG}x", entity_namespace="/bad ns") == codes.NAMESPACE_INVALID
    assert code(f"{TAG}x", entity_namespace=f"/{TAG}ok") == codes.NAMESPACE_INVALID
    assert code(f"{TAG}x", x=float("nan")) == codes.INVALID_POSE
    assert len(f.robots) == 3                             # the refusals made no robot
    assert delete(si, call_service, probe, "nobody").result == result.RESULT_NOT_FOUND
    # SCOPE_SPAWNED despawns what was spawned, and only that.
    reset = call_service(probe, si.srv.ResetSimulation, f"{FLEET}/reset_simulation",
                         si.srv.ResetSimulation.Request(
                             scope=si.srv.ResetSimulation.Request.SCOPE_SPAWNED))
    assert reset.result.result == result.RESULT_OK
    assert list(f.entities) == [f"{TAG}c1"]


def test_fleet_state_and_stepping_act_on_every_robot(si, fleet, probe, call_service, executor,
                                                     spin_until):
    f = fleet(2, f"{TAG}d")
    states, result = si.msg.SimulationState, si.msg.Result

    def set_to(state):
        request = si.srv.SetSimulationState.Request()
        request.state.state = state
        return call_service(probe, si.srv.SetSimulationState, f"{FLEET}/set_simulation_state",
                            request).result.result

    f.advance_to(50)
    assert set_to(states.STATE_PAUSED) == result.RESULT_OK and f.paused
    f.tick_callback()                                     # a paused fleet's time stands still
    assert f.steps == 50
    step = call_service(probe, si.srv.StepSimulation, f"{FLEET}/step_simulation",
                        si.srv.StepSimulation.Request(steps=30))
    assert step.result.result == result.RESULT_OK
    assert f.steps == 80 and [r.stats.steps for r in f.robots] == [80, 80]
    # A robot of a fleet has no standard services of its own, and its ~/step refuses.
    services = dict(probe.get_service_names_and_types())
    assert f"/{TAG}d1/vibro_sim/step_simulation" not in services
    refused = call_service(probe, Trigger, f"/{TAG}d1/vibro_sim/step", Trigger.Request())
    assert not refused.success and "fleet" in refused.message
    assert spawn(si, call_service, probe, f"{TAG}e").result.result == result.RESULT_OK
    assert set_to(states.STATE_STOPPED) == result.RESULT_OK
    assert list(f.entities) == [f"{TAG}d1", f"{TAG}d2"]  # stopping despawns (SCOPE_ALL)
    assert all(r.stepper.state.x == 0.0 for r in f.robots) and f.steps == 80
    assert set_to(states.STATE_PAUSED) == si.srv.SetSimulationState.Response.INCORRECT_TRANSITION
    assert set_to(states.STATE_PLAYING) == result.RESULT_OK and not f.paused
