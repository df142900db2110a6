"""Batch throughput: the batch stepper versus looping the single Stepper versus MuJoCo.

Writes the ``batch`` section of docs/performance.md (``--no-write``: print only). Run:
``python bench/bench_batch.py`` (``make bench`` runs every bench script).

Workload: ``n`` lanes of the default scenario with the excitation frequency spread evenly
over 20..40 rad/s (a speed-map row through the resonance: plenty of stick-slip switches).
Every engine is timed the same way: a fresh instance, ``WARMUP`` simulated seconds stepped
untimed (the start-up from rest), then the same simulated span timed; the figure is the
median over ``--repeats`` fresh instances. Throughput is given as lane-steps per wall second
and as simulated robot-seconds per wall second ("sim-s/s", the figure that compares engines
with different step sizes). The engines: the batch stepper (1 ms periods); the single
Stepper looped over a sample of the lanes (the loop the batch replaces; compared state by
state); MuJoCo stepping ``n`` copies of the equivalent model in one MjModel
(vibro_ros.crosscheck.mujoco_model, the cross-check's builder) at the time step of the
settings it is built with (the cross-check's ``DEFAULT_SETTINGS``), and the same at a 1 ms
step. Accuracy: each engine's distance travelled over ``ACCURACY`` s on five of the lanes
against the reference solver (solve_ivp DOP853, rtol 1e-10), so that the speeds are compared
at stated accuracy.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import numba
import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.stepper import Stepper
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # the repository root, for tools/
from tools.reporting import machine_info, write_section  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from kernel_profile import profile  # noqa: E402  (bench/kernel_profile.py)

ROOT = Path(__file__).resolve().parents[1]
PERIOD = 1e-3         # [s] the batch's and the Stepper's physics period
WARMUP = 0.3          # [s] simulated, stepped untimed before each timed span
WORK = 200_000        # lane-periods per timed span (at least 0.1 s, at most 1 s simulated)
ACCURACY = 2.0        # [s] simulated span of the accuracy check
ACCURACY_LANES = 5    # lanes (spread over the same frequencies) of the accuracy check
TARGET_LANES = 10_000        # target: the batch at this many lanes ...
TARGET_RATE = 1e7            # ... makes at least this many lane-steps per wall second
TARGET_VS_MUJOCO = 10.0      # ... and at least this many times MuJoCo's sim-s/s


SWEEP_GRID = (100, 100)      # target: a 10,000-lane speed map ...
SWEEP_SECONDS = 4.0          # ... of 4 s per lane ...
SWEEP_TARGET = 60.0          # ... "in seconds": read here as under a minute of wall time


def run_tool(args: list[str], cwd: str) -> tuple[float, float, list[str]]:
    """Wall and CPU time [s] (children's user + system) of one CLI run, and its output lines."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True, check=True,
                          env={**os.environ, "PYTHONUNBUFFERED": "1"})
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout.strip().splitlines()


