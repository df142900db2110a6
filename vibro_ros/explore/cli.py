"""``vibro-explore`` (``python -m vibro_ros.explore``): run the maps, print what they show.

One line per map (its lanes, the fastest forward lane and its speed, how many lanes walk
backward and hop) and the optimum under the base's force budget; ``--json`` prints the same
as one object, ``-o FILE`` writes every lane of every map as CSV (a ``map`` column, then
vibro-sweep's columns). The repository's docs/exploration.md is written from the same runs by
``python -m tools.explore --write``.
"""

from __future__ import annotations

import csv
import math

import numpy as np

from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail, json_text,
                           scenario_or_exit, tool_main, tool_parser)
from vibro_ros.exceptions import VibroError
from vibro_ros.explore.maps import REVERSE, run_maps, run_optimum

DEFAULT_CONFIG = "config/default.yaml"


def summary(maps: dict, optimum: dict) -> dict:
    """Per map: lanes, valid lanes, the fastest lane (its swept values, mean speed [m/s]),
    backward and hopping lanes; the optimum (values, mean speed [m/s], evaluations)."""
    out = {}
    for name, r in maps.items():
        v = np.asarray(r["mean_speed"], dtype=float)
        ok = np.asarray(r["valid"], dtype=bool) & np.isfinite(v)
        best = int(np.argmax(np.where(ok, v, -np.inf))) if ok.any() else None
        out[name] = {
            "lanes": int(len(v)), "valid": int(ok.sum()),
            "fastest": None if best is None else {
                **{a.name: float(r[a.name][best]) for a in r.axes},
                "mean_speed": float(v[best])},
            "backward": int((ok & (v < REVERSE)).sum()),
            "hopping": int((ok & np.asarray(r["detached"], dtype=bool)).sum()),
        }
    opt = optimum["opt"]
    out["optimum"] = {"values": dict(opt.values), "mean_speed": opt.mean_speed,
                      "feasible": opt.feasible, "evaluations": opt.evaluations}
    return out


def text(s: dict) -> str:
    lines = []
    for name, m in s.items():
        if name == "optimum":
            continue
        best = m["fastest"]
        where = ("none valid" if best is None else "fastest " + ", ".join(
            f"{k} = {v:.4g}" for k, v in best.items() if k != "mean_speed")
            + f": {best['mean_speed']:+.4f} m/s")
        lines.append(f"{name:10s} {m['lanes']} lanes ({m['valid']} valid), {where}; "
                     f"{m['backward']} walk backward, {m['hopping']} hop")
    o = s["optimum"]
    speed = f"{o['mean_speed']:+.4f} m/s" if math.isfinite(o["mean_speed"]) else "n/a"
    lines.append(f"optimum    {', '.join(f'{k} = {v:.4g}' for k, v in o['values'].items())}: "
                 f"{speed} ({'feasible' if o['feasible'] else 'infeasible'}, "
                 f"{o['evaluations']} candidates)")
    return "\n".join(lines)


def write_lanes(maps: dict, path: str) -> None:
    names = sorted({c for r in maps.values() for c in r.columns})
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["map", *names])
        for name, r in maps.items():
            cols = [r.columns.get(c) for c in names]
            for i in range(len(r["mean_speed"])):
                w.writerow([name, *("" if c is None else c[i] for c in cols)])


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = tool_parser("vibro-explore", __doc__.split("\n\n")[0])
    add_scenario_argument(parser, default=DEFAULT_CONFIG)
    add_output(parser, "write every lane of every map to FILE (CSV)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="coarse grids (smoke test)")
    args = parser.parse_args(argv)
    if args.output:
        try:
            check_writable(args.output, "--output")
        except VibroError as exc:
            fail(exc)
    base = scenario_or_exit(args).params
    maps = run_maps(base, args.quick, not args.quiet)
    optimum = run_optimum(base, args.quick, not args.quiet)
    s = summary(maps, optimum)
    print(json_text(s, indent=2) if args.json else text(s))
    if args.output:
        try:
            write_lanes(maps, args.output)
        except OSError as exc:
            fail(f"cannot write --output {args.output!r}: {exc.strerror or exc}", code=1)
    return 0
