"""cmd_vel in the harness: the speed controller in a test's loop, its speed map computed once.

A node that drives the robot as a mobile base (``geometry_msgs/Twist`` on ``cmd_vel``) needs
the speed controller between it and the sim (docs/speed_control.md). Computing the
controller's speed map takes seconds; :class:`SpeedMaps` keeps one per robot, so a pytest
session (the ``vibro_speed_controller`` fixture) computes it once::

    controller = add_speed_controller(sim)      # in the sim's namespace, on sim time
    sim.add_node(MyPlanner(**sim.node_options()))   # publishes cmd_vel
    sim.advance(6.0)
"""

from __future__ import annotations

import dataclasses
from typing import Any

from vibro_ros.config import Scenario
from vibro_ros.control import SpeedMap
from vibro_ros.ros.speed_controller import SpeedController, compute_speed_map


class SpeedMaps:
    """Speed maps by robot, each computed once (:func:`compute_speed_map`'s default ranges).

    The map depends on the robot (every parameter but the generator's excitation, which the
    map sweeps) and on the sim's ``max_force``; two scenarios that differ only in their
    excitation share one map (with the unbalanced exciter: only in its start command).
    """

    def __init__(self) -> None:
        self._maps: dict[tuple, SpeedMap] = {}

    def __len__(self) -> int:
        return len(self._maps)

    def get(self, scenario: Scenario) -> SpeedMap:
        """The map of ``scenario``'s robot: computed at the first call, then the same object."""
        params = scenario.params
        ex = params.excitation
        # a rotor map is the exciter's device's (its start command aside)
        device = (dataclasses.replace(ex.unbalanced, speed=0.0) if ex.model == "unbalanced"
                  else None)
        key = (tuple((f.name, getattr(params, f.name)) for f in dataclasses.fields(params)
                     if f.name != "excitation"), scenario.settings.max_force, device)
        if key not in self._maps:
            self._maps[key] = compute_speed_map(scenario)
        return self._maps[key]


def add_speed_controller(sim, speed_map: SpeedMap | None = None, *,
                         maps: SpeedMaps | None = None, **parameters: Any) -> SpeedController:
    """Put the speed controller in ``sim``'s loop (a SimHarness or a SimProcess): in the sim's
    namespace, on sim time, driving that sim; returns the node (``ready`` at once).

    Parameters
    ----------
    sim : SimHarness or SimProcess
        The harness; its :attr:`scenario` gives the robot the map is for.
    speed_map : SpeedMap, optional
        The map to use (e.g. one for other parameters than the sim's).
    maps : SpeedMaps, optional
        Where maps are kept between calls (the fixture's is per session); without it the
        map is computed for this call.
    **parameters
        The controller's ROS parameters (``command_timeout``, ``kp``, ``ki`` ...).
    """
    if speed_map is None:
        speed_map = (maps if maps is not None else SpeedMaps()).get(sim.scenario)
    return sim.add_node(SpeedController(speed_map=speed_map, **sim.node_options(**parameters)))


__all__ = ["SpeedMaps", "add_speed_controller"]
