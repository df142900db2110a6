"""What the sim reports about itself: the diagnostics status and the one-line status log.

Both compare the node's counters now with a snapshot from the previous report
(:class:`~vibro_ros.ros.pacing.Window`). The keys are documented in docs/ros_interface.md.
"""

from __future__ import annotations

from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from vibro_ros.config import SimSettings
from vibro_ros.model.state import Mode
from vibro_ros.ros.convert import REJECT_KINDS
from vibro_ros.ros.pacing import RunStats, Window, quantile, shares

RTF_WARN_FRACTION = 0.05  # WARN when the achieved real-time factor is off by more
MODE_LABELS = {Mode.STICK: "stick", Mode.SLIP_FORWARD: "slip+", Mode.SLIP_BACKWARD: "slip-",
               Mode.FLIGHT: "flight"}


@dataclass(frozen=True)
class RecordingState:
    """The sim's own recording (``record`` setting): ``state`` is "off" (no record path),
    "recording", or "stopped" (a write failed: nothing is recorded from then on);
    messages and bytes written so far; the error that stopped it."""

    state: str = "off"
    path: str = ""
    messages: int = 0
    bytes: int = 0
    error: str = ""


@dataclass(frozen=True)
class LeaseState:
    """The excitation lease (ros/lease.py): its length [s of sim time] (0: no lease held),
    the sim time left on it [s] (None: none held), how often one expired, and the sim time
    [s] of the last expiry while no commander has set the excitation since (None: none)."""

    seconds: float = 0.0
    remaining: float | None = None
    expiries: int = 0
    expired_at: float | None = None


@dataclass(frozen=True)
class Condition:
    """The node's state besides its counters."""

    sim_time: float          # [s]
    distance: float          # [m] since the start, over all resets
    paused: bool
    fault: str | None        # the model failure, if any
    command_active: bool
    recording: RecordingState = RecordingState()
    lease: LeaseState = LeaseState()


def rejected_key(kind: str) -> str:
    """Diagnostics key of the count of rejected commands of ``kind`` (``rejected_too_large``)."""
    return f"rejected_{kind.replace('-', '_').replace(' ', '_')}"


def achieved_factor(then: Window, now: Window, physics_rate: float) -> float:
    """Sim seconds per wall second between two snapshots."""
    return (now.steps - then.steps) / physics_rate / max(now.wall - then.wall, 1e-9)


def diagnostic_status(stats: RunStats, then: Window, now: Window, settings: SimSettings,
                      condition: Condition, *, name: str, hardware_id: str) -> DiagnosticStatus:
    """The sim's DiagnosticStatus for the window ``then`` .. ``now``."""
    wall = max(now.wall - then.wall, 1e-9)
    achieved = achieved_factor(then, now, settings.physics_rate)
    target = settings.real_time_factor
    problems = [condition.fault] if condition.fault else []
    recording, lease = condition.recording, condition.lease
    if recording.state == "stopped":
        problems.append(f"recording stopped: {recording.error}")
    if now.overruns > then.overruns:
        problems.append(f"{now.overruns - then.overruns} step overruns")
    if now.rejected > then.rejected:
        problems.append(f"{now.rejected - then.rejected} commands rejected")
    running = not (condition.paused or condition.fault)
    if running and target > 0 and abs(achieved - target) > RTF_WARN_FRACTION * target:
        problems.append(f"real-time factor {achieved:.3f} instead of {target:g}")
    if lease.expired_at is not None:
        problems.append(f"excitation lease expired at sim time {lease.expired_at:.3f} s: "
                        "generator off")
    if condition.fault or recording.state == "stopped":
        level = DiagnosticStatus.ERROR
    else:
        level = DiagnosticStatus.WARN if problems else DiagnosticStatus.OK
    since_start = max(now.wall - stats.start_wall, 1e-9)
    latencies = then.latencies  # the window's publishes were recorded into its start snapshot
    values = {
        "sim_time": f"{condition.sim_time:.6f}", "steps": stats.steps,
        "wall_time": f"{now.wall - stats.start_wall:.6f}",
        "cpu_time": f"{now.cpu - stats.start_cpu:.6f}",
        "cpu_percent": f"{100.0 * (now.cpu - then.cpu) / wall:.2f}",
        "physics_rate": settings.physics_rate, "paused": condition.paused,
        "fault": condition.fault or "",
        "real_time_factor_target": target, "real_time_factor": f"{achieved:.4f}",
        "real_time_factor_total": f"{condition.sim_time / since_start:.4f}",
        "step_overruns": stats.overruns, "dropped_time": f"{stats.dropped_time:.6f}",
        "publishes": stats.publishes, "late_publishes": stats.late_publishes,
        "publish_latency_p99_ms": f"{1e3 * quantile(latencies, 0.99):.3f}",
        "publish_latency_max_ms": f"{1e3 * max(latencies, default=0.0):.3f}",
        "publish_latency_p50_total_ms": f"{1e3 * stats.latency_quantile(0.5):.1f}",
        "publish_latency_p99_total_ms": f"{1e3 * stats.latency_quantile(0.99):.1f}",
        "publish_latency_max_total_ms": f"{1e3 * stats.latency_max:.1f}",
        "commands_received": stats.commands, "commands_rejected": stats.rejected_total,
        **{rejected_key(kind): stats.rejected.get(kind, 0) for kind in REJECT_KINDS},
        "watchdog_timeouts": stats.watchdog_timeouts,
        "command_active": condition.command_active,
        "parameter_sets_refused": stats.refused_parameters, "resets": stats.resets,
        "model_failures": stats.model_failures, "auto_resets": stats.auto_resets,
        "auto_reset": settings.auto_reset,
        "distance": f"{condition.distance:.6f}",
        "recording": recording.state, "recording_path": recording.path,
        "recorded_messages": recording.messages, "recorded_bytes": recording.bytes,
        "recording_error": recording.error,
        "excitation_lease": f"{lease.seconds:g}",
        "excitation_lease_remaining": "" if lease.remaining is None else f"{lease.remaining:.3f}",
        "excitation_lease_expiries": lease.expiries,
        **{f"mode_share_{mode.name.lower()}": f"{share:.4f}"
           for mode, share in zip(Mode, shares(now.modes, then.modes))},
    }
    message = "; ".join(problems) or ("paused" if condition.paused else "running")
    return DiagnosticStatus(level=level, name=name, hardware_id=hardware_id, message=message,
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])


def status_line(then: Window, now: Window, settings: SimSettings, condition: Condition) -> str:
    """``sim T s | travelled D m, average V m/s | stick S% slip+ F% slip- B% flight L% | RTF R``
    (average: travel / sim time, the ``average_speed`` of docs/model.md; mode shares and the
    achieved real-time factor over the window since ``then``)."""
    achieved = achieved_factor(then, now, settings.physics_rate)
    speed = condition.distance / condition.sim_time if condition.sim_time > 0 else 0.0
    modes = " ".join(f"{MODE_LABELS[m]} {100 * s:.0f}%"
                     for m, s in zip(Mode, shares(now.modes, then.modes)))
    state = (" (paused)" if condition.paused
             else " (model failure: publishing the last state)" if condition.fault else "")
    return (f"sim {condition.sim_time:8.2f} s | travelled {condition.distance:7.3f} m, "
            f"average {speed:.3f} m/s | {modes} | RTF {achieved:.2f}{state}")
