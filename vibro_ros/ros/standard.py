"""ROS 2's standard simulation interfaces (the simulation_interfaces package) for a world
(vibro_ros.ros.world: a lone sim's, or a fleet's): the services and the SimulateSteps action,
relative to the serving node (``/vibro_sim/get_simulator_features``, ...), with the result
codes each .srv documents. docs/ros_interface.md has the table of what each does here.

The package comes with a full ROS 2 install, and scripts/bootstrap.sh builds the interfaces
the sim serves into the venv where none is installed; without it (a bare pip install) these
services are not offered, the sim's own ones (~/pause, ~/reset, ~/step) are.
"""

from __future__ import annotations

import importlib
import time
from types import SimpleNamespace

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vibro_ros.ros import entities, stepjob
from vibro_ros.ros.world import WorldState

# Requests a service holds (all its clients together) before DDS drops the oldest, and the
# responses it keeps until the callers have them: bursts of a few thousand calls are answered
# (docs/ros_interface.md, "Services"). rclpy's default (depth 10) answered 33 of 100.
SERVICE_DEPTH = 4096
SERVICE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SERVICE_DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


def simulation_interfaces():
    """The simulation_interfaces modules (``.msg``, ``.srv``, ``.action``), or None where the
    package is not installed."""
    try:
        return SimpleNamespace(**{part: importlib.import_module(f"simulation_interfaces.{part}")
                                  for part in ("msg", "srv", "action")})
    except ImportError:
        return None


def features(msg, world) -> list[int]:
    """The SimulatorFeatures values of what is implemented for ``world``."""
    f = msg.SimulatorFeatures
    values = [f.ENTITY_TAGS, f.ENTITY_CATEGORIES, f.ENTITY_STATE_GETTING, f.ENTITY_STATE_SETTING,
              f.ENTITY_INFO_GETTING, f.SIMULATION_RESET, f.SIMULATION_RESET_STATE,
              f.SIMULATION_STATE_GETTING, f.SIMULATION_STATE_SETTING, f.SIMULATION_STATE_PAUSE,
              f.STEP_SIMULATION_SINGLE, f.STEP_SIMULATION_MULTIPLE, f.STEP_SIMULATION_ACTION]
    if world.can_spawn:
        values += [f.SPAWNING, f.DELETING, f.SPAWNABLES, f.SIMULATION_RESET_SPAWNED]
    return sorted(values)


