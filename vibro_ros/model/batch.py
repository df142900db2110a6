"""Batch stepper: many parameter sets ("lanes") advanced at once with numpy arrays.

The same physics and the same algorithm as :class:`vibro_ros.model.stepper.Stepper`, lane by
lane: a fixed period; one classical RK4 step over the rest of the period in the current
mode; a mode switch located by the Illinois method on RK4 sub-steps from the segment's start
to the same ``EVENT_TOLERANCE``; the state taken at the bracket's far side; the transition
rules of :meth:`SuspensionDynamics.transition` (called for the switching lane, so they are
the very same code); the same limit on switches per period and the same bottoming-out check.

Vectorization by masking: every lane integrates to the period end; lanes whose switching
functions crossed are re-integrated from the segment start to their own switch instant
(root finding runs on all crossing (lane, function) pairs at once), switch mode, and go
round again from there. The kernels (batch_kernel) mirror ``SuspensionDynamics`` operation for
operation, so a lane reproduces the single stepper to rounding (bit for bit on IEEE
hardware, see test/model/test_batch.py).

A lane that the single stepper would stop with an error (Painleve slip, bottoming out, an
undefined flight, a non-finite state) is frozen and reported in ``status``, never raising.
State layout: ``S[i, lane]`` with the rows of ``dynamics`` (x1, y1, vx1, vy1, xf, zf, vxf,
vzf, work_in, damper_loss, friction_loss).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from vibro_ros.exceptions import SimulationError, WellPosednessError
from vibro_ros.model.analysis import check_period, check_well_posed
from vibro_ros.model.batch_kernel import ROWS, R, Lanes, excitation, forces, switching
from vibro_ros.model.batch_kernel import find_switch as kfind_switch
from vibro_ros.model.batch_kernel import rk4 as krk4
from vibro_ros.model.dynamics import (CONTACT_TOLERANCE, STATE_SIZE, SWITCH_NAMES,
                                      SuspensionDynamics)
from vibro_ros.model.params import Params
from vibro_ros.model.state import ENERGY_FLOOR, Mode
from vibro_ros.model.stepper import MAX_EVENTS_PER_STEP, find_switch, rk4

# Below this many crossing (lane, function) pairs in a pass, switches are located per pair with
# the single stepper's scalar code (identical arithmetic; numpy's per-call overhead would
# dominate such small arrays).
SCALAR_PAIRS = 10


class BatchStepper:
    """Advances ``len(params)`` independent parameter sets in fixed periods, vectorized.

    Parameters
    ----------
    params : the lanes' parameter sets (any mix of massless and massive feet).
    period : physics period [s], as for Stepper.
    allow_invalid : a lane without a stable rest state (and not ``allow_unstable``) is frozen
        and reported in ``status`` instead of raising WellPosednessError.

    Attributes: ``S`` (STATE_SIZE, n) state; ``mode`` (n,) Mode codes; ``valid`` (n,) bool;
    ``status`` list of "ok" or the reason a lane stopped; ``time`` [s].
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
        self.status = ["ok"] * self.n
        self._dyn: list[SuspensionDynamics] = []
        P = np.zeros((len(ROWS), self.n))
        for j, p in enumerate(params):
            if not isinstance(p, Params):
                raise TypeError(f"params[{j}] must be a Params, got {p!r}")
            for report in (check_well_posed(p), check_period(p, self.period)):
                if not report.ok and not p.allow_unstable:
                    if not allow_invalid:
                        raise WellPosednessError(f"lane {j}: {report.message}")
                    if self.status[j] == "ok":
                        self.status[j] = report.message
            dyn = SuspensionDynamics(p)
            self._dyn.append(dyn)
            geo, ex = dyn.geometry, dyn.excitation
            values = dict(m1=p.m1, g=p.g, k1=p.k1, k2=p.k2, c1=p.c1, c2=p.c2, mu_s=p.mu_s,
                          mu_k=p.mu_k, mf=p.foot_mass, a0x=geo.a0x, b0x=geo.b0x, h=geo.h,
                          l10=geo.l10, l20=geo.l20, p1=geo.p1, p2=geo.p2,
                          xa=ex.x.amplitude, xw=ex.x.omega, xp=ex.x.phase, xo=ex.x.offset,
                          ya=ex.y.amplitude, yw=ex.y.omega, yp=ex.y.phase, yo=ex.y.offset,
                          um=CONTACT_TOLERANCE * p.m1 * p.g)
            for name, value in values.items():
                P[R[name], j] = value
        self.P = P
        self.massless = P[R["mf"]] == 0.0
        # Rounding of the preload balance, measured as SuspensionDynamics measures it (the same
        # arithmetic), so that the rest state is an exact fixed point in every lane.
        self._shifted = False
        rest = Lanes(P, np.arange(self.n), np.zeros(self.n, dtype=np.int64),
                      np.full((2, self.n), np.nan), self.massless, {}, False)
        FHV = forces(rest, np.zeros((STATE_SIZE, self.n)))[0]
        P[R["rx"]] = FHV[0]
        P[R["ry"]] = FHV[1] - P[R["m1"]] * P[R["g"]]
        self._load_status = tuple(self.status)
        self.set_external(0.0, 0.0)
        self.reset()

    # ----------------------------------------------------------------- control
    def reset(self) -> None:
        """All lanes back to rest at t = 0 (lanes refused at load stay invalid)."""
        self._steps = 0
        self.S = np.zeros((STATE_SIZE, self.n))
        self.mode = np.zeros(self.n, dtype=np.int64)
        self.shape_l = np.full((2, self.n), np.nan)
        self._shapes: list = [None] * self.n
        self.jump_loss = np.zeros(self.n)
        self.G = np.zeros((3, self.n))
        self.g_valid = np.zeros(self.n, dtype=bool)
        self.liftoffs = np.zeros(self.n, dtype=np.int64)
        self.status = list(self._load_status)
        self.valid = np.array([s == "ok" for s in self.status])
        for j, dyn in enumerate(self._dyn):
            if self.valid[j]:
                self.mode[j] = int(dyn.contact_mode(0.0, [0.0] * STATE_SIZE, 0.0, 0.0))
        self._errors: dict[int, str] = {}
        self._S_start = self.S
        self.count_liftoffs_from = 0.0

    def set_external(self, fx, fy) -> None:
        """Constant external force on each body [N] (scalars or (n,) arrays), paper axes."""
        self.P[R["fx"]] = fx
        self.P[R["fy"]] = fy
        self._shifted = bool(np.any(self.P[[R["xo"], R["yo"], R["fx"], R["fy"]]]))

    @property
    def time(self) -> float:
        """Simulated time [s] (an integer number of periods)."""
        return self._steps * self.period

    def _lanes(self, idx: np.ndarray | None) -> Lanes:
        shifted = self._shifted
        if idx is None:
            return Lanes(self.P, np.arange(self.n), self.mode, self.shape_l, self.massless,
                          self._errors, shifted)
        return Lanes(self.P[:, idx], idx, self.mode[idx], self.shape_l[:, idx],
                      self.massless[idx], self._errors, shifted)

    # -------------------------------------------------------------------- step
    def step(self, n_steps: int = 1) -> None:
        """Advance every valid lane by ``n_steps`` periods."""
        for _ in range(n_steps):
            self._step()

    def _step(self) -> None:
        t_end = (self._steps + 1) * self.period
        t_lane = np.full(self.n, self._steps * self.period)
        events = np.zeros(self.n, dtype=np.int64)
        self._S_start = self.S.copy()    # a lane stopped in this period goes back to it
        todo = None if self.valid.all() else np.flatnonzero(self.valid)
        while todo is None or todo.size:
            idx = np.arange(self.n) if todo is None else todo
            t0 = t_lane[idx]
            h = t_end - t0
            if not (h > 0.0).all():
                idx, t0, h = idx[h > 0.0], t0[h > 0.0], h[h > 0.0]
                todo = idx
                if not idx.size:
                    break
            L = self._lanes(todo)
            S0 = self.S[:, idx]
            # The first pass of a period starts every lane at the same instant.
            t_arg = t0[0] if todo is None else t0
            S1 = krk4(L, t_arg, S0, h)
            capped = events[idx] >= MAX_EVENTS_PER_STEP
            if capped.any():
                # The single stepper stops such a run (chattering), the state as it was.
                for j in idx[capped]:
                    self._stop(int(j), f"chattering: {MAX_EVENTS_PER_STEP} mode switches within "
                               f"one period at t = {t_lane[j]:.9f} s (now "
                               f"{Mode(int(self.mode[j])).name}); set foot_mass > 0 or lower "
                               "the excitation")
            stale = ~self.g_valid[idx]
            g0 = self.G[:, idx]
            if stale.any():
                sub = np.flatnonzero(stale)
                Ls = L.take(sub)
                g0[:, sub] = switching(Ls, S0[:, sub], forces(Ls, S0[:, sub]))
            g1 = switching(L, S1, forces(L, S1))
            # A mode ends when a switching function goes from >= 0 to < 0 (as in Stepper).
            crossed = (g0 >= 0.0) & (g1 < 0.0) & ~capped
            hit = crossed.any(axis=0)
            done = ~hit & ~capped
            dj = idx[done]
            self.S[:, dj] = S1[:, done]
            self.G[:, dj] = g1[:, done]
            self.g_valid[dj] = True
            t_lane[dj] = t_end
            if not hit.any():
                break
            pos = np.flatnonzero(hit)
            todo = self._switch(L, idx, pos, t0[pos], S0[:, pos], h[pos], g0[:, pos],
                                g1[:, pos], crossed[:, pos], t_lane, events)
        self._steps += 1
        self._check(t_end)

    def _switch(self, L: Lanes, idx, pos, t0, S0, h, g0, g1, crossed, t_lane, events):
        """Locate and apply the first switch of the lanes ``idx[pos]``; returns those still to
        finish the period."""
        rows, cols = np.nonzero(crossed)          # the crossing (function, lane) pairs
        lanes = idx[pos]
        if rows.size < SCALAR_PAIRS:
            theta = np.array([self._scalar_switch(int(lanes[c]), t0[c], S0[:, c], r, g0[r, c],
                                                  g1[r, c], h[c]) for r, c in zip(rows, cols)])
        else:
            theta = kfind_switch(L.take(pos[cols]), t0[cols], S0[:, cols], rows,
                                 g0[rows, cols], g1[rows, cols], h[cols])
        best = np.full((3, pos.size), math.inf)
        best[rows, cols] = theta
        best_i = np.argmin(best, axis=0)
        best_h = np.minimum(h, best[best_i, np.arange(pos.size)])
        if pos.size < SCALAR_PAIRS:
            S_ev = np.array([self._scalarkrk4(int(j), t0[k], S0[:, k], best_h[k])
                             for k, j in enumerate(lanes)]).T
        else:
            S_ev = krk4(L.take(pos), t0, S0, best_h)
        t_ev = t0 + best_h
        keep = []
        for k, j in enumerate(lanes):
            j = int(j)
            events[j] += 1
            t_lane[j] = t_ev[k]
            self.g_valid[j] = False
            mode = Mode(int(self.mode[j]))
            name = SWITCH_NAMES[mode][int(best_i[k])]
            fx, fy = float(self.P[R["fx"], j]), float(self.P[R["fy"], j])
            try:
                new, s, shape, loss = self._dyn[j].transition(
                    float(t_ev[k]), S_ev[:, k].tolist(), mode, name, fx, fy, self._shapes[j])
            except SimulationError as exc:
                self._stop(j, str(exc))
                continue
            if new is Mode.FLIGHT and name == "liftoff" and t_ev[k] >= self.count_liftoffs_from:
                self.liftoffs[j] += 1
            self.S[:, j] = s
            self.mode[j] = int(new)
            shape = shape if new is Mode.FLIGHT else None
            self._shapes[j] = shape
            self.shape_l[:, j] = (shape.l1, shape.l2) if shape is not None else (np.nan, np.nan)
            self.jump_loss[j] += loss
            keep.append(j)
        return np.array(keep, dtype=np.int64)

    def _scalarrates(self, j: int):
        """Lane ``j``'s derivative as the single stepper binds it (for scalar fallbacks)."""
        dyn, mode, shape = self._dyn[j], Mode(int(self.mode[j])), self._shapes[j]
        fx, fy = float(self.P[R["fx"], j]), float(self.P[R["fy"], j])
        return lambda t, s: dyn.derivative(t, s, mode, fx, fy, shape)

    def _scalarkrk4(self, j: int, t0: float, s0: np.ndarray, h: float) -> list[float]:
        try:
            return rk4(self._scalarrates(j), float(t0), s0.tolist(), float(h))
        except SimulationError as exc:
            self._errors.setdefault(j, str(exc))
            return [math.nan] * STATE_SIZE

    def _scalar_switch(self, j: int, t0: float, s0: np.ndarray, row: int, g_lo: float,
                       g_hi: float, h: float) -> float:
        """Switch instant of one (lane, function) pair with the single stepper's own code."""
        dyn, mode, shape = self._dyn[j], Mode(int(self.mode[j])), self._shapes[j]
        fx, fy = float(self.P[R["fx"], j]), float(self.P[R["fy"], j])
        fun = self._scalarrates(j)
        s0, t0 = s0.tolist(), float(t0)

        def g(theta: float) -> float:
            return dyn.switching(t0 + theta, rk4(fun, t0, s0, theta), mode, fx, fy, shape)[row]
        try:
            return find_switch(g, float(g_lo), float(g_hi), float(h))
        except SimulationError as exc:
            self._errors.setdefault(j, str(exc))
            return float(h)

    def _check(self, t_end: float) -> None:
        """Stop lanes the single stepper would stop: errors met while stepping, bottoming out,
        non-finite states."""
        for j, why in self._errors.items():
            self._stop(j, why)
        self._errors.clear()
        S = self.S
        with np.errstate(invalid="ignore"):
            bottom = self.valid & (S[1] - S[5] + self.P[R["h"]] <= 0.0)
            broken = self.valid & ~np.isfinite(S).all(axis=0)
        for j in np.flatnonzero(bottom | broken):
            why = ("the suspension bottomed out (hinge D reached the feet's hinge line)"
                   if bottom[j] else "the state became non-finite")
            self._stop(int(j), why)

    def _stop(self, j: int, why: str) -> None:
        """Freeze lane ``j`` at the start of the period it failed in (as Stepper raises)."""
        if self.valid[j]:
            self.valid[j] = False
            self.S[:, j] = self._S_start[:, j]
            self.status[j] = f"t = {self.time:.6f} s: {why}"

    # ------------------------------------------------------------------ output
    def output(self) -> dict[str, np.ndarray]:
        """Per-lane quantities of the current state (SI, paper axes): x, y, vx, vy, feet_x,
        feet_z, feet_vx (0 in STICK), mode, normal_force, friction_force and the energy ledger
        terms (work_in, kinetic, spring, gravity, damper_loss, friction_loss, impact_loss,
        residual, relative_residual)."""
        L = self._lanes(None)
        S = self.S
        with np.errstate(all="ignore"):
            F = forces(L, S, excitation(L, self.time))
            mf = L.mf
            kinetic = 0.5 * L.m1 * (S[2] * S[2] + S[3] * S[3]) + 0.5 * mf * (S[6] * S[6] + S[7] * S[7])
            d1, d2 = L.l10 - F[4][0], L.l20 - F[4][1]
            spring = L.p1 * d1 + 0.5 * L.k1 * d1 * d1 + L.p2 * d2 + 0.5 * L.k2 * d2 * d2
            gravity = L.g * (L.m1 * S[1] + mf * S[5])
            work, damp, fric = S[8], S[9], S[10]
            stored = kinetic + spring + gravity
            lost = damp + fric + self.jump_loss
            residual = work - stored - lost
            scale = np.maximum.reduce([np.abs(work), lost, np.abs(kinetic), np.abs(spring),
                                       np.abs(gravity), np.full_like(work, ENERGY_FLOOR)])
            relative = np.abs(residual) / scale
        return dict(x=S[0].copy(), y=S[1].copy(), vx=S[2].copy(), vy=S[3].copy(),
                    feet_x=S[4].copy(), feet_z=S[5].copy(),
                    feet_vx=np.where(L.stick, 0.0, F[3]), mode=self.mode.copy(),
                    normal_force=F[1], friction_force=F[2], work_in=work.copy(), kinetic=kinetic,
                    spring=spring, gravity=gravity, damper_loss=damp.copy(),
                    friction_loss=fric.copy(), impact_loss=self.jump_loss.copy(),
                    residual=residual, relative_residual=relative)

    # --------------------------------------------------------------------- run
    def run(self, duration: float, transient: float = 0.0, *,
            progress: Callable[[int, int], None] | None = None) -> BatchResult:
        """Reset, step ``duration`` [s] and summarize the window after ``transient`` [s].

        Mean speed is measured over a whole number of excitation periods inside the window
        where the excitation is periodic (see :func:`window_steps`); maxima and mode shares
        are sampled at every period end in the window. ``progress(done, total)`` is called
        about a hundred times.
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
        w = window_steps(self.P[R["xw"]], self.P[R["yw"]], self.P[R["xa"]], self.P[R["ya"]],
                         n_total - n_tr, self.period)
        end_at = n_tr + w
        x_a = self.S[4].copy()     # the feet's travel: no bias from the body's oscillation
        x_b = np.full(self.n, np.nan)
        y_hi = np.full(self.n, -math.inf)
        y_lo = np.full(self.n, math.inf)
        vx_hi = np.full(self.n, -math.inf)
        vy_abs = np.zeros(self.n)
        counts = np.zeros((4, self.n))
        lanes = np.arange(self.n)
        every = max(1, n_total // 100)
        for k in range(1, n_total + 1):
            self._step()
            S = self.S
            if k == n_tr:
                x_a = S[4].copy()
            if k > n_tr:
                np.maximum(y_hi, S[1], out=y_hi)
                np.minimum(y_lo, S[1], out=y_lo)
                np.maximum(vx_hi, S[2], out=vx_hi)
                np.maximum(vy_abs, np.abs(S[3]), out=vy_abs)
                counts[self.mode, lanes] += 1.0
                ends = end_at == k
                if ends.any():
                    x_b[ends] = S[4, ends]
            if progress is not None and (k % every == 0 or k == n_total):
                progress(k, n_total)
        out = self.output()
        return BatchResult.build(self, x_a, x_b, w, y_lo, y_hi, vx_hi, vy_abs,
                                 counts / (n_total - n_tr), out, duration, transient)


def window_steps(wx, wy, ax, ay, available: int, period: float) -> np.ndarray:
    """Steps of each lane's speed window: the largest whole number of excitation periods that
    fits in ``available`` steps (rounded to a step) when the excitation is periodic with one
    frequency, else all ``available`` steps. wx, wy [rad/s], ax, ay [N]: per-lane arrays."""
    wx, wy = np.asarray(wx, float), np.asarray(wy, float)
    on_x = (np.asarray(ax) != 0.0) & (wx > 0.0)
    on_y = (np.asarray(ay) != 0.0) & (wy > 0.0)
    omega = np.where(on_x, wx, wy)
    periodic = (on_x | on_y) & (~(on_x & on_y) | (wx == wy))
    T = 2.0 * math.pi / np.where(periodic, omega, 1.0)
    cycles = np.where(periodic, np.floor(available * period / T), 0.0)
    w = np.where(cycles >= 1.0, np.rint(cycles * T / period), available)
    return np.clip(w, 1, available).astype(np.int64)


@dataclass(frozen=True)
class BatchResult:
    """Figures of a batch run, one entry per lane (SI, paper axes).

    valid: the lane ran to the end; status: "ok" or why it stopped (its figures are then NaN).
    mean_speed [m/s]: steady walking speed (docs/model.md, "Figures of a run"): the feet's
    displacement over the window / window length (window [s]:
    whole excitation periods after the transient; over whole periods of a periodic motion the
    body travels the same, but the feet carry no bias from a slowly decaying body oscillation). y_amplitude [m]: half the peak-to-peak body
    height; y_max_abs [m]; vx_max, vy_max_abs [m/s] (period-end samples after the transient).
    mode_share (n, 4): fraction of period ends in STICK, SLIP_FORWARD, SLIP_BACKWARD, FLIGHT.
    detached: in flight after the transient (a lift-off then, or a period end in FLIGHT);
    liftoffs: lift-offs into flight after the transient.
    energy_residual [-]: |ledger residual| / largest energy flow at the end (as State.energy).
    x_final [m]: body position at the end.
    """

    duration: float
    transient: float
    period: float
    valid: np.ndarray
    status: tuple[str, ...]
    mean_speed: np.ndarray
    window: np.ndarray
    y_amplitude: np.ndarray
    y_max_abs: np.ndarray
    vx_max: np.ndarray
    vy_max_abs: np.ndarray
    mode_share: np.ndarray
    detached: np.ndarray
    liftoffs: np.ndarray
    energy_residual: np.ndarray
    x_final: np.ndarray

    COLUMNS = ("valid", "status", "mean_speed", "window", "y_amplitude", "y_max_abs", "vx_max",
               "vy_max_abs", "share_stick", "share_slip_forward", "share_slip_backward",
               "share_flight", "detached", "liftoffs", "energy_residual", "x_final")

    def __len__(self) -> int:
        return len(self.valid)

    @classmethod
    def build(cls, st: "BatchStepper", x_a, x_b, w, y_lo, y_hi, vx_hi, vy_abs, share, out,
              duration, transient) -> "BatchResult":
        bad = ~st.valid

        def clean(a, fill=np.nan):
            a = np.asarray(a, dtype=float).copy()
            a[bad] = fill
            return a
        window = w * st.period
        share = share.T.copy()
        share[bad] = np.nan
        return cls(duration, transient, st.period, st.valid.copy(), tuple(st.status),
                   clean((x_b - x_a) / window), window, clean(0.5 * (y_hi - y_lo)),
                   clean(np.maximum(np.abs(y_hi), np.abs(y_lo))), clean(vx_hi), clean(vy_abs),
                   share, (st.liftoffs > 0) | (np.nan_to_num(share[:, 3]) > 0),
                   st.liftoffs.copy(), clean(out["relative_residual"]),
                   clean(out["x"]))

    def row(self, j: int) -> dict:
        """Lane ``j`` as a flat dict in ``COLUMNS`` order."""
        values = [bool(self.valid[j]), self.status[j], *(float(getattr(self, n)[j]) for n in
                  ("mean_speed", "window", "y_amplitude", "y_max_abs", "vx_max", "vy_max_abs")),
                  *(float(v) for v in self.mode_share[j]), bool(self.detached[j]),
                  int(self.liftoffs[j]), float(self.energy_residual[j]), float(self.x_final[j])]
        return dict(zip(self.COLUMNS, values))


__all__ = ["BatchStepper", "BatchResult", "window_steps"]
