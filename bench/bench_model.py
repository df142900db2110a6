"""Benchmark of the physics core: stepper speed and stepper-versus-reference at equal accuracy.

Writes the ``model`` section of docs/performance.md. Run: ``python bench/bench_model.py``
(``make bench`` runs every bench script). Figures are medians of repeated runs on one core.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time
from pathlib import Path

import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import SimulationError
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.stepper import Stepper
from vibro_ros.reporting import machine_info, write_section

ROOT = Path(__file__).resolve().parents[1]


def stepper_speed(params, sim_seconds: float, repeats: int, record: bool) -> tuple[float, float]:
    """Median real-time factor and wall time per step [us] of the 1 ms stepper."""
    factors = []
    steps = int(round(sim_seconds / 1e-3))
    for _ in range(repeats):
        stepper = Stepper(params)
        start = time.perf_counter()
        for _ in range(steps):
            stepper.step(record=record)
        wall = time.perf_counter() - start
        factors.append(sim_seconds / wall)
    rtf = statistics.median(factors)
    return rtf, 1e3 / rtf  # a 1 ms period takes 1000/rtf microseconds


def profile_shares(params, sim_seconds: float) -> list[tuple[str, float]]:
    """Share of the stepper's time in its main functions (what limits it)."""
    stepper = Stepper(params)
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(int(sim_seconds / 1e-3)):
        stepper.step()
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = stats.total_tt
    rows = []
    for (filename, _, name), (_, _, tottime, _, _) in stats.stats.items():
        if "vibro_ros" in filename:
            rows.append((f"{Path(filename).name}:{name}", tottime / total))
    return sorted(rows, key=lambda r: -r[1])[:6]


def _timed_reference(params, duration: float, rtol: float, max_step: float):
    start = time.perf_counter()
    try:
        ref = solve_reference(params, duration, rtol=rtol, atol=rtol * 1e-2, max_step=max_step)
    except SimulationError:
        return None, float("inf")  # a wild trial step left the slip law's domain
    return ref, time.perf_counter() - start


def equal_accuracy(params, duration: float, repeats: int) -> dict:
    """The fastest reference settings (rtol, max_step) whose error at ``duration`` is no larger
    than the 1 ms stepper's, and both wall times (medians)."""
    truth = solve_reference(params, duration, rtol=1e-12, atol=1e-14).s[-1]
    walls = []
    for _ in range(repeats):
        stepper = Stepper(params)
        start = time.perf_counter()
        for _ in range(int(round(duration / 1e-3))):
            stepper.step()
        walls.append(time.perf_counter() - start)
    stepper_wall = statistics.median(walls)
    stepper_err = abs(stepper.state.x - truth[0]) + abs(stepper.state.y - truth[1])
    best = None
    for max_step in (2e-3, 1e-2, np.inf):
        for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
            ref, _ = _timed_reference(params, duration, rtol, max_step)
            if ref is None or not ref.success:
                continue
            err = abs(ref.s[-1, 0] - truth[0]) + abs(ref.s[-1, 1] - truth[1])
            if err <= stepper_err:
                wall = statistics.median(_timed_reference(params, duration, rtol, max_step)[1]
                                         for _ in range(repeats))
                if best is None or wall < best["ref_wall"]:
                    best = {"rtol": rtol, "max_step": max_step, "ref_err": err, "ref_wall": wall}
                break  # looser tolerances at this max_step were not accurate enough
    tight = statistics.median(_timed_reference(params, duration, 1e-10, 2e-3)[1] for _ in range(repeats))
    return {"stepper_err": stepper_err, "stepper_wall": stepper_wall, **best,
            "ratio": best["ref_wall"] / stepper_wall, "tight_wall": tight,
            "tight_ratio": tight / stepper_wall}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "performance.md")
    args = parser.parse_args(argv)
    params = load_scenario(ROOT / "config" / "default.yaml").params
    rtf, us = stepper_speed(params, args.seconds, args.repeats, record=True)
    rtf_bare, us_bare = stepper_speed(params, args.seconds, args.repeats, record=False)
    shares = profile_shares(params, 4.0)
    acc = equal_accuracy(params, 4.0, args.repeats)
    verdict = "meets" if rtf >= 20 else "misses"
    body = "\n".join([
        "## Physics core (bench/bench_model.py)",
        "",
        f"Machine: {machine_info()}.",
        f"Default scenario, 1 kHz physics, one core, pure Python; median of {args.repeats} runs "
        f"of {args.seconds:g} simulated seconds.",
        "",
        "| figure | value | target |",
        "|---|---|---|",
        f"| real-time factor, State record every step | {rtf:.1f}x ({us:.1f} us/step) | >= 20x (goal 100x): {verdict} |",
        f"| real-time factor, no record (`step(record=False)`) | {rtf_bare:.1f}x ({us_bare:.1f} us/step) | |",
        f"| stepper error after 4 s at 1 ms | {acc['stepper_err']:.2e} m | <= 1e-4 m |",
        f"| reference at equal accuracy (fastest settings found) | rtol {acc['rtol']:g}, max step "
        f"{acc['max_step']:g} s: error {acc['ref_err']:.2e} m, {acc['ref_wall']:.3f} s for 4 s "
        f"(stepper {acc['stepper_wall']:.3f} s) | |",
        f"| speed ratio stepper : reference, equal accuracy | {acc['ratio']:.2f}x | goal >= 10x |",
        f"| speed ratio stepper : reference at rtol 1e-10 | {acc['tight_ratio']:.2f}x | |",
        "",
        "Where the time goes (share of the stepper's own time, cProfile):",
        "",
        "| function | share |",
        "|---|---|",
        *[f"| {name} | {share:.0%} |" for name, share in shares],
        "",
        "What limits it: every physics period costs four evaluations of the leg forces (three "
        "RK4 stages plus the period-end evaluation shared with the next period's first stage and "
        "the switching functions), each some two dozen scalar float operations in CPython; the "
        "interpreter's per-operation cost, not the arithmetic, sets the figure. The reference "
        "solver shares the same force code, and DOP853 with a 2 ms step limit needs a similar "
        "number of force evaluations per simulated second, so at equal accuracy the two differ "
        "mainly by solve_ivp's per-step overhead. Beyond this, a compiled kernel (or the batch "
        "stepper, for many robots) is the way to go faster.",
    ])
    write_section(args.output, "model", body)
    print(body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
