"""Figures of a batch run: the speed window of each lane and the per-lane result record.

:class:`vibro_ros.model.batch.BatchStepper.run` measures the figures; this module holds what
it returns (:class:`BatchResult`) and how the window of the steady speed is chosen
(:func:`window_steps`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def window_steps(wx, wy, ax, ay, available: int, period: float) -> np.ndarray:
    """Steps of each lane's speed window.

    Parameters
    ----------
    wx, wy : array_like, shape (n,)
        Excitation frequencies per lane [rad/s].
    ax, ay : array_like, shape (n,)
        Excitation amplitudes per lane [N] (an axis with 0 is off).
    available : int
        Periods after the transient.
    period : float
        Physics period [s].

    Returns
    -------
    ndarray of int64, shape (n,)
        The largest whole number of excitation periods that fits in ``available`` steps
        (rounded to a step) where the excitation is periodic with one frequency, else
        ``available``; at least 1.
    """
    wx, wy = np.asarray(wx, float), np.asarray(wy, float)
    on_x = (np.asarray(ax) != 0.0) & (wx > 0.0)
    on_y = (np.asarray(ay) != 0.0) & (wy > 0.0)
    omega = np.where(on_x, wx, wy)
    periodic = (on_x | on_y) & (~(on_x & on_y) | (wx == wy))
    T = 2.0 * math.pi / np.where(periodic, omega, 1.0)
    cycles = np.where(periodic, np.floor(available * period / T), 0.0)
    w = np.where(cycles >= 1.0, np.rint(cycles * T / period), available)
    return np.clip(w, 1, available).astype(np.int64)


@dataclass(frozen=True)
class BatchResult:
    """Figures of a batch run, one entry per lane (SI units, paper axes).

    Attributes
    ----------
    duration, transient, period : float
        The run's simulated time, the transient left out, the physics period [s].
    valid : ndarray of bool, shape (n,)
        The lane ran to the end.
    status : tuple of str, length n
        "ok" or why the lane stopped (its figures are then NaN).
    mean_speed : ndarray, shape (n,)
        Steady walking speed [m/s] (docs/model.md, "Figures of a run"): the feet's
        displacement over the window / the window's length. Over whole periods of a
        periodic motion the body travels the same, but the feet carry no bias from a slowly
        decaying body oscillation.
    window : ndarray, shape (n,)
        The speed window [s]: whole excitation periods after the transient.
    y_amplitude, y_max_abs : ndarray, shape (n,)
        Half the peak-to-peak body height, and its largest |y| [m].
    vx_max, vy_max_abs : ndarray, shape (n,)
        Largest vx and |vy| [m/s] (period-end samples after the transient).
    mode_share : ndarray, shape (n, 4)
        Fraction of period ends in STICK, SLIP_FORWARD, SLIP_BACKWARD, FLIGHT [-].
    detached : ndarray of bool, shape (n,)
        In flight after the transient (a lift-off then, or a period end in FLIGHT).
    liftoffs : ndarray of int, shape (n,)
        Lift-offs into flight after the transient.
    energy_residual : ndarray, shape (n,)
        |ledger residual| / largest energy flow at the end [-] (as State.energy).
    x_final : ndarray, shape (n,)
        Body position at the end [m].
    """

    duration: float
    transient: float
    period: float
    valid: np.ndarray
    status: tuple[str, ...]
    mean_speed: np.ndarray
    window: np.ndarray
    y_amplitude: np.ndarray
    y_max_abs: np.ndarray
    vx_max: np.ndarray
    vy_max_abs: np.ndarray
    mode_share: np.ndarray
    detached: np.ndarray
    liftoffs: np.ndarray
    energy_residual: np.ndarray
    x_final: np.ndarray

    COLUMNS = ("valid", "status", "mean_speed", "window", "y_amplitude", "y_max_abs", "vx_max",
               "vy_max_abs", "share_stick", "share_slip_forward", "share_slip_backward",
               "share_flight", "detached", "liftoffs", "energy_residual", "x_final")

    def __len__(self) -> int:
        return len(self.valid)

    @classmethod
    def build(cls, period: float, valid: np.ndarray, status, liftoffs: np.ndarray, x_a, x_b, w,
              y_lo, y_hi, vx_hi, vy_abs, share, out, duration, transient) -> "BatchResult":
        # (the stepper's period, lane validity, status texts and lift-off counts are passed,
        # not the stepper: this module does not import the one that imports it)
        bad = ~valid

        def clean(a, fill=np.nan):
            a = np.asarray(a, dtype=float).copy()
            a[bad] = fill
            return a
        window = w * period
        share = share.T.copy()
        share[bad] = np.nan
        return cls(duration, transient, period, valid.copy(), tuple(status),
                   clean((x_b - x_a) / window), window, clean(0.5 * (y_hi - y_lo)),
                   clean(np.maximum(np.abs(y_hi), np.abs(y_lo))), clean(vx_hi), clean(vy_abs),
                   share, (liftoffs > 0) | (np.nan_to_num(share[:, 3]) > 0),
                   liftoffs.copy(), clean(out["relative_residual"]),
                   clean(out["x"]))

    def row(self, j: int) -> dict:
        """One lane's figures.

        Parameters
        ----------
        j : int
            Lane index.

        Returns
        -------
        dict
            ``COLUMNS`` -> value (Python scalars; units as the attributes).
        """
        values = [bool(self.valid[j]), self.status[j], *(float(getattr(self, n)[j]) for n in
                  ("mean_speed", "window", "y_amplitude", "y_max_abs", "vx_max", "vy_max_abs")),
                  *(float(v) for v in self.mode_share[j]), bool(self.detached[j]),
                  int(self.liftoffs[j]), float(self.energy_residual[j]), float(self.x_final[j])]
        return dict(zip(self.COLUMNS, values))


__all__ = ["BatchResult", "window_steps"]
