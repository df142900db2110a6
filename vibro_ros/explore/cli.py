"""``vibro-explore`` (``python -m vibro_ros.explore``): run the maps, write the report."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from vibro_ros.config import load_scenario
from vibro_ros.explore.figures import figures
from vibro_ros.explore.findings import Findings
from vibro_ros.explore.maps import run_maps, run_optimum, specs
from vibro_ros.explore.text import report
from vibro_ros.reporting import machine_info

ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str] | None = None) -> int:
    from vibro_ros.explore import __doc__ as doc
    parser = argparse.ArgumentParser(prog="vibro-explore", description=doc)
    parser.add_argument("--config", default=str(ROOT / "config" / "default.yaml"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "exploration.md"),
                        help="the Markdown report (its images go to img/ beside it)")
    parser.add_argument("--quick", action="store_true", help="coarse grids (smoke test)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    base = load_scenario(args.config).params
    start = time.monotonic()
    maps = run_maps(base, args.quick, not args.quiet)
    optimum = run_optimum(base, args.quick, not args.quiet)
    wall = time.monotonic() - start
    f = Findings.of(base, maps)
    out = Path(args.out)
    figs = figures(base, maps, f, out.parent / "img")
    config = Path(args.config).resolve()
    shown = config.relative_to(ROOT) if config.is_relative_to(ROOT) else config
    meta = {"lanes": sum(len(m["lane"]) for m in maps.values()) + optimum["opt"].evaluations,
            "wall": wall, "machine": machine_info(("numpy", "scipy")), "optimum": optimum,
            "config": str(shown)}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(report(base, maps, f, figs, specs(args.quick), meta))
    print(f"wrote {out} and {', '.join(figs.values())}")
    return 0
