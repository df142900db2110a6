"""The fit's acceptance campaign on synthetic logs (``python -m vibro_ros.fit.campaign``).

For ``sets`` random parameter sets (seeded, inside the box :data:`BOX`, itself inside each
parameter's allowed range) the model makes a log from rest as the robot's own sensors see it
(``--source sensors``, the default: the tracked pose and the IMU with the sim's sensor noise
models, no odometry; ``--source odom``: the sim's odometry with white noise added), and
:func:`vibro_ros.fit.fit` fits :data:`FREE` starting from the default scenario. Another ``error_sets`` logs are made with a model error the fit does not know
about: the feet 2 % heavier than the scenario's, held fixed in the fit. Each case reports
whether every true value lies inside its 95 % interval, which parameters were reported as not
identifiable, and the held-out average speed's error. ``--write`` puts the table into
its section of docs/fitting.md.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vibro_ros.exceptions import VibroError
from vibro_ros.fit.names import parse_free
from vibro_ros.fit.pipeline import FitOptions, fit
from vibro_ros.fit.synth import Noise, model_log, sensor_log
from vibro_ros.model import Params

# The sampling box of the random sets: within each parameter's allowed range, around the
# device (config/default.yaml), where the gait walks in contact.
BOX = {"k1": (0.6e4, 1.6e4), "k2": (2.0e4, 4.5e4), "c2": (30.0, 90.0), "mu_s": (0.45, 0.8)}
MU_K_RATIO = (0.7, 0.95)          # mu_k = ratio * mu_s
FREE = ("k1", "k2", "c2", "mu_s", "mu_k", "ground_stiffness")
FOOT_MASS_ERROR = 0.02            # the model-error cases' feet are this much heavier
SPEED_LIMIT = 0.02                # held-out average speed within 2 %
SECTION = "fit_campaign"          # its section of docs/fitting.md (vibro_ros.reporting)


@dataclass(frozen=True)
class Case:
    """One campaign case: its label, the true parameters, the log's model (the truth with any
    model error) and the scenario the fit starts from (everything it does not fit)."""

    label: str
    truth: Params
    generator: Params
    kind: str


def random_sets(n: int, seed: int, base: Params = Params()) -> list[Params]:
    """``n`` random parameter sets in :data:`BOX` whose logs the model can run (a set the model
    refuses is drawn again)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        values = {k: float(rng.uniform(*b)) for k, b in BOX.items()}
        values["mu_k"] = values["mu_s"] * float(rng.uniform(*MU_K_RATIO))
        try:
            out.append(base.replace(**values))
        except VibroError:
            continue
    return out


def cases(sets: int, error_sets: int, seed: int) -> list[Case]:
    drawn = random_sets(sets + error_sets, seed)
    out = [Case(f"set {i + 1}", p, p, "noise") for i, p in enumerate(drawn[:sets])]
    for i, p in enumerate(drawn[sets:]):
        heavy = p.replace(foot_mass=p.foot_mass * (1 + FOOT_MASS_ERROR))
        out.append(Case(f"error {i + 1}", p, heavy, "model error"))
    return out


def run_case(case: Case, duration: float, free=FREE, noise: Noise = Noise(), seed: int = 0,
             options: FitOptions = FitOptions(), source: str = "sensors") -> dict:
    """Make the case's log (``source``: "sensors" or "odom"), fit it from the default
    scenario, score it."""
    base = Params()
    if source == "sensors":
        log = sensor_log(case.generator, duration, seed=seed, source=f"synthetic {case.label}")
    else:
        log = model_log(case.generator, duration, noise=noise, seed=seed, source=f"synthetic {case.label}")
    rep = fit(log, base, parse_free(",".join(free), base), options)
    inside, joint, values = {}, {}, {}
    for e in rep.estimates:
        true = float(getattr(case.truth, e.name))
        values[e.name] = (true, e.value, e.low, e.high, e.identifiable)
        if e.identifiable:
            inside[e.name] = bool(e.low <= true <= e.high)
            joint[e.name] = bool(e.joint_low <= true <= e.joint_high)
    return {"label": case.label, "kind": case.kind, "converged": rep.converged, "inside": inside,
            "joint_inside": bool(joint) and all(joint.values()),
            "values": values, "unidentifiable": rep.unidentifiable,
            "speed_error": rep.held_out.speed_error, "measured_speed": rep.held_out.measured_speed,
            "wall": rep.wall, "runs": rep.runs, "rho": rep.rho}


def summary(rows: list[dict]) -> dict:
    """Coverage and speed figures over the noise cases and the model-error cases."""
    out = {}
    for kind in ("noise", "model error"):
        part = [r for r in rows if r["kind"] == kind]
        intervals = [v for r in part for v in r["inside"].values()]
        out[kind] = {"cases": len(part),
                     "all_inside": sum(all(r["inside"].values()) and r["converged"] for r in part),
                     "joint_inside": sum(r["joint_inside"] and r["converged"] for r in part),
                     "intervals": len(intervals), "inside": sum(intervals),
                     "per_parameter": {n: sum(r["inside"].get(n, False) for r in part) for n in FREE},
                     "speed_within": sum(abs(r["speed_error"]) <= SPEED_LIMIT for r in part
                                         if math.isfinite(r["speed_error"])),
                     "worst_speed": max((abs(r["speed_error"]) for r in part), default=math.nan)}
    return out


