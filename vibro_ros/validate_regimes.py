"""The device's regimes in docs/validation.md: feet of mass, end stops, the floor under the body.

Computed here from config/default.yaml (the device): the feet-mass study behind the default
(mean speed and flight against the massless model), and the stepper's convergence against
the solve_ivp reference in each new regime, with the energy ledger's closure. Called by
:mod:`vibro_ros.validate`.
"""

from __future__ import annotations

import math

import numpy as np

from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.lanes import stiff_step, substeps
from vibro_ros.model.params import Params
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.state import BodyContact, Mode, StopState
from vibro_ros.model.stepper import EVENT_TOLERANCE, Stepper

FOOT_MASSES = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0)     # [kg]; 0 = the paper's massless feet
PERIODS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)           # [s]
DURATION = 2.0                                    # [s] per convergence run
TIGHT_TOLERANCE = 1e-13   # [s] switch instants located this tightly: the event-location floor


def regimes(device: Params) -> dict[str, tuple[Params, tuple[float, float], str]]:
    """name -> (parameters, constant external force [N], what it exercises)."""
    ex = device.with_excitation
    return {
        "walking": (device, (0.0, 0.0), "the default excitation, no command"),
        "hopping": (ex(y_amplitude=400.0, y_phase=math.pi), (0.0, 0.0),
                    "F1y amplitude 400 N: the feet leave the ground"),
        "floor": (ex(y_amplitude=700.0, x_omega=20.0, y_omega=20.0), (0.0, 0.0),
                  "F1y amplitude 700 N at 20 rad/s: the body lands on the floor"),
        "push": (device, (150.0, -200.0), "a constant push (150, -200) N on the default"),
        "stops": (device, (-150.0, 0.0), "a push of 150 N backward: a leg on its long stop"),
    }


def _visited(chunk) -> str:
    feet = {Mode(int(m)).name for m in np.unique(chunk["mode"])}
    stops = {StopState(int(s)).name for s in np.unique(np.concatenate(
        [chunk["leg1_stop"], chunk["leg2_stop"]]))} - {"CLEAR"}
    body = {BodyContact(int(b)).name for b in np.unique(chunk["body_contact"])} - {"CLEAR"}
    parts = [" ".join(sorted(feet))]
    parts.append("stops " + " ".join(sorted(stops)) if stops else "no stop")
    parts.append("floor " + " ".join(sorted(body)) if body else "floor clear")
    return "; ".join(parts)


def convergence_rows(device: Params) -> list[tuple]:
    """Per regime: (name, what, contacts visited at 1 ms, errors [m] at PERIODS, orders,
    stepper energy residual at 1 ms, reference residual, reference switches, orders with the
    switch instants located to TIGHT_TOLERANCE)."""
    rows = []
    for name, (p, force, what) in regimes(device).items():
        ref = solve_reference(p, DURATION, external_force=force, rtol=1e-12, atol=1e-14)
        errors, tight, visited, residual = [], [], "", math.nan
        for period in PERIODS:
            for tolerance, out in ((EVENT_TOLERANCE, errors), (TIGHT_TOLERANCE, tight)):
                st = Stepper(p, period, event_tolerance=tolerance)
                chunk = st.advance(int(round(DURATION / period)), force)
                if not chunk.outcome.ok:
                    raise RuntimeError(f"{name} at {period:g} s: {chunk.outcome.message}")
                out.append(math.hypot(chunk["x"][-1] - ref.s[-1, 0], chunk["y"][-1] - ref.s[-1, 1]))
                if period == PERIODS[0] and tolerance == EVENT_TOLERANCE:
                    visited = _visited(chunk)
                    residual = st.state.energy.relative_residual()
        orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
        tight_orders = [math.log2(a / b) for a, b in zip(tight, tight[1:])]
        rows.append((name, what, visited, errors, orders, residual,
                     ref.ledger.relative_residual(), len(ref.events), ref.success, tight_orders))
    return rows


def foot_mass_rows(device: Params) -> list[tuple]:
    """Per foot mass: (mass [kg], mean speed [m/s], flight share, RK4 steps per 1 ms period
    clear of the stops and the floor, and while one is engaged, ok)."""
    lanes = [device.replace(foot_mass=m) for m in FOOT_MASSES]
    res = BatchStepper(lanes).run(6.0, 2.0)
    return [(m, float(res.mean_speed[j]), float(res.mode_share[j, Mode.FLIGHT]),
             substeps(lanes[j], 1e-3), round(1e-3 / stiff_step(lanes[j], 1e-3)), bool(res.valid[j]))
            for j, m in enumerate(FOOT_MASSES)]


