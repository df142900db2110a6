"""``vibro-explore`` (``python -m vibro_ros.explore``): run the maps, write the report."""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail, progress,
                           scenario_or_exit, tool_main, tool_parser)
from vibro_ros.exceptions import VibroError
from vibro_ros.explore.figures import figures
from vibro_ros.explore.findings import Findings
from vibro_ros.explore.maps import run_maps, run_optimum, specs
from vibro_ros.explore.text import report
from vibro_ros.reporting import machine_info

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "exploration.md"


@tool_main
def main(argv: list[str] | None = None) -> int:
    from vibro_ros.explore import __doc__ as doc
    parser = tool_parser("vibro-explore", doc.split("\n\n")[0])
    add_scenario_argument(parser, default=str(ROOT / "config" / "default.yaml"))
    add_output(parser, "write the Markdown report to FILE (its images go to img/ beside it)",
               old=("--out",))
    parser.add_argument("--write", action="store_true",
                        help=f"regenerate the repository's {DOC.relative_to(ROOT)} (and docs/img/)")
    parser.add_argument("--quick", action="store_true", help="coarse grids (smoke test)")
    args = parser.parse_args(argv)
    if args.write and args.output:
        parser.error("give --write or --output, not both")
    out = DOC if args.write else Path(args.output) if args.output else None
    if out is not None:
        try:
            check_writable(out, "--output")
        except VibroError as exc:
            fail(exc)
    base = scenario_or_exit(args).params
    say = progress(args)
    start = time.monotonic()
    maps = run_maps(base, args.quick, not args.quiet)
    optimum = run_optimum(base, args.quick, not args.quiet)
    wall = time.monotonic() - start
    f = Findings.of(base, maps)
    config = Path(args.config).resolve()
    shown = config.relative_to(ROOT) if config.is_relative_to(ROOT) else config
    meta = {"lanes": sum(len(m["lane"]) for m in maps.values()) + optimum["opt"].evaluations,
            "wall": wall, "machine": machine_info(("numpy", "scipy")), "optimum": optimum,
            "config": str(shown)}
    with tempfile.TemporaryDirectory() as scratch:   # print only: the figures go nowhere
        folder = out.parent if out is not None else Path(scratch)
        figs = figures(base, maps, f, folder / "img")
        text = report(base, maps, f, figs, specs(args.quick), meta)
    if out is None:
        sys.stdout.write(text)
        return 0
    out.write_text(text)
    say(f"wrote {out} and {', '.join(figs.values())}")
    return 0
