"""Seeded noise of a 3-axis inertial sensor, made in blocks (numpy; no ROS).

Per axis, at a fixed sample period dt, the noise added to the true value is

    white      N / sqrt(dt) * w                 (N: noise density [u/sqrt(Hz)])
  + flicker    sum of first-order Gauss-Markov processes whose correlation times span the
               band (bias instability B: an Allan-deviation floor of B*sqrt(2 ln2 / pi))
  + walk       b_k = b_(k-1) + K * sqrt(dt) * w  (K: bias random walk, from 0 at switch-on)
  + bias       a constant per axis

with w independent standard normal draws (IEEE Std 952 conventions, two-sided densities:
the Allan variance is N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 within the flicker band).

Sample k's noise depends on the seed and k only: the draws come from one PCG64 stream per
sensor, in blocks of ``BLOCK`` samples, so a run consuming samples one at a time and a
script consuming millions at once see the same bits.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter

from vibro_ros.sensors.params import InertialNoise

BLOCK = 4096                   # samples generated at a time
POLES_PER_DECADE = 2           # Gauss-Markov processes per decade of the flicker band
FLOOR = math.sqrt(2.0 * math.log(2.0) / math.pi)   # Allan floor / bias instability, 0.664


def stream(seed: int, key: int) -> np.random.Generator:
    """The generator of one sensor: the seed's stream number ``key`` (sensors draw from
    independent streams, so switching one off leaves the others' samples as they were)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(key,))))


def flicker_bank(noise: InertialNoise) -> tuple[np.ndarray, np.ndarray]:
    """Correlation times T_i [s] and standard deviations s_i [u] of the Gauss-Markov
    processes whose sum has the PSD B^2/(2 pi f) between 1/(2 pi T_max) and 1/(2 pi T_min).

    Poles spaced by a factor r (POLES_PER_DECADE per decade, half a decade beyond each end
    of the band so that the floor is flat inside it) with variances s_i^2 = B^2 ln(r) / pi:
    a Lorentzian 2 s^2 T / (1 + (2 pi f T)^2) per pole sums to B^2/(2 pi f) (the integral of
    a Lorentzian over log frequency)."""
    low, high = noise.bias_correlation
    low, high = low / math.sqrt(10.0), high * math.sqrt(10.0)
    n = max(2, math.ceil(POLES_PER_DECADE * math.log10(high / low)) + 1)
    times = np.geomspace(low, high, n)
    ratio = (high / low) ** (1.0 / (n - 1))
    sd = np.full(n, math.sqrt(math.log(ratio) / math.pi))
    # The sum falls short of the ideal by the band's edges (0.4 % at the defaults): scaled
    # so that its Allan deviation at the band's centre is exactly FLOOR * B.
    centre = math.sqrt(noise.bias_correlation[0] * noise.bias_correlation[1])
    sd *= noise.bias_instability * FLOOR / math.sqrt(_gauss_markov_avar(times, sd, centre))
    return times, sd


def _gauss_markov_avar(times: np.ndarray, sd: np.ndarray, tau):
    """Allan variance of a sum of Gauss-Markov processes (correlation times ``times`` [s],
    standard deviations ``sd``) at ``tau`` [s]."""
    out = 0.0
    for t, s in zip(times, sd):
        x = tau / t
        out = out + s * s * (2.0 * x - 3.0 + 4.0 * np.exp(-x) - np.exp(-2.0 * x)) / (x * x)
    return out


def allan_variance_model(noise: InertialNoise, tau: np.ndarray) -> np.ndarray:
    """The Allan variance [u^2] this noise has at averaging times ``tau`` [s] (white, the
    flicker bank's exact Gauss-Markov terms, the walk; the constant bias has none)."""
    tau = np.asarray(tau, dtype=float)
    out = noise.noise_density ** 2 / tau + noise.bias_random_walk ** 2 * tau / 3.0
    if noise.bias_instability > 0.0:
        out = out + _gauss_markov_avar(*flicker_bank(noise), tau)
    return out


class NoiseSource:
    """Additive noise of one 3-axis sensor at period ``dt`` [s] from generator ``rng``.

    :meth:`next` gives one sample's (3,) noise, :meth:`take` the next n as (n, 3); both draw
    the same blocks, so the same seed gives the same noise however it is consumed."""

    def __init__(self, noise: InertialNoise, dt: float, rng: np.random.Generator) -> None:
        self.noise = noise
        self.dt = float(dt)
        self.rng = rng
        times, sd = flicker_bank(noise)
        self._phi = np.exp(-self.dt / times)                   # per-sample decay of each pole
        self._gain = sd * np.sqrt(1.0 - self._phi ** 2)        # its drive per sample
        active = noise.bias_instability > 0.0
        # Switched on long ago: each pole starts in its stationary distribution.
        self._flicker = (sd[:, None] * rng.standard_normal((len(times), 3))
                         if active else np.zeros((len(times), 3)))
        self._active = active
        self._walk = np.zeros(3)
        self._bias = np.asarray(noise.bias, dtype=float)
        self._block = np.empty((0, 3))
        self._next = 0

    def _refill(self) -> None:
        n, rng, noise = BLOCK, self.rng, self.noise
        out = noise.noise_density / math.sqrt(self.dt) * rng.standard_normal((n, 3))
        if self._active:
            for i, (phi, gain) in enumerate(zip(self._phi, self._gain)):
                drive = gain * rng.standard_normal((n, 3))
                x, self._flicker[i] = self._pole(phi, drive, self._flicker[i])
                out += x
        if noise.bias_random_walk > 0.0:
            steps = noise.bias_random_walk * math.sqrt(self.dt) * rng.standard_normal((n, 3))
            walk = self._walk + np.cumsum(steps, axis=0)
            self._walk = walk[-1].copy()
            out += walk
        out += self._bias
        self._block, self._next = out, 0

    @staticmethod
    def _pole(phi: float, drive: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x_k = phi x_(k-1) + drive_k from x_(-1) = start, per column; (x, its last row)."""
        x, _ = lfilter([1.0], [1.0, -phi], drive, axis=0, zi=(phi * start)[None, :])
        return x, x[-1].copy()

    def next(self) -> np.ndarray:
        """The next sample's noise, shape (3,) [u]."""
        if self._next >= len(self._block):
            self._refill()
        row = self._block[self._next]
        self._next += 1
        return row

    def take(self, n: int) -> np.ndarray:
        """The next ``n`` samples' noise, shape (n, 3) [u]."""
        parts, left = [], int(n)
        while left > 0:
            if self._next >= len(self._block):
                self._refill()
            part = self._block[self._next:self._next + left]
            self._next += len(part)
            left -= len(part)
            parts.append(part)
        return np.concatenate(parts) if parts else np.empty((0, 3))


def digitize(values: np.ndarray, noise: InertialNoise) -> np.ndarray:
    """What the sensor outputs for ``values`` [u] (noise included): rounded to the
    resolution (one LSB), then clipped at +-range (saturation)."""
    out = values
    if noise.resolution > 0.0:
        out = np.round(out / noise.resolution) * noise.resolution
    return np.clip(out, -noise.range, noise.range)
