"""Where a period of the physics kernel goes: its parts timed in compiled loops.

Used by bench_model.py (the "profile" table of docs/performance.md). Each part runs ``n``
times inside one compiled loop on a lane taken from the default scenario mid-run (so no
dispatch, no Python), its arrays borrowed as the kernel's entry points borrow them; the
figure is the best of ``repeats`` runs per call (this thread's CPU time). ``step_period`` is timed advancing a real
run (its switches included), the others at one state. The Python-side costs of ``step()``
are timed on a Stepper: the dispatcher's call of a compiled function with the same
arguments that does nothing, and building the State from the record row.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from vibro_ros.model import layout as L
from vibro_ros.model.jit import borrow
from vibro_ros.model.kernel import lane_views, record, rk4, step_period
from vibro_ros.model.physics import copy_forces, excitation, forces_at, rates, switching
from vibro_ros.model.stepper import Stepper, state_from_row

_njit = numba.njit(nogil=True, error_model="numpy")   # not cached: nothing written here
# One loop per part, alike on purpose: a loop taking the part as a compiled-function argument
# adds that call (eight arrays) to each figure (measured: forces 71 -> 93 ns, rates 18 -> 35).


@_njit
def _excitation(F, I, n):
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    acc = 0.0
    for i in range(n):
        ex, ey = excitation(P, A, i * 1e-6, 0.0, 0.0)
        acc += ex + ey
    return acc


@_njit
def _forces(F, I, n):
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    acc = 0.0
    for i in range(n):
        copy_forces(forces_at(i * 1e-6, S, M, P, A, 0.0, 0.0), FB[2])
        acc += FB[2, 0]
    return acc


@_njit
def _rates(F, I, n):
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    acc = 0.0
    for i in range(n):
        FB[0, 0] += 1e-12   # a new input each time (nothing hoisted out of the loop)
        rates(S, M, P, FB[0], d)
        acc += d[2]
    return acc


@_njit
def _switching(F, I, n):
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    acc = 0.0
    for i in range(n):
        FB[0, 0] += 1e-12
        switching(S, M, P, A, FB[0], GS[1])
        acc += GS[1, 0]
    return acc


@_njit
def _rk4(F, I, n):
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    acc = 0.0
    rates(S, M, P, FB[0], W[0])
    for i in range(n):
        acc += rk4(i * 1e-6, S, P[L.PERIOD], M, P, A, 0.0, 0.0, W, FB[2], W[5])
        acc += W[5, 0]
    return acc


@_njit
def _step_period(F, I, n):
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    events = 0
    for i in range(n):
        events += step_period(S, M, A, P, 0.0, 0.0, W, GS, FB, CV, Ms, As)
    return events


@_njit
def _record(F, I, n, rec):
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    rec = borrow(rec)
    for i in range(n):
        record(S, M, A, P, 0.0, 0.0, 0, rec[i % rec.shape[0]], d, FB[0])
    return rec[0, 0]


@numba.njit(nogil=True)
def _nothing(F, I, fx, fy):
    return 0


def _repeat(fn, k: int, *args) -> None:
    for _ in range(k):       # results dropped: a list of them would time the garbage collector
        fn(*args)


def _best(run, n: int, repeats: int) -> float:
    """Best time per call [ns] of ``run(n)`` (a call of the loop, n iterations): the CPU
    time of this thread, so that other processes on a shared machine count less."""
    run(10)                                     # compiled before timing
    walls = []
    for _ in range(repeats):
        start = time.thread_time()
        run(n)
        walls.append(time.thread_time() - start)
    return min(walls) / n * 1e9


def profile(params, n: int = 200_000, repeats: int = 5) -> dict[str, float]:
    """Time per call [ns] of each part of a period (see the module docstring)."""
    st = Stepper(params)
    st.advance(1500)                            # mid-run: a state with its carried forces
    F, I = st._F, st._I
    lane = lambda fn: (lambda k: fn(F.copy(), I.copy(), k))   # noqa: E731 (fresh copies)
    rec = np.empty((1000, L.NR))
    out = {
        "excitation": _best(lane(_excitation), n, repeats),
        "forces": _best(lane(_forces), n, repeats),
        "rates": _best(lane(_rates), n, repeats),
        "switching": _best(lane(_switching), n, repeats),
        "rk4": _best(lane(_rk4), n, repeats),
        "step_period": _best(lane(_step_period), n, repeats),
        "record": _best(lambda k: _record(F.copy(), I.copy(), k, rec), n, repeats),
        "dispatch": _best(lambda k: _repeat(_nothing, k, F, I, 0.0, 0.0), n // 10, repeats),
        "state": _best(lambda k: _repeat(state_from_row, k, st._row), n // 10, repeats),
    }
    # A period without switches: k1's rates, one RK4 step, the forces and switching values at
    # its end; the rest of step_period is its bookkeeping and its switches.
    out["parts"] = out["rk4"] + out["rates"] + out["forces"] + out["switching"]
    out["rest"] = out["step_period"] - out["parts"]
    return out


__all__ = ["profile"]

if __name__ == "__main__":   # `make bench` runs every bench/*.py: print the profile
    from vibro_ros.model.params import Params
    for name, ns in profile(Params()).items():
        print(f"{name:12s} {ns:9.1f} ns")
