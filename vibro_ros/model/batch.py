"""Batch stepper: many parameter sets ("lanes") advanced in parallel by the physics kernel.

Each lane is the very same compiled code as :class:`vibro_ros.model.stepper.Stepper`
(:func:`vibro_ros.model.kernel.step_period`), so a lane reproduces the single stepper bit for
bit, events included; lanes run in parallel over the cores (numba ``prange``). A lane that the
single stepper would stop with an error is frozen at the start of the period it failed in
and reported in ``status`` / ``outcomes``, never raising.

Array orientation, as everywhere in the model: one row per lane, sample or period, the last
axis the slots (``s``: (lanes, layout.NS), like ``ReferenceResult.s`` (times, NS) and
``Stepper.s`` (NS,)). Inside, each lane's state, parameters and work space are packed
into one float64 and one int64 row (:func:`vibro_ros.model.kernel.lane_views`), so that a
lane's period touches one contiguous block of memory; ``s`` and ``P`` are views of them.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Callable, Sequence

import numba
import numpy as np

from vibro_ros.exceptions import WellPosednessError
from vibro_ros.model import layout as L
from vibro_ros.model.analysis import check_period, check_well_posed
from vibro_ros.model.batch_result import BatchResult, window_steps
from vibro_ros.model.kernel import (LF_A, LF_FB, LF_P, LF_S, LI_M, LI_MS, NLF, NLI,
                                    advance_lanes, record_lanes, run_lanes, start_lane)
from vibro_ros.model.lanes import OK_OUTCOME, Outcome, lane_parameters, outcome, substeps
from vibro_ros.model.params import Params
from vibro_ros.model.state import ENERGY_FLOOR

# Kernel calls in run(): at most _RUN_CALLS (progress is reported between calls), each of at
# least _CALL_WORK lane-periods: a parallel call waits for every thread to wake and finish,
# which on a loaded machine can take a scheduler time slice, so short calls cost more than
# their work (a 10,000-lane sweep in chunks of 256 lanes made 4,000 calls).
_RUN_CALLS = 100
_CALL_WORK = 200_000
# A call of fewer lane-periods runs on one thread: waking the other threads and waiting for
# them costs more than they save there (measured, 1 lane x 1000 periods under load: 85,000
# lane-steps/s on 2 threads, 2,060,000 on 1).
_PARALLEL_WORK = 20_000


@contextmanager
def _threads_for(work: int):
    """Run the kernel calls inside on one thread when ``work`` (lane-periods per call) is
    small, on numba's threads otherwise (the setting is restored after)."""
    if work >= _PARALLEL_WORK:
        yield
        return
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


