"""Allan deviation of a sampled sensor signal and the fit of its noise terms (IEEE Std 952):
what a lab does with a real IMU left at rest, done here on the simulated one."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from vibro_ros.sensors.noise import FLOOR


def allan_deviation(samples: np.ndarray, dt: float, taus: np.ndarray | None = None,
                    max_fraction: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Overlapping Allan deviation of ``samples`` (shape (n,) or (n, k): one column per axis)
    taken every ``dt`` [s].

    ``taus`` [s] are rounded to whole numbers of samples (default: 10 per decade from dt up
    to ``max_fraction`` of the record). Returns (tau [s], deviation [unit], shape (m,) or
    (m, k))."""
    y = np.asarray(samples, dtype=float)
    n = len(y)
    if taus is None:
        taus = np.geomspace(dt, max_fraction * n * dt, max(2, int(10 * math.log10(
            max_fraction * n)) + 1))
    m = np.unique(np.maximum(1, np.round(np.asarray(taus) / dt).astype(np.int64)))
    m = m[2 * m < n]
    # theta: the integral of the signal; averages over tau are differences of it.
    theta = np.concatenate([np.zeros((1,) + y.shape[1:]), np.cumsum(y, axis=0)]) * dt
    out = []
    for mi in m:
        d = theta[2 * mi:] - 2.0 * theta[mi:-mi] + theta[:-2 * mi]
        out.append(np.sqrt(np.mean(d * d, axis=0) / (2.0 * (mi * dt) ** 2)))
    return m * dt, np.array(out)


@dataclass(frozen=True)
class NoiseFit:
    """Noise terms read off an Allan deviation: white noise density N [u/sqrt(Hz)], bias
    instability B [u] (the floor / 0.664) and bias random walk K [u/s/sqrt(Hz)]."""

    noise_density: float
    bias_instability: float
    bias_random_walk: float


def fit_noise(tau: np.ndarray, adev: np.ndarray) -> NoiseFit:
    """Least squares of AVAR(tau) = N^2/tau + FLOOR^2 B^2 + K^2 tau/3 on ``adev`` (one
    column), each point weighted by its own size (relative errors), N^2, B^2, K^2 >= 0.
    Fit over the taus where the flicker floor is flat (within its correlation band)."""
    tau = np.asarray(tau, dtype=float)
    var = np.asarray(adev, dtype=float) ** 2
    design = np.column_stack([1.0 / tau, np.full_like(tau, FLOOR ** 2), tau / 3.0]) / var[:, None]
    coeffs, _ = nnls(design, np.ones_like(tau))
    n2, b2, k2 = coeffs
    return NoiseFit(math.sqrt(n2), math.sqrt(b2), math.sqrt(k2))