def tools(config: str, rate: float | None) -> list[str]:
    """The sweep and optimize CLIs as a user runs them, timed; ``rate``: the batch's measured
    lane-steps per second at 1000 lanes, for the kernel's share of the sweep."""
    bin_dir = Path(sys.executable).parent
    nx, ny = SWEEP_GRID
    lanes_n = nx * ny
    with tempfile.TemporaryDirectory() as tmp:
        sweep = [str(bin_dir / "vibro-sweep"), config, "-p", f"omega=20:40:{nx}",
                 "-p", f"phase_shift=-pi:pi:{ny}", "--duration", f"{SWEEP_SECONDS:g}",
                 "--output", "map.csv", "--quiet"]
        s_wall, s_cpu, out = run_tool(sweep, tmp)
        s_line = next((line for line in out if line.startswith("fastest")), out[-1])
        opt = [str(bin_dir / "vibro-optimize"), config, "-b", "omega=20:40",
               "-b", "phase_shift=-pi:pi", "--budget", "150", "--output", "best.yaml", "--quiet"]
        o_wall, o_cpu, out = run_tool(opt, tmp)
        o_line = "; ".join(out[:2])
    # The Python side of a sweep: checking and converting each lane's parameters.
    params = lanes(load_scenario(config).params, 256)
    start = time.perf_counter()
    BatchStepper(params)
    setup = (time.perf_counter() - start) / len(params)
    kernel = "" if rate is None else (
        f" Of that, the kernel's share at the batch's rate measured above (1000 lanes): "
        f"{lanes_n * SWEEP_SECONDS / PERIOD / rate:.1f} s; setting up a lane in Python (its "
        f"parameter checks and kernel row, BatchStepper's constructor) {setup * 1e3:.2f} ms, "
        f"{setup * lanes_n:.1f} s for the map.")
    return [
        f"**Tools on the batch**, run as a user runs them (subprocess, wall time; CPU time of "
        f"the process, all threads):",
        "",
        "| command | wall | CPU | output |",
        "|---|---:|---:|---|",
        f"| `vibro-sweep default.yaml -p omega=20:40:{nx} -p phase_shift=-pi:pi:{ny} "
        f"--duration {SWEEP_SECONDS:g}` ({lanes_n:,} lanes, CSV and PNG) | {s_wall:.1f} s | "
        f"{s_cpu:.1f} s | {s_line} |",
        f"| `vibro-optimize default.yaml -b omega=20:40 -b phase_shift=-pi:pi --budget 150` "
        f"| {o_wall:.1f} s | {o_cpu:.1f} s | {o_line} |",
        "",
        f"Target: a {lanes_n:,}-lane, {SWEEP_SECONDS:g}-s speed map \"in seconds\" (read as under "
        f"{SWEEP_TARGET:g} s of wall time): {s_wall:.1f} s, "
        f"{'meets' if s_wall < SWEEP_TARGET else '**misses**'}.{kernel}",
    ]


def lanes(base, n: int):
    omegas = np.linspace(20.0, 40.0, n) if n > 1 else np.array([30.0])
    return [base.with_excitation(x_omega=float(w), y_omega=float(w)) for w in omegas]


def timed(make: Callable, advance: Callable, steps: int, repeats: int) -> tuple[float, object]:
    """Median wall time [s] of ``advance(obj, steps)`` over ``repeats`` fresh ``obj = make()``
    (``make`` does the untimed warm-up); the last instance, for its final state."""
    walls, obj = [], None
    for _ in range(repeats):
        obj = make()
        start = time.perf_counter()
        advance(obj, steps)
        walls.append(time.perf_counter() - start)
    return statistics.median(walls), obj


def batch_engine(params):
    def make():
        b = BatchStepper(params, PERIOD)
        b.step(int(round(WARMUP / PERIOD)))
        return b
    return make, lambda b, steps: b.step(steps)


def loop_engine(params):
    def make():
        steppers = [Stepper(p, PERIOD) for p in params]
        for st in steppers:
            for _ in range(int(round(WARMUP / PERIOD))):
                st.step(record=False)
        return steppers

    def advance(steppers, steps):
        for st in steppers:
            for _ in range(steps - 1):
                st.step(record=False)
            st.step()  # the last one records the State compared with the batch
    return make, advance


def mujoco_settings(timestep: float | None):
    """The cross-check's MuJoCo settings (its time step, or ``timestep`` [s]); None without
    mujoco."""
    try:
        from vibro_ros.crosscheck.mujoco_model import DEFAULT_SETTINGS, mujoco_available
    except ImportError:
        return None
    if not mujoco_available():
        return None
    return DEFAULT_SETTINGS if timestep is None else DEFAULT_SETTINGS.replace(timestep=timestep)


def mujoco_engine(params, settings):
    from vibro_ros.crosscheck.mujoco_model import build_model

    def make():
        robots = build_model(params, settings, n_robots=len(params))  # settled at rest, t = 0
        robots.step(int(round(WARMUP / settings.timestep)))
        return robots
    return make, lambda robots, steps: robots.step(steps)