class StandardServices:
    """The standard services and action of ``world`` on ``node``. ``on_quit`` (a callable, or
    None: STATE_QUITTING unsupported) ends the process after a STATE_QUITTING request."""

    def __init__(self, node: Node, world, interfaces, on_quit=None) -> None:
        self.node, self.world, self.on_quit = node, world, on_quit
        self.msg, srv, action = interfaces.msg, interfaces.srv, interfaces.action
        self.srv = srv
        self.turns = stepjob.Turns(node)
        services = [("get_simulator_features", srv.GetSimulatorFeatures, self.get_features),
                    ("get_simulation_state", srv.GetSimulationState, self.get_state),
                    ("set_simulation_state", srv.SetSimulationState, self.set_state),
                    ("reset_simulation", srv.ResetSimulation, self.reset),
                    ("step_simulation", srv.StepSimulation, self.step_simulation),
                    ("get_entities", srv.GetEntities, self.get_entities),
                    ("get_entities_states", srv.GetEntitiesStates, self.get_entities_states),
                    ("get_entity_state", srv.GetEntityState, self.get_entity_state),
                    ("set_entity_state", srv.SetEntityState, self.set_entity_state),
                    ("get_entity_info", srv.GetEntityInfo, self.get_entity_info)]
        if world.can_spawn:
            services += [("spawn_entity", srv.SpawnEntity, self.spawn_entity),
                         ("delete_entity", srv.DeleteEntity, self.delete_entity),
                         ("get_spawnables", srv.GetSpawnables, self.get_spawnables)]
        for name, srv_type, callback in services:
            # (stepping suspends its callback: see stepjob.Turns for its callback group)
            group = self.turns.group if callback == self.step_simulation else None
            service = node.create_service(srv_type, f"~/{name}", callback,
                                          qos_profile=SERVICE_QOS, callback_group=group)
            if callback == self.step_simulation:
                self.step_service = service
        self.action = ActionServer(node, action.SimulateSteps, "~/simulate_steps",
                                   self.simulate_steps, callback_group=self.turns.group,
                                   goal_callback=lambda goal: GoalResponse.ACCEPT,
                                   cancel_callback=lambda goal: CancelResponse.ACCEPT)

    def close(self) -> None:
        """Destroy the action server: rclpy's Node.destroy_node leaves waitables, and the node
        would stay in the graph (safe to call twice)."""
        if self.action is not None:
            self.action.destroy()
            self.action = None

    def _result(self, response, code: int, message: str = ""):
        response.result.result = code
        response.result.error_message = message
        return response

    # ------------------------------------------------------------------ simulation
    def get_features(self, request, response):
        out = response.features
        out.features = features(self.msg, self.world)
        out.spawn_formats = ["vibro_ros_scenario"] if self.world.can_spawn else []
        out.custom_info = ("vibro_ros: one step is one physics period (1/physics_rate); sim time "
                           "never goes back (no SCOPE_TIME reset); entity poses are in each "
                           "robot's odom frame; see docs/ros_interface.md")
        return response

    def get_state(self, request, response):
        response.state.state = int(self.world.state)
        return self._result(response, self.msg.Result.RESULT_OK)

    def set_state(self, request, response):
        states, result, codes = self.msg.SimulationState, self.msg.Result, response
        world, target = self.world, request.state.state
        current = world.state
        if target == states.STATE_QUITTING:
            if self.on_quit is None:
                return self._result(response, result.RESULT_FEATURE_UNSUPPORTED,
                                    "quitting is not supported here: stop the process")
            if current != WorldState.STOPPED:
                world.stop()
            self.on_quit()
            return self._result(response, result.RESULT_OK, "stopped; the process ends")
        if target not in (states.STATE_STOPPED, states.STATE_PLAYING, states.STATE_PAUSED):
            return self._result(response, result.RESULT_FEATURE_UNSUPPORTED,
                                f"state {target} is not supported (the world is always loaded)")
        if target == current:
            return self._result(response, codes.ALREADY_IN_TARGET_STATE,
                                f"already in state {WorldState(target).name}")
        if target == states.STATE_PAUSED and current == WorldState.STOPPED:
            return self._result(response, codes.INCORRECT_TRANSITION,
                                "a stopped simulation cannot be paused: set it playing first")
        {states.STATE_STOPPED: world.stop, states.STATE_PLAYING: world.play,
         states.STATE_PAUSED: world.pause}[target]()
        return self._result(response, result.RESULT_OK)

    def reset(self, request, response):
        req, result = self.srv.ResetSimulation.Request, self.msg.Result
        scope, world = request.scope, self.world
        if scope in (req.SCOPE_DEFAULT, req.SCOPE_ALL):
            world.reset(spawned=world.can_spawn)
            return self._result(response, result.RESULT_OK,
                                "sim time is monotonic: it runs on (no SCOPE_TIME reset)")
        known = req.SCOPE_TIME | req.SCOPE_STATE | req.SCOPE_SPAWNED
        if scope & ~known:
            return self._result(response, result.RESULT_FEATURE_UNSUPPORTED,
                                f"scope {scope} has bits no scope defines")
        if scope & req.SCOPE_TIME:
            return self._result(response, result.RESULT_FEATURE_UNSUPPORTED,
                                "sim time is monotonic: it is never reset (SCOPE_TIME)")
        if scope & req.SCOPE_SPAWNED and not world.can_spawn:
            return self._result(response, result.RESULT_FEATURE_UNSUPPORTED,
                                "nothing is ever spawned into a lone sim (SCOPE_SPAWNED)")
        if scope & req.SCOPE_STATE:
            world.reset(spawned=bool(scope & req.SCOPE_SPAWNED))
        else:
            world.despawn()
        return self._result(response, result.RESULT_OK)

    # ------------------------------------------------------------------ stepping
    def _step_refusal(self, steps: int) -> tuple[int, str]:
        result = self.msg.Result
        refusal = self.world.step_refusal()
        if refusal:
            return result.RESULT_OPERATION_FAILED, refusal
        refusal = stepjob.steps_refusal(steps)
        if refusal:
            return result.RESULT_FEATURE_UNSUPPORTED, refusal
        return result.RESULT_OK, ""

    async def step_simulation(self, request, response, turns=None):
        code, refusal = self._step_refusal(int(request.steps))
        if refusal:
            return self._result(response, code, refusal)
        stepped = await stepjob.step(self.world, int(request.steps), turns or self.turns)
        if stepped.stopped:
            return self._result(response, self.msg.Result.RESULT_OPERATION_FAILED, stepped.stopped)
        return self._result(response, self.msg.Result.RESULT_OK)

    async def simulate_steps(self, goal_handle):
        result_type = self.msg.Result
        result = self.action.action_type.Result()
        steps = int(goal_handle.request.steps)
        code, refusal = self._step_refusal(steps)
        if refusal:
            goal_handle.abort()
            return self._result(result, code, refusal)
        feedback = self.action.action_type.Feedback()
        last = [0.0]

        def progress(done: int) -> None:
            now = time.monotonic()
            if done == steps or now - last[0] >= stepjob.FEEDBACK_PERIOD:
                last[0] = now
                feedback.completed_steps, feedback.remaining_steps = done, steps - done
                goal_handle.publish_feedback(feedback)

        stepped = await stepjob.step(self.world, steps, self.turns, progress=progress,
                                     cancelled=lambda: goal_handle.is_cancel_requested)
        if not stepped.stopped:
            goal_handle.succeed()
            return self._result(result, result_type.RESULT_OK)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return self._result(result, result_type.RESULT_OPERATION_FAILED, stepped.stopped)

    # ------------------------------------------------------------------ entities
    def _robot(self, name: str, response):
        robot = self.world.robots.get(name)
        if robot is None:
            self._result(response, self.msg.Result.RESULT_NOT_FOUND,
                         f"no entity {name!r} (there are {sorted(self.world.robots)})")
        return robot

    def get_entities(self, request, response):
        names, code, message = entities.select(list(self.world.robots), request.filters,
                                               self.msg, self.world.spawned)
        response.entities = names or []
        return self._result(response, code, message)

    def get_entities_states(self, request, response):
        names, code, message = entities.select(list(self.world.robots), request.filters,
                                               self.msg, self.world.spawned)
        response.entities = names or []
        states = []
        for name in response.entities:
            state = self.msg.EntityState()
            entities.fill_state(state, self.world.robots[name])
            states.append(state)
        response.states = states
        return self._result(response, code, message)

    def get_entity_state(self, request, response):
        robot = self._robot(request.entity, response)
        if robot is None:
            return response
        entities.fill_state(response.state, robot)
        return self._result(response, self.msg.Result.RESULT_OK)

    def set_entity_state(self, request, response):
        robot = self._robot(request.entity, response)
        if robot is None:
            return response
        state = request.state
        error = entities.pose_error(state.pose, state.header.frame_id, robot)
        if error:
            return self._result(response, response.INVALID_POSE, error)
        robot.loop.move_to(state.pose.position.x)
        return self._result(response, self.msg.Result.RESULT_OK, entities.move_note(state))

    def get_entity_info(self, request, response):
        robot = self._robot(request.entity, response)
        if robot is None:
            return response
        entities.fill_info(response.info, self.msg, robot, self.world.spawned_from(request.entity))
        return self._result(response, self.msg.Result.RESULT_OK)

    # ------------------------------------------------------------------ spawning (fleet)
    def spawn_entity(self, request, response):
        code, message, name = self.world.spawn(request, self.msg, response)
        response.entity_name = name
        return self._result(response, code, message)

    def delete_entity(self, request, response):
        if not self.world.delete(request.entity):
            return self._result(response, self.msg.Result.RESULT_NOT_FOUND,
                                f"no entity {request.entity!r} (there are {sorted(self.world.robots)})")
        return self._result(response, self.msg.Result.RESULT_OK)

    def get_spawnables(self, request, response):
        spawnables = []
        for uri, description in self.world.spawnables():
            item = self.msg.Spawnable(uri=uri, description=description)
            spawnables.append(item)
        response.spawnables = spawnables
        message = ("" if not request.sources else
                   f"sources not searched (only the installed scenarios are): {list(request.sources)}")
        return self._result(response, self.msg.Result.RESULT_OK, message)
