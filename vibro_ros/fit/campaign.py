"""The fit's acceptance campaign on synthetic logs (run by ``python -m tools.fit.campaign``).

For ``sets`` random parameter sets (seeded, inside the box :data:`BOX`, itself inside each
parameter's allowed range) the model makes a log from rest as the robot's own sensors see it
(``--source sensors``, the default: the tracked pose and the IMU with the sim's sensor noise
models, no odometry; ``--source odom``: the sim's odometry with white noise added), and
:func:`vibro_ros.fit.fit` fits :data:`FREE` starting from the default scenario. Another ``error_sets`` logs are made with a model error the fit does not know
about: the feet 2 % heavier than the scenario's, held fixed in the fit. Each case reports
whether every true value lies inside its 95 % interval, which parameters were reported as not
identifiable, and the held-out average speed's error. tools/fit/campaign.py runs it and
writes the table into its section of docs/fitting.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
