"""``python -m vibro_ros.robustness``: the robustness campaign (and the node soak run).

Runs :func:`~vibro_ros.robustness.campaign.campaign` on a scenario, prints the checks, and
writes the section ``robustness`` of docs/validation.md (between its markers). ``--soak SEC``
also runs the default sim with the default drive node (:mod:`vibro_ros.ros.soak`). Exit
status 1 when a check misses or the soak run faults, 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import VibroError
from vibro_ros.robustness.campaign import campaign, criteria
from vibro_ros.robustness.report import format_section

REPO = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO / "config" / "default.yaml"
DEFAULT_DOC = REPO / "docs" / "validation.md"
SECTION = "robustness"


def main(argv: list[str] | None = None) -> int:
    """The command line (see the module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(prog="vibro-robustness", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("config", nargs="?", default=str(DEFAULT_CONFIG), help="scenario file")
    parser.add_argument("--runs", type=int, default=1000, help="number of runs")
    parser.add_argument("--first", type=int, default=0, help="index of the first run")
    parser.add_argument("--seed", type=int, default=2026, help="campaign seed")
    parser.add_argument("--duration", type=float, default=20.0, help="sim time per run [s]")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    parser.add_argument("--soak", type=float, default=0.0, metavar="SEC",
                        help="also run the default sim + drive node for SEC of sim time (0: no)")
    parser.add_argument("--doc", default=str(DEFAULT_DOC), help="Markdown file whose robustness section is written")
    parser.add_argument("--no-write", action="store_true", help="print only; leave the docs alone")
    args = parser.parse_args(argv)
    try:
        if args.runs < 1 or args.first < 0 or args.soak < 0.0:
            raise ValueError(f"--runs must be >= 1, --first and --soak >= 0 (got {args.runs}, "
                             f"{args.first}, {args.soak})")
        scenario = load_scenario(args.config)
        result = campaign(scenario.params, runs=args.runs, seed=args.seed, duration=args.duration,
                          period=1.0 / scenario.settings.physics_rate,
                          max_force=scenario.settings.max_force, jobs=args.jobs, first=args.first)
    except (VibroError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    checks = criteria(result)
    for c in checks:
        print(f"{c.name:28s} limit {c.limit:40s} worst {c.worst:14s} "
              f"{'meets' if c.meets else f'misses ({len(c.bad)} runs, e.g. {list(c.bad[:5])})'}")
    for x in result.records:
        if x.failure is not None and args.runs <= 20:
            print(f"run {x.index}: {x.failure.kind} at t = {x.failure.time:.3f} s: {x.failure.message}")
    print(f"wall time {result.wall:.1f} s ({result.jobs} processes)")
    soak = None
    if args.soak > 0.0:
        from vibro_ros.ros.soak import soak as run_soak   # noqa: PLC0415  (ROS only when asked)
        soak = run_soak(args.soak)
        print(f"soak: {soak.sim_time:g} s of sim time, " + ("no fault" if soak.ok else f"fault: {soak.fault}"))
    if not args.no_write:
        from vibro_ros.reporting import write_section   # noqa: PLC0415
        command = "python -m vibro_ros.robustness" + (f" --soak {args.soak:g}" if soak else "")
        write_section(args.doc, SECTION, format_section(result, soak, command),
                      title="# Validation of the vibro_ros model")
        print(f"wrote the {SECTION} section of {args.doc}")
    return 0 if all(c.meets for c in checks) and (soak is None or soak.ok) else 1
