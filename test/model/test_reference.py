"""Stepper against the solve_ivp reference: energy audit and convergence order."""

from __future__ import annotations

import numpy as np
import pytest

from vibro_ros.model.reference import solve_reference
from vibro_ros.model.simulate import simulate

# Relative energy residual the 1 ms stepper keeps over 4 s (measured ~1e-6; docs/model.md).
STEPPER_ENERGY_TOLERANCE = 1e-5


def test_reference_energy_audit_closes(default_reference):
    assert default_reference.success
    assert default_reference.ledger.relative_residual() < 1e-6
    assert default_reference.ledger.friction_loss > 0 and default_reference.ledger.damper_loss > 0


def test_stepper_energy_audit_closes_within_tolerance(default_run):
    assert default_run.final.energy.relative_residual() < STEPPER_ENERGY_TOLERANCE


@pytest.mark.parametrize("changes", [
    {"foot_mass": 1.0},
    {"foot_mass": 1.0, "excitation_y_amplitude": 250.0},
    {"excitation_y_amplitude": 250.0},
])
def test_energy_audit_closes_with_foot_mass_and_flight(default_params, changes):
    p = default_params
    if "excitation_y_amplitude" in changes:
        p = p.with_excitation(y_amplitude=changes.pop("excitation_y_amplitude"))
    p = p.replace(**changes)
    ref = solve_reference(p, 3.0)
    assert ref.success, ref.message
    assert ref.ledger.relative_residual() < 1e-6
    run = simulate(p, 3.0)
    assert run.final.energy.relative_residual() < 5 * STEPPER_ENERGY_TOLERANCE
    assert abs(run.final.x - ref.s[-1, 0]) < 1e-3


def test_stepper_matches_reference_at_1ms(default_run, default_reference):
    ref = default_reference.s
    err = np.hypot(default_run["x"] - ref[:, 0], default_run["y"] - ref[:, 1])
    assert err.max() <= 1e-4  # 0.1 mm over 4 s
    speed_run = default_run["x"][-1] / 4.0
    speed_ref = ref[-1, 0] / 4.0
    assert abs(speed_run - speed_ref) <= 0.005 * abs(speed_ref)
    assert np.array_equal(default_run["mode"][1:], default_reference.mode[1:]) or \
        np.count_nonzero(default_run["mode"] != default_reference.mode) <= 40


def test_convergence_is_at_least_third_order(default_params, default_reference):
    final = default_reference.s[-1]
    errors = []
    for period in (1e-3, 5e-4, 2.5e-4, 1.25e-4):   # longer periods are sub-stepped
        run = simulate(default_params, 4.0, period=period)
        errors.append(abs(run.final.x - final[0]) + abs(run.final.y - final[1]))
    orders = [np.log2(a / b) for a, b in zip(errors, errors[1:]) if b > 1e-11]
    assert orders and min(orders) >= 3.0, (errors, orders)
