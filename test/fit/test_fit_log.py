"""The log record: commands held as the sim holds them, checked channels, the held-out split,
and the fittable names with their coordinates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.exceptions import ConfigError
from vibro_ros.fit.log import Commands, MotionLog
from vibro_ros.fit.names import FITTABLE, candidate, parse_free
from vibro_ros.model import Params


def test_a_command_is_held_for_its_timeout_or_until_the_next():
    c = Commands(np.array([0.002, 0.005, 0.020]), np.array([1.0, 2.0, 3.0]), np.array([0.0, -1.0, 0.0]),
                 timeout=0.004)
    f = c.forces(1e-3, 30)
    assert list(f[:, 0]) == [0, 0, 1, 1, 1, 2, 2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3, 3, 3, 3] + [0] * 6
    assert f[6, 1] == -1.0 and f[20, 1] == 0.0


def test_log_refuses_bad_channels_and_times():
    t = np.array([0.01, 0.02, 0.03])
    with pytest.raises(ConfigError, match="'vx' has shape"):
        MotionLog(t, t, t, t[:2], t)
    with pytest.raises(ConfigError, match="non-finite"):
        MotionLog(t, t, t, np.array([0.0, math.nan, 0.0]), t)
    with pytest.raises(ConfigError, match="increasing"):
        MotionLog(t[::-1], t, t, t, t)


def test_held_out_split_and_average_speed():
    t = np.arange(1, 101) * 0.01
    log = MotionLog(t, 0.2 * t, 0 * t, 0 * t + 0.2, 0 * t)
    assert log.split_time(0.2) == pytest.approx(0.8)
    assert log.average_speed(0.5, 1.0) == pytest.approx(0.2)
    with pytest.raises(ConfigError, match="--holdout"):
        log.split_time(1.0)


def test_free_names_are_checked_with_one_clear_reason():
    p = Params()
    with pytest.raises(ConfigError, match="unknown parameter 'k3'"):
        parse_free("k1,k3", p)
    with pytest.raises(ConfigError, match="'g' is read-only for a fit"):
        parse_free("g", p)
    with pytest.raises(ConfigError, match="read-only.*frequency"):
        parse_free("x_omega", p)
    with pytest.raises(ConfigError, match="given twice"):
        parse_free("k1,k1", p)
    with pytest.raises(ConfigError, match="at least one"):
        parse_free(" , ", p)
    assert "mu_k" in FITTABLE and "x_amplitude" in FITTABLE and "g" not in FITTABLE


def test_positive_parameters_move_in_logarithms_and_mu_k_stays_below_mu_s():
    p = Params()
    free = parse_free("k2,c1,phi10,mu_k", p)
    assert [f.log for f in free] == [True, False, False, True]   # c1 starts at 0: linear
    q = candidate(p, free, np.array([math.log(2e4), 5.0, 0.7, math.log(0.9)]))
    assert q.k2 == pytest.approx(2e4) and q.c1 == 5.0 and q.phi10 == 0.7
    assert q.mu_k == q.mu_s == 0.6   # mu_k asked above mu_s is held at mu_s


def test_the_progress_line_is_throttled_and_silent_when_quiet():
    import io
    from vibro_ros.fit.cli import ProgressLine
    out = io.StringIO()
    line = ProgressLine(every=0.0, stream=out)
    line("12 runs, best cost 3.5")
    line("24 runs, best cost 1.2")
    assert out.getvalue().splitlines()[-1].startswith("vibro-fit: 24 runs, best cost 1.2, ")
    quiet = io.StringIO()
    ProgressLine(enabled=False, every=0.0, stream=quiet)("x")
    assert quiet.getvalue() == ""


def test_a_sample_a_rounding_error_after_the_last_period_is_simulated():
    # sample times made by subtracting two clock readings: the last is 15.990000000000002 s, a
    # hair past period 15990; the replay used to leave it NaN ("the model's state is not
    # finite")
    from vibro_ros.fit.log import Series
    from vibro_ros.fit.objective import simulate
    t = np.linspace(0.01, 15.99, 1599)
    t[-1] = 1024.0 + 15.99 - 1024.0
    assert t[-1] > 15.99
    empty = np.zeros(0)
    log = MotionLog(empty, empty, empty, empty, empty, extra={"pose_x": Series(t, np.zeros_like(t))})
    m = simulate(Params(), log, 1e-3)
    assert m.error == "" and np.all(np.isfinite(m.pose_x))
