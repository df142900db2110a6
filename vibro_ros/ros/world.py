"""The world the standard simulation services (vibro_ros.ros.standard) act on: a lone sim's
(:class:`SimWorld`, one robot) or a fleet's (vibro_ros.ros.fleet_world, many robots on one
clock). A world has a state (:class:`WorldState`), plays, pauses, stops, resets and steps
itself, and names its robots (entities).

States, as simulation_interfaces/msg/SimulationState defines them: PLAYING (time runs),
PAUSED (time stands still; stepping allowed), STOPPED (paused and reset to the start: the
robots at rest at their initial poses; the only way on is PLAYING). Sim time never goes back:
a stop or a reset puts the robots at rest and time stays where it is.
"""

from __future__ import annotations

import enum

from std_srvs.srv import SetBool, Trigger


class WorldState(enum.IntEnum):
    """The states a world can be in (simulation_interfaces' SimulationState values)."""

    STOPPED = 0
    PLAYING = 1
    PAUSED = 2


def entity_name(namespace: str, default: str = "robot") -> str:
    """The entity name of the robot in ``namespace``: ``/robot1`` -> ``robot1``, ``/a/b`` ->
    ``a/b``; ``default`` in the root namespace."""
    return namespace.strip("/") or default


class SimWorld:
    """The world of a lone sim node (vibro_ros.ros.sim_node.VibroSim): one robot, the node's
    own time. PLAYING and PAUSED are the node's ``~/pause``; STOPPED is paused after a reset,
    until it plays again (a ``~/pause`` false included)."""

    can_spawn = False

    def __init__(self, node) -> None:
        self.node = node
        self.name = entity_name(node.get_namespace())
        self.stopped = False

    @property
    def robots(self) -> dict:
        """Entity name -> robot node."""
        return {self.name: self.node}

    def spawned(self, name: str) -> bool:
        """Whether robot ``name`` was spawned at run time (never, in a lone sim)."""
        return False

    def spawned_from(self, name: str) -> str:
        """The scenario file robot ``name`` was spawned from ('' for one that was not)."""
        return ""

    @property
    def state(self) -> WorldState:
        if not self.node.paused:
            return WorldState.PLAYING
        return WorldState.STOPPED if self.stopped else WorldState.PAUSED

    def pause_changed(self, paused: bool) -> None:
        """The node's pause changed (by ~/pause or here): playing ends a stop."""
        if not paused:
            self.stopped = False

    def _pause(self, paused: bool) -> None:
        self.node.pause_callback(SetBool.Request(data=paused), SetBool.Response())

    def play(self) -> None:
        self._pause(False)

    def pause(self) -> None:
        self._pause(True)

    def stop(self) -> None:
        self._pause(True)
        self.reset()
        self.stopped = True

    def reset(self, spawned: bool = False) -> None:
        """The robot back to rest at its initial pose (``spawned``: nothing is ever spawned)."""
        self.node.reset_callback(Trigger.Request(), Trigger.Response())

    @property
    def steps(self) -> int:
        """Sim time [physics steps]."""
        return self.node.stats.steps

    def step_refusal(self) -> str:
        """Why the world may not step now ('' when it may)."""
        state = self.state
        if state == WorldState.PLAYING:
            return "the simulation is playing: pause it first"
        if state == WorldState.STOPPED:
            return "the simulation is stopped: set it playing (then pause it) first"
        return ""

    def step(self, count: int, deadline: float | None) -> int:
        """Up to ``count`` physics steps, until ``time.monotonic()`` passes ``deadline`` (None:
        all of them)."""
        start = self.node.stats.steps
        self.node.loop.advance_to(start + count, deadline)
        return self.node.stats.steps - start
