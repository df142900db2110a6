"""Property tests: for any parameter set the model refuses it at load exactly when the analysis
says it has no stable rest state (or the period cannot resolve it), and a well-posed set keeps
the friction law and the energy audit while it runs.

The parameter sets are drawn from seeded generators (the same sets every run). Each test
collects what happened to its sets and asserts how many really ran the model, so that a
draw that drifts into refusals cannot pass by refusing everything.
"""

from __future__ import annotations

import math

import numpy as np

from vibro_ros.exceptions import ConfigError, SimulationError, WellPosednessError
from vibro_ros.model.analysis import (RK4_STABLE_LAMBDA_H, SOFT_TOLERANCE, analyze, check_period,
                                      critical_stiffness, fastest_rates)
from vibro_ros.model.params import AxisExcitation, Excitation, Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

EXAMPLES = 60
STEPS = 1500  # 1.5 s at 1 ms: past the start-up, several excitation periods

# Ranges of the drawn parameter sets (uniform; foot_mass from FOOT_MASSES).
RANGES = {
    "m1": (5.0, 60.0), "k1": (0.0, 5e4), "k2": (5e3, 6e4), "c1": (0.0, 200.0), "c2": (1.0, 200.0),
    "mu_s": (0.2, 0.9), "mu_ratio": (0.5, 1.0), "phi10": (0.3, 1.4), "phi20": (0.3, 2.8),
    "ax": (0.0, 150.0), "ay": (0.0, 150.0), "omega": (5.0, 60.0), "phase": (0.0, 2 * math.pi),
    "clearance": (0.1, 0.9),  # body clearance as a fraction of the hinge height
}
FOOT_MASSES = (0.0, 0.0, 0.5, 2.0)
L_DB0 = 0.2  # [m] rest length of leg 2


def build(d: dict) -> Params:
    return Params(m1=d["m1"], k1=d["k1"], k2=d["k2"], c1=d["c1"], c2=d["c2"], mu_s=d["mu_s"],
                  mu_k=d["mu_s"] * d["mu_ratio"], phi10=d["phi10"], phi20=d["phi20"],
                  foot_mass=d["foot_mass"], l_db0=L_DB0,
                  body_clearance=d["clearance"] * L_DB0 * math.sin(d["phi10"]),
                  excitation=Excitation(AxisExcitation(d["ax"], d["omega"]),
                                        AxisExcitation(d["ay"], d["omega"], d["phase"])))


def stiffened(d: dict) -> dict:
    """``d`` made well-posed where it can be: k1 (or, where no k1 helps, k2) raised to 1.5x the
    smallest stiffness that gives a stable rest state (analysis.critical_stiffness), and feet
    of 0.5 kg where massless feet would be too fast for the 1 ms period."""
    for name in ("k1", "k2"):
        try:
            needed = critical_stiffness(build(d), name)
        except ConfigError:
            return d  # refused by the parameter checks; run_outcome says so
        if needed is not None:
            d = {**d, name: max(d[name], 1.5 * needed)}
            break
    if d["foot_mass"] == 0.0 and not check_period(build(d), 1e-3).ok:
        d = {**d, "foot_mass": 0.5}
    return d


def refusal_outcome(d: dict) -> str:
    """Build ``d`` and the 1 ms Stepper; check a refusal against the analysis: the stepper
    refuses exactly when the rest stiffness K has no positive smallest eigenvalue or RK4 at
    1 ms cannot resolve the fastest dynamics, and the message is that verdict's. A set the
    parameter checks refuse (e.g. a body clearance above the hinge height) is "invalid"; its
    message must name the parameter."""
    try:
        p = build(d)
    except ConfigError as exc:
        assert str(exc).startswith("parameter '"), exc
        return "invalid"
    a = analyze(p)
    eigen = np.linalg.eigvalsh(a.stiffness)
    soft = eigen[0] <= SOFT_TOLERANCE * max(abs(eigen).max(), p.k1 + p.k2, 1.0)
    too_fast = max(fastest_rates(p))[0] * 1e-3 > RK4_STABLE_LAMBDA_H
    try:
        Stepper(p)
    except WellPosednessError as exc:
        assert soft or too_fast, f"refused although the analysis accepts it: {exc}"
        verdict = a.verdict if soft else check_period(p, 1e-3)
        assert str(exc) == verdict.message
        if soft:
            assert "no stable rest state" in str(exc) and f"{eigen[0]:.6g}" in str(exc)
        return "refused"
    assert not soft and not too_fast, "accepted although the analysis refuses it"
    return "accepted"


def run_outcome(d: dict) -> tuple[str, float]:
    """Run ``d`` for ``STEPS`` periods, checking the friction law at every step; return what
    happened and the final relative energy residual (nan unless it ran to the end). A
    SimulationError must state the time it happened at."""
    try:
        p = build(d)
        stepper = Stepper(p)
    except ConfigError as exc:
        # Some sets no k1 makes stable, or too fast for 1 ms (massless feet on weak dampers),
        # or refused by the parameter checks.
        outcome = refusal_outcome(d)
        assert outcome in ("refused", "invalid"), exc
        return outcome, math.nan
    try:
        for _ in range(STEPS):
            s = stepper.step()
            N, T = s.normal_force, s.friction_force
            if s.mode is Mode.STICK:
                assert s.feet_vx == 0.0 and abs(T) <= p.mu_s * N * (1 + 1e-9) + 1e-9
            elif s.mode is Mode.FLIGHT:
                assert N == 0.0 and T == 0.0
            else:
                # Near the Painleve limit the solved slip velocity is large and the balance
                # F_h = -mu_k*N*sign(v) carries its rounding: allow 1e-7 of the weight.
                assert abs(abs(T) - p.mu_k * N) <= 1e-7 * p.m1 * p.g
    except SimulationError as exc:
        assert "t = " in str(exc), f"a SimulationError that does not say when: {exc}"
        return "stopped", math.nan
    return "ran", s.energy.relative_residual()


def draws(seed: int) -> list[dict]:
    """``EXAMPLES`` parameter sets drawn from ``RANGES`` by a generator seeded with ``seed``:
    the same sets on every machine and in every run, whatever else the session runs."""
    rng = np.random.default_rng(seed)
    return [{**{name: float(rng.uniform(lo, hi)) for name, (lo, hi) in RANGES.items()},
             "foot_mass": float(rng.choice(FOOT_MASSES))} for _ in range(EXAMPLES)]


def test_refusal_at_load_is_exactly_the_analysis_verdict():
    results = [refusal_outcome(d) for d in draws(1)]
    # Measured on these 60 sets: 18 refused (no stable rest state), 42 accepted; both kinds
    # must stay represented (at least 12 and 30).
    assert results.count("refused") >= 12 and results.count("accepted") >= 30, results


def test_well_posed_sets_keep_the_friction_law_and_the_energy_audit():
    results = [run_outcome(stiffened(d)) for d in draws(2)]
    labels = [label for label, _ in results]
    residuals = [r for label, r in results if label == "ran"]
    # Measured on these 60 sets: 42 ran the whole 1.5 s, 5 stopped with a stated
    # SimulationError, 13 stayed refused (compressed legs whose geometric softness no single
    # leg stiffness overcomes: analysis.critical_stiffness is None for both).
    assert labels.count("ran") >= 35, labels
    # Relative energy residuals measured: median 1.3e-7, worst 8.7e-5 (a light, chattering
    # set); bounds 10x and ~3.5x those. The documented scenarios are held much tighter in
    # test_reference.py.
    assert float(np.median(residuals)) < 1.3e-6 and max(residuals) < 3e-4, sorted(residuals)
