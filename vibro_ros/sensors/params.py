"""Parameters of the robot's sensors and of the faults injected into them: frozen records
built from flat names (``sensors.imu.accel.noise_density``), as scenario files and ROS
parameters have them, every value checked against one table (``SPECS``).

Defaults follow a typical MEMS IMU and shaft encoder (docs/model.md, "Sensors"):

- accelerometer and gyroscope: the Bosch BMI088 (data sheet BST-BMI088-DS001): gyro rate
  noise density 0.014 deg/s/sqrt(Hz), accelerometer output noise density 160 ug/sqrt(Hz)
  (x, y typical), 16-bit outputs on the +-12 g and +-500 deg/s ranges; constant biases picked
  within its typical offsets (accelerometer +-20 mg, gyro +-1 deg/s). The data sheet gives no
  in-run bias instability or bias random walk: those defaults are typical of this class of
  MEMS part in published Allan-deviation measurements (assumptions, set your own).
- encoder: an AMS AS5600-class magnetic angle sensor, 12 bits (4096 counts) per revolution,
  about one count of angle noise (an assumption: its data sheet gives the resolution).
- tracked pose: a lab motion-capture system (sub-millimetre noise at 100 Hz, 10 ms latency).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

from vibro_ros.exceptions import ConfigError

PREFIX = "sensors."
G0 = 9.80665                      # standard gravity [m/s^2]: data sheets' "g" and "mg"
DEG = math.pi / 180.0
SENSOR_NAMES = ("imu", "encoder", "tracked_pose")
FAULT_SENSORS = ("", "all") + SENSOR_NAMES      # "" = no sensor (the fault is off)


DAY = 86400.0                     # [s] the longest latency or fault (the node's rule for durations)
NOISE = 1e3                       # the largest noise, bias or resolution (any unit): finite bounds


@dataclass(frozen=True)
class Spec:
    """One sensor parameter: default, range [lower, upper] (``lower`` excluded unless
    ``inclusive``; a bool or a string has none), what it is (with its unit) and whether it
    may change while the sim runs. The node turns the range into its ROS descriptor and
    docs/ros_interface.md's table (ros/parameters.parameter_ranges)."""

    default: Any
    lower: float = -NOISE
    upper: float = NOISE
    inclusive: bool = True
    what: str = ""
    runtime: bool = False

    @property
    def bounded(self) -> bool:
        return type(self.default) in (int, float)

    def text(self) -> str:
        return f"{'[' if self.inclusive else '('}{self.lower:g}, {self.upper:g}]"


def _inertial(kind: str, unit: str, rw_unit: str, density: float, instability: float,
              walk: float, bias: tuple[float, float, float], limit: float) -> dict[str, Spec]:
    base = f"{PREFIX}imu.{kind}."
    out = {
        base + "noise_density": Spec(density, 0.0, what=f"white noise density [{unit}/sqrt(Hz)]"),
        base + "bias_instability": Spec(instability, 0.0,
                                        what=f"bias instability B (flicker floor of the Allan "
                                             f"deviation, 0.664 B) [{unit}]"),
        base + "bias_random_walk": Spec(walk, 0.0, what=f"bias random walk [{rw_unit}]"),
        base + "bias_correlation_min": Spec(1.0, 0.0, 1e6, inclusive=False,
                                            what="shortest correlation time of the bias "
                                                 "instability (the floor's start) [s]"),
        base + "bias_correlation_max": Spec(1000.0, 0.0, 1e6, inclusive=False,
                                            what="longest correlation time of the bias "
                                                 "instability (the floor's end) [s]"),
        base + "range": Spec(limit, 0.0, 1e6, inclusive=False,
                             what=f"saturation: readings clip at +-range [{unit}]"),
        base + "resolution": Spec(2.0 * limit / 65536.0, 0.0,
                                  what=f"quantization step (one LSB; 0 = none) [{unit}]"),
    }
    for axis, value in zip("xyz", bias):
        out[base + f"bias.{axis}"] = Spec(value, what=f"constant bias, {axis} axis [{unit}]")
    return out


