"""Simulation control of the sim node beyond ~/reset and ~/pause: stepping a paused sim, the
frozen /clock while paused, and ROS 2's standard simulation_interfaces services where that
package is installed (a full ROS 2 Jazzy install has it; the PyPI wheels do not, and then
those services are simply not offered).

Services (names relative to the node, e.g. /robot1/vibro_sim/step):

- ``~/step`` (std_srvs/Trigger): advance a paused sim by ``step_periods`` physics periods
  (a run-time parameter, default 1), publishing at every publish instant on the way; refused
  while running.
- with simulation_interfaces: ``~/step_simulation`` (StepSimulation: ``steps`` periods),
  ``~/reset_simulation`` (ResetSimulation), ``~/get_simulation_state`` and
  ``~/set_simulation_state`` (PLAYING, PAUSED; STOPPED = paused and reset to rest).

Sim time never goes back: a reset puts the model at rest and time runs on (as ~/reset).
"""

from __future__ import annotations

import importlib

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_srvs.srv import SetBool, Trigger

PAUSED_CLOCK_PERIOD = 0.1   # [s] wall: /clock while paused, at most this far apart


def simulation_interfaces():
    """The ``simulation_interfaces`` (msg, srv) modules, or None where it is not installed."""
    try:
        return (importlib.import_module("simulation_interfaces.msg"),
                importlib.import_module("simulation_interfaces.srv"))
    except ImportError:
        return None


class SimControl:
    """The services above on ``node`` (the sim node: its ``paused``, ``loop``, ``stats``,
    ``settings``, ``outputs`` and its pause and reset callbacks), and a wall-clock timer that
    republishes the frozen /clock while the node is paused (so a node started then gets a time)."""

    def __init__(self, node: Node) -> None:
        self.node = node
        node.create_service(Trigger, "~/step", self.step_callback)
        period = max(1.0 / node.settings.publish_rate, PAUSED_CLOCK_PERIOD)
        node.create_timer(period, self.paused_clock_callback,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.interfaces = simulation_interfaces()
        if self.interfaces is not None:
            _, srv = self.interfaces
            node.create_service(srv.StepSimulation, "~/step_simulation", self.step_simulation_callback)
            node.create_service(srv.ResetSimulation, "~/reset_simulation",
                                self.reset_simulation_callback)
            node.create_service(srv.GetSimulationState, "~/get_simulation_state",
                                self.get_state_callback)
            node.create_service(srv.SetSimulationState, "~/set_simulation_state",
                                self.set_state_callback)

    # ------------------------------------------------------------------ own services
    def step(self, periods: int) -> str:
        """Advance the paused sim by ``periods`` physics periods; '' or why it cannot."""
        node = self.node
        if not node.paused:
            return "the sim is running: pause it first (~/pause)"
        node.loop.advance_to(node.stats.steps + periods)
        return ""

    def step_callback(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        periods = self.node.settings.step_periods
        refused = self.step(periods)
        response.success = not refused
        response.message = refused or (f"stepped {periods} physics period(s) to sim time "
                                       f"{self.node.sim_time:.6f} s")
        return response

    def paused_clock_callback(self) -> None:
        if self.node.paused:
            self.node.outputs.publish_clock(self.node.sim_time_ns)

    def _pause(self, paused: bool) -> None:
        self.node.pause_callback(SetBool.Request(data=paused), SetBool.Response())

    def _reset(self) -> None:
        self.node.reset_callback(Trigger.Request(), Trigger.Response())

    # ------------------------------------------------------------------ simulation_interfaces
    def _result(self, response, code: int, message: str = ""):
        response.result.result = code
        response.result.error_message = message
        return response

    def step_simulation_callback(self, request, response):
        msg, _ = self.interfaces
        refused = self.step(int(request.steps))
        if refused:
            return self._result(response, msg.Result.RESULT_OPERATION_FAILED, refused)
        return self._result(response, msg.Result.RESULT_OK)

    def reset_simulation_callback(self, request, response):
        msg, srv = self.interfaces
        if request.scope == srv.ResetSimulation.Request.SCOPE_TIME:
            return self._result(response, msg.Result.RESULT_FEATURE_UNSUPPORTED,
                                "sim time is monotonic: it is never reset")
        self._reset()  # SCOPE_STATE, SCOPE_ALL/DEFAULT: the model to rest, time runs on
        return self._result(response, msg.Result.RESULT_OK)

    def get_state_callback(self, request, response):
        msg, _ = self.interfaces
        response.state.state = (msg.SimulationState.STATE_PAUSED if self.node.paused
                                else msg.SimulationState.STATE_PLAYING)
        return self._result(response, msg.Result.RESULT_OK)

    def set_state_callback(self, request, response):
        msg, srv = self.interfaces
        states, target = msg.SimulationState, request.state.state
        current = states.STATE_PAUSED if self.node.paused else states.STATE_PLAYING
        if target == states.STATE_STOPPED:
            self._pause(True)
            self._reset()
        elif target not in (states.STATE_PLAYING, states.STATE_PAUSED):
            return self._result(response, msg.Result.RESULT_FEATURE_UNSUPPORTED,
                                f"state {target} is not supported (stop the process to quit)")
        elif target == current:
            return self._result(response, srv.SetSimulationState.Response.ALREADY_IN_TARGET_STATE)
        else:
            self._pause(target == states.STATE_PAUSED)
        return self._result(response, msg.Result.RESULT_OK)
