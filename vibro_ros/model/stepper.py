"""Real-time stepper: one lane of the compiled physics kernel (:mod:`vibro_ros.model.kernel`).

Each ``step()`` advances one fixed period (default 1 ms) and returns a :class:`State`;
``advance(n)`` advances ``n`` periods in one call and returns every period's end as arrays
(:class:`Chunk`), the fast path for headless runs and the node. Both are the same kernel
call, so they give the same bits.
"""

from __future__ import annotations

import numpy as np

from vibro_ros.exceptions import SimulationError, WellPosednessError
from vibro_ros.model import layout as L
from vibro_ros.model.analysis import check_period, check_well_posed
from vibro_ros.model.events import contact_mode
from vibro_ros.model.kernel import advance_lane, lane_work, record
from vibro_ros.model.physics import forces_at
from vibro_ros.model.lanes import (OK_OUTCOME, Outcome, lane_parameters, outcome,
                                   set_excitation_row, substeps)
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.state import BodyContact, EnergyLedger, Mode, State, StopState

EVENT_TOLERANCE = L.EVENT_TOLERANCE
MAX_EVENTS_PER_STEP = L.MAX_EVENTS_PER_STEP
_C = L.R
_MODES = tuple(Mode)
_STOPS = tuple(StopState)
_BODY = tuple(BodyContact)


class Chunk:
    """Periods advanced by one :meth:`Stepper.advance` call.

    Attributes
    ----------
    data : ndarray, shape (n, len(layout.RECORD))
        One row per period end, columns ``layout.RECORD`` (SI units, paper axes);
        ``chunk["x"]`` is the column ``x`` [m], shape (n,).
    outcome : Outcome
        How the chunk ended: the rows stop before a failed period.
    """

    __slots__ = ("data", "outcome")

    def __init__(self, data: np.ndarray, outcome: Outcome) -> None:
        self.data = data
        self.outcome = outcome

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, _C[name]]

    def __len__(self) -> int:
        return len(self.data)


def state_from_row(row) -> State:
    """The State of one record row.

    Parameters
    ----------
    row : ndarray, shape (len(layout.RECORD),)
        One row of a Chunk (SI units).

    Returns
    -------
    State
        The same values as Python floats and enums.
    """
    r = row.tolist()
    e = EnergyLedger(r[23], r[24], r[25], r[26], r[27], r[28], r[29], r[30], r[31])
    return State(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], _MODES[int(r[11])],
                 r[12], r[13], r[14], (r[15], r[16]), (r[17], r[18]), (r[19], r[20]),
                 (r[21], r[22]), e, int(r[37]), r[10], r[32], r[33], _BODY[int(r[34])],
                 (_STOPS[int(r[35])], _STOPS[int(r[36])]))


