"""The planner: the gait for a requested speed, from the speed map.

A *family* is the set of gaits of the map that differ only in force amplitude (one omega, one
pair of phases, one force direction). Along a family the speed rises with the force from 0
until the feet start to lift off. The planner drives with **one family per direction** (the
drive families), chosen from the map at construction: among the families whose lift-off-free
part reaches HEADROOM times the design speed, the one whose speed is least sensitive to the
force (smallest mean elasticity (F/v) dv/dF over speeds up to the design speed: a friction
error then changes the speed least and the loop's gain stays near one); if none reaches it,
the family with the largest speed. Within it, a speed is reached by the smallest
force amplitude that gives it (linear interpolation between the map's amplitudes, first
crossing). Why one family: changing omega at run time makes the generator's phase
``omega*t + phase`` jump unless the switch time is known exactly (over ROS it is not), and one
family gives the feedback loop a single monotone plant (the request maps to the force
continuously), so only the amplitude ever changes while the robot moves in one direction.

A rotor map (the unbalanced exciter, :meth:`SpeedMap.compute_rotors`) has one family: the
device's, its force rotors*m*e*w^2 growing with the rotor speed w, its direction fixed by the
device. Its drive family is its lift-off-free part cut at its fastest lane (the monotone part
the loop can climb: above it a faster command walks no faster, and the speed dips into
lift-off), and a speed is reached by the smallest rotor speed that gives it. A direction the
exciter does not walk at any rotor speed is refused, as for a force map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vibro_ros.control.gait import Gait
from vibro_ros.control.speed_map import SpeedMap

# Speeds within this of 0 [m/s] count as neither forward nor backward (a stalled lane).
STALL = 1e-3
# The speed [m/s] the drive family is chosen for by default (the acceptance program's fastest
# target), and the headroom above it the family must reach without lift-off, so that the loop
# can still ask for more when the real friction is higher than the map's.
DESIGN_SPEED = 0.2
HEADROOM = 1.5
# Speeds (fractions of the design speed) where the family's force sensitivity is judged.
JUDGED = (0.25, 0.5, 0.75, 1.0)
# Family keys are rounded so that gaits read back from a CSV group as computed.
_DIGITS = 9


@dataclass(frozen=True)
class Family:
    """The lift-off-free part of one family of the map, by increasing force.

    force : (k,) force amplitudes [N], starting at 0;  speed : (k,) mean speeds [m/s];
    unit : the family's gait at 1 N (direction, omega, phases);  lifts_off_at : the smallest
    force [N] of the family whose lane lifts off or fails (inf if none)."""

    unit: Gait
    force: np.ndarray
    speed: np.ndarray
    lifts_off_at: float

    def top(self, sign: int) -> float:
        """The largest speed [m/s] in direction ``sign`` (+1 forward, -1 backward), >= 0."""
        return float(max(0.0, np.max(sign * self.speed)))

    def force_for(self, speed: float) -> float:
        """Smallest force [N] reaching ``speed`` [m/s] (its sign is the direction), linear
        between grid points; the force of the top speed where it is out of reach."""
        sign = 1 if speed >= 0 else -1
        s = sign * self.speed
        target = abs(speed)
        above = np.nonzero(s >= target)[0]
        if len(above) == 0:
            return float(self.force[int(np.argmax(s))])
        i = int(above[0])
        if i == 0:
            return float(self.force[0])
        f0, f1, v0, v1 = self.force[i - 1], self.force[i], s[i - 1], s[i]
        return float(f0 + (f1 - f0) * (target - v0) / (v1 - v0))

    def elasticity(self, speed: float) -> float:
        """(F/v) dv/dF [-] at ``speed`` [m/s] on the map: the relative speed change per
        relative force change. 1 for a speed proportional to the force; large on a steep
        knee after a stiction dead zone, where a small change of the force, or a friction
        that shifts the knee, changes the speed a lot."""
        f = self.force_for(speed)
        sign = 1 if speed >= 0 else -1
        df = 0.05 * max(f, float(self.force[1]))
        lo, hi = max(0.0, f - df), f + df
        dv = sign * (self.speed_at(hi) - self.speed_at(lo))
        return float(f * dv / ((hi - lo) * abs(speed))) if dv > 0 else math.inf

    def speed_at(self, force: float) -> float:
        """The map's speed [m/s] at force ``force`` [N] (linear between grid points)."""
        return float(np.interp(force, self.force, self.speed))


