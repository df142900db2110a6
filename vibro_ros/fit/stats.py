"""Statistics at the optimum: intervals, correlation and what the log cannot identify.

Intervals come from the Jacobian J of the weighted residual r at the optimum (the parameters'
own coordinates) as a sandwich: cov = H^-1 S H^-1 with H = J^T J and S the long-run covariance
of the scores g_i = J_i r_i (Newey-West, Bartlett weights over ``lags`` samples, within each
channel). White measurement noise gives S = s^2 H and so the classical s^2 (J^T J)^-1; a model
that cannot reproduce the log exactly, or a sensor whose error drifts (an IMU's bias), leaves
a residual correlated from sample to sample (for a misfit of the gait, over its period), and
then n samples carry far less than n independent pieces of information: S grows with the
correlation and the interval widens with it, instead of claiming a precision the log does not
have. ``factor`` reports the median ratio of the sandwich's variance to the classical one
(1 for white residuals); no parameter's variance is below its classical one (a finite-sample
sandwich can dip below it). J must be the two-sided Jacobian of
:meth:`~vibro_ros.fit.solve.Problem.jac`: beside a cliff of the cost (a stick-slip event that
appears under a tiny change) a forward difference gives a column far too large, and an
interval far too narrow, in that direction. A logarithmic coordinate gives the interval exp(phi +- 1.96 sd),
asymmetric in the value.

A parameter is reported as *not identifiable* when (any of):

* its Jacobian column is below ``NULL_COLUMN`` of the largest (the log does not depend on it:
  e.g. the floor's stiffness in a log that never touches the floor);
* it takes part (weight > 0.5) in a singular direction whose singular value is below
  ``SINGULAR`` of the largest (it trades off exactly against others);
* its interval is wider than its range, or for a logarithmic coordinate spans more than a
  factor ``WIDE_FACTOR`` (the log bounds it only loosely).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

NULL_COLUMN = 1e-6
SINGULAR = 1e-6
WIDE_FACTOR = 10.0
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Estimate:
    """One parameter's estimate (SI units of the parameter).

    Attributes
    ----------
    name : str
    value : float
        Fitted value (the scenario's value when not identifiable).
    low, high : float
        95 % interval (NaN when not identifiable).
    start : float
        The scenario's value.
    identifiable : bool
    reason : str
        Why not identifiable ('' otherwise).
    joint_low, joint_high : float
        Simultaneous 95 % interval: all identifiable parameters inside theirs at once with
        95 % probability (Bonferroni: each at 1 - 0.05/m for m of them); NaN when not
        identifiable.
    """

    name: str
    value: float
    low: float
    high: float
    start: float
    identifiable: bool
    reason: str = ""
    joint_low: float = float("nan")
    joint_high: float = float("nan")


def z_joint(m: int) -> float:
    """The normal quantile of simultaneous 95 % intervals for m parameters (Bonferroni)."""
    from scipy.stats import norm
    return float(norm.ppf(1.0 - 0.05 / (2 * max(m, 1))))


def lag1(r: np.ndarray) -> float:
    """Lag-1 autocorrelation of a residual series (0 for fewer than 3 samples)."""
    if len(r) < 3:
        return 0.0
    r = r - r.mean()
    den = float(r @ r)
    return float(r[1:] @ r[:-1]) / den if den > 0 else 0.0


def largest_lag1(residual: np.ndarray, sizes) -> float:
    """The largest lag-1 autocorrelation (>= 0) among the channel blocks of ``sizes`` samples."""
    blocks = np.split(residual, np.cumsum(sizes)[:-1])
    return max(0.0, max(lag1(b) for b in blocks))


def long_run(J: np.ndarray, residual: np.ndarray, sizes, lags) -> np.ndarray:
    """Newey-West long-run covariance of the scores J_i * r_i, summed over channel blocks."""
    p = J.shape[1]
    S = np.zeros((p, p))
    start = 0
    for n, L in zip(sizes, lags):
        g = J[start:start + n] * residual[start:start + n, None]
        start += n
        S += g.T @ g
        for lag in range(1, min(int(L), n - 1) + 1):
            c = g[lag:].T @ g[:-lag]
            S += (1.0 - lag / (L + 1.0)) * (c + c.T)
    return S


def analyse(J: np.ndarray, residual: np.ndarray, free, theta: np.ndarray, sizes, lags=None):
    """Covariance and identifiability at the optimum.

    Parameters
    ----------
    J : ndarray, shape (n, p)
        Jacobian of the weighted residual (optimizer coordinates).
    residual : ndarray, shape (n,)
        Weighted residual at the optimum.
    free : sequence of FreeParameter
    theta : ndarray, shape (p,)
    sizes : sequence of int
        Samples of each channel block of the residual, in order.
    lags : sequence of int, optional
        Bartlett window of each block [samples] (default: 8).

    Returns
    -------
    dict
        ``cov`` (p, p) in optimizer coordinates (NaN rows for unidentifiable ones),
        ``correlation`` (p, p), ``unidentifiable`` {index: reason}, ``s2``, ``factor``,
        ``rho``, ``singular`` (singular values, largest first), ``column_norms``.
    """
    n, p = J.shape
    norms = np.linalg.norm(J, axis=0)
    bad: dict[int, str] = {}
    top = norms.max() if p else 0.0
    for j in range(p):
        if not np.isfinite(norms[j]) or norms[j] <= NULL_COLUMN * max(top, 1e-300):
            bad[j] = "the log does not depend on it (its Jacobian column is zero)"
    ok = [j for j in range(p) if j not in bad]
    s2 = float(residual @ residual) / max(n - len(ok), 1)
    factor, rho = 1.0, largest_lag1(residual, sizes)
    singular = np.zeros(0)
    cov = np.full((p, p), np.nan)
    if ok:
        Jo = J[:, ok]
        scale = np.linalg.norm(Jo, axis=0)
        U, s, Vt = np.linalg.svd(Jo / scale, full_matrices=False)
        singular = s
        for k in np.flatnonzero(s < SINGULAR * s[0]):
            for i in np.flatnonzero(np.abs(Vt[k]) > 0.5):
                bad.setdefault(ok[i], "it trades off against others: the log fixes only a "
                                      "combination of them (a singular value "
                                      f"{s[k] / s[0]:.1e} of the largest)")
        good = [j for j in ok if j not in bad]
        if good:
            Jg = J[:, good]
            sc = np.linalg.norm(Jg, axis=0)
            inv = np.linalg.pinv((Jg / sc).T @ (Jg / sc)) / np.outer(sc, sc)
            S = long_run(Jg, residual, sizes, lags if lags is not None else [8] * len(sizes))
            sandwich = inv @ S @ inv
            classical = s2 * inv
            ratio = np.diag(sandwich) / np.diag(classical)
            factor = float(np.median(ratio))
            # No interval narrower than the classical one (a finite-sample sandwich can dip
            # below): each parameter's variance raised to at least s^2 (J^T J)^-1, the
            # correlations kept.
            up = np.sqrt(1.0 / np.clip(ratio, 1e-12, 1.0))
            cov[np.ix_(good, good)] = sandwich * np.outer(up, up)
    for j, f in enumerate(free):
        if j in bad or not np.isfinite(cov[j, j]):
            continue
        sd = math.sqrt(max(cov[j, j], 0.0))
        lo, hi = f.to_value(theta[j] - Z95 * sd), f.to_value(theta[j] + Z95 * sd)
        if f.log and hi / lo > WIDE_FACTOR ** 2:
            bad[j] = (f"the log bounds it only loosely (95 % interval {lo:.3g} .. {hi:.3g}, more "
                      f"than a factor {WIDE_FACTOR:g} either way)")
        elif not f.log and math.isfinite(f.high - f.low) and hi - lo > f.high - f.low:
            bad[j] = f"its 95 % interval ({lo:.3g} .. {hi:.3g}) is wider than its range"
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    for j in bad:
        corr[j, :] = corr[:, j] = np.nan
    return {"cov": cov, "correlation": corr, "unidentifiable": bad, "s2": s2, "factor": factor,
            "rho": rho, "singular": singular, "column_norms": norms}
