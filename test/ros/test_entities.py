"""The robot as a simulation_interfaces entity (rclpy clients, the installed
simulation_interfaces): GetEntities with its filters, GetEntityState against odom,
SetEntityState moving the robot without changing its motion, GetEntityInfo, and the result
codes of the .srv files."""

from __future__ import annotations

import math

import pytest
from nav_msgs.msg import Odometry
from std_srvs.srv import Trigger

from vibro_ros.ros import convert


def get_entities(si, call_service, probe, base: str, **filters):
    request = si.srv.GetEntities.Request()
    for key, value in filters.items():
        if key == "tags":
            request.filters.tags.tags, request.filters.tags.filter_mode = value
        elif key == "categories":
            request.filters.categories = [si.msg.EntityCategory(category=c) for c in value]
        elif key == "bounds":
            request.filters.bounds.type = value
        else:
            setattr(request.filters, key, value)
    return call_service(probe, si.srv.GetEntities, f"{base}/get_entities", request)


def test_get_entities_and_their_filters(si, make_sim, probe, call_service):
    make_sim(namespace="/r7")
    base, msg = "/r7/vibro_sim", si.msg
    ok, tags = msg.Result.RESULT_OK, msg.TagsFilter
    every = get_entities(si, call_service, probe, base)
    assert every.result.result == ok and list(every.entities) == ["r7"]
    assert list(get_entities(si, call_service, probe, base, filter="^r[0-9]$").entities) == ["r7"]
    assert list(get_entities(si, call_service, probe, base, filter="robot").entities) == []
    robots = get_entities(si, call_service, probe, base,
                          categories=[msg.EntityCategory.CATEGORY_ROBOT])
    assert list(robots.entities) == ["r7"]
    humans = get_entities(si, call_service, probe, base,
                          categories=[msg.EntityCategory.CATEGORY_HUMAN])
    assert humans.result.result == ok and list(humans.entities) == []
    tagged = get_entities(si, call_service, probe, base,
                          tags=(["vibro_ros", "spawned"], tags.FILTER_MODE_ANY))
    assert list(tagged.entities) == ["r7"]
    assert list(get_entities(si, call_service, probe, base, tags=(
        ["vibro_ros", "spawned"], tags.FILTER_MODE_ALL)).entities) == []
    bad = get_entities(si, call_service, probe, base, filter="([")
    assert bad.result.result == msg.Result.RESULT_OPERATION_FAILED and "regular" in \
        bad.result.error_message
    sphere = get_entities(si, call_service, probe, base, bounds=msg.Bounds.TYPE_SPHERE)
    assert sphere.result.result == msg.Result.RESULT_FEATURE_UNSUPPORTED


def test_entity_state_is_the_odometry_and_a_move_keeps_the_motion(si, make_sim, probe, executor,
                                                                  spin_until, wait_matched,
                                                                  call_service):
    srv, msg = si.srv, si.msg
    sim, twin = make_sim(namespace="/moved"), make_sim(namespace="/twin")
    subs = [probe.listen("/moved/odom", Odometry), probe.listen("/twin/odom", Odometry)]
    for sub in subs:
        assert wait_matched(executor, sub)
    for node in (sim, twin):
        node.advance(0.2)
    base = "/moved/vibro_sim"
    got = call_service(probe, srv.GetEntityState, f"{base}/get_entity_state",
                       srv.GetEntityState.Request(entity="moved"))
    assert got.result.result == msg.Result.RESULT_OK
    assert spin_until(executor, lambda: len(probe.received["/moved/odom"]) == 20)
    odom = probe.received["/moved/odom"][-1]
    state = got.state
    assert state.header.frame_id == odom.header.frame_id == "moved/odom"
    assert convert.stamp_to_ns(state.header.stamp) == convert.stamp_to_ns(odom.header.stamp)
    assert state.pose.position == odom.pose.pose.position
    assert state.twist.linear == odom.twist.twist.linear
    assert math.isfinite(state.acceleration.linear.x)
    missing = call_service(probe, srv.GetEntityState, f"{base}/get_entity_state",
                           srv.GetEntityState.Request(entity="nobody"))
    assert missing.result.result == msg.Result.RESULT_NOT_FOUND

    # Move it 5 m ahead: a get-modify-set with the state just read (height and twist stay the
    # model's, as the OK result's message says).
    request = srv.SetEntityState.Request(entity="moved", state=state)
    request.state.pose.position.x = state.pose.position.x + 5.0
    moved = call_service(probe, srv.SetEntityState, f"{base}/set_entity_state", request)
    assert moved.result.result == msg.Result.RESULT_OK, moved.result.error_message
    assert "only position.x" in moved.result.error_message
    for node in (sim, twin):
        node.advance(0.3)
    assert spin_until(executor, lambda: all(len(probe.received[s]) == 50 for s in (
        "/moved/odom", "/twin/odom")))
    after = probe.received["/moved/odom"][20:]
    same = probe.received["/twin/odom"][20:]
    # The motion is the twin's, bit for bit; only the place differs, by the move.
    assert [m.twist.twist for m in after] == [m.twist.twist for m in same]
    assert [m.pose.pose.position.z for m in after] == [m.pose.pose.position.z for m in same]
    shift = [a.pose.pose.position.x - b.pose.pose.position.x for a, b in zip(after, same)]
    assert shift == pytest.approx([5.0] * len(shift), abs=1e-12)

    bad = srv.SetEntityState.Request(entity="moved")
    invalid = srv.SetEntityState.Response.INVALID_POSE
    for field, value in (("y", 0.1), ("x", math.nan)):
        request = srv.SetEntityState.Request(entity="moved")
        setattr(request.state.pose.position, field, value)
        assert call_service(probe, srv.SetEntityState, f"{base}/set_entity_state",
                            request).result.result == invalid, field
    bad.state.pose.orientation.z, bad.state.pose.orientation.w = math.sqrt(0.5), math.sqrt(0.5)
    assert call_service(probe, srv.SetEntityState, f"{base}/set_entity_state",
                        bad).result.result == invalid
    elsewhere = srv.SetEntityState.Request(entity="moved")
    elsewhere.state.header.frame_id = "map"
    refused = call_service(probe, srv.SetEntityState, f"{base}/set_entity_state", elsewhere)
    assert refused.result.result == invalid and "moved/odom" in refused.result.error_message
    assert call_service(probe, srv.SetEntityState, f"{base}/set_entity_state",
                        srv.SetEntityState.Request(entity="x")).result.result == \
        msg.Result.RESULT_NOT_FOUND
    # A reset puts it back at rest where it started.
    sim.reset_callback(Trigger.Request(), Trigger.Response())
    assert sim.loop.placed(sim.loop.last_state).x == 0.0


def test_entity_info(si, make_sim, probe, call_service):
    make_sim()
    srv, msg = si.srv, si.msg
    info = call_service(probe, srv.GetEntityInfo, "/vibro_sim/get_entity_info",
                        srv.GetEntityInfo.Request(entity="robot"))
    assert info.result.result == msg.Result.RESULT_OK
    assert info.info.category.category == msg.EntityCategory.CATEGORY_ROBOT
    assert list(info.info.tags) == ["vibro_ros"] and "/vibro_sim" in info.info.description
    assert call_service(probe, srv.GetEntityInfo, "/vibro_sim/get_entity_info",
                        srv.GetEntityInfo.Request(entity="r2")).result.result == \
        msg.Result.RESULT_NOT_FOUND
