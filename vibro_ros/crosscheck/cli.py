"""``python -m vibro_ros.crosscheck``: vibro_ros against an independent MuJoCo model.

The command line (``vibro-crosscheck``): runs
:func:`~vibro_ros.crosscheck.compute.compute`, prints the table and a sentence per scenario,
and with ``--write`` regenerates the section ``crosscheck`` of docs/validation.md (between
its markers; the rest of the file belongs to ``vibro_ros.validate``) and
docs/img/crosscheck_default.png (``-o FILE``: that section in FILE instead). Exit status 1
when a check fails (:func:`~vibro_ros.crosscheck.verdicts.verdict`), 2 for bad input or a
missing ``mujoco``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vibro_ros.cli import (add_output, check_writable, fail, progress, tool_main,
                           tool_parser)
from vibro_ros.config import load_scenario
from vibro_ros.crosscheck.compute import compute
from vibro_ros.crosscheck.report import explain, format_section, format_table, plot
from vibro_ros.crosscheck.scenarios import QUICK_SCENARIOS
from vibro_ros.crosscheck.verdicts import verdicts
from vibro_ros.exceptions import VibroError

REPO = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO / "config" / "massless.yaml"   # the massless model vs its MuJoCo twin
DEFAULT_DOC = REPO / "docs" / "validation.md"
DEFAULT_IMG = REPO / "docs" / "img" / "crosscheck_default.png"
SECTION = "crosscheck"


@tool_main
def main(argv: list[str] | None = None) -> int:
    """The command line (see the module docstring); returns the exit status."""
    parser = tool_parser("vibro-crosscheck", __doc__.split("\n\n")[0])
    parser.add_argument("config", nargs="?", default=str(DEFAULT_CONFIG),
                        help="base scenario file (the variants change it)")
    parser.add_argument("--device", default=str(REPO / "config" / "default.yaml"),
                        help="the device's scenario file: the regimes (hop, landing, stops, floor) "
                             "are provoked from it")
    parser.add_argument("--quick", action="store_true",
                        help=f"short windows and the scenarios {', '.join(QUICK_SCENARIOS)} (test size)")
    parser.add_argument("--scenario", action="append", metavar="NAME", help="run only NAME (repeatable)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    add_output(parser, "Markdown file whose crosscheck section is written (its figure in img/ "
                       "beside it)", old=("--doc",))
    parser.add_argument("--write", action="store_true",
                        help="regenerate the crosscheck section of the repository's "
                             "docs/validation.md")
    parser.add_argument("--no-write", action="store_true", help=argparse.SUPPRESS)  # the default now
    args = parser.parse_args(argv)
    if args.write and args.output:
        parser.error("give --write or --output, not both")
    doc = DEFAULT_DOC if args.write else Path(args.output) if args.output else None
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    try:
        if doc is not None:
            check_writable(doc, "--output")
        base = load_scenario(args.config).params
        device = load_scenario(args.device).params
        results = compute(base, quick=args.quick, names=tuple(args.scenario) if args.scenario else None,
                          jobs=args.jobs, device=device, log=progress(args))
    except (ImportError, VibroError, ValueError) as exc:   # no mujoco, bad scenario or input
        fail(exc)
    print(format_table(results))
    vs = verdicts(results)
    for res, v in zip(results.scenarios, vs):
        print("  " + explain(res, v).replace("`", ""))
    print("stick creep (block, chosen settings, 25/50/90 % of mu*N): "
          + ", ".join(f"{c:.2e}" for n, _, c_list in results.block_creep if "chosen" in n for c in c_list)
          + f" m/s; mechanism at 25 %: {results.mechanism_creep:.2e} m/s")
    print(f"wall time {results.wall:.1f} s ({results.jobs} processes)")
    if doc is not None:
        from vibro_ros.reporting import write_section   # noqa: PLC0415
        img = doc.parent / "img" / DEFAULT_IMG.name
        name = plot(results, img)
        write_section(doc, SECTION, format_section(results, f"img/{name}" if name else None),
                      title="# Validation of the vibro_ros model")
        progress(args)(f"wrote the {SECTION} section of {doc}" + (f" and {img}" if name else ""))
    return 1 if any(v.failures for v in vs) else 0
