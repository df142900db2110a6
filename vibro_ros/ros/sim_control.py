"""Simulation control of the sim node beyond ~/reset and ~/pause: stepping a paused sim, the
frozen /clock while paused, and ROS 2's standard simulation_interfaces services
(vibro_ros.ros.standard) for the sim's world of one robot (vibro_ros.ros.world.SimWorld).

Services (names relative to the node, e.g. /robot1/vibro_sim/step):

- ``~/step`` (std_srvs/Trigger): advance a paused sim by ``step_periods`` physics periods
  (a run-time parameter, default 1, at most config.MAX_STEPS), publishing at every publish
  instant on the way; refused while running or stopped. It steps a slice at a time
  (vibro_ros.ros.stepjob), so the node keeps serving while it works.
- the standard services and the SimulateSteps action, where simulation_interfaces is
  installed; a robot of a fleet has none (the fleet node serves the fleet's world), and its
  ``~/step`` refuses (the fleet steps all robots together).

Sim time never goes back: a reset puts the model at rest and time runs on (as ~/reset).
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_srvs.srv import Trigger

from vibro_ros.ros import stepjob
from vibro_ros.ros.standard import SERVICE_QOS, StandardServices, simulation_interfaces
from vibro_ros.ros.world import SimWorld

PAUSED_CLOCK_PERIOD = 0.1   # [s] wall: /clock while paused, at most this far apart
FLEET_STEP_REFUSAL = "this robot is one of a fleet: step the fleet (/vibro_fleet/step_simulation)"


class SimControl:
    """The services above on ``node`` (the sim node: its ``paused``, ``loop``, ``stats``,
    ``settings``, ``outputs`` and its pause and reset callbacks), and a wall-clock timer that
    republishes the frozen /clock while the node is paused (so a node started then gets a time).
    ``in_fleet``: the node is a robot of a fleet (no standard services; ``~/step`` refuses)."""

    def __init__(self, node: Node, in_fleet: bool = False) -> None:
        self.node = node
        self.world = SimWorld(node)
        self.in_fleet = in_fleet
        self.turns = stepjob.Turns(node)
        self._step_service = node.create_service(Trigger, "~/step", self.step_callback,
                                                 qos_profile=SERVICE_QOS,
                                                 callback_group=self.turns.group)
        period = max(1.0 / node.settings.publish_rate, PAUSED_CLOCK_PERIOD)
        node.create_timer(period, self.paused_clock_callback,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.interfaces = None if in_fleet else simulation_interfaces()
        self.standard = (StandardServices(node, self.world, self.interfaces)
                         if self.interfaces is not None else None)

    def synchronous(self) -> None:
        """Stepping requests work to their end before the node serves anything else (rclpy's
        EventsExecutor runs no coroutine service callbacks; the SimulateSteps action still
        steps a slice at a time)."""
        stepjob.synchronous(self._step_service, self.step_callback)
        if self.standard is not None:
            stepjob.synchronous(self.standard.step_service, self.standard.step_simulation)

    def close(self) -> None:
        """Destroy what the node's destroy_node leaves (the action server)."""
        if self.standard is not None:
            self.standard.close()

    def on_quit(self, callback) -> None:
        """Let STATE_QUITTING end the process through ``callback`` (the process's stop)."""
        if self.standard is not None:
            self.standard.on_quit = callback

    # ------------------------------------------------------------------ own services
    def refusal(self, periods: int) -> str:
        """Why the sim cannot step ``periods`` physics periods now ('' when it can)."""
        if self.in_fleet:
            return FLEET_STEP_REFUSAL
        if not self.node.paused:
            return "the sim is running: pause it first (~/pause)"
        return self.world.step_refusal() or stepjob.steps_refusal(periods)

    def step(self, periods: int) -> str:
        """Advance the paused sim by ``periods`` physics periods now, in one go (in-process
        callers); '' or why it cannot."""
        refused = self.refusal(periods)
        if not refused:
            self.world.step(periods, None)
        return refused

    async def step_callback(self, request: Trigger.Request, response: Trigger.Response,
                            turns=None) -> Trigger.Response:
        periods = self.node.settings.step_periods
        refused = self.refusal(periods)
        if not refused:
            stepped = await stepjob.step(self.world, periods, turns or self.turns)
            refused = stepped.stopped
        response.success = not refused
        response.message = refused or (f"stepped {periods} physics period(s) to sim time "
                                       f"{self.node.sim_time:.6f} s")
        return response

    def paused_clock_callback(self) -> None:
        if self.node.paused:
            self.node.outputs.publish_clock(self.node.sim_time_ns)