SPECS: dict[str, Spec] = {
    PREFIX + "seed": Spec(0, 0, 2 ** 31 - 1, what="seed of every sensor's noise (integer >= 0): "
                                                  "the same seed gives the same samples"),
    PREFIX + "imu.enabled": Spec(True, what="publish the IMU (imu)"),
    PREFIX + "imu.rate": Spec(200.0, 0.0, 1e5, inclusive=False, what="IMU output data rate "
                                                                     "(sim time) [Hz]"),
    PREFIX + "imu.latency": Spec(0.0, 0.0, DAY, what="IMU delivery latency (sim time) [s]"),
    **_inertial("accel", "m/s^2", "m/s^3/sqrt(Hz)", 160e-6 * G0, 50e-6 * G0, 1e-5,
                (0.03, -0.02, 0.05), 12.0 * G0),
    **_inertial("gyro", "rad/s", "rad/s^2/sqrt(Hz)", 0.014 * DEG, 10.0 * DEG / 3600.0, 3e-7,
                (0.002, -0.003, 0.001), 500.0 * DEG),
    PREFIX + "encoder.enabled": Spec(True, what="publish the exciter rotor's encoder in "
                                                "joint_states"),
    PREFIX + "encoder.rate": Spec(200.0, 0.0, 1e5, inclusive=False, what="encoder sample rate "
                                                                         "(sim time) [Hz]"),
    PREFIX + "encoder.latency": Spec(0.0, 0.0, DAY, what="encoder delivery latency [s]"),
    PREFIX + "encoder.counts_per_revolution": Spec(4096, 2, 2 ** 31 - 1,
                                                   what="counts per revolution (integer >= 2)"),
    PREFIX + "encoder.angle_noise": Spec(1.5e-3, 0.0, 1.0, what="white angle noise before the "
                                                           "counting, standard deviation [rad]"),
    PREFIX + "encoder.speed_window": Spec(0.02, 0.0, 60.0, inclusive=False,
                                          what="speed = counted angle change over this "
                                               "window [s] (at least one sample)"),
    PREFIX + "tracked_pose.enabled": Spec(False, what="publish a tracked pose (tracked_pose)"),
    PREFIX + "tracked_pose.rate": Spec(100.0, 0.0, 1e5, inclusive=False,
                                       what="tracking rate [Hz]"),
    PREFIX + "tracked_pose.latency": Spec(0.01, 0.0, DAY, what="tracking latency [s]"),
    PREFIX + "tracked_pose.position_noise": Spec(5e-4, 0.0, 1.0, what="position noise per axis, "
                                                                 "standard deviation [m]"),
    PREFIX + "tracked_pose.orientation_noise": Spec(2e-3, 0.0, 1.0, what="orientation noise per "
                                                                    "axis, std [rad]"),
    PREFIX + "faults.dropout.sensor": Spec("", what="sensor that drops out: imu, encoder, "
                                                    "tracked_pose, all; '' = none", runtime=True),
    PREFIX + "faults.dropout.start": Spec(-1.0, -1.0, 1e9, what="sim time it starts [s]; < 0: "
                                                                "when set", runtime=True),
    PREFIX + "faults.dropout.duration": Spec(0.0, 0.0, DAY, what="how long [s] (0 = off)",
                                             runtime=True),
    PREFIX + "faults.latency_spike.sensor": Spec("", what="sensor whose delivery is delayed "
                                                          "(as dropout.sensor)", runtime=True),
    PREFIX + "faults.latency_spike.start": Spec(-1.0, -1.0, 1e9, what="sim time it starts [s]; "
                                                                      "< 0: when set", runtime=True),
    PREFIX + "faults.latency_spike.duration": Spec(0.0, 0.0, DAY, what="how long [s] (0 = off)",
                                                   runtime=True),
    PREFIX + "faults.latency_spike.latency": Spec(0.1, 0.0, DAY, what="extra latency of the samples "
                                                                 "taken meanwhile [s]",
                                                  runtime=True),
    PREFIX + "faults.stuck_rotor.start": Spec(-1.0, -1.0, 1e9, what="sim time the exciter's "
                                                                    "rotor jams [s]; < 0: when set",
                                              runtime=True),
    PREFIX + "faults.stuck_rotor.duration": Spec(0.0, 0.0, DAY, what="how long [s] (0 = off)",
                                                 runtime=True),
}
SENSOR_KEYS = frozenset(SPECS)
RUNTIME_KEYS = frozenset(name for name, spec in SPECS.items() if spec.runtime)


def _check(name: str, value: Any) -> Any:
    """``value`` of parameter ``name`` checked against its Spec (ConfigError naming both)."""
    spec = SPECS[name]
    kind = type(spec.default)
    if kind is bool or kind is str:
        if type(value) is not kind:
            raise ConfigError(f"sensor parameter {name!r} must be "
                              f"{'true or false' if kind is bool else 'a string'}, got {value!r}")
        if name.endswith(".sensor") and value not in FAULT_SENSORS:
            raise ConfigError(f"sensor parameter {name!r} = {value!r} must be one of "
                              f"{list(FAULT_SENSORS)}")
        return value
    integer = kind is int
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)) \
            or not math.isfinite(value):
        raise ConfigError(f"sensor parameter {name!r} must be a finite "
                          f"{'integer' if integer else 'number'}, got {value!r}")
    low, high = spec.lower, spec.upper
    if value > high or value < low or (value == low and not spec.inclusive):
        raise ConfigError(f"sensor parameter {name!r} ({spec.what}) = {value!r} is outside the "
                          f"allowed range {spec.text()}")
    return int(value) if integer else float(value)