class Stepper:
    """Advances the suspension model in fixed periods (the real-time driver of the model).

    Parameters
    ----------
    params : Params
        The parameter set; refused with WellPosednessError if the rest state is not stable
        unless ``params.allow_unstable``.
    period : float
        Physics period [s] (default 1 ms), in (0, 0.1]; stiff contacts are sub-stepped
        inside it.
    event_tolerance : float
        Width [s] to which each switch instant is bracketed, in (0, 1e-9] (default
        EVENT_TOLERANCE; a convergence study may ask for less).

    Attributes
    ----------
    params : Params
        The parameter set in use (its excitation as last set).
    period : float
        Physics period [s].

    Raises
    ------
    WellPosednessError
        The rest state is not stable, or the period cannot resolve the fastest dynamics
        (unless ``params.allow_unstable``).
    ValueError
        For a period outside (0, 0.1] s or an event tolerance outside (0, 1e-9] s.
    """

    def __init__(self, params: Params, period: float = 1e-3,
                 event_tolerance: float = EVENT_TOLERANCE) -> None:
        if not (isinstance(period, (int, float)) and 0.0 < period <= 0.1):
            raise ValueError(f"period must be in (0, 0.1] s, got {period!r}")
        if not (isinstance(event_tolerance, (int, float)) and 0.0 < event_tolerance <= 1e-9):
            raise ValueError(f"event_tolerance must be in (0, 1e-9] s, got {event_tolerance!r}")
        step = period / substeps(params, period)      # what RK4 takes inside a period
        for report in (check_well_posed(params), check_period(params, step)):
            if not report.ok and not params.allow_unstable:
                raise WellPosednessError(report.message)
        self.params = params
        self.period = float(period)
        self._P = lane_parameters(params, self.period, float(event_tolerance))
        self._one_fx = np.zeros(1)
        self._one_fy = np.zeros(1)
        self._one = np.zeros((1, L.NR))
        self.reset()

    # ----------------------------------------------------------------- control
    def reset(self, *, x: float = 0.0, y: float = 0.0, vx: float = 0.0, vy: float = 0.0) -> State:
        """Back to rest, or to a body offset and velocity with the feet at rest.

        Parameters
        ----------
        x, y : float
            Body offset from rest [m].
        vx, vy : float
            Body velocity [m/s].

        Returns
        -------
        State
            The state at t = 0.

        Raises
        ------
        SimulationError
            When that state has no ground contact or puts the body's bottom below the floor.
        """
        self._S = np.zeros(L.NS)
        self._S[:4] = (x, y, vx, vy)
        self._M = np.zeros(L.NM, dtype=np.int64)
        self._A = np.zeros(L.NA)
        self._M[L.FEET] = contact_mode(0.0, self._S, self._M, self._P, self._A, 0.0, 0.0)
        if self._M[L.FEET] == L.FLIGHT:
            raise SimulationError(f"the initial state (x={x}, y={y}, vx={vx}, vy={vy}) has no "
                                  "ground contact")
        if y + self.params.body_clearance < 0.0:
            raise SimulationError(f"the initial state (y={y}) puts the body's bottom below the floor")
        self._outcome = OK_OUTCOME
        self._work = lane_work()
        F = np.array(forces_at(0.0, self._S, self._M, self._P, self._A, 0.0, 0.0))
        record(self._S, self._M, self._A, self._P, 0.0, 0.0, 0, self._one[0], np.empty(L.NS), F)
        self._state = state_from_row(self._one[0])
        return self._state

    def set_excitation(self, excitation: Excitation) -> None:
        """Replace the built-in generator from the next step on (the state stays as it is).

        Parameters
        ----------
        excitation : Excitation
            The new generator (forces [N], omega [rad/s], phase [rad]).
        """
        if not isinstance(excitation, Excitation):
            raise TypeError(f"excitation must be an Excitation, got {excitation!r}")
        self.params = self.params.replace(excitation=excitation)
        set_excitation_row(self._P, excitation)
        self._work[2][0] = 0.0   # the carried forces hold the old generator's

    @property
    def state(self) -> State:
        """State: the state after the last step (or the reset)."""
        if self._state is None:
            self._state = state_from_row(self._one[0])
        return self._state

    @property
    def s(self) -> np.ndarray:
        """Hybrid state, shape (NS,): the layout slots (x1, y1 [m], vx1, vy1 [m/s], xf, zf [m],
        vxf, vzf [m/s], energy quadratures [J]), as a row of ``BatchStepper.s`` and
        ``ReferenceResult.s``; a read-only view."""
        view = self._S.view()
        view.flags.writeable = False
        return view

    @property
    def mode(self) -> Mode:
        """The feet's contact mode after the last step."""
        return _MODES[int(self._M[L.FEET])]

    @property
    def time(self) -> float:
        """Simulated time [s]: an integer number of periods since the reset."""
        return int(self._M[L.STEPS]) * self.period

    @property
    def outcome(self) -> Outcome:
        """How the last step or advance ended (kind "ok" unless a period failed)."""
        return self._outcome

    @property
    def substeps(self) -> int:
        """RK4 sub-steps per period (more than one where stiff stops need them)."""
        return int(self._P[L.NSUB])

    def step(self, external_force: tuple[float, float] = (0.0, 0.0), *,  # noqa: F811
             record: bool = True) -> State | None:
        """Advance one period.

        Parameters
        ----------
        external_force : tuple of float, shape (2,)
            (fx, fy) [N] on the body (paper axes), held over the period, added to the
            generator.
        record : bool
            Build the State (False: skip it, the fast path when only the last one is read).

        Returns
        -------
        State or None
            The state at the period's end (None when ``record`` is False).

        Raises
        ------
        SimulationError
            The period failed (``.outcome`` says how); the stepper is left as it was.
        """
        self._one_fx[0] = external_force[0]
        self._one_fy[0] = external_force[1]
        if advance_lane(self._S, self._M, self._A, self._P, self._one_fx, self._one_fy,
                        self._one, *self._work) != 1:
            self._raise()
        if not record:
            self._state = None   # built from the record row when asked for
            return None
        self._state = state_from_row(self._one[0])
        return self._state

    def advance(self, n: int, external_force=(0.0, 0.0)) -> Chunk:
        """Advance ``n`` periods in one call (the same bits as ``n`` calls of :meth:`step`).

        Parameters
        ----------
        n : int
            Number of periods, >= 0.
        external_force : array_like, shape (2,) or (n, 2)
            (fx, fy) [N] held throughout, or one force per period.

        Returns
        -------
        Chunk
            The periods' ends, shape (m, len(layout.RECORD)) with m <= n: a failed period
            ends the chunk early (``chunk.outcome``, also ``self.outcome``) without raising.

        Raises
        ------
        ValueError
            For n < 0 or a force of another shape.
        """
        n = int(n)
        if n < 0:
            raise ValueError(f"n must be >= 0 periods, got {n!r}")
        f = np.asarray(external_force, dtype=float)
        if f.shape == (2,):
            fx, fy = np.full(n, f[0]), np.full(n, f[1])
        elif f.shape == (n, 2):
            fx, fy = np.ascontiguousarray(f[:, 0]), np.ascontiguousarray(f[:, 1])
        else:
            raise ValueError(f"external_force must be (fx, fy) or shape ({n}, 2), "
                             f"got shape {f.shape}")
        rec = np.empty((n, L.NR))
        done = advance_lane(self._S, self._M, self._A, self._P, fx, fy, rec, *self._work)
        if done:
            self._state = state_from_row(rec[done - 1])
        if done < n:
            self._set_outcome()
        return Chunk(rec[:done], self._outcome)

    def _set_outcome(self) -> None:
        code = int(self._M[L.OUTCOME])
        self._outcome = outcome(code, self._A[L.FAIL_T], int(self._M[L.FEET]))
        self._M[L.OUTCOME] = L.OK   # the stepper stays usable as it was before that period

    def _raise(self) -> None:
        self._set_outcome()
        exc = SimulationError(self._outcome.message)
        exc.outcome = self._outcome
        raise exc


__all__ = ["Stepper", "Chunk", "state_from_row", "EVENT_TOLERANCE", "MAX_EVENTS_PER_STEP"]
