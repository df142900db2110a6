"""``vibro-analyze CONFIG``: statics, natural modes and the well-posedness verdict as a table."""

from __future__ import annotations

import argparse
import json

from vibro_ros.cli import add_scenario_argument, scenario_or_exit
from vibro_ros.model.analysis import analyze, format_analysis


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="vibro-analyze", description=__doc__,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    add_scenario_argument(parser)
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    a = analyze(scenario_or_exit(args).params)
    if args.json:
        print(json.dumps({
            "ok": a.verdict.ok, "verdict": a.verdict.message,
            "soft_direction": a.verdict.soft_direction, "preloads": a.preloads,
            "stiffness": a.stiffness.tolist(), "damping": a.damping.tolist(),
            "modes": [m.__dict__ for m in a.modes], "free_lengths": a.free_lengths,
            "touchdown_height": a.touchdown_height, "static_margin": a.static_margin,
            "peak_utilization": a.peak_utilization,
        }, indent=2, default=float))
    else:
        print(format_analysis(a))
    # Exit status 1 tells scripts the configuration would be refused.
    return 0 if a.verdict.ok or args.allow_unstable else 1


if __name__ == "__main__":
    raise SystemExit(main())
