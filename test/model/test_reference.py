"""Stepper against the solve_ivp reference: energy audit and convergence order."""

from __future__ import annotations

import numpy as np
import pytest

from vibro_ros.model.reference import solve_reference
from vibro_ros.model.simulate import simulate
from vibro_ros.robustness.campaign import ENERGY_RESIDUAL_LIMIT

# The requirements, not today's figures (docs/validation.md has those, regenerated): the 1 ms
# stepper's ledger closes to the robustness limit (ENERGY_RESIDUAL_LIMIT, 0.01 %), its path
# stays within 1e-4 m of the reference and its average speed within 0.5 %; the reference, which
# judges it, is "tight" (MODEL.md): 100 times below that limit, so that its own error cannot
# pass or fail the stepper. test_convergence_is_fourth_order checks how the error shrinks.
REFERENCE_ENERGY_TOLERANCE = ENERGY_RESIDUAL_LIMIT / 100
STEPPER_ENERGY_TOLERANCE = ENERGY_RESIDUAL_LIMIT
POSITION_TOLERANCE = 1e-4      # [m]
SPEED_TOLERANCE = 0.005        # relative


def test_reference_energy_audit_closes(default_reference):
    assert default_reference.success
    assert default_reference.ledger.relative_residual() < REFERENCE_ENERGY_TOLERANCE
    assert default_reference.ledger.friction_loss > 0 and default_reference.ledger.damper_loss > 0


def test_stepper_energy_audit_closes_within_tolerance(default_run):
    assert default_run.final.energy.relative_residual() < STEPPER_ENERGY_TOLERANCE


# (foot mass [kg], vertical amplitude [N] or None for the default's), run for 3 s, held to the
# same requirements.
AUDIT_CASES = {
    "massive feet": (1.0, None),
    "massive feet, flight": (1.0, 250.0),     # the body meets the floor (plastic, then compliant)
    "massless feet, flight": (0.0, 250.0),    # (the floor, too)
}


@pytest.mark.parametrize("case", AUDIT_CASES)
def test_energy_audit_closes_with_foot_mass_and_flight(default_params, case):
    foot_mass, y_amplitude = AUDIT_CASES[case]
    p = default_params.replace(foot_mass=foot_mass)
    if y_amplitude is not None:
        p = p.with_excitation(y_amplitude=y_amplitude)
    ref = solve_reference(p, 3.0)
    assert ref.success, ref.message
    assert ref.ledger.relative_residual() < REFERENCE_ENERGY_TOLERANCE
    run = simulate(p, 3.0)
    assert run.final.energy.relative_residual() < STEPPER_ENERGY_TOLERANCE
    assert abs(run.final.x - ref.s[-1, 0]) < POSITION_TOLERANCE


def test_stepper_matches_reference_at_1ms(default_run, default_reference):
    ref = default_reference.s
    err = np.hypot(default_run["x"] - ref[:, 0], default_run["y"] - ref[:, 1])
    assert err.max() <= POSITION_TOLERANCE
    speed_run = default_run["x"][-1] / 4.0
    speed_ref = ref[-1, 0] / 4.0
    assert abs(speed_run - speed_ref) <= SPEED_TOLERANCE * abs(speed_ref)
    # The same contact mode at every millisecond of the 4 s.
    assert np.array_equal(default_run["mode"], default_reference.mode)


def test_convergence_is_fourth_order(massless_params, default_reference):
    """Halving the period from 4 ms to 0.5 ms divides the error at 4 s by 2^4 each time
    (measured orders 3.92, 4.04, 4.00; checked to 4 +- 0.15). The finest error (9.6e-10 m) is
    far above the reference's own (rtol 1e-10), so every ratio measures the stepper."""
    final = default_reference.s[-1]
    errors = []
    for period in (2e-3, 1e-3, 5e-4, 2.5e-4):   # 4 ms would be sub-stepped (the floor)
        run = simulate(massless_params, 4.0, period=period)
        errors.append(abs(run.final.x - final[0]) + abs(run.final.y - final[1]))
    orders = [np.log2(a / b) for a, b in zip(errors, errors[1:])]
    assert len(orders) == 3 and all(abs(order - 4.0) <= 0.15 for order in orders), (errors, orders)
