"""The ``sim`` executable (``ros2 run vibro_ros sim``, ``vibro-sim``): its command line, the
rclpy executor it runs, its stop condition (the start-up check for a second sim of the same
name, then ``--duration`` of sim time) and exit status. The node is
:class:`vibro_ros.ros.sim_node.VibroSim`."""

from __future__ import annotations

import sys
from typing import Callable

from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.task import Future

from vibro_ros.cli import ToolParser, program_name
from vibro_ros.exceptions import ConfigError
from vibro_ros.process import parse_arguments, run_process
from vibro_ros.ros.graph import StartupCheck
from vibro_ros.ros.sim_node import VibroSim


def _events_executor():
    from rclpy.experimental import EventsExecutor

    return EventsExecutor()


EXECUTORS = {"single": SingleThreadedExecutor, "events": _events_executor}


def main(argv: list[str] | None = None) -> int:
    """``sim [--duration SEC] [--real-time-factor F] [--executor E] [--ros-args ...]``.

    Exit status 0 when stopped by Ctrl-C/SIGTERM or at --duration; 1 if the model failed
    during a --duration run (without auto_reset); 2 for bad ROS arguments, a bad parameter,
    scenario or record path, or another node of the same name in the graph at start."""
    argv = list(sys.argv if argv is None else argv)
    parser = ToolParser(
        prog=program_name("sim"),
        description="vibro_ros virtual device: steps the suspension model in real time and "
                    "publishes odom, contact, friction_state, contact_mode, robot_markers, "
                    "diagnostics and /clock; subscribes wrench.",
        epilog="ROS arguments follow --ros-args, e.g. --ros-args --params-file "
               "config/default.yaml -p excitation.x.amplitude:=0.0 -r __ns:=/robot1")
    parser.add_argument("--duration", type=float, default=None, metavar="SEC",
                        help="stop after this much sim time (default: run until Ctrl-C; "
                             "inf: the same)")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="F",
                        help="override the real_time_factor parameter (0 = as fast as possible)")
    parser.add_argument("--executor", choices=sorted(EXECUTORS), default="single",
                        help="rclpy executor: 'single' (SingleThreadedExecutor, default) or "
                             "'events' (rclpy.experimental.EventsExecutor: usually less CPU, "
                             "see docs/performance.md)")
    args = parse_arguments(parser, argv)   # exits 2 on bad ROS arguments
    overrides = []
    if args.real_time_factor is not None:
        overrides.append(Parameter("real_time_factor", value=float(args.real_time_factor)))
    run = SimRun(args.duration)

    def build(process):
        node = VibroSim(parameter_overrides=overrides, ros_argv=argv)
        node.control.on_quit(process.request_stop)   # SetSimulationState STATE_QUITTING
        if args.executor == "events":
            node.control.synchronous()   # the EventsExecutor runs no coroutine services
        return node
    return run_process("sim", argv, build, executor=EXECUTORS[args.executor], until=run.until,
                       finish=lambda node: node.close(), exit_status=run.exit_status)


class SimRun:
    """The sim executable's stop condition and exit status (for process.run_process): the
    start-up check for a name conflict, then --duration ``duration`` [s] of sim time."""

    def __init__(self, duration: float | None) -> None:
        self.duration = duration
        self.check: StartupCheck | None = None
        self.done: Future | None = None

    def until(self, nodes) -> Callable[[], bool]:
        node = nodes[0]
        self.done = node.stop_after(self.duration) if self.duration is not None else None
        self.check = StartupCheck(node)
        return lambda: self.check.done() or (self.done is not None and self.done.done())

    def exit_status(self, nodes) -> int:
        """2 (a ConfigError) for a name conflict, 1 for a model failure in a --duration run."""
        if self.check is not None and self.check.conflict is not None:
            nodes[0].outputs.discard_recording()   # a refused start leaves no bag
            raise ConfigError(self.check.conflict)
        return 1 if nodes[0].fault is not None and self.done is not None else 0


if __name__ == "__main__":
    sys.exit(main())
