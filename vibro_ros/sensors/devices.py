"""The sensors themselves, one sample at a time (numpy; no ROS): the body's IMU, the exciter
rotor's encoder and a lab's pose tracker. Each reads the model's true state and returns what
the hardware would report, with its seeded noise. Axes are ROS's (x forward, y left, z up);
the model's paper y is ROS z.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from vibro_ros.model.params import Excitation
from vibro_ros.model.state import State
from vibro_ros.sensors.noise import NoiseSource, digitize, stream
from vibro_ros.sensors.params import EncoderParams, ImuParams, PoseParams

# Noise streams of the seed, one per sensor (noise.stream).
ACCEL_STREAM, GYRO_STREAM, ENCODER_STREAM, POSE_STREAM, ENCODER2_STREAM = range(5)
TWO_PI = 2.0 * math.pi


def specific_force(state: State, gravity: tuple[float, float]) -> tuple[float, float, float]:
    """What an ideal accelerometer on the body reads [m/s^2]: the body's acceleration minus
    gravity, in the body frame (the ground's axes: the body does not turn). ``gravity`` =
    (forward component, normal magnitude) of the model (geometry.gravity_components: (0, g)
    on level ground, (-g sin a, g cos a) on an incline a). At rest on level ground (0, 0, g)."""
    forward, normal = gravity
    return (state.ax - forward, 0.0, state.ay + normal)


class Imu:
    """The body's IMU: specific force and angular velocity with the noise of ``params``, taken
    every 1/params.rate of sim time (the noise sources' period)."""

    def __init__(self, params: ImuParams, seed: int, gravity: tuple[float, float]) -> None:
        self.params = params
        self.gravity = gravity
        dt = 1.0 / params.rate
        self.accel = NoiseSource(params.accel, dt, stream(seed, ACCEL_STREAM))
        self.gyro = NoiseSource(params.gyro, dt, stream(seed, GYRO_STREAM))

    def sample(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """(specific force [m/s^2], angular velocity [rad/s]), each shape (3,): the body never
        turns, so the gyroscope reads its noise and bias alone."""
        p = self.params
        force = np.array(specific_force(state, self.gravity)) + self.accel.next()
        rate = self.gyro.next()
        return digitize(force, p.accel), digitize(rate, p.gyro)

    def sample_many(self, ax: np.ndarray, ay: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The next len(ax) samples at once from the body's accelerations ``ax``, ``ay``
        [m/s^2] (paper axes) at the sample instants: the same bits as :meth:`sample` one by
        one; shapes (n, 3)."""
        forward, normal = self.gravity
        true = np.column_stack([np.asarray(ax) - forward, np.zeros_like(ax),
                                np.asarray(ay) + normal])
        n = len(true)
        p = self.params
        return (digitize(true + self.accel.take(n), p.accel),
                digitize(self.gyro.take(n), p.gyro))

    def covariances(self) -> tuple[float, float]:
        """Per-sample variance of one axis (accelerometer [(m/s^2)^2], gyroscope
        [(rad/s)^2]): the white noise at this rate plus the quantization's LSB^2/12. The
        biases are not in it: they are not white (an estimator tracks them)."""
        rate = self.params.rate
        return tuple(n.noise_density ** 2 * rate + n.resolution ** 2 / 12.0
                     for n in (self.params.accel, self.params.gyro))


def generator_rotor(excitation: Excitation) -> tuple[float, float]:
    """(omega [rad/s], phase [rad]) of the `force` model's virtual rotor: the generator axis
    with the larger amplitude (x on a tie), whose phase omega*t + phase a crank or rotor making
    that sinusoidal force would have."""
    axis = excitation.x if abs(excitation.x.amplitude) >= abs(excitation.y.amplitude) else excitation.y
    return axis.omega, axis.phase


class Encoder:
    """A rotor's shaft encoder: the angle counted in ``counts_per_revolution`` steps (white
    angle noise before the counting) and the speed from the counted angle's change over
    ``speed_window``. Position is the multi-turn angle [rad] (turns accumulate)."""

    def __init__(self, params: EncoderParams, seed: int, key: int = ENCODER_STREAM) -> None:
        self.params = params
        self.rng = stream(seed, key)
        self.step = TWO_PI / params.counts_per_revolution          # one count [rad]
        self.window = max(1, round(params.speed_window * params.rate))
        self._history: deque[tuple[float, int]] = deque(maxlen=self.window + 1)

    def sample(self, t: float, angle: float) -> tuple[float, float]:
        """(counted angle [rad], speed [rad/s]) at time ``t`` [s] for the true ``angle`` [rad]
        (the history restarts when t goes back: the model was reset)."""
        noise = self.params.angle_noise * self.rng.standard_normal()
        count = math.floor((angle + noise) / self.step)
        history = self._history
        if history and t <= history[-1][0]:
            history.clear()
        history.append((t, count))
        t0, c0 = history[0]
        speed = (count - c0) * self.step / (t - t0) if t > t0 else 0.0
        return count * self.step, speed


class PoseTracker:
    """A lab's tracker of the body's pose: position with white noise per axis, orientation
    as a small random rotation (white rotation vector per axis) of the true identity."""

    def __init__(self, params: PoseParams, seed: int, rest_height: float) -> None:
        self.params = params
        self.rng = stream(seed, POSE_STREAM)
        self.rest_height = rest_height

    def sample(self, state: State) -> tuple[float, ...]:
        """(x, y, z [m], qx, qy, qz, qw) of base_link in odom, measured."""
        p = self.params
        d = self.rng.standard_normal(6)
        x, y, z = (state.x + p.position_noise * d[0], p.position_noise * d[1],
                   self.rest_height + state.y + p.position_noise * d[2])
        r = p.orientation_noise * d[3:]
        angle = math.sqrt(float(r @ r))
        if angle == 0.0:
            return x, y, z, 0.0, 0.0, 0.0, 1.0
        s = math.sin(0.5 * angle) / angle
        return x, y, z, s * r[0], s * r[1], s * r[2], math.cos(0.5 * angle)

    def covariance(self) -> tuple[float, float]:
        """(position [m^2], orientation [rad^2]) variance per axis."""
        return self.params.position_noise ** 2, self.params.orientation_noise ** 2
