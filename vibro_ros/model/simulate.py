"""Headless runs: step a scenario from rest, keep the time history, summarize it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode, State
from vibro_ros.model import layout
from vibro_ros.model.stepper import Chunk, Stepper

# Columns of a trajectory (and of the CSV the run command writes), SI units, paper axes. The
# feet's vertical state (feet_z, feet_vz), the floor's reaction on the body and the contact
# codes (body_contact: BodyContact, leg1_stop/leg2_stop: StopState) make flight, landings and
# stops auditable from the file alone; new columns go at the end so old indices keep.
COLUMNS = ("t", "x", "y", "vx", "vy", "ax", "ay", "feet_x", "feet_z", "feet_vx", "mode",
           "normal_force", "friction_force", "friction_utilization", "leg1_length", "leg2_length",
           "leg1_force", "leg2_force", "excitation_x", "excitation_y", "work_in", "kinetic",
           "spring", "gravity", "damper_loss", "friction_loss", "impact_loss", "energy_residual_joules",
           "feet_vz", "body_normal_force", "body_friction_force", "body_contact", "leg1_stop",
           "leg2_stop", "stop_loss", "ground_loss")


def state_row(s: State) -> tuple[float, ...]:
    """One trajectory row.

    Parameters
    ----------
    s : State
        The state.

    Returns
    -------
    tuple of float, length len(COLUMNS)
        Its values in ``COLUMNS`` order (SI units; codes as floats).
    """
    e = s.energy
    return (s.t, s.x, s.y, s.vx, s.vy, s.ax, s.ay, s.feet_x, s.feet_z, s.feet_vx, int(s.mode),
            s.normal_force, s.friction_force, s.friction_utilization, s.leg_lengths[0],
            s.leg_lengths[1], s.leg_forces[0], s.leg_forces[1], s.applied_force[0], s.applied_force[1],
            e.work_in, e.kinetic, e.spring, e.gravity, e.damper_loss, e.friction_loss,
            e.impact_loss, e.residual, s.feet_vz, s.body_normal_force, s.body_friction_force,
            int(s.body_contact), int(s.leg_stops[0]), int(s.leg_stops[1]), e.stop_loss,
            e.ground_loss)


def chunk_rows(chunk: Chunk) -> np.ndarray:
    """The rows of a :meth:`Stepper.advance` chunk.

    Parameters
    ----------
    chunk : Chunk
        n periods' ends.

    Returns
    -------
    ndarray, shape (n, len(COLUMNS))
        Rows in ``COLUMNS`` order, the same bits as :func:`state_row` of each period's State.
    """
    d, R = chunk.data, layout.R
    out = np.empty((len(d), len(COLUMNS)))
    for j, name in enumerate(COLUMNS):
        if name != "energy_residual_joules":
            out[:, j] = d[:, R[name]]
    col = {name: d[:, R[name]] for name in ("work_in", "kinetic", "spring", "gravity",
                                           "damper_loss", "friction_loss", "impact_loss",
                                           "stop_loss", "ground_loss")}
    # EnergyLedger.residual's order of operations: work_in - stored - dissipated.
    stored = col["kinetic"] + col["spring"] + col["gravity"]
    dissipated = (col["damper_loss"] + col["friction_loss"] + col["impact_loss"]
                  + col["stop_loss"] + col["ground_loss"])
    out[:, COLUMNS.index("energy_residual_joules")] = col["work_in"] - stored - dissipated
    return out


@dataclass(frozen=True)
class Trajectory:
    """Time history of a run.

    Attributes
    ----------
    data : ndarray, shape (n + 1, len(COLUMNS))
        One row per period end, row 0 the initial state; ``traj["x"]`` is the column ``x``
        (SI units, as ``COLUMNS``).
    period : float
        Physics period [s].
    final : State
        The state of the last row.
    """

    data: np.ndarray
    period: float
    final: State

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, COLUMNS.index(name)]


@dataclass(frozen=True)
class RunSummary:
    """Figures of a run (SI units; definitions in docs/model.md, "Figures of a run").

    Attributes
    ----------
    duration : float
        Simulated time [s].
    average_speed : float
        (x(T) - x(0))/T [m/s]: body travel over the whole run, start-up included (not
        ``mean_speed``, the steady walking speed of BatchResult).
    distance : float
        x(T) - x(0) [m].
    max_abs_y, max_vx, max_abs_vy : float
        Largest |y| [m], vx and |vy| [m/s] over the rows.
    max_abs_ax, max_abs_ay : float
        Largest |ax|, |ay| [m/s^2].
    mode_share : dict of str to float
        Fraction of steps ending in each Mode, by name [-].
    energy_residual : float
        |ledger residual| / largest energy flow at the end [-].
    energy_residual_joules : float
        The ledger residual itself [J].
    events : int
        Mode changes between consecutive rows.
    detached : bool
        Some step ended in FLIGHT.
    """

    duration: float
    average_speed: float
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
        """The fields by name.

        Returns
        -------
        dict
            Field name -> value (units as the attributes).
        """
        return dict(self.__dict__)


def simulate(params: Params, duration: float, *, period: float = 1e-3,
             external_force: tuple[float, float] = (0.0, 0.0)) -> Trajectory:
    """Step a parameter set from rest and keep the whole history in memory.

    Parameters
    ----------
    params : Params
        The parameter set.
    duration : float
        Simulated time [s], > 0.
    period : float
        Physics period [s].
    external_force : tuple of float, shape (2,)
        Constant (fx, fy) on the body [N], paper axes.

    Returns
    -------
    Trajectory
        round(duration/period) + 1 rows, the initial state first.

    Raises
    ------
    ValueError
        For a duration that is not a positive number of seconds.
    SimulationError, WellPosednessError
        As the Stepper raises them.
    """
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    stepper = Stepper(params, period)
    n = int(round(duration / period))
    rows = [state_row(stepper.state)]
    for _ in range(n):
        rows.append(state_row(stepper.step(external_force)))
    return Trajectory(np.array(rows), period, stepper.state)


class RunFigures:
    """The figures of a :class:`RunSummary`, accumulated block by block in constant memory.

    ``add`` rows (shape (n, len(COLUMNS)), in order; the first row is the initial state),
    then ``summary(final)``: the same bits as a summary of the whole history at once.
    """

    def __init__(self) -> None:
        self._first: np.ndarray | None = None
        self._last: np.ndarray | None = None
        self._max = {name: -math.inf for name in ("abs_y", "vx", "abs_vy", "abs_ax", "abs_ay")}
        self._modes = np.zeros(len(Mode), dtype=np.int64)
        self._events = 0
        self.rows = 0

    def add(self, rows: np.ndarray) -> None:
        """Fold rows into the figures.

        Parameters
        ----------
        rows : array_like, shape (n, len(COLUMNS))
            The next rows, in time order.
        """
        rows = np.atleast_2d(np.asarray(rows, dtype=float))
        if not len(rows):
            return
        col = {name: rows[:, COLUMNS.index(name)] for name in ("y", "vx", "vy", "ax", "ay", "mode")}
        for key, values in (("abs_y", np.abs(col["y"])), ("vx", col["vx"]),
                            ("abs_vy", np.abs(col["vy"])), ("abs_ax", np.abs(col["ax"])),
                            ("abs_ay", np.abs(col["ay"]))):
            self._max[key] = max(self._max[key], float(np.max(values)))
        modes = col["mode"]
        if self._last is not None:
            modes = np.concatenate(([self._last[COLUMNS.index("mode")]], modes))
        else:
            self._first = rows[0].copy()
        self._events += int(np.count_nonzero(np.diff(modes)))
        # Share over the steps: the initial state is no step.
        self._modes += np.bincount(modes[1:].astype(int), minlength=len(Mode))[:len(Mode)]
        self._last = rows[-1].copy()
        self.rows += len(rows)

    def summary(self, final: State) -> RunSummary:
        """The figures of the rows added so far.

        Parameters
        ----------
        final : State
            The state of the last row (its energy ledger gives the residuals).

        Returns
        -------
        RunSummary
            The figures; ValueError when no rows were added.
        """
        if self._first is None or self._last is None:
            raise ValueError("no rows added")
        t, x = COLUMNS.index("t"), COLUMNS.index("x")
        duration = float(self._last[t] - self._first[t])
        distance = float(self._last[x] - self._first[x])
        steps = max(int(self._modes.sum()), 1)
        share = {m.name: float(self._modes[m]) / steps for m in Mode}
        return RunSummary(
            duration=duration,
            average_speed=distance / duration if duration > 0 else math.nan,
            distance=distance,
            max_abs_y=self._max["abs_y"],
            max_vx=self._max["vx"],
            max_abs_vy=self._max["abs_vy"],
            max_abs_ax=self._max["abs_ax"],
            max_abs_ay=self._max["abs_ay"],
            mode_share=share,
            energy_residual=final.energy.relative_residual(),
            energy_residual_joules=final.energy.residual,
            events=self._events,
            detached=share["FLIGHT"] > 0.0,
        )


def summarize(traj: Trajectory) -> RunSummary:
    """The run's headline figures.

    Parameters
    ----------
    traj : Trajectory
        A run, e.g. from :func:`simulate`.

    Returns
    -------
    RunSummary
        Its figures.
    """
    figures = RunFigures()
    figures.add(traj.data)
    return figures.summary(traj.final)
