"""Statics and well-posedness: exact preloads, stiffness, modes, and the paper set's verdict."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from vibro_ros.exceptions import WellPosednessError
from vibro_ros.model.analysis import analyze, check_well_posed
from vibro_ros.model.stepper import Stepper



def test_preloads_carry_the_weight_exactly(default_params):
    a = analyze(default_params)
    geo = a.geometry
    force = a.preloads[0] * np.array(geo.e1) + a.preloads[1] * np.array(geo.e2)
    assert force == pytest.approx([0.0, default_params.m1 * default_params.g], abs=1e-9)
    # Leg 1 is vertical in the paper's geometry: it carries the whole weight.
    assert a.preloads[0] == pytest.approx(30.0 * 9.81)


def test_stiffness_has_the_geometric_term(default_params):
    a = analyze(default_params)
    p1, l10 = a.preloads[0], a.geometry.l10
    k2 = default_params.k2
    # Leg 1 vertical, leg 2 at 45 deg: K = k1 e1e1' + k2 e2e2' - (P1/L10) diag(1, 0).
    expected = np.array([[k2 / 2 - p1 / l10, k2 / 2], [k2 / 2, default_params.k1 + k2 / 2]])
    assert a.stiffness == pytest.approx(expected, rel=1e-12)
    assert a.verdict.ok
    freqs = sorted(m.frequency_hz for m in a.modes)
    assert freqs == pytest.approx(np.sqrt(np.linalg.eigvalsh(expected) / 30.0) / (2 * math.pi))


def test_paper_set_is_rejected_naming_the_soft_direction(paper_params):
    verdict = check_well_posed(paper_params)
    assert not verdict.ok
    dx, dy = verdict.soft_direction
    assert abs(math.hypot(dx, dy) - 1.0) < 1e-12
    assert "direction" in verdict.message and "k1" in verdict.message
    assert "allow_unstable" in verdict.message
    with pytest.raises(WellPosednessError, match="no stable rest state"):
        Stepper(paper_params)
    Stepper(paper_params.replace(allow_unstable=True))  # the explicit override


def test_paper_set_literally_simulated_breaks_down(paper_params):
    """MODEL.md: run anyway, the body drifts along the soft direction and the mechanism fails
    within about half a second (measured: the body drifts 14 cm from the feet and the model
    has no answer at t = 0.5235 s; checked to 0.4..0.65 s and more than 10 cm)."""
    from vibro_ros.exceptions import SimulationError
    stepper = Stepper(paper_params.replace(allow_unstable=True))
    drift = 0.0
    with pytest.raises(SimulationError):
        for _ in range(2000):
            s = stepper.step()
            drift = max(drift, math.hypot(s.x - s.feet_x, s.y))
    assert 0.4 < stepper.time < 0.65 and drift > 0.1


def test_analyze_command_prints_table_and_verdict(config_dir):
    ok = subprocess.run([sys.executable, "-m", "vibro_ros.analyze", str(config_dir / "default.yaml")],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert "VERDICT: OK" in ok.stdout and "mode 2: frequency" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "vibro_ros.analyze", str(config_dir / "paper.yaml")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 1
    assert "VERDICT: REJECTED" in bad.stdout and "direction" in bad.stdout
