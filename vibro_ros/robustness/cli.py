"""``python -m vibro_ros.robustness``: the robustness campaign (and the node soak run).

Runs :func:`~vibro_ros.robustness.campaign.campaign` on a scenario and prints the checks;
``--write`` regenerates the section ``robustness`` of docs/validation.md (between its
markers; ``-o FILE``: that section in FILE instead). ``--soak SEC``
also runs the default sim with the default drive node (:mod:`vibro_ros.ros.soak`). Exit
status 1 when a check misses or the soak run faults, 2 for bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail, progress,
                           tool_main, tool_parser)
from vibro_ros.config import load_scenario
from vibro_ros.exceptions import VibroError
from vibro_ros.robustness.campaign import campaign, criteria
from vibro_ros.robustness.report import format_section

REPO = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO / "config" / "default.yaml"
DEFAULT_DOC = REPO / "docs" / "validation.md"
SECTION = "robustness"


@tool_main
def main(argv: list[str] | None = None) -> int:
    """The command line (see the module docstring); returns the exit status."""
    parser = tool_parser("vibro-robustness", __doc__.split("\n\n")[0])
    add_scenario_argument(parser, default=str(DEFAULT_CONFIG))
    parser.add_argument("--runs", type=int, default=1000, help="number of runs")
    parser.add_argument("--first", type=int, default=0, help="index of the first run")
    parser.add_argument("--seed", type=int, default=2026, help="campaign seed")
    parser.add_argument("--duration", type=float, default=20.0, help="sim time per run [s]")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    parser.add_argument("--soak", type=float, default=0.0, metavar="SEC",
                        help="also run the default sim + drive node for SEC of sim time (0: no)")
    add_output(parser, "Markdown file whose robustness section is written", old=("--doc",))
    parser.add_argument("--write", action="store_true",
                        help="regenerate the robustness section of the repository's "
                             "docs/validation.md")
    parser.add_argument("--no-write", action="store_true", help=argparse.SUPPRESS)  # the default now
    args = parser.parse_args(argv)
    if args.write and args.output:
        parser.error("give --write or --output, not both")
    doc = DEFAULT_DOC if args.write else Path(args.output) if args.output else None
    try:
        if args.runs < 1 or args.first < 0 or args.soak < 0.0 or (args.jobs is not None
                                                                  and args.jobs < 1):
            raise ValueError(f"--runs and --jobs must be >= 1, --first and --soak >= 0 (got "
                             f"{args.runs}, {args.jobs}, {args.first}, {args.soak})")
        if doc is not None:
            check_writable(doc, "--output")
        scenario = load_scenario(args.config)
        if args.allow_unstable:
            scenario = type(scenario)(scenario.params.replace(allow_unstable=True),
                                      scenario.settings, scenario.source)
        result = campaign(scenario.params, runs=args.runs, seed=args.seed, duration=args.duration,
                          period=1.0 / scenario.settings.physics_rate,
                          max_force=scenario.settings.max_force, jobs=args.jobs, first=args.first,
                          log=progress(args))
    except (VibroError, ValueError) as exc:
        fail(exc)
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
    if doc is not None:
        from vibro_ros.reporting import write_section   # noqa: PLC0415
        command = "python -m vibro_ros.robustness --write" + (f" --soak {args.soak:g}" if soak else "")
        write_section(doc, SECTION, format_section(result, soak, command),
                      title="# Validation of the vibro_ros model")
        progress(args)(f"wrote the {SECTION} section of {doc}")
    return 0 if all(c.meets for c in checks) and (soak is None or soak.ok) else 1
