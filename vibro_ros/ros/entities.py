"""The robots as simulation_interfaces entities: their ground-truth state (EntityState), a move
(SetEntityState), their info (EntityInfo) and the GetEntities filters.

An entity's pose is in its robot's odom frame (``robot1/odom``; an empty frame id, the
standard's "world", means the same): x along the ground [m], z the height of the body's centre
D [m], orientation identity (the body does not rotate; y is 0, the model is planar). Only x
can be set: a move shifts the whole robot along the ground with its motion unchanged
(vibro_ros.ros.stepping); its height, velocities and accelerations are the dynamics'.
"""

from __future__ import annotations

import math
import re

from vibro_ros.ros import convert

WORLD_FRAMES = ("", "world")     # the frame ids that mean "the robot's odom frame" here
TOLERANCE = 1e-9                 # [m], [-]: what counts as 0 in a pose's y and rotation


def fill_state(out, robot) -> None:
    """``out`` (EntityState) = ``robot``'s state now: its last published state, moved."""
    loop = robot.loop
    state = loop.placed(loop.last_state)
    convert.to_stamp(loop.stamp_ns(), out.header.stamp)
    out.header.frame_id = robot.odom_frame
    out.pose.position.x, out.pose.position.y = state.x, 0.0
    out.pose.position.z = robot.geometry.h + state.y
    q = out.pose.orientation
    q.x = q.y = q.z = 0.0
    q.w = 1.0
    out.twist.linear.x, out.twist.linear.y, out.twist.linear.z = state.vx, 0.0, state.vy
    out.acceleration.linear.x, out.acceleration.linear.y = state.ax, 0.0
    out.acceleration.linear.z = state.ay


def pose_error(pose, frame_id: str, robot) -> str:
    """Why ``pose`` (geometry_msgs/Pose in ``frame_id``) cannot be where ``robot`` goes ('' if
    it can)."""
    p, q = pose.position, pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        return f"the pose is not finite: {values}"
    if frame_id not in WORLD_FRAMES + (robot.odom_frame,):
        return (f"frame {frame_id!r} is not known here: poses are in the robot's odom frame "
                f"({robot.odom_frame!r}, or '')")
    if abs(p.y) > TOLERANCE:
        return f"position.y = {p.y!r}: the model is planar (y is always 0)"
    if max(abs(q.x), abs(q.y), abs(q.z), abs(abs(q.w) - 1.0)) > TOLERANCE:
        return "the orientation must be the identity: the body does not rotate"
    return ""


def move_note(state) -> str:
    """What of a SetEntityState request stays the model's (the OK result's message)."""
    given = [name for name, v in (("position.z", state.pose.position.z),
                                  ("twist", _norm(state.twist)),
                                  ("acceleration", _norm(state.acceleration))) if v != 0.0]
    return ("" if not given else
            f"{', '.join(given)} left to the dynamics: only position.x can be set")


def _norm(twist) -> float:
    return math.fsum(abs(v) for v in (twist.linear.x, twist.linear.y, twist.linear.z,
                                      twist.angular.x, twist.angular.y, twist.angular.z))


def fill_info(out, msg, robot, spawned_from: str = "") -> None:
    """``out`` (EntityInfo): a robot; tagged ``vibro_ros``, and ``spawned`` if it was."""
    out.category.category = msg.EntityCategory.CATEGORY_ROBOT
    out.description = (f"vibro_ros vibration-driven robot (node {robot.get_fully_qualified_name()}"
                       + (f", spawned from {spawned_from}" if spawned_from else "") + ")")
    out.tags = ["vibro_ros"] + (["spawned"] if spawned_from else [])


def tags_of(spawned: bool) -> set[str]:
    return {"vibro_ros", "spawned"} if spawned else {"vibro_ros"}


def select(names: list[str], filters, msg, spawned) -> tuple[list[str] | None, int, str]:
    """The ``names`` that pass ``filters`` (EntityFilters): (names, result code, message);
    names is None when the filters are refused. ``spawned(name)`` tells spawned robots."""
    result = msg.Result
    if filters.bounds.type != msg.Bounds.TYPE_EMPTY:
        return None, result.RESULT_FEATURE_UNSUPPORTED, (
            "bounds filters are not supported (ENTITY_BOUNDS is not among the features)")
    try:
        pattern = re.compile(filters.filter)
    except re.error as exc:
        return None, result.RESULT_OPERATION_FAILED, (
            f"filter {filters.filter!r} is not a regular expression: {exc}")
    categories = {c.category for c in filters.categories}
    wanted = set(filters.tags.tags)
    mode = filters.tags.filter_mode
    if wanted and mode not in (msg.TagsFilter.FILTER_MODE_ANY, msg.TagsFilter.FILTER_MODE_ALL):
        return None, result.RESULT_FEATURE_UNSUPPORTED, f"tags filter_mode {mode} is not defined"
    chosen = []
    for name in names:
        if filters.filter and pattern.search(name) is None:
            continue
        if categories and msg.EntityCategory.CATEGORY_ROBOT not in categories:
            continue
        tags = tags_of(spawned(name))
        if wanted and not (wanted <= tags if mode == msg.TagsFilter.FILTER_MODE_ALL
                           else wanted & tags):
            continue
        chosen.append(name)
    return chosen, result.RESULT_OK, ""
