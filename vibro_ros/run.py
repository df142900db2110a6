"""``python -m vibro_ros.run CONFIG --duration T``: step a scenario headless from rest.

Prints a summary (``--json``: one JSON object) and optionally writes the full time history
as CSV (columns in vibro_ros.model.simulate.COLUMNS, SI units, paper axes).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys

from vibro_ros.cli import add_scenario_argument, fail, scenario_or_exit
from vibro_ros.exceptions import VibroError
from vibro_ros.model.simulate import COLUMNS, simulate, summarize


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="vibro-run", description=__doc__,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    add_scenario_argument(parser)
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time [s]")
    parser.add_argument("--period", type=float, default=None,
                        help="physics period [s] (default: 1/physics_rate of the scenario)")
    parser.add_argument("--csv", metavar="FILE", help="write the time history to FILE")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.duration) and args.duration > 0):
        fail(ValueError(f"--duration must be > 0 s, got {args.duration}"))
    scenario = scenario_or_exit(args)
    period = args.period or 1.0 / scenario.settings.physics_rate
    if args.csv:
        try:  # fail before the run, not after it
            open(args.csv, "w").close()
        except OSError as exc:
            fail(exc)
    try:
        traj = simulate(scenario.params, args.duration, period=period)
    except (VibroError, ValueError) as exc:
        fail(exc)
    summary = summarize(traj)
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(COLUMNS)
            writer.writerows(traj.data.tolist())
    if args.json:
        print(json.dumps(summary.as_dict()))
    else:
        d = summary.as_dict()
        shares = ", ".join(f"{k} {v:.1%}" for k, v in d.pop("mode_share").items())
        for key, value in d.items():
            print(f"{key:24s} {value:.6g}" if isinstance(value, float) else f"{key:24s} {value}")
        print(f"{'mode_share':24s} {shares}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