def markdown(rows: list[dict], duration: float, noise: Noise, command: str, wall: float,
             source: str = "sensors") -> str:
    s = summary(rows)
    what = ("the robot's own sensors as the sim models them: the tracked pose (100 Hz, 0.5 mm "
            "white noise) and the IMU (200 Hz: white noise, bias instability, random walk, constant "
            "bias, quantization), no odometry" if source == "sensors" else
            f"the sim's odometry at 100 Hz with white noise added ({noise.position:g} m on x, y; "
            f"{noise.velocity:g} m/s on vx, vy)")
    lines = [f"`{command}` ({wall:.0f} s wall on the shared 2-core machine). Logs of {duration:g} s "
             f"made by the model from rest (the default excitation), measured by {what}; fitted "
             f"{', '.join(FREE)} from config/default.yaml's values, the last 20 % held out.", "",
             "| case | true / fitted [95 % interval] | all inside | all inside the simultaneous 95 % | not identifiable | held-out speed (error) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        cells = []
        for name, (true, value, lo, hi, ident) in r["values"].items():
            if ident:
                mark = "" if r["inside"][name] else " **outside**"
                cells.append(f"{name} {true:.4g} / {value:.4g} [{lo:.4g}, {hi:.4g}]{mark}")
        lines.append(f"| {r['label']} ({r['kind']}) | {'; '.join(cells)} | "
                     f"{'yes' if all(r['inside'].values()) else 'no'}{'' if r['converged'] else ' (not converged)'} | "
                     f"{'yes' if r['joint_inside'] else 'no'} | "
                     f"{', '.join(r['unidentifiable']) or 'none'} | "
                     f"{r['measured_speed']:.4f} m/s ({100 * r['speed_error']:+.2f} %) |")
    n, e = s["noise"], s["model error"]
    lines += ["",
              f"- Noise cases: every true value inside its simultaneous 95 % interval in **{n['joint_inside']} "
              f"of {n['cases']}** sets; inside every marginal 95 % interval in {n['all_inside']} of "
              f"{n['cases']} (for {len(FREE) - 1} parameters a calibrated marginal interval holds all of "
              f"them at once with probability 0.95^{len(FREE) - 1} = {0.95 ** (len(FREE) - 1):.2f}); "
              f"{n['inside']} of {n['intervals']} marginal intervals hold their true value "
              f"({100 * n['inside'] / max(n['intervals'], 1):.0f} %); per parameter: "
              + ", ".join(f"{k} {v}/{n['cases']}" for k, v in n["per_parameter"].items()
                          if k not in ("ground_stiffness",)) + ".",
              f"- Held-out average speed within {100 * SPEED_LIMIT:g} %: {n['speed_within']} of {n['cases']} "
              f"noise cases (worst {100 * n['worst_speed']:.2f} %), {e['speed_within']} of {e['cases']} "
              f"model-error cases (worst {100 * e['worst_speed']:.2f} %).",
              f"- Model-error cases (feet {100 * FOOT_MASS_ERROR:g} % heavier, unknown to the fit): every "
              f"true value inside the simultaneous intervals in {e['joint_inside']} of {e['cases']}, the "
              f"marginal ones in {e['all_inside']}; {e['inside']} of {e['intervals']} "
              "marginal intervals hold their true value: the parameters absorb the error the fit "
              "does not know about, while the held-out speed stays predicted.",
              "- ground_stiffness (the floor under the body) was reported not identifiable in "
              f"{sum('ground_stiffness' in r['unidentifiable'] for r in rows)} of {len(rows)} cases: these "
              "gaits never touch the floor."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vibro_ros.fit.campaign", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sets", type=int, default=10, help="random parameter sets with noise (10)")
    parser.add_argument("--error-sets", type=int, default=3, help="sets with a 2 %% model error (3)")
    parser.add_argument("--duration", type=float, default=20.0, help="log length [s] (20)")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the sets (2026)")
    parser.add_argument("--starts", type=int, default=2, help="multi-start points per fit (2)")
    parser.add_argument("--source", choices=("sensors", "odom"), default="sensors",
                        help="what measures the motion (sensors: tracked pose and IMU)")
    parser.add_argument("--write", action="store_true", help="update docs/fitting.md")
    args = parser.parse_args(argv)
    start = time.monotonic()
    rows = []
    noise = Noise()
    for k, case in enumerate(cases(args.sets, args.error_sets, args.seed)):
        row = run_case(case, args.duration, seed=k, noise=noise, options=FitOptions(starts=args.starts),
                       source=args.source)
        rows.append(row)
        print(f"{case.label}: converged {row['converged']}, inside {row['inside']}, not identifiable "
              f"{row['unidentifiable']}, held-out speed {100 * row['speed_error']:+.2f} %, "
              f"{row['wall']:.1f} s", flush=True)
    command = "python -m vibro_ros.fit.campaign" + "".join(
        f" {a}" for a in (argv if argv is not None else sys.argv[1:]) if a != "--write")
    text = markdown(rows, args.duration, noise, command, time.monotonic() - start, args.source)
    print(text)
    if args.write:
        from vibro_ros.reporting import write_section
        write_section(Path(__file__).resolve().parents[2] / "docs" / "fitting.md",
                      f"{SECTION}_{args.source}", text,
                      title="# Fitting the model to a recorded run")
    return 0


if __name__ == "__main__":
    sys.exit(main())
