"""Property tests: for any parameter set the model refuses it at load exactly when the analysis
says it has no stable rest state (or the period cannot resolve it), and a well-posed set keeps
the friction law and the energy audit while it runs.

Hypothesis is derandomized (CI runs the same examples every time; set derandomize=False to
explore). Each test collects what happened to its examples and asserts how many really ran
the model, so that a strategy that drifts into refusals cannot pass by refusing everything.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vibro_ros.exceptions import SimulationError, WellPosednessError
from vibro_ros.model.analysis import (RK4_STABLE_LAMBDA_H, SOFT_TOLERANCE, analyze, check_period,
                                      critical_stiffness, fastest_rates)
from vibro_ros.model.params import AxisExcitation, Excitation, Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

EXAMPLES = 60
STEPS = 1500  # 1.5 s at 1 ms: past the start-up, several excitation periods

params_strategy = st.builds(
    dict,
    m1=st.floats(5.0, 60.0), k1=st.floats(0.0, 5e4), k2=st.floats(5e3, 6e4),
    c1=st.floats(0.0, 200.0), c2=st.floats(1.0, 200.0),
    mu_s=st.floats(0.2, 0.9), mu_ratio=st.floats(0.5, 1.0),
    phi10=st.floats(0.3, 1.4), phi20=st.floats(0.3, 2.8),
    foot_mass=st.sampled_from([0.0, 0.0, 0.5, 2.0]),
    ax=st.floats(0.0, 150.0), ay=st.floats(0.0, 150.0), omega=st.floats(5.0, 60.0),
    phase=st.floats(0.0, 2 * math.pi),
)


def build(d: dict) -> Params:
    return Params(m1=d["m1"], k1=d["k1"], k2=d["k2"], c1=d["c1"], c2=d["c2"], mu_s=d["mu_s"],
                  mu_k=d["mu_s"] * d["mu_ratio"], phi10=d["phi10"], phi20=d["phi20"],
                  foot_mass=d["foot_mass"],
                  excitation=Excitation(AxisExcitation(d["ax"], d["omega"]),
                                        AxisExcitation(d["ay"], d["omega"], d["phase"])))


def stiffened(d: dict) -> dict:
    """``d`` with k1 raised to 1.5x the smallest stiffness that gives a stable rest state
    (analysis.critical_stiffness), so that the set is well-posed and the model runs."""
    p = build(d)
    needed = critical_stiffness(p, "k1")
    return d if needed is None else {**d, "k1": max(d["k1"], 1.5 * needed)}


def refusal_outcome(d: dict) -> str:
    """Build ``d`` and the 1 ms Stepper; check a refusal against the analysis: the stepper
    refuses exactly when the rest stiffness K has no positive smallest eigenvalue or RK4 at
    1 ms cannot resolve the fastest dynamics, and the message is that verdict's."""
    p = build(d)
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
    p = build(d)
    try:
        stepper = Stepper(p)
    except WellPosednessError as exc:
        # Some sets no k1 makes stable, or too fast for 1 ms (massless feet on weak dampers).
        assert refusal_outcome(d) == "refused", exc
        return "refused", math.nan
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


def collect(strategy, outcome) -> list:
    """``outcome(d)`` of each of ``EXAMPLES`` derandomized examples of ``strategy``."""
    results = []

    @settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(strategy)
    def check(d):
        results.append(outcome(d))

    check()
    return results


def test_refusal_at_load_is_exactly_the_analysis_verdict():
    results = collect(params_strategy, refusal_outcome)
    # Measured on these 60 examples: 30 refused (no stable rest state), 30 accepted; both
    # kinds must stay well represented (at least 20 each).
    assert results.count("refused") >= 20 and results.count("accepted") >= 20, results


def test_well_posed_sets_keep_the_friction_law_and_the_energy_audit():
    results = collect(params_strategy.map(stiffened), run_outcome)
    labels = [label for label, _ in results]
    residuals = [r for label, r in results if label == "ran"]
    # Measured on these 60 examples: 39 ran the whole 1.5 s, 8 stopped with a stated
    # SimulationError, 13 stayed refused (no k1 stabilizes them, or 1 ms is too long).
    assert labels.count("ran") >= 30, labels
    # Relative energy residuals measured: median 9.1e-8, worst 3.6e-3 (a light, chattering
    # set); bounds 10x and ~3x those. The documented scenarios are held much tighter in
    # test_reference.py.
    assert float(np.median(residuals)) < 1e-6 and max(residuals) < 1e-2, sorted(residuals)
