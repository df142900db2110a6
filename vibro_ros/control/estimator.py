"""The measured walking speed: the mean of the positions over a window of whole excitation
periods (over whole periods the oscillation inside a period cancels)."""

from __future__ import annotations

import bisect
import math

# A sample that moves faster than this [m/s] from the last one is a jump of the odometry
# origin (the sim's reset), not motion: 20 times the fastest gait of the default map.
JUMP_SPEED = 10.0


class SpeedEstimator:
    """Mean speed [m/s] of the odometry positions over a window of whole periods.

    Parameters
    ----------
    window : float
        Longest window [s] asked of :meth:`speed` (the samples kept span it). Over whole
        periods of a periodic motion the oscillation inside a period cancels, so the mean is
        the walking speed; the caller picks the window (whole excitation periods).
    """

    def __init__(self, window: float) -> None:
        if not (math.isfinite(window) and window > 0.0):
            raise ValueError(f"window must be a positive number of seconds, got {window!r}")
        self.window = float(window)
        self._t: list[float] = []
        self._x: list[float] = []

    def add(self, t: float, x: float) -> None:
        """One odometry sample: time ``t`` [s], position ``x`` [m]. A sample earlier than the
        last one, or one that jumps faster than JUMP_SPEED from it, restarts the estimate (a
        reset of the sim: the clock or the odometry origin went back)."""
        if self._t and t <= self._t[-1]:
            if t == self._t[-1]:
                self._x[-1] = float(x)
                return
            self.clear()
        if self._t and abs(x - self._x[-1]) > JUMP_SPEED * (t - self._t[-1]):
            self.clear()
        self._t.append(float(t))
        self._x.append(float(x))
        # keep one sample before the longest window's start for the interpolation
        cut = bisect.bisect_left(self._t, self._t[-1] - self.window) - 1
        if cut > 0:
            del self._t[:cut], self._x[:cut]

    @property
    def last_time(self) -> float:
        """Time [s] of the latest sample (-inf before the first)."""
        return self._t[-1] if self._t else -math.inf

    def clear(self) -> None:
        self._t.clear()
        self._x.clear()

    def speed(self, window: float | None = None) -> float | None:
        """(x(t) - x(t - window)) / window [m/s] for the latest t, x interpolated linearly
        between samples; ``window`` [s] defaults to (and may not exceed) ``self.window``.
        None until the samples span the window."""
        w = self.window if window is None else float(window)
        if not (0.0 < w <= self.window + 1e-12):
            raise ValueError(f"window must be in (0, {self.window!r}] s, got {window!r}")
        if not self._t or self._t[-1] - self._t[0] < w - 1e-9:
            return None
        t0 = self._t[-1] - w
        i = max(1, bisect.bisect_left(self._t, t0))
        ta, tb, xa, xb = self._t[i - 1], self._t[i], self._x[i - 1], self._x[i]
        x0 = xa + (xb - xa) * (t0 - ta) / (tb - ta) if tb > ta else xb
        return (self._x[-1] - x0) / w


def whole_periods(period: float, span: float) -> float:
    """The whole number of ``period`` [s] nearest to ``span`` [s] (at least one), in s."""
    return period * max(1, round(span / period))


__all__ = ["SpeedEstimator", "whole_periods", "JUMP_SPEED"]
