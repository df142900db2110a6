"""Parameters of the suspension model: a frozen, validated record (SI units).

Names follow the paper (docs/model.md, "Mechanism and coordinates"): body 1 of mass ``m1`` on leg 1 (``k1``, ``c1``,
hinge A) and leg 2 (``k2``, ``c2``, hinge B), both hinged at D on the body.
Angles in radians, lengths in metres, forces in newtons.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.exciter import (EXCITER_MODELS, AxisExcitation, Excitation, Unbalanced,
                                     validate_unbalanced)
from vibro_ros.model.ground import Ground, validate_ground, zones_from_flat


PAPER_EXCITATION = Excitation(
    x=AxisExcitation(amplitude=100.0, omega=30.0),
    y=AxisExcitation(amplitude=100.0, omega=30.0),
)


@dataclass(frozen=True)
class Params:
    """The model's parameter set (frozen, validated on construction).

    Defaults are the ``default`` scenario, the device (docs/model.md, config/default.yaml). The
    field names are the scenario-file keys and the sim's ROS parameter names (``excitation``
    as ``excitation.x.omega`` etc.).

    Attributes
    ----------
    m1 : float
        Body mass [kg].
    k1, k2 : float
        Stiffness of leg 1 (A-D) and leg 2 (B-D) [N/m].
    c1, c2 : float
        Damping of leg 1 and leg 2 [N*s/m].
    mu_s, mu_k : float
        Static and kinetic friction coefficients [-], mu_k <= mu_s.
    l_db0 : float
        Rest length of leg 2 (D-B) [m].
    phi10, phi20 : float
        The paper's rest angles to the ground [rad], in (0, pi): ``phi10`` is leg 2's,
        ``phi20`` leg 1's (code uses :attr:`leg2_rest_angle`, :attr:`leg1_rest_angle`).
    g : float
        Gravity [m/s^2].
    foot_mass : float
        Feet mass [kg]; 0 = massless feet (the paper's model, config/massless.yaml).
    stop_min_ratio, stop_max_ratio : float
        Each leg's length is kept within [stop_min_ratio*L_i0, stop_max_ratio*L_i0]
        (L_i0: its rest length) by an end stop [-].
    stop_stiffness, stop_damping : float
        The end stops' unilateral spring-damper [N/m], [N*s/m] (it never pulls);
        stop_stiffness = 0 removes the stops.
    body_clearance : float
        Gap between the body's bottom and the floor at rest [m] (below the hinge height).
    ground_stiffness, ground_damping : float
        The floor's compliant, unilateral contact with the body's bottom [N/m], [N*s/m]
        (Coulomb friction mu_s/mu_k, exact stick/slip).
    excitation : Excitation
        The built-in exciter on the body (the ideal generator or the unbalanced rotors).
    ground : Ground
        The ground's incline and friction zones (:mod:`vibro_ros.model.ground`).
    allow_unstable : bool
        Run even if the rest state is not stable (explicit override).

    Raises
    ------
    ConfigError
        On construction, for a value outside its range (``SCALAR_RANGES``), mu_k > mu_s,
        parallel legs, a clearance above the hinge height, an excitation beyond
        :func:`force_limit`, or massless feet without a horizontal damper.
    """

    m1: float = 30.0
    k1: float = 1.0e4
    k2: float = 3.0e4
    c1: float = 0.0
    c2: float = 50.0
    mu_s: float = 0.6
    mu_k: float = 0.5
    l_db0: float = 0.2
    phi10: float = math.pi / 4
    phi20: float = math.pi / 2
    g: float = 9.81
    foot_mass: float = 1.0
    stop_min_ratio: float = 0.5
    stop_max_ratio: float = 1.5
    stop_stiffness: float = 1.0e7
    stop_damping: float = 200.0
    body_clearance: float = 0.06
    ground_stiffness: float = 1.0e7
    ground_damping: float = 5000.0
    excitation: Excitation = PAPER_EXCITATION
    ground: Ground = field(default_factory=Ground)
    allow_unstable: bool = False

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def leg1_rest_angle(self) -> float:
        """Rest angle of leg 1 (A-D) to the ground [rad]: the paper's (and the file's) ``phi20``."""
        return self.phi20

    @property
    def leg2_rest_angle(self) -> float:
        """Rest angle of leg 2 (B-D) to the ground [rad]: the paper's (and the file's) ``phi10``."""
        return self.phi10

    def replace(self, **changes: Any) -> "Params":
        """A copy with fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and new values (units as the fields).

        Returns
        -------
        Params
            The new parameter set; ConfigError if it is invalid.
        """
        return dataclasses.replace(self, **changes)

    def with_excitation(self, **entries: float) -> "Params":
        """A copy with excitation entries changed (validated again).

        Parameters
        ----------
        **entries : float
            Code names of :data:`EXCITATION_NAMES`: ``x_omega=25.0`` one axis, ``omega=25.0``
            both axes (units as the field: amplitude/offset [N], omega [rad/s], phase [rad]);
            applied in the order given.

        Returns
        -------
        Params
            The new parameter set.

        Raises
        ------
        ConfigError
            For an unknown name or a value the model refuses.
        """
        unknown = sorted(set(entries) - set(EXCITATION_NAMES))
        if unknown:
            raise ConfigError(f"unknown excitation entry {unknown[0]!r}; expected one of "
                              f"{', '.join(EXCITATION_NAMES)}")
        flat = {key: value for name, value in entries.items() for key in EXCITATION_NAMES[name]}
        return params_from_flat(flat, self)


# Allowed ranges, used by the validator and as ROS parameter descriptors.
# name: (lower, upper, lower_inclusive, description); the upper bound is excluded. Every bound
# is finite: far beyond any device, but where the model still integrates (a stiffness of 1e300
# N/m or a mass of 1e300 kg would turn the state into inf/NaN).
SCALAR_RANGES: dict[str, tuple[float, float, bool, str]] = {
    "m1": (0.0, 1e5, False, "body mass [kg]"),
    "foot_mass": (0.0, 1e5, True, "feet mass [kg], 0 = massless feet"),
    "k1": (0.0, 1e10, True, "stiffness of leg 1 (A-D) [N/m]"),
    "k2": (0.0, 1e10, True, "stiffness of leg 2 (B-D) [N/m]"),
    "c1": (0.0, 1e8, True, "damping of leg 1 [N*s/m]"),
    "c2": (0.0, 1e8, True, "damping of leg 2 [N*s/m]"),
    "mu_s": (0.0, 100.0, False, "static friction coefficient [-]"),
    "mu_k": (0.0, 100.0, False, "kinetic friction coefficient [-]"),
    "l_db0": (0.0, 100.0, False, "rest length of leg 2 (D-B) [m]"),
    "phi10": (0.0, math.pi, False, "rest angle of leg 2 to the ground [rad]"),
    "phi20": (0.0, math.pi, False, "rest angle of leg 1 to the ground [rad]"),
    "g": (0.0, 1000.0, False, "gravity [m/s^2]"),
    "stop_min_ratio": (0.0, 1.0, False, "shortest leg length / rest length (end stop) [-]"),
    "stop_max_ratio": (1.0, 100.0, False, "longest leg length / rest length (end stop) [-]"),
    "stop_stiffness": (0.0, 1e12, True, "end-stop stiffness [N/m], 0 = no end stops"),
    "stop_damping": (0.0, 1e10, True, "end-stop damping [N*s/m]"),
    "body_clearance": (0.0, 100.0, False, "gap body bottom - floor at rest [m], < hinge height"),
    "ground_stiffness": (0.0, 1e12, False, "floor contact stiffness under the body [N/m]"),
    "ground_damping": (0.0, 1e10, True, "floor contact damping under the body [N*s/m]"),
}
# The generator's frequency and phase, [lower, upper] both included (amplitude and offset are
# bounded by force_limit instead): omega*t + phase must stay an exact angle over any run; at
# 1e308 rad/s omega*t overflows to inf within two seconds and every force after is NaN.
EXCITATION_RANGES: dict[str, tuple[float, float]] = {"omega": (0.0, 1e4), "phase": (-100.0, 100.0)}
EXCITATION_FIELDS = ("amplitude", "omega", "phase", "offset")
# The one naming scheme of excitation entries in code (Params.with_excitation, the sweep and
# optimiser names): "<axis>_<field>" for one axis (x_omega), "<field>" for both (omega). Files
# and ROS parameters use the dotted names they map to (excitation.x.omega).
EXCITATION_NAMES: dict[str, tuple[str, ...]] = {
    **{f"{axis}_{f}": (f"excitation.{axis}.{f}",) for axis in ("x", "y") for f in EXCITATION_FIELDS},
    **{f: (f"excitation.x.{f}", f"excitation.y.{f}") for f in EXCITATION_FIELDS},
}
# Largest force per axis the model is asked to integrate, in body weights (m1*g): a finite
# force is not enough (1e200 N turns the state into inf/NaN within one period), and beyond
# ~1000 g the body moves metres per millisecond, outside anything the legs can represent.
FORCE_LIMIT_WEIGHTS = 1000.0
EXCITATION_UNITS = {"amplitude": "N", "omega": "rad/s", "phase": "rad", "offset": "N"}


def force_limit(p: Params) -> float:
    """Largest force per axis the model integrates: FORCE_LIMIT_WEIGHTS body weights.

    Bounds the built-in generator (``|amplitude| + |offset|``) and the node's ``max_force``.

    Parameters
    ----------
    p : Params
        The parameter set (its m1 [kg] and g [m/s^2]).

    Returns
    -------
    float
        FORCE_LIMIT_WEIGHTS * m1 * g [N].
    """
    return FORCE_LIMIT_WEIGHTS * p.m1 * p.g


def _check_number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"parameter {name!r} must be a number, got {value!r} "
                          f"({type(value).__name__})")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"parameter {name!r} must be finite, got {value!r}")
    return value


def _validate(p: Params) -> None:
    for name, (lower, upper, lower_inclusive, what) in SCALAR_RANGES.items():
        value = _check_number(name, getattr(p, name))
        below = value < lower if lower_inclusive else value <= lower
        if below or value >= upper:
            bracket = "[" if lower_inclusive else "("
            raise ConfigError(f"parameter {name!r} ({what}) = {value!r} is outside the allowed "
                              f"range {bracket}{lower:g}, {upper:g})")
        object.__setattr__(p, name, value)
    if p.mu_k > p.mu_s:
        raise ConfigError(f"parameter 'mu_k' = {p.mu_k!r} exceeds 'mu_s' = {p.mu_s!r}: kinetic "
                          "friction must not be larger than static friction")
    if not isinstance(p.allow_unstable, bool):
        raise ConfigError(f"parameter 'allow_unstable' must be true or false, got {p.allow_unstable!r}")
    if not isinstance(p.excitation, Excitation):
        raise ConfigError(f"parameter 'excitation' must be an Excitation, got {p.excitation!r}")
    for axis in ("x", "y"):
        ax = getattr(p.excitation, axis)
        for fname in EXCITATION_FIELDS:
            _check_number(f"excitation.{axis}.{fname}", getattr(ax, fname))
        for fname, (lower, upper) in EXCITATION_RANGES.items():
            value = getattr(ax, fname)
            if not lower <= value <= upper:
                hint = " (use the phase to flip the sign)" if fname == "omega" and value < 0 else ""
                raise ConfigError(f"parameter 'excitation.{axis}.{fname}' = {value!r} "
                                  f"[{EXCITATION_UNITS[fname]}] is outside the allowed range "
                                  f"[{lower:g}, {upper:g}]{hint}")
        peak, limit = abs(ax.amplitude) + abs(ax.offset), force_limit(p)
        if peak > limit:
            raise ConfigError(f"excitation.{axis}: |amplitude| + |offset| = {peak!r} N exceeds "
                              f"{limit:.6g} N ({FORCE_LIMIT_WEIGHTS:g} times the body's weight "
                              "m1*g), more than the model can integrate")
    if p.excitation.model not in EXCITER_MODELS:
        raise ConfigError(f"parameter 'excitation.model' must be one of {', '.join(EXCITER_MODELS)}, "
                          f"got {p.excitation.model!r}")
    if not isinstance(p.excitation.unbalanced, Unbalanced):
        raise ConfigError(f"parameter 'excitation.unbalanced' must be an Unbalanced, got "
                          f"{p.excitation.unbalanced!r}")
    validate_unbalanced(p.excitation.unbalanced,
                        force_limit(p) if p.excitation.model == "unbalanced" else None)
    if not isinstance(p.ground, Ground):
        raise ConfigError(f"parameter 'ground' must be a Ground, got {p.ground!r}")
    validate_ground(p.ground)
    hinge_height = p.l_db0 * math.sin(p.leg2_rest_angle)
    if p.body_clearance >= hinge_height:
        raise ConfigError(f"parameter 'body_clearance' = {p.body_clearance!r} m must be below the "
                          f"hinge height l_db0*sin(phi10) = {hinge_height:.6g} m (the body's bottom "
                          "is under hinge D)")
    # Parallel legs cannot carry the weight (eq. 13 has no solution).
    if abs(math.sin(p.leg2_rest_angle - (math.pi - p.leg1_rest_angle))) < 1e-9:
        raise ConfigError(f"legs are parallel (phi10 = {p.phi10!r}, phi20 = {p.phi20!r} give "
                          "the same line): the static equilibrium has no solution")
    if p.foot_mass == 0.0:
        # Massless feet slip at a velocity set by the dampers' horizontal action.
        e1x = math.cos(math.pi - p.leg1_rest_angle)
        e2x = math.cos(p.leg2_rest_angle)
        c_hh = p.c1 * e1x * e1x + p.c2 * e2x * e2x
        if c_hh <= 1e-12:
            raise ConfigError("massless feet (foot_mass = 0) need a damper that acts "
                              f"horizontally, but c1*cos^2 + c2*cos^2 = {c_hh!r}: set foot_mass > 0 "
                              "or give a leg damping and a non-vertical direction")


def params_to_flat(p: Params) -> dict[str, Any]:
    """The parameter set as flat names, as in scenario files and ROS parameters.

    Parameters
    ----------
    p : Params
        The parameter set.

    Returns
    -------
    dict of str to float or bool
        Every field by name (SI units), the excitation as ``excitation.x.omega`` etc.
    """
    flat: dict[str, Any] = {name: getattr(p, name) for name in SCALAR_RANGES}
    for axis in ("x", "y"):
        for fname in EXCITATION_FIELDS:
            flat[f"excitation.{axis}.{fname}"] = getattr(getattr(p.excitation, axis), fname)
    flat["excitation.model"] = p.excitation.model
    for fname in UNBALANCED_FIELDS:
        flat[f"excitation.unbalanced.{fname}"] = getattr(p.excitation.unbalanced, fname)
    flat["ground.incline"] = p.ground.incline
    flat["ground.zones"] = p.ground.flat_zones()
    flat["allow_unstable"] = p.allow_unstable
    return flat


UNBALANCED_FIELDS = tuple(f.name for f in dataclasses.fields(Unbalanced))
MODEL_KEYS = frozenset(params_to_flat(Params()))


def params_from_flat(values: Mapping[str, Any], base: Params | None = None) -> Params:
    """Build a Params from flat names (as :func:`params_to_flat` gives them).

    Parameters
    ----------
    values : mapping of str to float or bool
        Flat names and values (SI units); the names not given keep ``base``'s.
    base : Params, optional
        The set the values change (default ``Params()``).

    Returns
    -------
    Params
        The validated parameter set.

    Raises
    ------
    ConfigError
        For an unknown name or an invalid value or combination.
    """
    unknown = sorted(set(values) - MODEL_KEYS)
    if unknown:
        raise ConfigError(f"unknown model parameter(s) {unknown}; known: {sorted(MODEL_KEYS)}")
    flat = params_to_flat(base or Params())
    flat.update(values)
    axes = {}
    for axis in ("x", "y"):
        axes[axis] = AxisExcitation(**{f: _check_number(f"excitation.{axis}.{f}",
                                                         flat[f"excitation.{axis}.{f}"])
                                      for f in EXCITATION_FIELDS})
    scalars = {name: flat[name] for name in SCALAR_RANGES}
    rotors = Unbalanced(**{f: flat[f"excitation.unbalanced.{f}"] for f in UNBALANCED_FIELDS})
    ground = Ground(incline=flat["ground.incline"], zones=zones_from_flat(flat["ground.zones"]))
    return Params(excitation=Excitation(axes["x"], axes["y"], flat["excitation.model"], rotors),
                  ground=ground, allow_unstable=flat["allow_unstable"], **scalars)
