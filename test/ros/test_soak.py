"""The soak run: default sim + default drive node in sim time (the full 10 minutes is
``python -m vibro_ros.robustness --soak 600``)."""

from __future__ import annotations

import pytest

from vibro_ros.ros.soak import soak


def test_default_sim_with_default_drive_runs_without_fault(ros_context):
    """15 s of sim time: past the 12.9 s at which this pair used to stop."""
    result = soak(15.0, context=ros_context)
    assert result.ok, result.fault
    assert result.sim_time == pytest.approx(15.0)
    # The drive node really drove it: its commands reached the sim and never lapsed (the
    # watchdog drops a command after 0.5 s of sim time without a new one).
    assert result.commands > 15.0 / 0.5 and result.published >= result.commands
    assert result.timeouts == 0
    assert result.distance > 0.5


def test_bad_duration_is_refused():
    with pytest.raises(ValueError, match="duration"):
        soak(0.0)
