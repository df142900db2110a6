"""Benchmark of the physics core: stepper speed, and stepper versus reference at equal error.

Writes the ``model`` section of docs/performance.md. Run: ``python bench/bench_model.py``
(``make bench`` runs every bench script). Speeds are medians of repeated runs on one core:
``step()`` per call, ``advance()`` in chunks, the bare compiled kernel, and the start-up
time of a fresh interpreter cold (compiling), warm (cached) and interpreted.

Equal error: both solvers are tuned over a range of settings (the stepper's period, the
reference's rtol and max_step) and each run's error after ``WINDOW`` s is measured against a
tighter reference (rtol 1e-12). Each solver's (error, wall time) points are its
work-precision curve (as solver papers show them; for the reference, the lower envelope). The
1 ms stepper is compared with the reference at the stepper's error, interpolated log-log on the
reference's curve (or at the nearest error it reaches, said so).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import SimulationError
from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.stepper import Stepper
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # the repository root, for tools/
from tools.reporting import machine_info, write_section  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from kernel_profile import profile  # noqa: E402  (bench/kernel_profile.py)

ROOT = Path(__file__).resolve().parents[1]
WINDOW = 4.0                                     # [s] simulated span of the accuracy runs
PERIODS = (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4)     # [s] stepper settings tried
RTOLS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)  # reference settings tried (atol = rtol/100)
MAX_STEPS = (2e-3, np.inf)                       # [s] reference step limits tried
RTF_TARGET = 40.0                                # real-time factor of step() (target)
STEP_TARGET = 5.0                                # [us] one step() call (target)
CHUNK_TARGET = 1e6                               # [periods/s] chunked advance (target)
ERROR_TARGET = 1e-4                              # [m] stepper position error after 4 s
RATIO_GOAL = 10.0                                # stepper faster than the reference, equal error


def verdict(ok: bool) -> str:
    return "meets" if ok else "**misses**"


def stepper_speed(params, sim_seconds: float, repeats: int, record: bool) -> tuple[float, float, float]:
    """Median real-time factor and wall time per step [us] of the 1 ms stepper, and the
    median CPU time of this thread per step [ns] (what the profile's parts add up to)."""
    factors, cpu = [], []
    steps = int(round(sim_seconds / 1e-3))
    for _ in range(repeats):
        stepper = Stepper(params)
        start, start_cpu = time.perf_counter(), time.thread_time()
        for _ in range(steps):
            stepper.step(record=record)
        cpu.append((time.thread_time() - start_cpu) / steps * 1e9)
        factors.append(sim_seconds / (time.perf_counter() - start))
    rtf = statistics.median(factors)
    return rtf, 1e3 / rtf, statistics.median(cpu)  # a 1 ms period takes 1000/rtf us


def chunked_speed(params, sim_seconds: float, repeats: int, chunk: int) -> tuple[float, float]:
    """Median periods per wall second of ``Stepper.advance`` in chunks of ``chunk`` periods
    (every period recorded into arrays), as the node and ``vibro-run`` step, and the median
    CPU time of this thread per period [ns]."""
    rates, cpu = [], []
    n = int(round(sim_seconds / 1e-3))
    for _ in range(repeats):
        stepper = Stepper(params)
        stepper.advance(chunk)                      # compiled and warm before timing
        start, start_cpu = time.perf_counter(), time.thread_time()
        for _ in range(n // chunk):
            stepper.advance(chunk)
        cpu.append((time.thread_time() - start_cpu) / ((n // chunk) * chunk) * 1e9)
        rates.append((n // chunk) * chunk / (time.perf_counter() - start))
    return statistics.median(rates), statistics.median(cpu)


def kernel_speed(params, sim_seconds: float, repeats: int) -> float:
    """Median periods per wall second of the bare kernel: one BatchStepper lane, no record."""
    rates = []
    n = int(round(sim_seconds / 1e-3))
    for _ in range(repeats):
        b = BatchStepper([params])
        b.step(10)
        start = time.perf_counter()
        b.step(n)
        rates.append(n / (time.perf_counter() - start))
    return statistics.median(rates)


START_SCRIPT = """
import sys, time
t0 = time.perf_counter()
sys.path.insert(0, sys.argv[1])
from vibro_ros.model.params import Params
from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.stepper import Stepper
st = Stepper(Params())
st.step((1.0, 0.0))
st.advance(10)
print(time.perf_counter() - t0)
"""


def start_times() -> dict[str, float]:
    """Wall time [s] of a fresh interpreter importing the model, making a Stepper and stepping
    it: ``cold`` from a copy of the package with no compiled cache (it compiles), ``warm``
    the same copy again (cached code), ``interpreted`` with NUMBA_DISABLE_JIT=1 (nothing
    compiled or loaded: the start-up of a pure-Python model)."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copytree(ROOT / "vibro_ros", Path(tmp) / "vibro_ros",
                        ignore=shutil.ignore_patterns("__pycache__"))
        cache = {"NUMBA_CACHE_DIR": str(Path(tmp) / "cache")}   # not the user's shared cache
        for name, env in (("cold", cache), ("warm", cache), ("interpreted", {"NUMBA_DISABLE_JIT": "1"})):
            done = subprocess.run([sys.executable, "-c", START_SCRIPT, tmp], capture_output=True,
                                  text=True, check=True, env={**os.environ, **env}, cwd=tmp)
            out[name] = float(done.stdout.split()[-1])
    return out


def median_wall(run, repeats: int) -> float:
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        walls.append(time.perf_counter() - start)
    return statistics.median(walls)


def stepper_curve(params, truth, repeats: int) -> list[dict]:
    """Error after WINDOW s and median wall time of the stepper at each of PERIODS."""
    points = []
    for period in PERIODS:
        runs = []

        def run(period=period):
            stepper = Stepper(params, period)
            for _ in range(int(round(WINDOW / period)) - 1):
                stepper.step(record=False)
            runs.append(stepper.step())  # the final State, for the error
        wall = median_wall(run, repeats)
        err = abs(runs[-1].x - truth[0]) + abs(runs[-1].y - truth[1])
        points.append({"setting": f"period {period * 1e3:g} ms", "period": period, "err": err,
                       "wall": wall})
    return points


def reference_curve(params, truth, repeats: int) -> list[dict]:
    """Error after WINDOW s, median wall time and evaluations of the reference at each rtol
    and max_step (runs that fail, e.g. a wild trial step leaving the slip law's domain, are
    left out)."""
    points = []
    for max_step in MAX_STEPS:
        for rtol in RTOLS:
            def run(rtol=rtol, max_step=max_step):
                return solve_reference(params, WINDOW, rtol=rtol, atol=rtol * 1e-2, max_step=max_step)
            try:
                ref = run()
            except SimulationError:
                continue
            if not ref.success:
                continue
            err = abs(ref.s[-1, 0] - truth[0]) + abs(ref.s[-1, 1] - truth[1])
            points.append({"setting": f"rtol {rtol:g}, max step {max_step:g} s", "err": err,
                           "wall": median_wall(run, repeats), "nfev": ref.nfev})
    return points


def envelope(points: list[dict]) -> list[dict]:
    """The work-precision curve: the points no other point beats in both error and wall time,
    by increasing error."""
    front = [p for p in points if not any(q["err"] <= p["err"] and q["wall"] < p["wall"] for q in points)]
    return sorted(front, key=lambda p: p["err"])


def wall_at(front: list[dict], err: float) -> float:
    """Wall time [s] at error ``err`` on a work-precision curve, log-log interpolated."""
    if len(front) == 1:
        return front[0]["wall"]
    le = [math.log(max(p["err"], 1e-300)) for p in front]
    lw = [math.log(p["wall"]) for p in front]
    return math.exp(float(np.interp(math.log(err), le, lw)))


def equal_error(stepper_pts: list[dict], ref_pts: list[dict]) -> dict:
    """The 1 ms stepper against the reference tuned to the same error: the reference's wall
    time at the stepper's 1 ms error, log-log interpolated on its work-precision curve (or at
    the nearest error its curve reaches, said so)."""
    r_front = envelope(ref_pts)
    at_1ms = next(p for p in stepper_pts if p["period"] == 1e-3)
    lo, hi = r_front[0]["err"], r_front[-1]["err"]
    err = min(max(at_1ms["err"], lo), hi)
    where = ("the stepper's 1 ms error" if err == at_1ms["err"] else
             f"{err:.2e} m, the reference's nearest error to the stepper's 1 ms error")
    ref_wall = wall_at(r_front, err)
    return {"err": err, "where": where, "r_front": r_front, "at_1ms": at_1ms,
            "stepper_wall": at_1ms["wall"], "ref_wall": ref_wall,
            "ratio": ref_wall / at_1ms["wall"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per speed run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "performance.md")
    parser.add_argument("--no-write", action="store_true", help="print, do not write the doc")
    parser.add_argument("--compare", metavar="REV", default="",
                        help="also time the bare kernel against git revision REV, alternately "
                             "(bench/kernel_ab.py)")
    args = parser.parse_args(argv)
    against = None
    if args.compare:
        from kernel_ab import compare  # noqa: PLC0415  (bench/kernel_ab.py)
        against = compare(args.compare)
    params = load_scenario(ROOT / "config" / "default.yaml").params
    rtf, us, step_cpu = stepper_speed(params, args.seconds, args.repeats, record=True)
    rtf_bare, us_bare, _ = stepper_speed(params, args.seconds, args.repeats, record=False)
    chunk10, per_chunk10 = chunked_speed(params, args.seconds, args.repeats, 10)
    chunk1k, per_chunked = chunked_speed(params, args.seconds * 5, args.repeats, 1000)
    bare = kernel_speed(params, args.seconds * 5, args.repeats)
    starts = start_times()
    truth = solve_reference(params, WINDOW, rtol=1e-12, atol=1e-14).s[-1]
    reps = max(1, args.repeats // 2)
    stepper_pts = stepper_curve(params, truth, reps)
    cmp = equal_error(stepper_pts, reference_curve(params, truth, reps))
    err_1ms = cmp["at_1ms"]["err"]
    curve = ["| solver | setting | error after 4 s [m] | wall for 4 s [s] |", "|---|---|---:|---:|"]
    curve += [f"| stepper | {p['setting']} | {p['err']:.2e} | {p['wall']:.3f} |" for p in stepper_pts]
    curve += [f"| reference | {p['setting']} | {p['err']:.2e} | {p['wall']:.3f} |" for p in cmp["r_front"]]
    if cmp["err"] is not None:
        ref_near = min(cmp["r_front"], key=lambda p: abs(math.log(max(p["err"], 1e-300) / cmp["err"])))
        ratio_row = (f"| speed ratio reference : stepper wall time at equal error ({cmp['where']}) "
                     f"| {cmp['ratio']:.2f}x (stepper {cmp['stepper_wall']:.3f} s, reference "
                     f"{cmp['ref_wall']:.3f} s for 4 s) | >= {RATIO_GOAL:g}x (goal): "
                     f"{verdict(cmp['ratio'] >= RATIO_GOAL)} |")
        evals = (f" At equal error the reference's nearest run ({ref_near['setting']}) made "
                 f"{ref_near['nfev'] / WINDOW:,.0f} right-hand-side evaluations per simulated second.")
    else:
        ratio_row = (f"| speed ratio at equal error | not measurable: {cmp['where']} | "
                     f">= {RATIO_GOAL:g}x (goal): not judged |")
        evals = ""
    prof = profile(params, repeats=args.repeats)
    wall_share = per_chunked * 1e-9 * chunk1k          # CPU / wall of the chunked runs
    body = "\n".join([
        "## Physics core (bench/bench_model.py)",
        "",
        f"Machine: {machine_info(('numpy', 'scipy', 'numba'))}.",
        f"Default scenario (the device), 1 kHz physics, one core, the compiled kernel; speeds "
        f"are the median of {args.repeats} runs of {args.seconds:g} simulated seconds (chunks "
        f"of 1000 and the bare kernel: {5 * args.seconds:g} s).",
        "",
        "| figure | value | target |",
        "|---|---|---|",
        f"| `advance()` in chunks of 10 periods (every period recorded into arrays) | "
        f"{chunk10:,.0f} periods/s | >= {CHUNK_TARGET:,.0f}: {verdict(chunk10 >= CHUNK_TARGET)} |",
        f"| `advance()` in chunks of 1000 periods | {chunk1k:,.0f} periods/s | >= "
        f"{CHUNK_TARGET:,.0f}: {verdict(chunk1k >= CHUNK_TARGET)} |",
        f"| the bare kernel (one BatchStepper lane, nothing recorded) | {bare:,.0f} periods/s | |",
        *([] if against is None else [
            f"| the bare kernel's CPU time per period against `{against['rev']}` (each tree in a "
            f"fresh interpreter, alternately, {against['rounds']} rounds, best of "
            f"{against['runs']} x {against['periods']:,} periods each; median of the paired "
            f"ratios, their range) | "
            f"{statistics.median(against['here']):.0f} ns vs "
            f"{statistics.median(against['there']):.0f} ns: ratio {against['ratio']:.3f} "
            f"({against['low']:.3f} to {against['high']:.3f}) | <= 1.10: "
            f"{verdict(against['ratio'] <= 1.10)} |"]),
        f"| one `step()` from Python, returning a State | {us:.2f} us ({rtf:,.0f}x real time) "
        f"| <= {STEP_TARGET:g} us: {verdict(us <= STEP_TARGET)}; >= {RTF_TARGET:g}x real time: "
        f"{verdict(rtf >= RTF_TARGET)} |",
        f"| `step(record=False)` (no State built) | {us_bare:.2f} us ({rtf_bare:,.0f}x real time) | |",
        f"| stepper error after 4 s at 1 ms | {err_1ms:.2e} m | <= {ERROR_TARGET:g} m: "
        f"{verdict(err_1ms <= ERROR_TARGET)} |",
        ratio_row,
        f"| start: fresh interpreter, import, first Stepper and steps: cold (compiles), warm "
        f"(cached), interpreted (NUMBA_DISABLE_JIT=1) | {starts['cold']:.1f} s, "
        f"{starts['warm']:.2f} s, {starts['interpreted']:.2f} s | warm <= interpreted + 1 s: "
        f"{verdict(starts['warm'] <= starts['interpreted'] + 1.0)} |",
        "",
        f"Where the time goes (bench/kernel_profile.py: each part in a compiled loop, best of "
        f"{args.repeats}, this thread's CPU time, on a lane of the default scenario mid-run):",
        "",
        "| part | per call |",
        "|---|---:|",
        f"| excitation (the generator's two sines) | {prof['excitation']:.1f} ns |",
        f"| forces at a state (excitation included) | {prof['forces']:.1f} ns |",
        f"| rates from the forces | {prof['rates']:.1f} ns |",
        f"| switching functions from the forces | {prof['switching']:.1f} ns |",
        f"| one RK4 step (three stages: 3 forces, 3 rates) | {prof['rk4']:.1f} ns |",
        f"| **one period** (`step_period` on the run, switches included) | "
        f"**{prof['step_period']:.1f} ns** |",
        f"| recording a period into its row | {prof['record']:.1f} ns |",
        f"| Python: the dispatcher's call of a compiled function with step()'s arguments "
        f"(two arrays, two floats) | {prof['dispatch']:.1f} ns |",
        f"| Python: building the State from the row | {prof['state']:.1f} ns |",
        "",
        f"A period without switches is one rates call, one RK4 step, the forces and switching "
        f"values at its end ({prof['parts']:.0f} ns together, four force evaluations in all: "
        f"{4 * prof['forces'] / prof['step_period']:.0%} of the period); the remaining "
        f"{max(prof['rest'], 0.0):.0f} ns are the period's bookkeeping (saving the state, "
        "checks) and its switches (Illinois iterations, each an RK4 step and a forces "
        f"evaluation). In CPU time of the benchmark's thread (the speeds above are wall time, "
        f"{wall_share:.0%} of it CPU here: on a loaded machine the rest is waiting for a core), "
        f"a period chunked costs {per_chunked:.0f} ns in chunks of 1000 (period + record = "
        f"{prof['step_period'] + prof['record']:.0f} ns, the rest the chunk's call and its "
        f"arrays) and {per_chunk10:.0f} ns in chunks of 10 (one call and its arrays per 10 "
        f"periods); a `step()` call {step_cpu:.0f} ns, of which a period and its record, the "
        f"dispatch and the State are "
        f"{prof['step_period'] + prof['record'] + prof['dispatch'] + prof['state']:.0f} ns.",
        "",
        "Work-precision curves (error after 4 s against solve_ivp at rtol 1e-12; wall time: median "
        f"of {reps} runs; every stepper period, and the reference settings no other reference "
        "setting beats in both error and time):",
        "",
        *curve,
        "",
        f"{evals.strip()}",
    ])
    print(body)
    if not args.no_write:
        write_section(args.output, "model", body)
        print(f"wrote the model section of {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
