"""The measured run a fit works on: a :class:`MotionLog` (SI units, paper axes, model time).

A log holds the measured body motion at its sample instants (odometry: travel, height and
their rates; optionally a tracked pose and IMU accelerations) and the commands the robot
received (wrench commands, held as the sim holds them). Times are *model* time: t = 0 is the
instant the model starts from rest (the sim's reset; for a real robot, the instant its
exciter started with the robot standing still).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vibro_ros.exceptions import ConfigError

# Odometry channels (paper axes): travel x, height offset y, their rates.
CHANNELS = ("x", "y", "vx", "vy")
# Every channel a log may hold, and the model's record column it is compared with: odometry,
# the tracked pose (positions only), the IMU (the body's acceleration: specific force plus
# gravity, so that the model's ax, ay compare directly).
MODEL_COLUMN = {"x": "x", "y": "y", "vx": "vx", "vy": "vy", "pose_x": "x", "pose_y": "y",
                "imu_ax": "ax", "imu_ay": "ay"}
UNITS = {"x": "m", "y": "m", "vx": "m/s", "vy": "m/s", "pose_x": "m", "pose_y": "m",
         "imu_ax": "m/s^2", "imu_ay": "m/s^2"}
# Channels compared up to a constant: an accelerometer's bias is not the model's (the
# sensors' constant bias and its slow drift), so its mean residual is taken out.
BIAS_FREE = frozenset({"imu_ax", "imu_ay"})


@dataclass(frozen=True)
class Series:
    """One measured channel: sample times [s] (model time, increasing) and values (SI)."""

    t: np.ndarray
    v: np.ndarray

    def __post_init__(self) -> None:
        t, v = np.asarray(self.t, dtype=float), np.asarray(self.v, dtype=float)
        if t.shape != v.shape or t.ndim != 1:
            raise ConfigError(f"a channel's times {t.shape} and values {v.shape} differ in shape")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ConfigError("a channel holds non-finite times or values")
        if len(t) and (np.any(np.diff(t) <= 0) or t[0] <= 0):
            raise ConfigError("a channel's sample times must be increasing and after the start (t > 0)")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "v", v)


@dataclass(frozen=True)
class Commands:
    """Wrench commands as the robot received them (paper axes).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Receipt times [s] (model time), non-decreasing.
    fx, fy : ndarray, shape (n,)
        Forward and upward force [N] of each command.
    timeout : float
        A command is held this long [s] unless a newer one replaces it (the sim's
        ``command_timeout``).
    """

    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fx: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fy: np.ndarray = field(default_factory=lambda: np.zeros(0))
    timeout: float = 0.5
    rotor_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rotor_speeds: tuple = ()

    def rotor_schedule(self, period: float, n: int) -> list[tuple[int, tuple | None]]:
        """The unbalanced exciter's speed commands as the sim applies them: (first period,
        speeds [rad/s]) in order; None = the scenario's configured speed (before any command).
        A command received at step s holds from period s until a newer one or until
        ``timeout`` passes, when the rotors are commanded to 0 (the sim's watchdog)."""
        out: list[tuple[int, tuple | None]] = [(0, None)]
        hold = max(1, round(self.timeout / period))
        starts = np.round(np.asarray(self.rotor_t) / period).astype(np.int64)
        for j, s in enumerate(starts):
            s = max(int(s), 0)
            if s >= n:
                break
            out.append((s, tuple(self.rotor_speeds[j])))
            nxt = int(starts[j + 1]) if j + 1 < len(starts) else n
            if s + hold < min(nxt, n):
                out.append((s + hold, (0.0,)))
        return out

    def forces(self, period: float, n: int) -> np.ndarray:
        """The force held over each of ``n`` periods from t = 0, as the sim holds commands.

        A command received at step s (``round(t/period)``) acts on periods s .. s + m - 1,
        m = max(1, round(timeout/period)), unless a later command replaces it.

        Parameters
        ----------
        period : float
            Physics period [s].
        n : int
            Number of periods.

        Returns
        -------
        ndarray, shape (n, 2)
            (fx, fy) [N] per period.
        """
        out = np.zeros((n, 2))
        if not len(self.t):
            return out
        hold = max(1, round(self.timeout / period))
        starts = np.round(self.t / period).astype(np.int64)
        for j, s in enumerate(starts):
            end = starts[j + 1] if j + 1 < len(starts) else n
            end = min(end, s + hold, n)
            if end > s >= 0 or (s < 0 < end):
                out[max(s, 0):end] = (self.fx[j], self.fy[j])
        return out

    def window(self, t1: float) -> "Commands":
        """The commands received before ``t1`` [s]."""
        keep, rk = self.t < t1, np.asarray(self.rotor_t) < t1
        return Commands(self.t[keep], self.fx[keep], self.fy[keep], self.timeout,
                        np.asarray(self.rotor_t)[rk], tuple(s for s, k in zip(self.rotor_speeds, rk) if k))


@dataclass(frozen=True)
class MotionLog:
    """A measured run: body motion at sample instants and the commands.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s], model time (t = 0: the model at rest), increasing, > 0.
    x : ndarray, shape (n,)
        Body travel [m] since t = 0 (odometry pose x).
    y : ndarray, shape (n,)
        Body height above its rest height [m] (odometry pose z minus the rest height).
    vx, vy : ndarray, shape (n,)
        Body velocity [m/s] (odometry twist linear x, z).
    commands : Commands
        The wrench commands received.
    source : str
        Where the log came from (a bag path, "synthetic ...").
    notes : tuple of str
        What was assumed reading it (e.g. the time origin), for the report.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    commands: Commands = field(default_factory=Commands)
    source: str = "<memory>"
    notes: tuple[str, ...] = ()
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = sorted(set(self.extra) - set(MODEL_COLUMN) | (set(self.extra) & set(CHANNELS)))
        if unknown:
            raise ConfigError(f"unknown extra log channel(s) {unknown}; known: "
                              f"{sorted(set(MODEL_COLUMN) - set(CHANNELS))}")
        n = len(self.t)
        for name in CHANNELS:
            values = np.asarray(getattr(self, name), dtype=float)
            if values.shape != (n,):
                raise ConfigError(f"log channel {name!r} has shape {values.shape}, the times {(n,)}")
            if not np.all(np.isfinite(values)):
                raise ConfigError(f"log channel {name!r} holds non-finite values")
            object.__setattr__(self, name, values)
        t = np.asarray(self.t, dtype=float)
        if n and (not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0) or t[0] <= 0):
            raise ConfigError("log sample times must be finite, increasing and after the start (t > 0)")
        object.__setattr__(self, "t", t)

    def __len__(self) -> int:
        return len(self.t)

    def channels(self) -> dict:
        """Every measured channel by name (MODEL_COLUMN's names): odometry's four when the
        log has odometry, then the extra ones."""
        out = {c: Series(self.t, getattr(self, c)) for c in CHANNELS} if len(self.t) else {}
        out.update(self.extra)
        return out

    @property
    def duration(self) -> float:
        """Time [s] from the model's start to the last sample of any channel."""
        return max((float(s.t[-1]) for s in self.channels().values() if len(s.t)), default=0.0)

    def channel(self, name: str) -> np.ndarray:
        """A channel's values by name."""
        return self.channels()[name].v

    def travel(self) -> Series | None:
        """The measured travel: odometry x, else the tracked pose's x (None without either)."""
        ch = self.channels()
        return ch.get("x") or ch.get("pose_x")

    def average_speed(self, t0: float = 0.0, t1: float = math.inf) -> float:
        """Average speed [m/s] over the samples in [t0, t1]: travel between the first and the
        last of them divided by their time apart (docs/model.md's ``average_speed`` of a part)."""
        tr = self.travel()
        if tr is None:
            return math.nan
        idx = np.flatnonzero((tr.t >= t0 - 1e-12) & (tr.t <= t1 + 1e-12))
        if len(idx) < 2:
            return math.nan
        i, j = idx[0], idx[-1]
        return float((tr.v[j] - tr.v[i]) / (tr.t[j] - tr.t[i]))

    def split_time(self, holdout: float) -> float:
        """The time [s] after which the last ``holdout`` fraction (0..1) of the log lies."""
        if not 0.0 <= holdout < 1.0:
            raise ConfigError(f"--holdout must be a fraction in [0, 1), got {holdout!r}")
        return self.duration * (1.0 - holdout)
