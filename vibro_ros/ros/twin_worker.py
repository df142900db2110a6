"""The speed controller's twin in a worker thread: a SpeedLoop's question at a step down (its
twin's rotor speed for the new target, :mod:`vibro_ros.control.twin`) takes a fit and a
bisection, up to seconds; the executor must not wait for it (the rotor commands keep
streaming, the sim's watchdog would stop the rotors), so one worker thread answers and the
executor hands the answer to the loop at its next position sample. The loop's fits only
(at other target changes) run there too, one at a time and never ahead of a question; each
fit starts from the one before. The compiled kernel releases the GIL, so the fit runs beside
the node's callbacks."""

from __future__ import annotations

import math
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

from vibro_ros.control import SpeedLoop
from vibro_ros.control.twin import RMS_TRUST, TwinFit, TwinRequest, answer
from vibro_ros.model.params import Params


@dataclass(frozen=True)
class TwinAnswer:
    """The last answer: target [m/s], the twin's rotor speed [rad/s] (nan: none), the fit
    (None if it failed), wall seconds from the question to the answer, the error ('' if
    none)."""

    target: float
    rotor_speed: float
    fit: TwinFit | None
    seconds: float
    error: str = ""


class TwinWorker:
    """Answers ``loop``'s twin questions on ``base`` (the map's robot) in one thread."""

    def __init__(self, base: Params, clock) -> None:
        self.base = base
        self._clock = clock          # () -> wall seconds
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="twin")
        self._pending: tuple[TwinRequest, Future, float] | None = None
        self._fitting: Future | None = None       # a fit only (the next question's prior)
        self.prior: TwinFit | None = None          # the last fit (the worker thread's)
        self.asked = 0
        self.last: TwinAnswer | None = None

    def _answer(self, request: TwinRequest):
        """In the worker thread: the answer from the last fit, which it then replaces."""
        omega, fit = answer(self.base, request, self.prior)
        self.prior = fit
        return omega, fit

    def poll(self, loop: SpeedLoop) -> None:
        """Send the loop's new question (a newer one supersedes an unanswered one: the loop
        ignores an answer for another target) and hand it a finished answer."""
        request = loop.take_twin_request()
        if request is not None and request.target is None:
            # a fit only: one at a time, never ahead of a question
            if self._pending is None and (self._fitting is None or self._fitting.done()):
                self._fitting = self._pool.submit(self._answer, request)
        elif request is not None:
            self.asked += 1
            self._pending = (request, self._pool.submit(self._answer, request),
                             self._clock())
        if self._pending is None or not self._pending[1].done():
            return
        request, future, asked_at = self._pending
        self._pending = None
        try:
            omega, fit = future.result()
            error = ("" if omega is not None else
                     f"the twin does not explain the run (travel residual {1000 * fit.rms:.2f} "
                     f"mm above {1000 * RMS_TRUST:g} mm: ground it does not model, more "
                     f"than one friction zone?)" if not fit.explains else
                     "no rotor speed of the twin's bracket walks at the target")
        except Exception as exc:     # a failed fit: the loop holds its own correction
            omega, fit, error = None, None, f"{type(exc).__name__}: {exc}"
        self.last = TwinAnswer(request.target, math.nan if omega is None else omega, fit,
                               self._clock() - asked_at, error)
        loop.answer_twin(request.target, omega)

    @property
    def busy(self) -> bool:
        return self._pending is not None

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)


__all__ = ["TwinWorker", "TwinAnswer"]
