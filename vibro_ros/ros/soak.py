"""The soak run: the default sim driven by the default ``drive`` node, as fast as possible.

``ros2 run vibro_ros sim`` and ``ros2 run vibro_ros drive`` with their defaults, in one
process and one executor: the sim at ``real_time_factor`` 0 with its own pacing timer (one
publish period per tick, the executor serving the commands in between) and the drive node on
the sim's ``/clock`` (``use_sim_time``), so the whole run is in sim time and needs no wall
clock. :func:`soak` runs it for a given sim time and reports whether the sim faulted.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from vibro_ros.ros.drive_node import Drive
from vibro_ros.ros.sim_node import VibroSim
from vibro_ros.ros.stepping import fault_text


@dataclass(frozen=True)
class SoakResult:
    """sim_time [s] reached; fault: the sim's model failure (None: none); commands: wrench
    messages the sim received, published: the drive node's count; timeouts: commands the
    sim's watchdog dropped (0: the drive's force acted all along); distance [m]: travel;
    wall [s]: the run's wall time."""

    sim_time: float
    fault: str | None
    commands: int
    published: int
    timeouts: int
    distance: float
    wall: float

    @property
    def ok(self) -> bool:
        return self.fault is None


def soak(duration: float = 600.0, *, context: Context | None = None,
         domain_id: int | None = None) -> SoakResult:
    """Run the default sim and the default drive node for ``duration`` [s] of sim time at
    real_time_factor 0 (see the module). ``context``: an initialized rclpy context to use;
    else one is made (on ``domain_id`` when given) and shut down at the end."""
    if not duration > 0.0:
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    own = context is None
    if own:
        context = Context()
        rclpy.init(context=context, **({} if domain_id is None else {"domain_id": domain_id}))
    executor = SingleThreadedExecutor(context=context)
    sim = drive = None
    try:
        sim = VibroSim(context=context, parameter_overrides=[
            Parameter("real_time_factor", value=0.0), Parameter("status_period", value=0.0)])
        drive = Drive(context=context, parameter_overrides=[Parameter("use_sim_time", value=True)])
        executor.add_node(sim)
        executor.add_node(drive)
        start = time.perf_counter()
        done = sim.stop_after(duration)
        executor.spin_until_future_complete(done)
        wall = time.perf_counter() - start
        fault = fault_text(sim.fault) if sim.fault is not None else None
        return SoakResult(sim.sim_time, fault, sim.stats.commands, drive.published,
                          sim.stats.watchdog_timeouts, sim.distance, wall)
    finally:
        for node in (drive, sim):
            if node is not None:
                executor.remove_node(node)
                if node is sim:
                    node.close()
                node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        if own:
            context.try_shutdown()


__all__ = ["SoakResult", "soak"]
