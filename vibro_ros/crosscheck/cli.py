"""``python -m vibro_ros.crosscheck``: vibro_ros against an independent MuJoCo model.

The command line (``vibro-crosscheck``): runs :func:`~vibro_ros.crosscheck.compute.compute`
(a progress line per finished run on stderr), prints the table and a sentence per scenario.
Exit status 1 when a check fails (:func:`~vibro_ros.crosscheck.verdicts.verdict`), 2 for bad
input or a missing ``mujoco``. The repository's docs/validation.md section is written from
the same run by ``python -m tools.crosscheck --write``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vibro_ros.cli import fail, progress, tool_main, tool_parser
from vibro_ros.config import load_scenario
from vibro_ros.crosscheck.compute import Results, compute
from vibro_ros.crosscheck.scenarios import QUICK_SCENARIOS
from vibro_ros.crosscheck.table import explain, format_table
from vibro_ros.crosscheck.verdicts import verdicts
from vibro_ros.exceptions import VibroError

REPO = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO / "config" / "massless.yaml"   # the massless model vs its MuJoCo twin


def parser(prog: str = "vibro-crosscheck") -> argparse.ArgumentParser:
    """The command line's parser (tools.crosscheck adds its --write to it)."""
    p = tool_parser(prog, __doc__.split("\n\n")[0])
    p.add_argument("config", nargs="?", default=str(DEFAULT_CONFIG),
                   help="base scenario file (the variants change it)")
    p.add_argument("--device", default=str(REPO / "config" / "default.yaml"),
                   help="the device's scenario file: the regimes (hop, landing, stops, floor) "
                        "are provoked from it")
    p.add_argument("--quick", action="store_true",
                   help=f"short windows and the scenarios {', '.join(QUICK_SCENARIOS)} (test size)")
    p.add_argument("--scenario", action="append", metavar="NAME", help="run only NAME (repeatable)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    return p


def run(args: argparse.Namespace) -> Results:
    """Compute and print; exit 2 with one line for bad input or a missing mujoco."""
    if args.jobs is not None and args.jobs < 1:
        fail(f"--jobs must be >= 1, got {args.jobs}")
    try:
        base = load_scenario(args.config).params
        device = load_scenario(args.device).params
        results = compute(base, quick=args.quick, names=tuple(args.scenario) if args.scenario else None,
                          jobs=args.jobs, device=device, log=progress(args))
    except (ImportError, VibroError, ValueError) as exc:   # no mujoco, bad scenario or input
        fail(exc)
    print(format_table(results))
    for res, v in zip(results.scenarios, verdicts(results)):
        print("  " + explain(res, v).replace("`", ""))
    print("stick creep (block, chosen settings, 25/50/90 % of mu*N): "
          + ", ".join(f"{c:.2e}" for n, _, c_list in results.block_creep if "chosen" in n for c in c_list)
          + f" m/s; mechanism at 25 %: {results.mechanism_creep:.2e} m/s")
    print(f"wall time {results.wall:.1f} s ({results.jobs} processes)")
    return results


def status(results: Results) -> int:
    """1 when a check fails, else 0."""
    return 1 if any(v.failures for v in verdicts(results)) else 0


@tool_main
def main(argv: list[str] | None = None) -> int:
    """The command line (see the module docstring); returns the exit status."""
    return status(run(parser().parse_args(argv)))
