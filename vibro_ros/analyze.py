"""``vibro-analyze CONFIG``: statics, natural modes and the well-posedness verdict as a table.

The verdict linearizes the legs about the rest state: it covers small motions only. A short
run from rest under the scenario's excitation (the large-motion check,
:func:`vibro_ros.model.motion_check.large_motion_check`) follows it and says whether the
robot stays up, collapses onto its body, sinks or makes the model fail.
"""

from __future__ import annotations

import argparse

from vibro_ros.cli import (add_scenario_argument, json_text, scenario_or_exit, tool_main,
                           tool_parser)
from vibro_ros.model.analysis import analyze, format_analysis
from vibro_ros.model.motion_check import DEFAULT_DURATION, MotionCheck, large_motion_check


def _positive_seconds(text: str) -> float:
    value = float(text)
    if not value >= 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number of seconds >= 0, got {text!r}")
    return value


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = tool_parser("vibro-analyze", __doc__.split("\n\n")[0])
    add_scenario_argument(parser)
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--motion-check", type=_positive_seconds, default=DEFAULT_DURATION,
                        metavar="SEC", help="length of the large-motion check from rest [s] (0: skip it)")
    args = parser.parse_args(argv)
    params = scenario_or_exit(args).params
    a = analyze(params)
    motion: MotionCheck | None = None
    if args.motion_check > 0.0 and (a.verdict.ok or args.allow_unstable):
        motion = large_motion_check(params, args.motion_check)
    if args.json:
        print(json_text({
            "ok": a.verdict.ok, "verdict": a.verdict.message, "verdict_scope": "small motions",
            "soft_direction": a.verdict.soft_direction, "preloads": a.preloads,
            "stiffness": a.stiffness.tolist(), "damping": a.damping.tolist(),
            "modes": [m.__dict__ for m in a.modes], "free_lengths": a.free_lengths,
            "touchdown_height": a.touchdown_height, "static_margin": a.static_margin,
            "peak_utilization": a.peak_utilization,
            "large_motion": None if motion is None else {**motion.__dict__, "ok": motion.ok},
        }, indent=2))
    else:
        print(format_analysis(a))
        print("  (the verdict covers small motions about the rest state: the legs linearized)")
        if motion is not None:
            print(("LARGE MOTION: OK - " if motion.ok else f"LARGE MOTION: {motion.outcome.upper()} - ")
                  + motion.message + f" ({args.motion_check:g} s from rest under the scenario's excitation)")
    # Exit status 1 tells scripts the configuration would be refused or does not stay up.
    refused = not (a.verdict.ok or args.allow_unstable)
    return 1 if refused or (motion is not None and not motion.ok) else 0


if __name__ == "__main__":
    raise SystemExit(main())
