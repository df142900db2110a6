"""All sensors of one robot on the sim's step count (no ROS): when each samples, when each
sample is delivered (latency, latency spikes, dropouts) and when the exciter's rotor is
jammed (the stuck-rotor fault).

Time is the node's step count (sim time x physics_rate, monotonic across resets). Sensor
``name`` at ``rate`` samples at steps ceil(k * physics_rate / rate), k = 1, 2, ...; its
sample k's noise depends on the seed and k only, so a run is the same, bit for bit, however
it is stepped. A sample is delivered ``latency`` later (plus a spike's extra latency while
one lasts), never before an earlier sample of the same sensor (a link delivers in order),
and a sample taken during a dropout is lost.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Any

from vibro_ros.model.geometry import gravity_components, rest_geometry
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.state import State
from vibro_ros.sensors.devices import (ENCODER2_STREAM, ENCODER_STREAM, TWO_PI, Encoder, Imu,
                                       PoseTracker, generator_rotor)
from vibro_ros.sensors.params import SENSOR_NAMES, Fault, SensorParams

ENCODER_JOINT = "exciter_rotor"   # the `force` model's virtual rotor (devices.generator_rotor)
ROTOR_JOINTS = ("exciter_rotor1", "exciter_rotor2")   # the unbalanced exciter's rotors
ENCODER_STREAMS = (ENCODER_STREAM, ENCODER2_STREAM)   # noise streams of their encoders
FAULT_KINDS = ("dropout", "latency_spike", "stuck_rotor")


@dataclass(frozen=True)
class Delivery:
    """One sample handed to its consumer: ``sensor`` (SENSOR_NAMES), ``stamp`` the step it
    was taken at (its header stamp), ``data``: imu (specific force (3,) [m/s^2], angular
    velocity (3,) [rad/s]); encoder (joint names, angles [rad], speeds [rad/s]); tracked_pose
    (x, y, z [m], qx, qy, qz, qw)."""

    sensor: str
    stamp: int
    data: Any


@dataclass
class Counts:
    """Samples of one sensor: taken, delivered, lost to a dropout, delayed by a spike."""

    taken: int = 0
    delivered: int = 0
    dropped: int = 0
    delayed: int = 0


def _window(fault: Fault, rate: float, now: int) -> tuple[int, int]:
    """[first, end) steps of a fault (start < 0: from ``now``); empty when off."""
    if fault.duration <= 0.0:
        return (0, 0)
    first = now if fault.start < 0.0 else round(fault.start * rate)
    return first, first + max(1, round(fault.duration * rate))


class SensorSuite:
    """The sensors of ``sensors`` on a robot of ``params`` stepped at ``physics_rate`` [Hz].

    The node calls :meth:`at` whenever its step count reaches :attr:`next_step`, with the
    model's state there; it returns the deliveries due, and :attr:`jammed` tells whether the
    rotor must stand still from that step on."""

    def __init__(self, sensors: SensorParams, params: Params, physics_rate: float,
                 now: int = 0) -> None:
        self.params = sensors
        self.rate = float(physics_rate)
        self.excitation: Excitation = params.excitation
        self.counts = {name: Counts() for name in SENSOR_NAMES}
        self.devices: dict[str, Any] = {}
        if sensors.imu.enabled:
            self.devices["imu"] = Imu(sensors.imu, sensors.seed, gravity_components(params))
        self.rotors = (params.excitation.unbalanced.rotors
                       if params.excitation.model == "unbalanced" else 0)
        # One encoder per rotor (the `force` model's one virtual rotor), each its own stream.
        self.encoder_joints = ROTOR_JOINTS[:self.rotors] if self.rotors else (ENCODER_JOINT,)
        if sensors.encoder.enabled:
            self.devices["encoder"] = [Encoder(sensors.encoder, sensors.seed, key)
                                       for key in ENCODER_STREAMS[:len(self.encoder_joints)]]
        if sensors.tracked_pose.enabled:
            self.devices["tracked_pose"] = PoseTracker(sensors.tracked_pose, sensors.seed,
                                                       rest_geometry(params).h)
        self._rates = {name: getattr(sensors, name).rate for name in self.devices}
        self._index = {name: 1 for name in self.devices}
        self._next = {name: self._sample_step(name, 1) for name in self.devices}
        self._last_due = {name: 0 for name in self.devices}
        self._queue: list[tuple[int, int, Delivery]] = []     # (due, order, delivery)
        self._order = 0
        self._jam_angle: float | None = None
        self._turns = [0.0] * len(self.encoder_joints)     # unwrapping the rotors' angles
        self._last_angle: list[float | None] = [None] * len(self.encoder_joints)
        self.set_faults(sensors, now)

    # ------------------------------------------------------------------ schedule
    def _sample_step(self, name: str, k: int) -> int:
        return math.ceil(k * self.rate / self._rates[name] - 1e-9)

    @property
    def next_step(self) -> int:
        """The next step count at which :meth:`at` must be called."""
        steps = list(self._next.values())
        if self._queue:
            steps.append(self._queue[0][0])
        steps += [s for w in (self._dropout, self._spike, self._jam) for s in w if s > self._now]
        return min(steps) if steps else math.inf

    def start_at(self, step: int) -> None:
        """Begin at step count ``step`` instead of 0 (a robot spawned into a running fleet
        takes the fleet's time): each sensor's first sample is its first one after ``step``,
        and the fault windows are armed from there."""
        for name in self.devices:
            k = max(1, math.floor(step * self._rates[name] / self.rate))
            while self._sample_step(name, k) <= step:
                k += 1
            self._index[name], self._next[name] = k, self._sample_step(name, k)
            self._last_due[name] = step
        self.set_faults(self.params, step)

    def set_faults(self, sensors: SensorParams, now: int, kinds=FAULT_KINDS) -> None:
        """Take the fault windows of ``kinds`` from ``sensors`` (set at step ``now``: a start
        < 0 means now); the other faults' windows stay as they were armed."""
        self.params = sensors
        self._now = now
        if "dropout" in kinds:
            self._dropout = _window(sensors.dropout, self.rate, now)
        if "latency_spike" in kinds:
            self._spike = _window(sensors.latency_spike, self.rate, now)
        if "stuck_rotor" in kinds:
            self._jam = _window(sensors.stuck_rotor, self.rate, now)

    def set_excitation(self, excitation: Excitation) -> None:
        """The generator commanded now (the `force` model's virtual rotor follows it)."""
        self.excitation = excitation

    def jammed(self, step: int) -> bool:
        """Whether the exciter's rotor is stuck at step ``step``."""
        return self._jam[0] <= step < self._jam[1]

    def active(self, step: int) -> dict[str, str]:
        """The faults standing at ``step``: kind -> description."""
        out = {}
        for kind, (first, end), fault in (("dropout", self._dropout, self.params.dropout),
                                          ("latency_spike", self._spike, self.params.latency_spike),
                                          ("stuck_rotor", self._jam, self.params.stuck_rotor)):
            if first <= step < end:
                what = {"dropout": f"{fault.sensor} drops out",
                        "latency_spike": f"{fault.sensor} +{fault.latency:g} s latency",
                        "stuck_rotor": "exciter rotor stuck"}[kind]
                out[kind] = f"{what} until sim time {end / self.rate:.3f} s"
        return out

    # ------------------------------------------------------------------ sampling
    def at(self, step: int, state: State) -> list[Delivery]:
        """Sample every sensor due at ``step`` from ``state`` and return what is delivered
        at ``step`` (in sample order)."""
        self._now = step
        jammed = self.jammed(step)
        if not jammed:
            self._jam_angle = None
        for name, due in self._next.items():
            if due == step:
                self._take(name, step, state, jammed)
                self._index[name] += 1
                self._next[name] = self._sample_step(name, self._index[name])
        out = []
        queue = self._queue
        while queue and queue[0][0] <= step:
            delivery = heapq.heappop(queue)[2]
            self.counts[delivery.sensor].delivered += 1
            out.append(delivery)
        return out

    def _take(self, name: str, step: int, state: State, jammed: bool) -> None:
        counts = self.counts[name]
        counts.taken += 1
        device = self.devices[name]
        if name == "encoder":
            readings = [encoder.sample(state.t, angle)
                        for encoder, angle in zip(device, self._rotor_angles(state, jammed))]
            data = (self.encoder_joints, tuple(r[0] for r in readings),
                    tuple(r[1] for r in readings))
        else:
            data = device.sample(state)
        fault = self.params
        if fault.dropout.hits(name) and self._dropout[0] <= step < self._dropout[1]:
            counts.dropped += 1
            return
        latency = getattr(fault, name).latency
        if fault.latency_spike.hits(name) and self._spike[0] <= step < self._spike[1]:
            latency += fault.latency_spike.latency
            counts.delayed += 1
        due = max(step + round(latency * self.rate), self._last_due[name])
        self._last_due[name] = due
        self._order += 1
        heapq.heappush(self._queue, (due, self._order, Delivery(name, step, data)))

    def _rotor_angles(self, state: State, jammed: bool) -> list[float]:
        """True multi-turn angles [rad] of the rotors the encoders are on: the unbalanced
        exciter's (the model's state, in [0, 2 pi) each, unwrapped here: a rotor turns less
        than half a turn between samples below pi * rate), or the generator's virtual rotor,
        frozen while jammed."""
        if self.rotors:
            out = []
            for i, angle in enumerate(state.rotor_angle[:self.rotors]):
                last = self._last_angle[i]
                if last is not None:
                    step = angle - last
                    self._turns[i] -= TWO_PI * round(step / TWO_PI)
                self._last_angle[i] = angle
                out.append(angle + self._turns[i])
            return out
        omega, phase = generator_rotor(self.excitation)
        angle = omega * state.t + phase
        if jammed:
            if self._jam_angle is None:
                self._jam_angle = angle
            return [self._jam_angle]
        return [angle]
