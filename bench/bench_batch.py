"""Batch throughput: the batch stepper versus looping the single Stepper versus MuJoCo.

Writes the ``batch`` section of docs/performance.md (``--no-write``: print only). Run:
``python bench/bench_batch.py`` (``make bench`` runs every bench script).

Workload: ``n`` lanes of the default scenario with the excitation frequency spread evenly
over 20..40 rad/s (a speed-map row through the resonance: plenty of stick-slip switches),
timed after a 0.3 s start-up. Throughput = lanes x periods / wall second; "sim-s/s" =
simulated robot-seconds per wall second (steps/s x step size), the figure to compare across
engines with different step sizes. The same lanes are also stepped one by one with the
single Stepper (the loop the batch replaces) and compared state by state. MuJoCo steps
``n`` copies of the equivalent model (vibro_ros.crosscheck.mujoco_model, the cross-check's
builder, its settings: 0.1 ms steps, noslip iterations) in one MjModel with the excitation
applied every step, and once more at the batch's 1 ms step (same step count; MuJoCo's
accuracy at that step is not validated).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.stepper import Stepper
from vibro_ros.reporting import machine_info, write_section

ROOT = Path(__file__).resolve().parents[1]
WARMUP = 300          # periods stepped before timing (the start-up from rest)
WORK = 200_000        # lane-steps per timed batch run (at least 100, at most 1000 periods)
FAILED: dict[int, str] = {}   # robot count -> why MuJoCo could not be timed


def lanes(base, n: int):
    omegas = np.linspace(20.0, 40.0, n) if n > 1 else np.array([30.0])
    return [base.with_excitation(x_omega=float(w), y_omega=float(w)) for w in omegas]


def time_batch(params, repeats: int) -> tuple[float, np.ndarray, int]:
    """Median lane-steps/s of the batch stepper; its final state; periods timed."""
    n = len(params)
    steps = int(min(1000, max(100, WORK // n)))
    rates, final = [], None
    for _ in range(repeats):
        b = BatchStepper(params)
        b.step(WARMUP)
        start = time.perf_counter()
        b.step(steps)
        rates.append(n * steps / (time.perf_counter() - start))
        final = b.S[:6].copy()
    return statistics.median(rates), final, steps


def time_loop(params, steps: int) -> tuple[float, np.ndarray]:
    """Lane-steps/s of looping the single Stepper over the lanes; their final states."""
    steppers = [Stepper(p) for p in params]
    for st in steppers:
        for _ in range(WARMUP):
            st.step(record=False)
    start = time.perf_counter()
    for st in steppers:
        for _ in range(steps):
            st.step(record=False)
    rate = len(params) * steps / (time.perf_counter() - start)
    return rate, np.array([st._s[:6] for st in steppers]).T


def time_mujoco(base, n: int, timestep: float | None = None) -> float | None:
    """Robot-steps/s of MuJoCo stepping ``n`` copies of the model (None without mujoco)."""
    try:
        from vibro_ros.crosscheck.mujoco_model import DEFAULT_SETTINGS, build_model, mujoco_available
    except ImportError:
        return None
    if not mujoco_available():
        return None
    settings = DEFAULT_SETTINGS if timestep is None else DEFAULT_SETTINGS.replace(timestep=timestep)
    try:
        robots = build_model(base, settings, n_robots=n, settle=timestep is None)
    except (ValueError, MemoryError) as exc:      # e.g. "Could not allocate memory"
        FAILED[n] = str(exc).splitlines()[0]
        return None
    robots.step(50)
    steps = int(min(5000, max(100, 2 * WORK // n)))
    start = time.perf_counter()
    robots.step(steps)
    return n * steps / (time.perf_counter() - start)


def crossover(rows, ahead, what: str, negated: str) -> str:
    """A sentence: from which measured lane count on ``ahead(row)`` holds (rows where it
    cannot be judged, ``ahead`` None, are left out)."""
    rows = [r for r in rows if ahead(r) is not None]
    ok = [r[0] for r in rows if ahead(r)]
    if not ok:
        return f"At none of the measured counts {negated}."
    first = min(ok)
    later = all(ahead(r) for r in rows if r[0] >= first)
    return (f"From {first} lanes on {what}." if later else
            f"{what[0].upper()}{what[1:]} at {', '.join(map(str, ok))} lanes.")


def fmt(v: float | None, digits: int = 3) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:,.0f}" if v >= 100 else f"{v:.{digits}g}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--lanes", default="1,10,100,1000,10000",
                        help="lane counts (1,10,100,1000,10000)")
    parser.add_argument("--mujoco-max", type=int, default=1000,
                        help="largest robot count MuJoCo is timed at (its settling grows with it)")
    parser.add_argument("--repeats", type=int, default=3, help="batch runs per count (median)")
    parser.add_argument("--loop-lanes", type=int, default=20,
                        help="lanes the single-stepper loop is timed on (its cost is linear)")
    parser.add_argument("--config", default=str(ROOT / "config" / "default.yaml"))
    parser.add_argument("--output", default=str(ROOT / "docs" / "performance.md"))
    parser.add_argument("--no-write", action="store_true", help="print, do not write the doc")
    args = parser.parse_args(argv)
    counts = [int(v) for v in args.lanes.split(",")]
    base = load_scenario(args.config).params
    period = 1e-3
    rows, worst = [], 0.0
    for n in counts:
        params = lanes(base, n)
        batch, final, steps = time_batch(params, args.repeats)
        sample = params[:: max(1, n // args.loop_lanes)][: args.loop_lanes]
        loop, loop_final = time_loop(sample, steps)
        picked = [params.index(p) for p in sample]
        worst = max(worst, float(np.max(np.abs(final[:, picked] - loop_final))))
        mj = time_mujoco(base, n) if n <= args.mujoco_max else None
        mj1 = time_mujoco(base, n, timestep=period) if n <= args.mujoco_max else None
        rows.append((n, batch, loop, mj, mj1))
        print(f"{n:5d} lanes: batch {batch:12,.0f} steps/s, loop {loop:10,.0f}, "
              f"mujoco 0.1 ms {fmt(mj):>10}, mujoco 1 ms {fmt(mj1):>10}", flush=True)
    mj_dt = 1e-4
    table = ["| lanes | batch steps/s | batch sim-s/s | single-stepper loop steps/s | batch / loop "
             "| MuJoCo steps/s (0.1 ms) | MuJoCo sim-s/s | batch / MuJoCo (sim time) "
             "| MuJoCo steps/s (1 ms) |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for n, batch, loop, mj, mj1 in rows:
        ratio = batch * period / (mj * mj_dt) if mj else None
        table.append(f"| {n} | {fmt(batch)} | {fmt(batch * period)} | {fmt(loop)} | "
                     f"{batch / loop:.2f} | {fmt(mj)} | {fmt(mj * mj_dt if mj else None)} | "
                     f"{fmt(ratio)} | {fmt(mj1)} |")
    best = max(rows, key=lambda r: r[1])
    body = "\n".join([
        "## Batch stepper (bench/bench_batch.py)",
        "",
        f"Machine: {machine_info(('numpy', 'scipy', 'mujoco'))}.",
        "",
        "Workload: n lanes of the default scenario with the excitation frequency spread over "
        "20..40 rad/s (a speed-map row across the resonance, with frequent stick-slip "
        f"switches), timed after {WARMUP} periods from rest; batch figures are the median of "
        f"{args.repeats} runs on one core. A step of the batch and of the single Stepper is one "
        "1 ms physics period; a MuJoCo step is 0.1 ms (the cross-check's setting), so "
        "**sim-s/s** (simulated robot-seconds per wall second) is the like-for-like figure. "
        "MuJoCo steps n copies of the equivalent model in one MjModel (the cross-check's "
        "builder), the excitation applied every step; its last column repeats that at a 1 ms "
        "step for a step-for-step count (its accuracy there is not validated)."
        + "".join(f" n/a at {n}: MuJoCo could not build the model ({why})." for n, why in FAILED.items())
        + (f" Not timed beyond {args.mujoco_max} robots." if max(counts) > args.mujoco_max else ""),
        "",
        *table,
        "",
        f"Batch lanes against the single Stepper looped over the same parameter sets "
        f"(up to {args.loop_lanes} lanes per count, final x, y, vx, vy, feet x, feet z): "
        f"max |difference| = {worst:.3g} (the batch repeats the stepper's arithmetic).",
        "",
        f"Fastest batch: {fmt(best[1])} lane-steps/s at {best[0]} lanes "
        f"({fmt(best[1] * period)} simulated seconds per wall second). "
        + crossover(rows, lambda r: r[1] > r[2], "the batch is ahead of the single-Stepper loop",
                    "is the batch ahead of the single-Stepper loop")
        + " " + crossover(rows, lambda r: None if r[3] is None else r[1] * period > r[3] * mj_dt,
                          "it is ahead of MuJoCo in simulated time",
                          "is it ahead of MuJoCo in simulated time")
        + " " + crossover(rows, lambda r: None if r[4] is None else r[1] > r[4],
                          "it is ahead of MuJoCo step for step (1 ms steps)",
                          "is it ahead of MuJoCo step for step (1 ms steps)")
        + " With few lanes the batch pays numpy's per-call overhead on tiny arrays; with many, "
        "the root finding of the lanes that switch mode in a period (Illinois iterations, each "
        "an RK4 trial step) is the larger part of its time.",
    ])
    print(body)
    if not args.no_write:
        write_section(args.output, "batch", body)
        print(f"wrote the batch section of {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