@dataclass(frozen=True)
class InertialNoise:
    """Noise of one 3-axis inertial sensor (accelerometer: u = m/s^2; gyroscope: u = rad/s).

    noise_density [u/sqrt(Hz)], bias_instability [u], bias_random_walk [u*sqrt(Hz), i.e.
    u/s per sqrt(Hz)], bias_correlation (shortest, longest) [s] of the bias instability,
    bias (x, y, z) [u] constant, range [u] (saturation), resolution [u] (one LSB, 0 = none).
    """

    noise_density: float
    bias_instability: float
    bias_random_walk: float
    bias_correlation: tuple[float, float]
    bias: tuple[float, float, float]
    range: float
    resolution: float

    def __post_init__(self) -> None:
        low, high = self.bias_correlation
        if not 0.0 < low <= high:
            raise ConfigError(f"bias correlation times ({low!r}, {high!r}) s must satisfy "
                              "0 < bias_correlation_min <= bias_correlation_max")


@dataclass(frozen=True)
class ImuParams:
    enabled: bool
    rate: float
    latency: float
    accel: InertialNoise
    gyro: InertialNoise


@dataclass(frozen=True)
class EncoderParams:
    enabled: bool
    rate: float
    latency: float
    counts_per_revolution: int
    angle_noise: float
    speed_window: float


@dataclass(frozen=True)
class PoseParams:
    enabled: bool
    rate: float
    latency: float
    position_noise: float
    orientation_noise: float


@dataclass(frozen=True)
class Fault:
    """One fault window: ``sensor`` ('' none, 'all' or a sensor name; the stuck rotor has
    none), ``start`` [s sim time, < 0: from when it is set], ``duration`` [s], ``latency`` [s]
    (the latency spike's extra delay)."""

    sensor: str = ""
    start: float = -1.0
    duration: float = 0.0
    latency: float = 0.0

    def hits(self, sensor: str) -> bool:
        return self.duration > 0.0 and self.sensor in ("all", sensor)


@dataclass(frozen=True)
class SensorParams:
    """Every sensor of the robot, the faults and the one noise seed (see ``SPECS``)."""

    seed: int
    imu: ImuParams
    encoder: EncoderParams
    tracked_pose: PoseParams
    dropout: Fault
    latency_spike: Fault
    stuck_rotor: Fault


def _noise(v: Mapping[str, Any], kind: str) -> InertialNoise:
    b = f"{PREFIX}imu.{kind}."
    return InertialNoise(v[b + "noise_density"], v[b + "bias_instability"],
                         v[b + "bias_random_walk"],
                         (v[b + "bias_correlation_min"], v[b + "bias_correlation_max"]),
                         tuple(v[b + f"bias.{a}"] for a in "xyz"), v[b + "range"],
                         v[b + "resolution"])


def sensors_from_flat(values: Mapping[str, Any] | None = None) -> SensorParams:
    """SensorParams from flat names (those not given keep their defaults); ConfigError for
    an unknown name or a value out of its range, naming it."""
    values = values or {}
    unknown = sorted(set(values) - SENSOR_KEYS)
    if unknown:
        raise ConfigError(f"unknown sensor parameter(s) {unknown}; known: {sorted(SENSOR_KEYS)}")
    v = {name: spec.default for name, spec in SPECS.items()}
    v.update({name: _check(name, value) for name, value in values.items()})
    p = PREFIX
    fault = {kind: Fault(v.get(f"{p}faults.{kind}.sensor", ""), v[f"{p}faults.{kind}.start"],
                         v[f"{p}faults.{kind}.duration"], v.get(f"{p}faults.{kind}.latency", 0.0))
             for kind in ("dropout", "latency_spike", "stuck_rotor")}
    return SensorParams(
        seed=v[p + "seed"],
        imu=ImuParams(v[p + "imu.enabled"], v[p + "imu.rate"], v[p + "imu.latency"],
                      _noise(v, "accel"), _noise(v, "gyro")),
        encoder=EncoderParams(*(v[f"{p}encoder.{f.name}"] for f in fields(EncoderParams))),
        tracked_pose=PoseParams(*(v[f"{p}tracked_pose.{f.name}"] for f in fields(PoseParams))),
        **fault)


def sensors_to_flat(s: SensorParams) -> dict[str, Any]:
    """The flat names and values of ``s`` (inverse of :func:`sensors_from_flat`)."""
    p = PREFIX
    out: dict[str, Any] = {p + "seed": s.seed}
    for name, rec in (("imu", s.imu), ("encoder", s.encoder), ("tracked_pose", s.tracked_pose)):
        for f in fields(rec):
            value = getattr(rec, f.name)
            if isinstance(value, InertialNoise):
                base = f"{p}{name}.{f.name}."
                for g in fields(InertialNoise):
                    item = getattr(value, g.name)
                    if g.name == "bias":
                        out.update({f"{base}bias.{a}": b for a, b in zip("xyz", item)})
                    elif g.name == "bias_correlation":
                        out[base + "bias_correlation_min"], out[base + "bias_correlation_max"] = item
                    else:
                        out[base + g.name] = item
            else:
                out[f"{p}{name}.{f.name}"] = value
    for kind in ("dropout", "latency_spike", "stuck_rotor"):
        fault = getattr(s, kind)
        for f in fields(Fault):
            name = f"{p}faults.{kind}.{f.name}"
            if name in SPECS:
                out[name] = getattr(fault, f.name)
    return out


DEFAULT_SENSORS = sensors_from_flat()
