"""What the speed controller checks and reports: the cmd_vel check and its diagnostics status.

The keys are documented in docs/speed_control.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist

NON_FORWARD_TOLERANCE = 1e-9   # [m/s, rad/s] a component the robot cannot follow, if larger


@dataclass
class Counters:
    """What the node counted since its start (mutable: the node adds to it)."""

    commands: int = 0                 # cmd_vel messages received
    commands_refused: int = 0         # of those, refused (non-finite, non-forward)
    command_timeouts: int = 0         # commands stopped by the command timeout
    odom: int = 0                     # odom messages received
    odom_refused: int = 0             # of those, ignored (position not finite)
    parameter_sets: int = 0           # SetParametersAtomically calls sent to the sim
    parameter_sets_refused: int = 0   # of those, refused by the sim
    lease_renewals: int = 0           # the applied gait sent again to renew the sim's lease
    rotor_commands: int = 0           # rotor speed commands published (unbalanced exciter)


@dataclass(frozen=True)
class Snapshot:
    """The controller's state at one report.

    target, request, measured [m/s]: the commanded speed, what the loop asks the planner for
    (target + integral), the speed measured over whole excitation periods (None before one
    window of odom). gait: the planned excitation (its ``parameters()``); applied: whether
    the sim accepted it; saturated and reason: the planner's verdict; reachable [m/s]: the
    map's (v_min, v_max).
    """

    target: float
    request: float
    measured: float | None
    gait: dict[str, float]
    applied: bool
    saturated: bool
    reason: str
    reachable: tuple[float, float]
    map_source: str
    map_gaits: int
    map_seconds: float
    command_active: bool
    sim_ready: bool
    counters: Counters
    ready: bool = True        # the map is in (before: the robot is held stopped)
    failure: str = ""         # why the computed map cannot drive (the node then stops)
    rotors: bool = False      # drives the rotors on ``commands`` (sim_ready: a subscriber)
    twin: dict = field(default_factory=dict)   # the rotor loop's twin (twin_values)


def zone_text(patch) -> str:
    """A twin's friction zone as ``x_min..x_max xfactor`` [m, travel since rest]; "" for none."""
    return "" if patch is None else f"{patch.x_min:.4f}..{patch.x_max:.4f} x{patch.factor:.4f}"


def twin_values(worker, loop) -> dict[str, str]:
    """Diagnostics of the rotor loop's twin (``worker`` a TwinWorker or None): questions asked,
    the last answer (target, rotor speed, fitted friction scale, incline and friction zone,
    the travel's residual, seconds), whether a step's brake is on."""
    if worker is None:
        return {}
    out = {"twin_questions": str(worker.asked), "twin_busy": str(worker.busy),
           "braking": str(loop is not None and loop.braking)}
    a = worker.last
    if a is not None:
        out.update({"twin_target": f"{a.target:.6f}", "twin_rotor_speed": f"{a.rotor_speed:.6f}",
                    "twin_seconds": f"{a.seconds:.3f}", "twin_error": a.error})
        if a.fit is not None:
            out.update({"twin_friction_scale": f"{a.fit.friction_scale:.6f}",
                        "twin_incline": f"{a.fit.incline:.6f}",
                        "twin_rms": f"{a.fit.rms:.6g}",
                        "twin_zone": zone_text(a.fit.patch)})
    return out


def command_error(msg: Twist) -> str:
    """Why a cmd_vel cannot be followed ('' = it can): only ``linear.x`` may be non-zero
    (the robot walks straight ahead), every component must be finite."""
    components = {"linear.x": msg.linear.x, "linear.y": msg.linear.y, "linear.z": msg.linear.z,
                  "angular.x": msg.angular.x, "angular.y": msg.angular.y,
                  "angular.z": msg.angular.z}
    bad = [f"{k} = {v!r}" for k, v in components.items() if not math.isfinite(v)]
    if bad:
        return "not finite: " + ", ".join(bad)
    other = [f"{k} = {v!r}" for k, v in components.items()
             if k != "linear.x" and abs(v) > NON_FORWARD_TOLERANCE]
    if other:
        return ("the robot only walks straight ahead (linear.x); non-zero " + ", ".join(other))
    return ""


def speed_value(speed: float) -> str:
    """A speed [m/s] for diagnostics: six decimals, or six digits where that would print
    hundreds (a cmd_vel of 1e308 is finite and taken, then saturated)."""
    return f"{speed:.6f}" if abs(speed) < 1e6 else f"{speed:.6g}"


def diagnostic_status(s: Snapshot, *, name: str, hardware_id: str) -> DiagnosticStatus:
    """The controller's DiagnosticStatus: OK; WARN while the sim's service is missing, the
    target is saturated or refused, or the sim refused the excitation."""
    problems = []
    if s.failure:
        problems.append(s.failure)
    elif not s.ready:
        problems.append("not ready: computing the speed map (the robot is held stopped)")
    if not s.sim_ready:
        problems.append("waiting for the sim's rotor commands subscription" if s.rotors else
                        "waiting for the sim's parameter service")
    if s.reason:
        problems.append(s.reason)
    elif s.saturated:
        problems.append("saturated")
    if s.counters.parameter_sets_refused:  # (rotor commands are never refused by a reply)
        problems.append(f"{s.counters.parameter_sets_refused} excitation changes refused by "
                        "the sim")
    level = (DiagnosticStatus.ERROR if s.failure else
             DiagnosticStatus.WARN if problems else DiagnosticStatus.OK)
    c = s.counters
    values = {
        "target_speed": speed_value(s.target), "request_speed": speed_value(s.request),
        "measured_speed": "" if s.measured is None else f"{s.measured:.6f}",
        **{name: f"{value:.6g}" for name, value in s.gait.items()},
        "excitation_applied": s.applied, "saturated": s.saturated, "reason": s.reason,
        "reachable_min": f"{s.reachable[0]:.6f}", "reachable_max": f"{s.reachable[1]:.6f}",
        "map_source": s.map_source, "map_gaits": s.map_gaits,
        "map_seconds": f"{s.map_seconds:.3f}",
        "ready": s.ready, "command_active": s.command_active, "commands_received": c.commands,
        "commands_refused": c.commands_refused, "command_timeouts": c.command_timeouts,
        "odom_received": c.odom, "odom_refused": c.odom_refused, "sim_ready": s.sim_ready,
        "parameter_sets": c.parameter_sets, "parameter_sets_refused": c.parameter_sets_refused,
        "lease_renewals": c.lease_renewals, "rotor_commands": c.rotor_commands,
        **s.twin,
    }
    message = "; ".join(problems) or ("tracking" if s.target else "stopped")
    return DiagnosticStatus(level=level, name=name, hardware_id=hardware_id, message=message,
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
