"""``python -m tools.explore``: run vibro_ros.explore's maps and write docs/exploration.md."""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from tools.explore.figures import figures
from tools.explore.findings import Findings
from tools.explore.text import report
from tools.reporting import machine_info
from vibro_ros.cli import (add_output, add_scenario_argument, add_write, checked_output,
                           progress, scenario_or_exit, tool_main, tool_parser)
from vibro_ros.explore.maps import run_maps, run_optimum, specs

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "exploration.md"


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = tool_parser("python -m tools.explore", __doc__)
    add_scenario_argument(parser, default=str(ROOT / "config" / "default.yaml"))
    add_output(parser, "write the Markdown report to FILE (its images go to img/ beside it)")
    add_write(parser, "docs/exploration.md (and docs/img/)")
    parser.add_argument("--quick", action="store_true", help="coarse grids (smoke test)")
    args = parser.parse_args(argv)
    out = checked_output(parser, args, DOC)
    base = scenario_or_exit(args).params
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
    progress(args)(f"wrote {out} and {', '.join(figs.values())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
