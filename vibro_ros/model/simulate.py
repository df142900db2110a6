"""Headless runs: step a scenario from rest, keep the time history, summarize it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode, State
from vibro_ros.model.stepper import Stepper

# Columns of a trajectory (and of the CSV the run command writes), SI units, paper axes.
COLUMNS = ("t", "x", "y", "vx", "vy", "ax", "ay", "feet_x", "feet_z", "feet_vx", "mode",
           "normal_force", "friction_force", "friction_utilization", "leg1_length", "leg2_length",
           "leg1_force", "leg2_force", "excitation_x", "excitation_y", "work_in", "kinetic",
           "spring", "gravity", "damper_loss", "friction_loss", "impact_loss", "energy_residual")


def state_row(s: State) -> tuple[float, ...]:
    """One trajectory row in ``COLUMNS`` order."""
    e = s.energy
    return (s.t, s.x, s.y, s.vx, s.vy, s.ax, s.ay, s.feet_x, s.feet_z, s.feet_vx, int(s.mode),
            s.normal_force, s.friction_force, s.friction_utilization, s.leg_lengths[0],
            s.leg_lengths[1], s.leg_forces[0], s.leg_forces[1], s.excitation[0], s.excitation[1],
            e.work_in, e.kinetic, e.spring, e.gravity, e.damper_loss, e.friction_loss,
            e.impact_loss, e.residual)


@dataclass(frozen=True)
class Trajectory:
    """Time history of a run: ``data[:, COLUMNS.index(name)]``; row 0 is the initial state."""

    data: np.ndarray
    period: float
    final: State

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, COLUMNS.index(name)]


@dataclass(frozen=True)
class RunSummary:
    """Figures of a run (SI). mean_speed = (x(T) - x(0))/T; mode_share: fraction of steps
    ending in each mode; energy_residual: |ledger residual| / largest energy flow."""

    duration: float
    mean_speed: float
    distance: float
    max_abs_y: float
    max_vx: float
    max_abs_vy: float
    max_abs_ax: float
    max_abs_ay: float
    mode_share: dict[str, float]
    energy_residual: float
    energy_residual_joules: float
    events: int
    detached: bool

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def simulate(params: Params, duration: float, *, period: float = 1e-3,
             force: tuple[float, float] = (0.0, 0.0)) -> Trajectory:
    """Step ``params`` from rest for ``duration`` [s] with a constant external ``force`` [N]."""
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    stepper = Stepper(params, period)
    n = int(round(duration / period))
    rows = [state_row(stepper.state)]
    for _ in range(n):
        rows.append(state_row(stepper.step(force)))
    return Trajectory(np.array(rows), period, stepper.state)


def summarize(traj: Trajectory) -> RunSummary:
    """The run's headline figures."""
    t, x = traj["t"], traj["x"]
    duration = float(t[-1] - t[0])
    modes = traj["mode"][1:].astype(int)
    share = {m.name: float(np.count_nonzero(modes == m)) / max(len(modes), 1) for m in Mode}
    final = traj.final
    return RunSummary(
        duration=duration,
        mean_speed=float((x[-1] - x[0]) / duration),
        distance=float(x[-1] - x[0]),
        max_abs_y=float(np.max(np.abs(traj["y"]))),
        max_vx=float(np.max(traj["vx"])),
        max_abs_vy=float(np.max(np.abs(traj["vy"]))),
        max_abs_ax=float(np.max(np.abs(traj["ax"]))),
        max_abs_ay=float(np.max(np.abs(traj["ay"]))),
        mode_share=share,
        energy_residual=final.energy.relative_residual(),
        energy_residual_joules=final.energy.residual,
        events=int(np.count_nonzero(np.diff(traj["mode"]))),
        detached=share["FLIGHT"] > 0.0,
    )
