"""pacing.py: the wall-clock pacer, timer periods and the statistics helpers."""

from __future__ import annotations

import pytest

from vibro_ros.ros.pacing import (LATENCY_BIN, LEAD_STEPS, Pacer, RunStats, quantile, shares,
                                  Throttle, tick_period)


def test_pacer_maps_wall_time_to_steps():
    pacer = Pacer(rate=1000.0, real_time_factor=2.0, wall=100.0, steps=50)
    assert pacer.steps_per_second == 2000.0
    assert pacer.target(100.0) == 50
    assert pacer.target(100.010) == 70          # 10 ms wall = 20 ms sim = 20 steps
    assert pacer.due(70) == pytest.approx(100.010)
    # A tick a hair early still reaches the step that is due (no publish slips to the next tick).
    assert pacer.target(100.010 - 0.2 / 2000.0) == 70
    assert pacer.target(100.010 - (LEAD_STEPS + 0.05) / 2000.0) == 69
    pacer.anchor(200.0, 1000)
    assert pacer.target(200.5) == 2000


def test_tick_period_divides_the_publish_period():
    assert tick_period(100.0, 1.0, 0.001, 0.02) == pytest.approx(0.01)
    assert tick_period(100.0, 0.5, 0.001, 0.02) == pytest.approx(0.02)
    assert tick_period(30.0, 1.0, 0.001, 0.02) == pytest.approx(1 / 60)   # 33.3 ms in two
    assert tick_period(1.0, 1.0, 0.001, 0.02) == pytest.approx(0.02)
    assert tick_period(100.0, 50.0, 0.001, 0.02) == 0.001                 # clamped


def test_quantile_and_shares():
    assert quantile([], 0.99) == 0.0
    values = [float(i) for i in range(1, 101)]
    assert quantile(values, 0.99) == 99.0
    assert quantile(values, 1.0) == 100.0
    assert quantile([5.0], 0.5) == 5.0
    assert shares([6, 2, 2, 0], [2, 0, 0, 0]) == [0.5, 0.25, 0.25, 0.0]
    assert shares([1, 1, 1, 1], [1, 1, 1, 1]) == [0.0] * 4


def test_run_stats_counts_latencies_and_rejections():
    stats = RunStats()
    window = stats.window(0.0)
    for late in (0.0001, 0.0002, 0.0003, 0.006):
        stats.latency(late, late_after=0.005, window=window)
    assert stats.publishes == 4 and stats.late_publishes == 1
    assert window.latencies == [0.0001, 0.0002, 0.0003, 0.006]
    assert stats.latency_quantile(0.5) <= 0.0003 + LATENCY_BIN
    assert stats.latency_quantile(1.0) == pytest.approx(0.006 + LATENCY_BIN, abs=LATENCY_BIN)
    assert stats.reject("non-finite") == 1
    assert stats.reject("too large") == 2
    assert stats.reject("non-finite") == 3
    assert stats.rejected == {"non-finite": 2, "too large": 1}


def test_throttle_lets_one_message_per_key_through_per_period():
    throttle = Throttle(1e9)           # a period no test outlives
    assert throttle.ready("rejected") and not throttle.ready("rejected")
    assert throttle.ready("watchdog")  # keys are held back separately
    assert all(Throttle(0.0).ready("x") for _ in range(3))


def test_drop_backlog_gives_up_only_what_exceeds_the_limit():
    pacer = Pacer(1000.0, 1.0, wall=0.0)
    assert pacer.drop_backlog(target=800, steps=0, limit=1000) == 0 and pacer.anchor_steps == 0
    assert pacer.drop_backlog(target=5000, steps=1000, limit=1000) == 3000
    assert pacer.target(5.0) == 2000      # due now: the steps made plus the limit
