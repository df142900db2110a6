"""vibro-speed-map: compute a scenario's speed map (the default ranges of vibro_ros.control)
and write it as a CSV that the speed controller loads (``speed_map`` parameter) instead of
computing it at start; prints how long it took, the drive family and the reachable range."""

from __future__ import annotations

import math

from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail,
                           positive_seconds, scenario_or_exit, tool_main, tool_parser)
from vibro_ros.control.planner import Planner
from vibro_ros.control.speed_map import DURATION, FORCES, TRANSIENT, ControlRanges, SpeedMap
from vibro_ros.exceptions import VibroError


@tool_main
def main(argv=None) -> int:
    ap = tool_parser("vibro-speed-map", __doc__)
    add_scenario_argument(ap)
    add_output(ap, "CSV to write (vibro-sweep's format), required", old=("--out",))
    ap.add_argument("--max-force", type=float, default=None,
                    help="largest force amplitude [N] (default: the scenario's max_force)")
    ap.add_argument("--forces", type=int, default=FORCES, help="force amplitudes per family")
    ap.add_argument("--duration", type=float, default=DURATION, help="seconds per lane")
    ap.add_argument("--transient", type=float, default=TRANSIENT,
                    help="seconds left out of the mean speed")
    args = ap.parse_args(argv)
    if args.output is None:
        ap.error("-o/--output FILE is required")
    sc = scenario_or_exit(args)
    try:
        positive_seconds(args.duration, "--duration")
        if not (math.isfinite(args.transient) and 0.0 <= args.transient < args.duration):
            raise ValueError(f"--transient must be in [0, --duration), got {args.transient!r}")
        check_writable(args.output, "--output")
        max_force = sc.settings.max_force if args.max_force is None else args.max_force
        ranges = ControlRanges.for_scenario(sc.params, max_force, forces=args.forces)
    except (VibroError, ValueError) as exc:
        fail(exc)
    m = SpeedMap.compute(sc.params, ranges, args.duration, args.transient)
    m.save(args.output)
    print(f"{len(m)} gaits in {m.wall_time:.1f} s wall time ({m.cpu_time:.1f} s CPU) -> {args.output}")
    try:
        p = Planner(m)
    except ValueError as exc:
        print(f"warning: {exc}")
        return 0
    f = p.forward or p.backward
    print(f"drive family: omega {f.unit.omega:.3f} rad/s, x_amplitude:y_amplitude "
          f"{f.unit.x_amplitude:.3f}:{f.unit.y_amplitude:.3f}, y_phase - x_phase "
          f"{f.unit.y_phase - f.unit.x_phase:+.3f} rad; {p.range_text()}")
    return 0


__all__ = ["main"]