def families(speed_map: SpeedMap) -> list[Family]:
    """The map's families with a lift-off-free start (a lane at force 0 that is valid)."""
    if speed_map.rotors is not None:
        return _rotor_family(speed_map)
    groups: dict[tuple, list[int]] = {}
    for j, g in enumerate(speed_map.gaits):
        f = g.force
        key = (round(g.omega, _DIGITS), round(g.x_phase, _DIGITS), round(g.y_phase, _DIGITS),
               round(math.atan2(g.y_amplitude, g.x_amplitude), _DIGITS) if f > 0 else None)
        groups.setdefault(key, []).append(j)
    zeros = {k[:3]: idx for k, idx in groups.items() if k[3] is None}
    out = []
    for key, idx in groups.items():
        if key[3] is None:
            continue
        # one lane at force 0 (every direction of an omega and phases shares it)
        idx = sorted(idx + zeros.get(key[:3], [])[:1], key=lambda j: speed_map.gaits[j].force)
        usable = _usable(speed_map, idx)
        if usable is None:
            continue          # no usable start: at rest it already fails or there is no 0 lane
        force, speed, first_bad = usable
        g = speed_map.gaits[idx[-1]]
        unit = g.scaled(1.0)
        out.append(Family(unit, force[:first_bad], speed[:first_bad],
                          float(force[first_bad]) if first_bad < len(idx) else math.inf))
    return out


def _usable(speed_map: SpeedMap, idx: list[int]) -> tuple[np.ndarray, np.ndarray, int] | None:
    """(force [N], speed [m/s], first bad index) of the lanes ``idx`` (by increasing force):
    the first bad lane is the first that failed, lifted off or has no speed; None when the
    lanes have no usable start (a lane at force 0 and one more before the first bad)."""
    force = np.array([speed_map.gaits[j].force for j in idx])
    speed = np.array([speed_map.mean_speed[j] for j in idx])
    bad = ~np.asarray(speed_map.valid)[idx] | np.asarray(speed_map.lifts_off)[idx] | \
        ~np.isfinite(speed)
    first_bad = int(np.argmax(bad)) if bad.any() else len(idx)
    if first_bad < 2 or force[0] != 0.0:
        return None
    return force, speed, first_bad


def _rotor_family(speed_map: SpeedMap) -> list[Family]:
    """A rotor map's one family (see the module docstring), [] without a usable start."""
    idx = sorted(range(len(speed_map)), key=lambda j: speed_map.gaits[j].omega)
    usable = _usable(speed_map, idx)
    if usable is None:
        return []
    force, speed, first_bad = usable
    lifts_off_at = float(force[first_bad]) if first_bad < len(idx) else math.inf
    # the monotone part: up to the fastest lane of the lift-off-free part, either way
    top = int(np.argmax(np.abs(speed[:first_bad])))
    if top < 1:
        return []
    unit = speed_map.gaits[idx[top]].scaled(1.0)
    return [Family(unit, force[:top + 1], speed[:top + 1], lifts_off_at)]


@dataclass(frozen=True)
class Plan:
    """The planner's answer.

    gait : the gait to apply;  speed : the map's speed of that gait [m/s];  saturated : the
    request was out of reach and the gait is the nearest reachable one (or the stop gait for
    a refused direction);  reason : why, empty when the request is met."""

    gait: Gait
    speed: float
    saturated: bool = False
    reason: str = ""


