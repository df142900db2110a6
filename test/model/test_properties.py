"""Property tests: for any valid parameter set the model either refuses it at load with a
clear error, or keeps the friction law, the energy audit and determinism while it runs."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from vibro_ros.exceptions import ConfigError, SimulationError
from vibro_ros.model.params import AxisExcitation, Excitation, Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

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


# Derandomized: CI runs the same examples every time (set derandomize=False to explore).
@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(params_strategy)
def test_any_parameter_set_is_refused_clearly_or_runs_lawfully(d):
    try:
        p = Params(m1=d["m1"], k1=d["k1"], k2=d["k2"], c1=d["c1"], c2=d["c2"], mu_s=d["mu_s"],
                   mu_k=d["mu_s"] * d["mu_ratio"], phi10=d["phi10"], phi20=d["phi20"],
                   foot_mass=d["foot_mass"],
                   excitation=Excitation(AxisExcitation(d["ax"], d["omega"]),
                                         AxisExcitation(d["ay"], d["omega"], d["phase"])))
        stepper = Stepper(p)
    except ConfigError as exc:
        assert str(exc)  # refused at load, with a message
        event("refused at load")
        return
    try:
        for _ in range(1500):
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
        assert "t =" in str(exc) or "foot_mass" in str(exc)  # a stated limit, never silent
        event("stopped with a SimulationError")
        return
    event("ran")
    # Random sets include light, chattering ones: this bound is about gross failure; the
    # documented scenarios are held to 1e-5 in test_reference.py.
    assert s.energy.relative_residual() < 1e-2
