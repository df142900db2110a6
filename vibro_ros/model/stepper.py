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
from vibro_ros.model.kernel import (LF_A, LF_CV, LF_D, LF_FB, LF_P, LF_ROW, LF_S, LI_M, LI_MS,
                                    NLF, NLI, advance_lane, record_lane, start_lane, step_lane)
from vibro_ros.model.lanes import (OK_OUTCOME, Outcome, lane_parameters, outcome,
                                   rotor_commands, set_excitation_row, substeps)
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


_new = object.__new__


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

    Notes
    -----
    Built without the dataclasses' ``__init__`` (which sets each frozen field through
    ``object.__setattr__``; that was most of a ``step()`` call's cost); the records compare,
    hash and print as any other.
    """
    r = row.tolist()
    e = _new(EnergyLedger)
    e.__dict__.update(work_in=r[23], kinetic=r[24], spring=r[25], gravity=r[26],
                      damper_loss=r[27], friction_loss=r[28], impact_loss=r[29],
                      stop_loss=r[30], ground_loss=r[31], initial=r[41])
    n = int(r[42])
    s = _new(State)
    s.__dict__.update(t=r[0], x=r[1], y=r[2], vx=r[3], vy=r[4], ax=r[5], ay=r[6], feet_x=r[7],
                      feet_z=r[8], feet_vx=r[9], mode=_MODES[int(r[11])], normal_force=r[12],
                      friction_force=r[13], friction_utilization=r[14],
                      leg_lengths=(r[15], r[16]), leg_forces=(r[17], r[18]),
                      applied_force=(r[19], r[20]), external_force=(r[21], r[22]), energy=e,
                      events=int(r[37]), feet_vz=r[10], body_normal_force=r[32],
                      body_friction_force=r[33], body_contact=_BODY[int(r[34])],
                      leg_stops=(_STOPS[int(r[35])], _STOPS[int(r[36])]),
                      rotor_angle=tuple(r[43:43 + 2 * n:2]), rotor_speed=tuple(r[44:44 + 2 * n:2]))
    return s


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
        # The lane's packed rows (kernel.lane_views): one float and one int array, so that a
        # call passes two arrays; the named parts are views of them.
        self._F = np.zeros(NLF)
        self._I = np.zeros(NLI, dtype=np.int64)
        self._views()
        self._held = np.zeros(2)                # advance()'s held force
        self._P[:] = lane_parameters(params, self.period, float(event_tolerance))
        self.reset()

    def _views(self) -> None:
        self._S, self._A = self._F[LF_S:LF_A], self._F[LF_A:LF_P]
        self._P, self._row = self._F[LF_P:LF_FB], self._F[LF_ROW:LF_D]
        self._M = self._I[LI_M:LI_MS]

    def __getstate__(self) -> dict:
        # The named parts are views of the two rows: copies (deepcopy, pickle) rebuild them.
        return {k: v for k, v in self.__dict__.items() if k not in ("_S", "_A", "_P", "_row", "_M")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._views()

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
        P = self._P.copy()
        self._F[:] = 0.0       # state, work space and the carried forces
        self._I[:] = 0
        self._P[:] = P
        self._S[:4] = (x, y, vx, vy)
        if start_lane(self._F, self._I, 0.0, 0.0) == L.FLIGHT:
            raise SimulationError(f"the initial state (x={x}, y={y}, vx={vx}, vy={vy}) has no "
                                  "ground contact")
        if y + self.params.body_clearance < 0.0:
            raise SimulationError(f"the initial state (y={y}) puts the body's bottom below the floor")
        self._outcome = OK_OUTCOME
        record_lane(self._F, self._I, 0.0, 0.0)
        self._state = state_from_row(self._row)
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
        old = self.params.excitation
        self.params = self.params.replace(excitation=excitation)
        if excitation.model == "unbalanced" and old.model != "unbalanced":
            self._A[L.ROT_T0] = self.time   # the rotors (at rest) start here
        set_excitation_row(self._P, excitation)
        self._F[LF_CV] = 0.0   # the carried forces hold the old generator's

    def set_rotor_speed(self, speeds) -> None:
        """Command the unbalanced exciter's rotor speeds from the next step on.

        Parameters
        ----------
        speeds : float or sequence of float
            One speed [rad/s] for every rotor, or one per rotor; |speed| <= max_speed.

        Raises
        ------
        ValueError
            Without the unbalanced exciter, for a count that is neither 1 nor the rotors', or
            a speed that is not finite or past max_speed.
        """
        self._P[L.WC1:L.WC2 + 1] = rotor_commands(self.params, speeds)
        self._F[LF_CV] = 0.0   # the carried forces hold the old command's acceleration

    @property
    def rotor_command(self) -> tuple[float, ...]:
        """The unbalanced exciter's rotor speed commands [rad/s], one per rotor (() without)."""
        n = self.params.excitation.unbalanced.rotors if self.params.excitation.model == "unbalanced" else 0
        return tuple(float(w) for w in self._P[L.WC1:L.WC1 + n])

    def stop_rotors(self) -> None:
        """A jammed rotor: the unbalanced exciter's rotors stop where they stand, speeds and
        commands 0 from the next step on (their angles stay; the sensors' stuck_rotor fault)."""
        self._A[L.ROT_W1] = self._A[L.ROT_W2] = 0.0
        self._P[L.WC1:L.WC2 + 1] = 0.0
        self._F[LF_CV] = 0.0   # the carried forces hold the spinning rotors'

    @property
    def state(self) -> State:
        """State: the state after the last step (or the reset)."""
        if self._state is None:
            self._state = state_from_row(self._last)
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
        if step_lane(self._F, self._I, float(external_force[0]), float(external_force[1])) < 0:
            self._raise()
        if not record:
            self._state, self._last = None, self._row   # built from the row when asked for
            return None
        self._state = state_from_row(self._row)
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
        f = external_force
        if not (type(f) is tuple and len(f) == 2 and isinstance(f[0], float)
                and isinstance(f[1], float)):   # (fx, fy) floats, the node's call, go as they are
            f = np.asarray(f, dtype=float)
        if type(f) is tuple or f.shape == (2,):   # held: one-element arrays, no copies
            fx, fy = self._held[0:1], self._held[1:2]
            self._held[0], self._held[1] = f[0], f[1]
        elif f.shape == (n, 2):
            fx, fy = np.ascontiguousarray(f[:, 0]), np.ascontiguousarray(f[:, 1])
        else:
            raise ValueError(f"external_force must be (fx, fy) or shape ({n}, 2), "
                             f"got shape {f.shape}")
        rec = np.empty((n, L.NR))
        done = advance_lane(self._F, self._I, fx, fy, rec)
        if done:
            self._state, self._last = None, rec[done - 1].copy()   # the State when asked for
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
