"""The robustness campaign: its random programs, its runs and checks, and a small seeded
campaign on the default scenario (the full one is ``python -m vibro_ros.robustness``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.config import load_scenario
from vibro_ros.robustness.campaign import campaign, criteria, run_one
from vibro_ros.robustness.programs import KINDS, Component, random_program
from tools.robustness.report import format_section

SMALL_RUNS = 12          # the suite's campaign: 12 seeded runs of 5 s (the full one: 1000 x 20 s)
SMALL_DURATION = 5.0


def test_programs_stay_within_max_force_and_cover_every_kind():
    rng = np.random.default_rng(7)
    programs = [random_program(rng, 1000.0, 20.0) for _ in range(200)]
    kinds = {c.kind for p in programs for c in p.components}
    assert kinds == set(KINDS)
    peak = max(math.hypot(*p.force(t)) for p in programs for t in np.linspace(0.0, 20.0, 401))
    assert peak <= 1000.0 * (1 + 1e-12)
    assert peak > 990.0   # the extremes are drawn, not only moderate pushes
    angles = [c.direction for p in programs for c in p.components]
    assert min(angles) < -3.0 and max(angles) > 3.0   # any planar direction


def test_component_shapes():
    step = Component("step", 0.0, 100.0, t0=1.0)
    assert step.scale(0.999) == 0.0 and step.scale(1.0) == 100.0
    ramp = Component("ramp", 0.0, 100.0, t0=1.0, t1=3.0)
    assert ramp.scale(2.0) == pytest.approx(50.0) and ramp.scale(10.0) == 100.0
    pulse = Component("impulse", math.pi / 2, 80.0, t0=2.0, t1=2.01)
    assert pulse.scale(2.005) == 80.0 and pulse.scale(2.01) == 0.0
    wave = Component("sinusoid", 0.0, 10.0, t0=0.0, omega=2.0, phase=0.5)
    assert wave.scale(1.0) == pytest.approx(10.0 * math.sin(2.5))
    with pytest.raises(ValueError, match="kind"):
        Component("wobble", 0.0, 1.0).scale(0.0)


def test_a_run_is_determined_by_its_seed(default_params):
    a = run_one(default_params, 5, 3, duration=1.0)
    b = run_one(default_params, 5, 3, duration=1.0)
    c = run_one(default_params, 5, 4, duration=1.0)
    assert a == b and a.program != c.program


def test_parallel_campaign_equals_serial(default_params):
    serial = campaign(default_params, runs=4, duration=0.5, jobs=1)
    parallel = campaign(default_params, runs=4, duration=0.5, jobs=2)
    assert repr(serial.records) == repr(parallel.records)   # repr: exact floats, nan == nan


def test_checks_report_failing_runs(config_dir, tmp_path):
    """On the paper's massless feet a 1000 N command program makes the model stop: the
    campaign records it, the check misses and the generated text says so."""
    massless = load_scenario(config_dir / "massless.yaml").params
    result = campaign(massless, runs=6, duration=1.0, jobs=1)
    failed = [r.index for r in result.records if r.failure is not None]
    assert failed, "expected the massless model to fail under some 1000 N programs"
    first = next(c for c in criteria(result) if c.name == "model failures")
    assert not first.meets and list(first.bad) == failed
    text = format_section(result)
    assert "| model failures | 0 runs |" in text and "| misses |" in text
    assert "Campaign result: misses model failures" in text


@pytest.mark.parametrize("bad", [dict(runs=0), dict(duration=-1.0), dict(max_force=math.nan)])
def test_bad_campaign_arguments_are_refused(default_params, bad):
    with pytest.raises(ValueError):
        campaign(default_params, **bad)


@pytest.fixture(scope="module")
def small_campaign(default_params):
    return campaign(default_params, runs=SMALL_RUNS, duration=SMALL_DURATION, jobs=1)


HOLDS = ("model failures", "non-finite values", "feet below the ground", "energy residual (relative)")
# The contacts' limits: held since landings on the floor and the stops are impacts.
CONTACTS = ("body into the floor", "leg past its end stop")


def test_small_seeded_campaign_on_the_default_scenario(small_campaign):
    """The default device under random 1000 N command programs: no model failure, no
    non-finite value, no feet below the ground, an energy ledger that closes; and the runs
    really reach the regimes the campaign is for (flight, the floor, the stops)."""
    checks = {c.name: c for c in criteria(small_campaign)}
    assert set(checks) == set(HOLDS) | set(CONTACTS)
    for name in HOLDS:
        assert checks[name].meets, (name, checks[name].worst, checks[name].bad)
    r = small_campaign.records
    assert all(x.steps == int(round(SMALL_DURATION / 1e-3)) for x in r)
    assert sum(x.flight_share > 0 for x in r) >= 3 and sum(x.floor_share > 0 for x in r) >= 2
    assert sum(x.stop_share > 0 for x in r) >= 2


def test_floor_and_stops_hold_in_the_small_campaign(small_campaign):
    checks = {c.name: c for c in criteria(small_campaign)}
    missed = {name: (checks[name].worst, checks[name].bad) for name in CONTACTS if not checks[name].meets}
    assert not missed, missed


def test_the_report_names_the_runs_with_the_largest_stop_overruns(small_campaign):
    """The section says which runs press hardest on a stop and how far their bodies went."""
    text = format_section(small_campaign)
    worst = max(small_campaign.records, key=lambda x: x.stop_overrun)
    assert worst.stop_overrun > 0.0   # the small campaign reaches a stop (asserted above too)
    assert f"{worst.stop_overrun:.2%} in run {worst.index}" in text
    pressed = [x for x in small_campaign.records if x.stop_overrun > 0.0]
    far = sorted(abs(x.travel) for x in sorted(pressed, key=lambda x: -x.stop_overrun)[:3])
    assert f"whose body ends {far[0]:.0f} to {far[-1]:.0f} m from where it started" in text
