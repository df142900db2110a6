"""Fit benchmark: a 30 s log, 6 free parameters, wall time of ``vibro_ros.fit.fit``.

Writes the ``fit`` section of docs/performance.md (``--no-write``: print only). Run::

    python bench/bench_fit.py                 # about 2 minutes
    python bench/bench_fit.py --no-write --jobs 2

The log is made by the model (a parameter set away from the default scenario, 100 Hz
odometry with measurement noise, :mod:`vibro_ros.fit.synth`); the fit frees k1, k2, c2,
mu_s, mu_k and m1 from config/default.yaml's values with the CLI's defaults (4 starts, the
last 20 % held out). The target: under 60 s of wall time on the 2-core machine. Each job
count is run once (the kernel is compiled before timing); the machine's load average at
the start and end is printed with the figures, since other processes share the cores.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from vibro_ros.fit.names import parse_free  # noqa: E402
from vibro_ros.fit.pipeline import FitOptions, fit  # noqa: E402
from vibro_ros.fit.synth import model_log  # noqa: E402
from vibro_ros.model import Params  # noqa: E402
from tools.reporting import machine_info, write_section  # noqa: E402

FREE = "k1,k2,c2,mu_s,mu_k,m1"
TRUTH = dict(k1=1.25e4, k2=2.6e4, c2=60.0, mu_s=0.65, mu_k=0.47, m1=31.0)
TARGET = 60.0   # [s] wall


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=30.0, help="log length [s] (30)")
    parser.add_argument("--jobs", type=int, nargs="+", default=[os.cpu_count() or 1, 1],
                        help="thread counts to time (all cores, then 1)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    parser.add_argument("--output", default=str(REPO / "docs" / "performance.md"))
    args = parser.parse_args(argv)
    base = Params()
    truth = base.replace(**TRUTH)
    log = model_log(truth, args.duration, seed=11)
    free = parse_free(FREE, base)
    fit(model_log(truth, 2.0, seed=1), base, free[:1], FitOptions(starts=1))   # compile, warm up
    rows = []
    for jobs in args.jobs:
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        rep = fit(log, base, free, FitOptions(jobs=jobs))
        wall = time.perf_counter() - t0
        rows.append((jobs, wall, rep, load0, os.getloadavg()[0]))
        print(f"jobs {jobs}: {wall:.1f} s wall, {rep.runs} model runs, converged {rep.converged}, "
              f"load {load0:.1f} -> {os.getloadavg()[0]:.1f}", flush=True)
    jobs, wall, rep, _, _ = rows[0]
    inside = sum(e.identifiable and e.low <= TRUTH[e.name] <= e.high for e in rep.estimates)
    lines = ["## Fit (bench/bench_fit.py)", "",
             f"`python bench/bench_fit.py`: `vibro_ros.fit.fit` on a {args.duration:g} s log (100 Hz "
             f"odometry with noise, made by the model), {len(free)} free parameters ({FREE}) from "
             "config/default.yaml's values, 4 starts, last 20 % held out. Machine: "
             f"{machine_info()}; shared with other engineers' work (load averages below).", "",
             "| threads | wall [s] | model runs | runs/s | load at start -> end | converged |",
             "|---:|---:|---:|---:|---|---|"]
    for j, w, r, l0, l1 in rows:
        lines.append(f"| {j} | {w:.1f} | {r.runs} | {r.runs / w:.1f} | {l0:.1f} -> {l1:.1f} | "
                     f"{'yes' if r.converged else 'no'} |")
    verdict = "meets" if wall < TARGET and rep.converged else "misses"
    lines += ["", f"With {jobs} threads the fit took {wall:.1f} s: it **{verdict}** the target of "
              f"under {TARGET:g} s. {inside} of {len(free)} true values lie inside their 95 % "
              f"intervals; held-out average speed error {100 * rep.held_out.speed_error:+.2f} %."]
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(args.output, "fit", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