class Planner:
    """Gaits for requested speeds from a :class:`SpeedMap` (see the module docstring).

    Parameters
    ----------
    speed_map : SpeedMap
        The map; it needs at least one family with a forward (or backward) speed above
        STALL before lift-off, else ValueError.
    design_speed : float
        Speed [m/s] the drive families are chosen for (both directions).
    """

    def __init__(self, speed_map: SpeedMap, design_speed: float = DESIGN_SPEED) -> None:
        if not (math.isfinite(design_speed) and design_speed > STALL):
            raise ValueError(f"design_speed must be a speed above {STALL} m/s, got {design_speed!r}")
        self.speed_map = speed_map
        self.design_speed = float(design_speed)
        fams = families(speed_map)
        self.forward = _best(fams, +1, self.design_speed)
        self.backward = _best(fams, -1, self.design_speed)
        if self.forward is None and self.backward is None:
            raise ValueError(f"speed map ({speed_map.source}) has no gait that walks (faster "
                             f"than {STALL} m/s) without lift-off: no speed can be planned")

    @property
    def rotors(self):
        """The unbalanced exciter the planner drives (a rotor map), else None."""
        return self.speed_map.rotors

    @property
    def period(self) -> float:
        """The drive's excitation period [s], the loop's update interval: the family's for
        the ideal generator; for rotors the period of the rotor speed that walks at the
        design speed (or the fastest reachable speed, if lower)."""
        fam = self.forward or self.backward
        if self.rotors is None:
            return fam.unit.period
        sign = 1 if fam is self.forward else -1
        speed = sign * min(self.design_speed, fam.top(sign))
        return fam.unit.scaled(fam.force_for(speed)).period

    @property
    def reachable(self) -> tuple[float, float]:
        """(v_min, v_max) [m/s]: the slowest (most backward) and fastest speeds the drive
        families reach without lift-off; 0 where a direction has no gait."""
        lo = -self.backward.top(-1) if self.backward else 0.0
        hi = self.forward.top(+1) if self.forward else 0.0
        return lo, hi

    def range_text(self) -> str:
        lo, hi = self.reachable
        return f"reachable range [{lo:.3f}, {hi:.3f}] m/s"

    def stop(self) -> Gait:
        """The stop gait (amplitudes 0) of the forward drive family (else the backward one)."""
        fam = self.forward or self.backward
        return fam.unit.stopped()

    def family(self, speed: float) -> Family | None:
        """The drive family for a speed's direction (None where that direction has none)."""
        return self.forward if speed >= 0 else self.backward

    def plan(self, speed: float) -> Plan:
        """The gait for ``speed`` [m/s] (>0 forward, <0 backward, 0 stop)."""
        if not math.isfinite(speed):
            raise ValueError(f"speed must be a finite number of m/s, got {speed!r}")
        if speed == 0.0:
            return Plan(self.stop(), 0.0)
        fam = self.family(speed)
        if fam is None:
            way = "backward" if speed < 0 else "forward"
            why = (f"the unbalanced exciter (force line at "
                   f"{math.degrees(self.rotors.direction):.1f} deg) walks {way} at no rotor "
                   "speed of the map without lift-off" if self.rotors is not None else
                   f"the speed map has no {way} gait without lift-off")
            return Plan(self.stop(), 0.0, True,
                        f"{way} speed {speed_text(speed)} m/s refused: {why}; "
                        f"{self.range_text()}")
        sign = 1 if speed > 0 else -1
        force = fam.force_for(speed)
        gait = fam.unit.scaled(force)
        got = fam.speed_at(force)
        if abs(speed) > fam.top(sign):
            at = (f"rotor speed {gait.omega:.2f} rad/s" if gait.rotors is not None
                  else f"{force:.1f} N")
            return Plan(gait, got, True, f"speed {speed_text(speed)} m/s is out of reach: "
                        f"{self.range_text()} (saturated at {got:.3f} m/s, {at})")
        return Plan(gait, got)


def speed_text(speed: float) -> str:
    """A speed [m/s] for a message: three decimals, or three digits where that would print
    hundreds of them (a saturated cmd_vel of 1e308)."""
    return f"{speed:.3f}" if abs(speed) < 1e6 else f"{speed:.3g}"


def _best(fams: list[Family], sign: int, design: float) -> Family | None:
    """The drive family in direction ``sign`` (see the module docstring), None if no family
    passes STALL in that direction."""
    moving = [f for f in fams if f.top(sign) > STALL]
    able = [f for f in moving if f.top(sign) >= HEADROOM * design]
    if not able:
        return max(moving, key=lambda f: f.top(sign), default=None)
    return min(able, key=lambda f: (float(np.mean([f.elasticity(sign * k * design)
                                                    for k in JUDGED])), -f.top(sign)))


__all__ = ["Family", "Plan", "Planner", "families", "STALL", "DESIGN_SPEED", "HEADROOM", "JUDGED"]
