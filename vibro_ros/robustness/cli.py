"""``python -m vibro_ros.robustness``: the robustness campaign (and the node soak run).

Runs :func:`~vibro_ros.robustness.campaign.campaign` on a scenario (a progress line per tenth
of the runs on stderr) and prints the checks. ``--soak SEC`` also runs the default sim with
the default drive node (:mod:`vibro_ros.ros.soak`). Exit status 1 when a check misses or the
soak run faults, 2 for bad input. The repository's docs/validation.md section is written from
the same run by ``python -m tools.robustness --write``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vibro_ros.cli import add_scenario_argument, fail, progress, tool_main, tool_parser
from vibro_ros.config import load_scenario
from vibro_ros.exceptions import VibroError
from vibro_ros.robustness.campaign import CampaignResult, campaign, criteria

REPO = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO / "config" / "default.yaml"


def parser(prog: str = "vibro-robustness") -> argparse.ArgumentParser:
    """The command line's parser (tools.robustness adds its --write to it)."""
    p = tool_parser(prog, __doc__.split("\n\n")[0])
    add_scenario_argument(p, default=str(DEFAULT_CONFIG))
    p.add_argument("--runs", type=int, default=1000, help="number of runs")
    p.add_argument("--first", type=int, default=0, help="index of the first run")
    p.add_argument("--seed", type=int, default=2026, help="campaign seed")
    p.add_argument("--duration", type=float, default=20.0, help="sim time per run [s]")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    p.add_argument("--soak", type=float, default=0.0, metavar="SEC",
                   help="also run the default sim + drive node for SEC of sim time (0: no)")
    return p


def run(args: argparse.Namespace):
    """Run and print -> (campaign result, soak result or None, exit status)."""
    try:
        if args.runs < 1 or args.first < 0 or args.soak < 0.0 or (args.jobs is not None
                                                                  and args.jobs < 1):
            raise ValueError(f"--runs and --jobs must be >= 1, --first and --soak >= 0 (got "
                             f"{args.runs}, {args.jobs}, {args.first}, {args.soak})")
        scenario = load_scenario(args.config)
        params = scenario.params.replace(allow_unstable=True) if args.allow_unstable \
            else scenario.params
        result: CampaignResult = campaign(
            params, runs=args.runs, seed=args.seed, duration=args.duration,
            period=1.0 / scenario.settings.physics_rate, max_force=scenario.settings.max_force,
            jobs=args.jobs, first=args.first, log=progress(args))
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
    status = 0 if all(c.meets for c in checks) and (soak is None or soak.ok) else 1
    return result, soak, status


@tool_main
def main(argv: list[str] | None = None) -> int:
    """The command line (see the module docstring); returns the exit status."""
    return run(parser().parse_args(argv))[2]