class BatchStepper:
    """Advances ``len(params)`` independent parameter sets in fixed periods, in parallel.

    Parameters
    ----------
    params : sequence of Params
        The lanes' parameter sets (any mix of massless and massive feet).
    period : float
        Physics period [s], as for Stepper.
    allow_invalid : bool
        A lane without a stable rest state (and not ``allow_unstable``) is frozen and
        reported in ``status`` instead of raising WellPosednessError.

    Attributes
    ----------
    n : int
        Number of lanes.
    params : list of Params
        The lanes' parameter sets.
    period : float
        Physics period [s].
    P : ndarray, shape (n, layout.NP)
        The lanes' kernel parameters (rows named in ``layout.P_NAMES``).

    Raises
    ------
    WellPosednessError
        A lane has no stable rest state (unless ``allow_invalid`` or its ``allow_unstable``).
    ValueError, TypeError
        For a period outside (0, 0.1] s, no lanes, or an entry that is not a Params.

    Notes
    -----
    The per-lane properties (``s``, ``mode``, ``valid``, ``status``, ``outcomes``, ...) have
    one row or entry per lane, in the order of ``params``.
    """

    def __init__(self, params: Sequence[Params], period: float = 1e-3, *,
                 allow_invalid: bool = False) -> None:
        if not (isinstance(period, (int, float)) and 0.0 < period <= 0.1):
            raise ValueError(f"period must be in (0, 0.1] s, got {period!r}")
        params = list(params)
        if not params:
            raise ValueError("params must hold at least one parameter set")
        self.params = params
        self.period = float(period)
        self.n = len(params)
        refused: dict[int, str] = {}
        self._F = np.zeros((self.n, NLF))
        self._I = np.zeros((self.n, NLI), dtype=np.int64)
        rows = self._F[:, LF_P:LF_FB]
        for j, p in enumerate(params):
            if not isinstance(p, Params):
                raise TypeError(f"params[{j}] must be a Params, got {p!r}")
            step = self.period / substeps(p, self.period)
            for report in (check_well_posed(p), check_period(p, step)):
                if not report.ok and not p.allow_unstable:
                    if not allow_invalid:
                        raise WellPosednessError(f"lane {j}: {report.message}")
                    refused.setdefault(j, report.message)
            rows[j] = lane_parameters(p, self.period)
        self._views()
        self._refused = refused
        self.count_liftoffs_from = 0.0
        self.reset()

    def _views(self) -> None:
        self.P = self._F[:, LF_P:LF_FB]     # the lanes' parameter rows, a view
        self._S, self._A = self._F[:, LF_S:LF_A], self._F[:, LF_A:LF_P]
        self._M = self._I[:, LI_M:LI_MS]

    def __getstate__(self) -> dict:
        # The named parts are views of the lanes' rows: copies (deepcopy, pickle) rebuild them.
        return {k: v for k, v in self.__dict__.items() if k not in ("P", "_S", "_A", "_M")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._views()

    # ----------------------------------------------------------------- control
    def reset(self) -> None:
        """All lanes back to rest at t = 0 (lanes refused at load stay invalid)."""
        self._steps = 0
        P = self.P.copy()
        self._F[:] = 0.0
        self._I[:] = 0
        self.P[:] = P
        for j in range(self.n):
            if j in self._refused:
                self._M[j, L.OUTCOME] = -1
            else:
                start_lane(self._F[j], self._I[j], 0.0, 0.0)
        self.count_liftoffs_from = 0.0

    def set_external_force(self, fx, fy) -> None:
        """Set a constant external force on each body, from the next step on.

        Parameters
        ----------
        fx, fy : float or array_like, shape (n,)
            Forward and upward force on each lane's body [N] (paper axes).
        """
        self.P[:, L.FX] = fx
        self.P[:, L.FY] = fy

    @property
    def count_liftoffs_from(self) -> float:
        """float: lift-offs before this time [s] are not counted in ``liftoffs``."""
        return self._lift_from

    @count_liftoffs_from.setter
    def count_liftoffs_from(self, t: float) -> None:
        self._lift_from = float(t)
        if hasattr(self, "_A"):
            self._A[:, L.LIFT_FROM] = t

    @property
    def time(self) -> float:
        """float: simulated time [s] (an integer number of periods)."""
        return self._steps * self.period

    @property
    def s(self) -> np.ndarray:
        """Hybrid states, shape (n, NS): lane j is row j, columns the layout slots (x1, y1 [m],
        vx1, vy1 [m/s], xf, zf [m], vxf, vzf [m/s], energy quadratures [J]); a read-only view."""
        view = self._S.view()
        view.flags.writeable = False
        return view

    @property
    def mode(self) -> np.ndarray:
        """ndarray of int64, shape (n,): the feet's Mode codes (a view)."""
        return self._M[:, L.FEET]

    @property
    def valid(self) -> np.ndarray:
        """ndarray of bool, shape (n,): True where the lane has run without failure."""
        return self._M[:, L.OUTCOME] == L.OK

    @property
    def liftoffs(self) -> np.ndarray:
        """ndarray, shape (n,): lift-offs into flight since ``count_liftoffs_from``."""
        return self._M[:, L.LIFTOFFS]

    @property
    def events(self) -> np.ndarray:
        """ndarray, shape (n,): mode switches (feet, stops, floor) per lane since the reset."""
        return self._M[:, L.EVENTS]

    @property
    def jump_loss(self) -> np.ndarray:
        """ndarray, shape (n,): impact losses booked so far [J]."""
        return self._A[:, L.IMPACT]

    @property
    def outcomes(self) -> list[Outcome]:
        """list of Outcome, length n: kind "ok", a failure kind, or "invalid" (refused)."""
        out = []
        for j in range(self.n):
            code = int(self._M[j, L.OUTCOME])
            if code < 0:
                out.append(Outcome("invalid", math.nan, self._refused[j]))
            elif code == L.OK:
                out.append(OK_OUTCOME)
            else:
                out.append(outcome(code, self._A[j, L.FAIL_T], int(self._M[j, L.FEET])))
        return out

    @property
    def status(self) -> list[str]:
        """list of str, length n: "ok", or why the lane stopped (its Outcome's message)."""
        return ["ok" if o.ok else o.message for o in self.outcomes]

    # -------------------------------------------------------------------- step
    def step(self, n_steps: int = 1) -> None:
        """Advance every valid lane by some periods (lanes in parallel).

        Parameters
        ----------
        n_steps : int
            Number of periods; a lane that fails stops at the start of its failed period.
        """
        with _threads_for(self.n * int(n_steps)):
            advance_lanes(self._F, self._I, int(n_steps))
        self._steps += int(n_steps)

    # ------------------------------------------------------------------ output
    def output(self) -> dict[str, np.ndarray]:
        """Per-lane quantities of the current state (SI units, paper axes).

        Returns
        -------
        dict of str to ndarray, shape (n,)
            Every column of layout.RECORD (x, y [m], vx, vy [m/s], feet_x, feet_z [m],
            feet_vx (0 in STICK), feet_vz [m/s], mode, normal_force, friction_force [N], the
            energy ledger terms [J] ...) plus the ledger's ``residual`` [J] and
            ``relative_residual`` [-].
        """
        rec = np.empty((self.n, L.NR))
        with np.errstate(all="ignore"):
            record_lanes(self._F, self._I, rec)
        out = {name: rec[:, i].copy() for i, name in enumerate(L.RECORD)}
        out["mode"] = self.mode.copy()
        stored = out["kinetic"] + out["spring"] + out["gravity"]
        lost = (out["damper_loss"] + out["friction_loss"] + out["impact_loss"] + out["stop_loss"]
                + out["ground_loss"])
        work = out["work_in"]
        residual = work - stored - lost
        scale = np.maximum.reduce([np.abs(work), lost, np.abs(out["kinetic"]),
                                   np.abs(out["spring"]), np.abs(out["gravity"]),
                                   np.full_like(work, ENERGY_FLOOR)])
        out["residual"] = residual
        with np.errstate(all="ignore"):
            out["relative_residual"] = np.abs(residual) / scale
        return out

    # --------------------------------------------------------------------- run
    def run(self, duration: float, transient: float = 0.0, *,
            progress: Callable[[int, int], None] | None = None) -> BatchResult:
        """Reset, step every lane and summarize the window after the transient.

        Parameters
        ----------
        duration : float
            Simulated time from rest [s], > 0.
        transient : float
            Time left out of the figures [s], in [0, duration).
        progress : callable, optional
            ``progress(done, total)`` in periods, called about a hundred times.

        Returns
        -------
        BatchResult
            The figures per lane. The mean speed is measured over a whole number of
            excitation periods inside the window where the excitation is periodic
            (:func:`window_steps`); maxima and mode shares are sampled at every period end
            in the window.

        Raises
        ------
        ValueError
            For a duration or transient out of range.
        """
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
        if not (isinstance(transient, (int, float)) and 0.0 <= transient < duration):
            raise ValueError(f"transient must be in [0, duration) s, got {transient!r}")
        self.reset()
        n_total = int(round(duration / self.period))
        n_tr = int(round(transient / self.period))
        if n_total <= n_tr:
            raise ValueError(f"duration {duration!r} s leaves no period after the transient")
        self.count_liftoffs_from = n_tr * self.period
        P = self.P
        rotors = P[:, L.EXM] != 0.0   # the unbalanced exciter: periodic at its rotors' speeds
        w = window_steps(np.where(rotors, np.abs(P[:, L.WC1]), P[:, L.XW]),
                         np.where(rotors, np.abs(P[:, L.WC2]), P[:, L.YW]),
                         np.where(rotors, 1.0, P[:, L.XA]), np.where(rotors, 1.0, P[:, L.YA]),
                         n_total - n_tr, self.period)
        end_at = (n_tr + w).astype(np.int64)
        stats = np.empty((self.n, 10))
        stats[:, 0] = self._S[:, 4]
        stats[:, 1] = np.nan
        stats[:, 2], stats[:, 3], stats[:, 4] = np.inf, -np.inf, -np.inf
        stats[:, 5:] = 0.0
        every = max(1, n_total // _RUN_CALLS, -(-_CALL_WORK // self.n))
        k = 0
        with _threads_for(self.n * every):
            while k < n_total:
                k_next = min(n_total, k + every)
                run_lanes(self._F, self._I, k, k_next, n_tr, end_at, stats)
                self._steps = k = k_next
                if progress is not None:
                    progress(k, n_total)
        out = self.output()
        return BatchResult.build(self.period, self.valid, self.status, self.liftoffs,
                                 stats[:, 0], stats[:, 1], w, stats[:, 2], stats[:, 3],
                                 stats[:, 4], stats[:, 5], stats[:, 6:].T / (n_total - n_tr),
                                 out, duration, transient)


__all__ = ["BatchStepper", "BatchResult", "window_steps"]
