"""Test your own ROS 2 nodes against the virtual robot, launch-free, in plain pytest.

``pip install vibro_ros`` registers a pytest plugin (:mod:`vibro_ros.testing.plugin`); its
fixtures ``vibro_sim``, ``vibro_sim_factory``, ``vibro_sim_process`` and ``vibro_isolation``
are all a test needs. The same parts work without pytest::

    from vibro_ros.testing import RosIsolation, SimHarness

    with RosIsolation() as iso, SimHarness(iso.context) as sim:
        sim.add_node(MyNode(**sim.node_options()))
        sim.advance(10.0)

- :class:`RosIsolation`: an rclpy context on a DDS domain of its own, loopback discovery.
- :class:`SimHarness`: the sim, an observer and the test's nodes in one executor, stepped
  in lockstep in sim time (deterministic, faster than real time).
- :class:`SimProcess`: the sim as a subprocess, with the same helpers, paced by its clock.
- :class:`Odom`, :class:`Contact`: the latest odom and contact as values.
- :func:`read_sensors`, :func:`inject_fault` (:mod:`vibro_ros.testing.sensors`): the robot's
  IMU, encoder and tracked pose as a stack reads them, and hardware faults on demand.
- :func:`add_speed_controller`, :class:`SpeedMaps`: the speed controller in the loop, for
  nodes that drive the robot with cmd_vel (the map computed once per robot).

Guide with complete examples: docs/testing.md.

Importing this package imports no ROS: the names load on first use, so that the pytest
plugin costs nothing in a test run that does not use it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below, for type checkers and IDEs
    from vibro_ros.model.state import Mode
    from vibro_ros.testing.isolation import HarnessError, RosIsolation
    from vibro_ros.testing.observe import Contact, Odom
    from vibro_ros.testing.remote import SimProcess
    from vibro_ros.testing.sensors import SensorReader, inject_fault, read_sensors
    from vibro_ros.testing.sim import DEFAULT_WALL_TIMEOUT, SimHarness
    from vibro_ros.testing.speed import SpeedMaps, add_speed_controller

_HOMES = {"Mode": "vibro_ros.model.state", "HarnessError": "vibro_ros.testing.isolation",
          "RosIsolation": "vibro_ros.testing.isolation", "Contact": "vibro_ros.testing.observe",
          "Odom": "vibro_ros.testing.observe", "SimProcess": "vibro_ros.testing.remote",
          "DEFAULT_WALL_TIMEOUT": "vibro_ros.testing.sim", "SimHarness": "vibro_ros.testing.sim",
          "SpeedMaps": "vibro_ros.testing.speed", "add_speed_controller": "vibro_ros.testing.speed",
          "read_sensors": "vibro_ros.testing.sensors", "inject_fault": "vibro_ros.testing.sensors",
          "SensorReader": "vibro_ros.testing.sensors"}
__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module 'vibro_ros.testing' has no attribute {name!r}")
    return getattr(importlib.import_module(_HOMES[name]), name)
