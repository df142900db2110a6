"""Fits of synthetic logs made by the model with measurement noise: the quick subset of the
campaign (``python -m tools.fit.campaign`` runs the full 10 + 3, docs/fitting.md).

Each asserts what a user relies on: the true values inside the 95 % intervals, the floor's
stiffness reported as not identifiable from a gait that never touches the floor (instead of
a made-up value), the held-out average speed predicted within 2 %."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.fit.campaign import SPEED_LIMIT, Case, cases, run_case
from vibro_ros.fit.names import parse_free
from vibro_ros.fit.pipeline import FitOptions, fit
from vibro_ros.fit.synth import NO_NOISE, model_log
from vibro_ros.model import Params

QUICK = FitOptions(starts=1)


def test_a_random_set_is_recovered_within_its_intervals():
    case = cases(1, 0, seed=2026)[0]
    row = run_case(case, 8.0, options=QUICK, source="odom")
    assert row["converged"]
    assert row["inside"] and all(row["inside"].values()), row["values"]
    assert row["unidentifiable"] == ["ground_stiffness"]
    assert abs(row["speed_error"]) <= SPEED_LIMIT


def test_a_parameter_the_log_cannot_see_gets_no_value():
    log = model_log(Params().replace(k2=2.8e4), 6.0, seed=5)
    base = Params()
    rep = fit(log, base, parse_free("k2,ground_damping", base), QUICK)
    ground = next(e for e in rep.estimates if e.name == "ground_damping")
    assert not ground.identifiable and "does not depend on it" in ground.reason
    assert ground.value == base.ground_damping and math.isnan(ground.low)
    assert rep.params.ground_damping == base.ground_damping
    assert np.isnan(rep.correlation[1]).all()
    k2 = next(e for e in rep.estimates if e.name == "k2")
    assert k2.identifiable and k2.low <= 2.8e4 <= k2.high and rep.converged


def test_nothing_identifiable_is_not_converged():
    log = model_log(Params(), 4.0, seed=1)
    rep = fit(log, Params(), parse_free("ground_stiffness", Params()), QUICK)
    assert not rep.converged and "identifies none" in rep.message


def test_noise_free_logs_give_the_exact_values():
    truth = Params().replace(c2=55.0, mu_k=0.45)
    rep = fit(model_log(truth, 5.0, noise=NO_NOISE), Params(), parse_free("c2,mu_k", Params()), QUICK)
    assert rep.converged
    assert [e.value for e in rep.estimates] == pytest.approx([55.0, 0.45], rel=1e-6)
    assert rep.rms["vx"] < 1e-7


def test_a_model_error_still_predicts_the_held_out_speed():
    # Feet 2 % heavier than the fit knows (held at the scenario's 1 kg).
    p = cases(0, 1, seed=2026)[0]
    row = run_case(Case("error", p.truth, p.generator, "model error"), 8.0, options=QUICK, source="sensors")
    assert row["converged"] and abs(row["speed_error"]) <= SPEED_LIMIT


def test_a_minimum_beside_a_cliff_of_the_cost_is_reached_and_covered():
    # The campaign's set 10 with the robot's sensors: its minimum lies beside a cliff of the
    # cost (a stick-slip event that vanishes under a tiny change of c2). With forward
    # differences only, the fit stalled there 5 units of cost above the minimum and c2's
    # interval missed the true value by 2.8 standard deviations.
    case = cases(10, 0, seed=2026)[9]
    row = run_case(case, 20.0, seed=9, options=FitOptions(starts=2), source="sensors")
    assert row["converged"]
    assert row["inside"] and all(row["inside"].values()), row["values"]
    assert abs(row["speed_error"]) <= SPEED_LIMIT


def test_the_campaign_section_names_its_command_and_has_a_row_per_case(capsys):
    """tools/fit/campaign.py (the docs/fitting.md writer) prints, without --write, the command
    that reproduces it and one table row for each case it ran."""
    from tools.fit.campaign import main
    args = ["--sets", "1", "--error-sets", "1", "--duration", "3", "--starts", "1"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert f"`python -m tools.fit.campaign {' '.join(args)}`" in out
    assert out.count("| set 1 (noise) |") == 1 and out.count("| error 1 (model error) |") == 1