def section(device: Params) -> list[str]:
    """The markdown lines of the device's section."""
    feet = foot_mass_rows(device)
    conv = convergence_rows(device)
    massless = feet[0][1]
    chosen = next(r for r in feet if r[0] == device.foot_mass)
    lines = [
        "## The device: feet of mass, end stops, the floor",
        "",
        f"config/default.yaml: feet of {device.foot_mass:g} kg, leg stops at "
        f"[{device.stop_min_ratio:g}, {device.stop_max_ratio:g}] x rest length "
        f"({device.stop_stiffness:g} N/m, {device.stop_damping:g} N*s/m), the body's bottom "
        f"{device.body_clearance:g} m above a floor of {device.ground_stiffness:g} N/m, "
        f"{device.ground_damping:g} N*s/m (docs/model.md).",
        "",
        "Feet mass and gait (default excitation, mean speed over 2-6 s, BatchStepper):",
        "",
        "| foot mass [kg] | mean speed [m/s] | vs massless | flight share | RK4 steps per 1 ms "
        "(clear / on a stop or the floor) |",
        "|---|---|---|---|---|",
    ]
    for m, speed, flight, nsub, nstiff, ok in feet:
        rel = f"{100.0 * (speed / massless - 1.0):+.1f} %" if m > 0 else "-"
        lines.append(f"| {m:g}{'' if ok else ' (failed)'} | {speed:.4f} | {rel} | "
                     f"{flight:.3f} | {nsub} / {nstiff} |")
    lines += [
        "",
        f"At {device.foot_mass:g} kg the device walks at {chosen[1]:.4f} m/s, "
        f"{100.0 * abs(chosen[1] / massless - 1.0):.1f} % "
        f"{'above' if chosen[1] > massless else 'below'} the massless model, "
        f"with {chosen[3]} RK4 step{'s' if chosen[3] > 1 else ''} per 1 ms period clear of the "
        f"stops and the floor ({chosen[4]} while one is engaged).",
        "",
        f"Convergence in the device's regimes: position error after {DURATION:g} s against "
        "the solve_ivp reference (DOP853, rtol 1e-12, terminal events), and the energy ledger "
        "(|residual| / largest flow; stop and floor losses booked):",
        "",
        "| regime | what | contacts visited (1 ms) | " + " | ".join(f"err {p * 1e3:g} ms [m]" for p in PERIODS)
        + f" | orders | orders, switches to {TIGHT_TOLERANCE:g} s | ledger, stepper 1 ms "
        "| ledger, reference | reference switches |",
        "|---|---|---|" + "---|" * len(PERIODS) + "---|---|---|---|---|",
    ]
    worst = tight_worst = math.inf
    low = []
    for name, what, visited, errors, orders, res, ref_res, n_ev, ok, tight in conv:
        worst = min(worst, min(orders))
        tight_worst = min(tight_worst, min(tight))
        if min(orders) < 3.5:
            low.append(name)
        lines.append(f"| {name} | {what} | {visited} | " + " | ".join(f"{e:.2e}" for e in errors)
                     + f" | {', '.join(f'{o:.2f}' for o in orders)} | "
                     f"{', '.join(f'{o:.2f}' for o in tight)} | {res:.1e} | {ref_res:.1e} | "
                     f"{n_ev}{'' if ok else ' (failed)'} |")
    lines += [
        "",
        f"With every switch located to {EVENT_TOLERANCE:g} s (the stepper's default) the smallest "
        f"observed order is {worst:.2f} "
        f"({'4th order, RK4, holds' if worst >= 3.5 else 'below 3.5 in ' + ', '.join(low) + ': the order is not reached'}"
        "); with the switches located to "
        f"{TIGHT_TOLERANCE:g} s it is {tight_worst:.2f}"
        + (f" ({'4th order holds' if tight_worst >= 3.5 else 'still below 3.5'}"
           f"{': where the default misses, the finest steps meet the error floor of event location, a switch instant known to ' + format(EVENT_TOLERANCE, 'g') + ' s moving the state by up to that times the jump of the rates at the switch (an impact, a stop taking up load)' if worst < 3.5 <= tight_worst else ''})")
        + ".",
        "",
    ]
    return lines
