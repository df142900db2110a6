"""vibro-speed-map: compute a scenario's speed map (the default ranges of vibro_ros.control)
and write it as a CSV that the speed controller loads (``speed_map`` parameter) instead of
computing it at start; prints how long it took, the drive family and the reachable range.
With the unbalanced exciter (``excitation.model: unbalanced``) it computes the rotor map: the
walking speed over rotor speed commands from 0 to max_speed, each lane from rest with the
motor's lag (the CSV's swept column is excitation.unbalanced.speed, as a vibro-sweep over
that name writes it)."""

from __future__ import annotations

import math

from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail,
                           positive_seconds, scenario_or_exit, tool_main, tool_parser)
from vibro_ros.control.planner import Planner
from vibro_ros.control.speed_map import (DURATION, FORCES, ROTOR_DURATION, ROTOR_SPEEDS,
                                         ROTOR_TRANSIENT, TRANSIENT, ControlRanges, SpeedMap)
from vibro_ros.exceptions import VibroError


@tool_main
def main(argv=None) -> int:
    ap = tool_parser("vibro-speed-map", __doc__)
    add_scenario_argument(ap)
    add_output(ap, "CSV to write (vibro-sweep's format), required", old=("--out",))
    ap.add_argument("--max-force", type=float, default=None,
                    help="largest force amplitude [N] (default: the scenario's max_force)")
    ap.add_argument("--forces", type=int, default=FORCES, help="force amplitudes per family")
    ap.add_argument("--rotor-speeds", type=int, default=ROTOR_SPEEDS,
                    help="rotor speed commands from 0 to max_speed (unbalanced exciter)")
    ap.add_argument("--duration", type=float, default=None,
                    help=f"seconds per lane (default {DURATION:g}; {ROTOR_DURATION:g} for rotors)")
    ap.add_argument("--transient", type=float, default=None,
                    help=f"seconds left out of the mean speed (default {TRANSIENT:g}; "
                         f"{ROTOR_TRANSIENT:g} for rotors)")
    args = ap.parse_args(argv)
    if args.output is None:
        ap.error("-o/--output FILE is required")
    sc = scenario_or_exit(args)
    rotors = sc.params.excitation.model == "unbalanced"
    if args.duration is None:
        args.duration = ROTOR_DURATION if rotors else DURATION
    if args.transient is None:
        args.transient = ROTOR_TRANSIENT if rotors else TRANSIENT
    try:
        positive_seconds(args.duration, "--duration")
        if not (math.isfinite(args.transient) and 0.0 <= args.transient < args.duration):
            raise ValueError(f"--transient must be in [0, --duration), got {args.transient!r}")
        check_writable(args.output, "--output")
        if rotors:
            if not (isinstance(args.rotor_speeds, int) and args.rotor_speeds >= 2):
                raise ValueError(f"--rotor-speeds must be a whole number >= 2, got "
                                 f"{args.rotor_speeds!r}")
            return _rotor_map(sc.params, args)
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


def _rotor_map(params, args) -> int:
    import numpy as np

    u = params.excitation.unbalanced
    m = SpeedMap.compute_rotors(params, np.linspace(0.0, u.max_speed, args.rotor_speeds),
                                args.duration, args.transient)
    m.save(args.output)
    print(f"{len(m)} rotor speeds in {m.wall_time:.1f} s wall time ({m.cpu_time:.1f} s CPU) "
          f"-> {args.output}")
    try:
        p = Planner(m)
    except ValueError as exc:
        print(f"warning: {exc}")
        return 0
    top = p.forward.unit.scaled(float(p.forward.force[-1])).omega if p.forward else 0.0
    print(f"drive: {u.rotors} rotor(s), force line {math.degrees(u.direction):.1f} deg, rotor "
          f"speeds 0 .. {top:.2f} rad/s (lift-off-free, monotone); {p.range_text()}")
    return 0


__all__ = ["main"]