def distance_errors(base, mj_settings: dict) -> dict[str, tuple[float, float]]:
    """(max |x - x_ref| [m], max relative error of the distance) over ``ACCURACY`` s on
    ``ACCURACY_LANES`` lanes, per engine name; the reference is solve_ivp at rtol 1e-10."""
    params = lanes(base, ACCURACY_LANES)
    ref = np.array([solve_reference(p, ACCURACY).s[-1, 0] for p in params])
    b = BatchStepper(params, PERIOD)
    b.step(int(round(ACCURACY / PERIOD)))
    finals = {"batch": np.array(b.s[:, 0])}
    for name, settings in mj_settings.items():
        from vibro_ros.crosscheck.mujoco_model import build_model
        robots = build_model(params, settings, n_robots=len(params))
        robots.step(int(round(ACCURACY / settings.timestep)))
        finals[name] = robots.x()
    return {name: (float(np.max(np.abs(x - ref))), float(np.max(np.abs(x - ref) / np.abs(ref))))
            for name, x in finals.items()}


def crossover(rows, ahead, what: str, negated: str) -> str:
    """A sentence: from which measured lane count on ``ahead(row)`` holds (rows where it
    cannot be judged, ``ahead`` None, are left out)."""
    rows = [r for r in rows if ahead(r) is not None]
    ok = [r["n"] for r in rows if ahead(r)]
    if not ok:
        return f"At none of the measured counts {negated}."
    first = min(ok)
    later = all(ahead(r) for r in rows if r["n"] >= first)
    plural = "lane" if first == 1 else "lanes"
    return (f"From {first} {plural} on {what}." if later else
            f"{what[0].upper()}{what[1:]} at {', '.join(map(str, ok))} lanes.")


def fmt(v: float | None, digits: int = 3) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:,.0f}" if v >= 100 else f"{v:.{digits}g}"


def ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b else None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--lanes", default="1,10,100,1000,10000",
                        help="lane counts (1,10,100,1000,10000)")
    parser.add_argument("--mujoco-max", type=int, default=1000,
                        help="largest robot count MuJoCo is timed at (its settling grows with it)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="fresh instances timed per engine and count (median)")
    parser.add_argument("--loop-lanes", type=int, default=20,
                        help="lanes the single-stepper loop is timed on (its cost is linear)")
    parser.add_argument("--config", default=str(ROOT / "config" / "default.yaml"))
    parser.add_argument("--output", default=str(ROOT / "docs" / "performance.md"))
    parser.add_argument("--no-write", action="store_true", help="print, do not write the doc")
    parser.add_argument("--no-tools", action="store_true",
                        help="do not time vibro-sweep and vibro-optimize")
    args = parser.parse_args(argv)
    counts = [int(v) for v in args.lanes.split(",")]
    base = load_scenario(args.config).params
    mj = mujoco_settings(None)
    mj1 = mujoco_settings(PERIOD)
    mj_dt = mj.timestep if mj is not None else None
    failed: dict[int, str] = {}
    rows, worst = [], 0.0
    for n in counts:
        params = lanes(base, n)
        span = min(1.0, max(0.1, WORK / n * PERIOD))          # simulated seconds timed
        steps = int(round(span / PERIOD))
        wall, b = timed(*batch_engine(params), steps, args.repeats)
        row = {"n": n, "batch": n * span / wall}
        pick = list(range(0, n, max(1, n // args.loop_lanes)))[: args.loop_lanes]
        wall, steppers = timed(*loop_engine([params[j] for j in pick]), steps, args.repeats)
        row["loop"] = len(pick) * span / wall
        loop_final = np.array([[getattr(st.state, k) for k in ("x", "y", "vx", "vy", "feet_x", "feet_z")]
                               for st in steppers]).T
        worst = max(worst, float(np.max(np.abs(b.s[pick, :6].T - loop_final))))
        for key, settings in (("mujoco", mj), ("mujoco_1ms", mj1)):
            row[key] = None
            if settings is None or n > args.mujoco_max:
                continue
            try:
                wall, _ = timed(*mujoco_engine(params, settings), int(round(span / settings.timestep)),
                                args.repeats)
            except (ValueError, MemoryError) as exc:      # e.g. "Could not allocate memory"
                failed[n] = str(exc).splitlines()[0]
                continue
            row[key] = n * span / wall
        rows.append(row)
        print(f"{n:5d} lanes, sim-s/s: batch {fmt(row['batch'])}, loop {fmt(row['loop'])}, "
              f"mujoco {fmt(row['mujoco'])}, mujoco 1 ms {fmt(row['mujoco_1ms'])}", flush=True)
    errors = distance_errors(base, {} if mj is None else {"mujoco": mj, "mujoco_1ms": mj1})
    mj_label = f"{mj_dt * 1e3:g} ms" if mj_dt else "n/a"
    table = ["| lanes | batch lane-steps/s | batch sim-s/s | single-Stepper loop sim-s/s | batch / loop "
             f"| MuJoCo at {mj_label} sim-s/s | batch / MuJoCo at {mj_label} | MuJoCo at 1 ms sim-s/s "
             "| batch / MuJoCo at 1 ms |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        table.append(f"| {r['n']} | {fmt(r['batch'] / PERIOD)} | {fmt(r['batch'])} | {fmt(r['loop'])} | "
                     f"{fmt(ratio(r['batch'], r['loop']))} | {fmt(r['mujoco'])} | "
                     f"{fmt(ratio(r['batch'], r['mujoco']))} | {fmt(r['mujoco_1ms'])} | "
                     f"{fmt(ratio(r['batch'], r['mujoco_1ms']))} |")
    names = {"batch": "batch stepper, 1 ms", "mujoco": f"MuJoCo at {mj_label} (the cross-check's step)",
             "mujoco_1ms": "MuJoCo at 1 ms"}
    accuracy = [f"| engine | max abs error of x at {ACCURACY:g} s [m] | max relative error of the distance |",
                "|---|---:|---:|"]
    accuracy += [f"| {names[k]} | {a:.3g} | {rel:.3g} |" for k, (a, rel) in errors.items()]
    best = max(rows, key=lambda r: r["batch"])
    at_target = next((r for r in rows if r["n"] == TARGET_LANES), None)
    if at_target is None:
        target = f"Target ({TARGET_LANES:,} lanes, >= {TARGET_RATE:.0e} lane-steps/s): not measured."
    else:
        rate = at_target["batch"] / PERIOD
        target = (f"Target: {TARGET_LANES:,} lanes at >= {TARGET_RATE:,.0f} lane-steps/s: "
                  f"{fmt(rate)} lane-steps/s, {'meets' if rate >= TARGET_RATE else '**misses**'} "
                  f"({rate / TARGET_RATE:.2f} of the target).")
        if rate < TARGET_RATE:
            prof = profile(base, repeats=args.repeats)
            cores = numba.get_num_threads()
            need = cores / TARGET_RATE * 1e9
            target += (f" Why (bench/kernel_profile.py, one core's CPU time): a lane-step is one "
                       f"kernel period, {prof['step_period']:.0f} ns, so {cores} cores give at "
                       f"most {fmt(cores / prof['step_period'] * 1e9)} lane-steps/s; the target "
                       f"needs {need:.0f} ns per period, while its four force evaluations alone "
                       f"take {4 * prof['forces']:.0f} ns ({prof['forces']:.0f} ns each: two "
                       f"square roots, four divisions, the generator's two sines at "
                       f"{prof['excitation']:.0f} ns, and the call).")
    mj_rows = [r for r in rows if r["mujoco"] is not None]
    if mj_rows:
        r = max(mj_rows, key=lambda r: r["n"])
        factor = r["batch"] / r["mujoco"]
        target += (f" Against MuJoCo at {mj_label} (largest count both ran, {r['n']} lanes): "
                   f"{factor:.1f}x its sim-s/s, target >= {TARGET_VS_MUJOCO:g}x: "
                   f"{'meets' if factor >= TARGET_VS_MUJOCO else '**misses**'}.")
    mj_note = ""
    if "mujoco" in errors:
        e_mj, e_mj1, e_b = errors["mujoco"][1], errors["mujoco_1ms"][1], errors["batch"][1]
        same = max(e_mj, e_mj1) <= 2.0 * min(e_mj, e_mj1)
        feet = (f"feet of {base.foot_mass:g} kg" if base.foot_mass > 0 else
                f"feet of {mj.foot_mass_ratio:g} x m1 for the massless ones")
        mj_note = (f" MuJoCo's distance error ({e_mj:.2g} at {mj_label}, {e_mj1:.2g} at 1 ms) is "
                   f"{fmt(e_mj / e_b, 2)} times the batch's ({e_b:.2g})"
                   + ("; it changes by less than 2x between the two steps, so it comes mostly from "
                      f"the twin's modelling (soft contact, {feet}; docs/validation.md), not from "
                      "its step." if same else
                      "; it changes with MuJoCo's step (more than 2x between the two)."))
    body = "\n".join([
        "## Batch stepper (bench/bench_batch.py)",
        "",
        f"Machine: {machine_info(('numpy', 'scipy', 'numba', 'mujoco'))}; the batch runs its lanes "
        f"in parallel on {numba.get_num_threads()} threads (numba), the other engines on one core.",
        "",
        "Workload: n lanes of the default scenario with the excitation frequency spread over "
        "20..40 rad/s (a speed-map row across the resonance, with frequent stick-slip "
        "switches). Every engine is timed alike: a fresh instance, "
        f"{WARMUP:g} s of simulated time stepped untimed from rest, then the same simulated span "
        f"timed (between 0.1 s and 1 s: {WORK:,} lane-periods at 1 ms); median of {args.repeats} "
        "fresh instances. **sim-s/s** (simulated robot-seconds per wall second) is "
        "the like-for-like figure across step sizes. The batch and the single Stepper step 1 ms "
        f"periods; MuJoCo steps n copies of the equivalent model in one MjModel (the "
        f"cross-check's builder and settings, time step {mj_label} read from them; settled at "
        "rest), the excitation applied every step, and again at a 1 ms step."
        + "".join(f" n/a at {n}: MuJoCo could not build the model ({why})." for n, why in failed.items())
        + (f" MuJoCo not timed beyond {args.mujoco_max} robots." if max(counts) > args.mujoco_max else ""),
        "",
        *table,
        "",
        f"Accuracy of each engine ({ACCURACY_LANES} of the lanes, 20..40 rad/s, body position x after "
        f"{ACCURACY:g} s against the reference solver, solve_ivp DOP853 rtol 1e-10):",
        "",
        *accuracy,
        "",
        "Batch lanes against the single Stepper looped over the same parameter sets (up to "
        f"{args.loop_lanes} lanes per count, final x, y, vx, vy, feet x, feet z): max |difference| "
        f"= {worst:.3g}" + (", so the loop's accuracy is the batch's." if worst == 0.0 else "."),
        "",
        f"Fastest batch: {fmt(best['batch'])} sim-s/s at {best['n']} lanes. "
        + crossover(rows, lambda r: r["batch"] > r["loop"], "the batch is ahead of the single-Stepper loop",
                    "is the batch ahead of the single-Stepper loop")
        + " " + crossover(rows, lambda r: None if r["mujoco"] is None else r["batch"] > r["mujoco"],
                          f"it is ahead of MuJoCo at {mj_label} in simulated time",
                          f"is it ahead of MuJoCo at {mj_label} in simulated time")
        + " " + crossover(rows, lambda r: None if r["mujoco_1ms"] is None else r["batch"] > r["mujoco_1ms"],
                          "it is ahead of MuJoCo at 1 ms",
                          "is it ahead of MuJoCo at 1 ms")
        + mj_note,
        "",
        target,
        *([] if args.no_tools else
          ["", *tools(args.config, next((r["batch"] / PERIOD for r in rows if r["n"] == 1000), None))]),
    ])
    print(body)
    if not args.no_write:
        write_section(args.output, "batch", body)
        print(f"wrote the batch section of {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
