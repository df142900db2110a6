"""Running a grid: lanes in chunks in the batch stepper, here or on a Dask cluster, and the
sweep's table (:class:`SweepResult`)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.batch import BatchResult, BatchStepper
from vibro_ros.model.params import Params
from vibro_ros.sweep.axes import Axis, check_axes
from vibro_ros.sweep.names import apply

CHUNK = 256          # lanes per batch (and per Dask task)

def natural_frequencies(p: Params) -> tuple[float, float]:
    """Undamped natural frequencies [Hz] of the body on held feet (nan where not stiff)."""
    from vibro_ros.model.analysis import stiffness_matrix
    from vibro_ros.model.geometry import rest_geometry
    lam = np.linalg.eigvalsh(stiffness_matrix(p, rest_geometry(p)))
    f = np.sqrt(np.where(lam > 0, lam, np.nan) / p.m1) / (2 * math.pi)
    return float(f[0]), float(f[1])


def run_chunk(params: Sequence[Params], duration: float, transient: float,
              period: float) -> list[dict]:
    """One chunk of lanes in one batch stepper -> rows (the unit of work of a Dask task)."""
    res = BatchStepper(params, period, allow_invalid=True).run(duration, transient)
    return [res.row(j) for j in range(len(res))]


def run_lanes(params: Sequence[Params], duration: float, transient: float, *,
              period: float = 1e-3, chunk: int = CHUNK, progress: Callable | None = None,
              client=None) -> list[dict]:
    """Run ``params`` in chunks of ``chunk`` lanes, here or on the Dask ``client``; one
    BatchResult row per lane, in order. ``progress(done, total)`` counts lane-steps."""
    chunks = [list(params[k:k + chunk]) for k in range(0, len(params), chunk)]
    steps = int(round(duration / period))
    total = max(1, len(params) * steps)
    rows: list[list[dict]] = [[] for _ in chunks]
    done = 0
    if client is None:
        for c, part in enumerate(chunks):
            def tick(k, n, done=done, size=len(part)):
                if progress:
                    progress(done + k * size, total)
            res = BatchStepper(part, period, allow_invalid=True).run(duration, transient,
                                                                     progress=tick)
            rows[c] = [res.row(j) for j in range(len(res))]
            done += len(part) * steps
    else:
        from distributed import as_completed
        futures = {client.submit(run_chunk, part, duration, transient, period, pure=False): c
                   for c, part in enumerate(chunks)}
        for fut in as_completed(list(futures)):
            c = futures[fut]
            rows[c] = fut.result()
            done += len(chunks[c]) * steps
            if progress:
                progress(done, total)
    return [r for part in rows for r in part]


@dataclass(frozen=True)
class SweepResult:
    """The sweep's table: ``columns[name]`` arrays over lanes (grid order: the last axis
    fastest), plus the axes and run settings."""

    axes: tuple[Axis, ...]
    columns: dict
    duration: float
    transient: float
    period: float

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def grid(self, name: str) -> np.ndarray:
        """Column ``name`` shaped like the grid (one dimension per axis)."""
        return np.asarray(self.columns[name]).reshape([len(a.values) for a in self.axes])


def check_run(duration: float, transient: float, period: float, chunk: int) -> None:
    """The run settings of a sweep (seconds, lanes per chunk); ConfigError naming the bad one."""
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ConfigError(f"chunk must be a whole number >= 1, got {chunk!r}")
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration must be > 0 s, got {duration!r}")
    if not (math.isfinite(transient) and 0 <= transient < duration):
        raise ConfigError(f"transient must be in [0, duration), got {transient!r}")
    if not (math.isfinite(period) and 0 < period <= duration):
        raise ConfigError(f"period must be in (0, duration] s, got {period!r}")


def sweep(base: Params, axes: Sequence[Axis], duration: float = 4.0, transient: float = 1.0, *,
          period: float = 1e-3, chunk: int = CHUNK, progress: Callable | None = None,
          client=None) -> SweepResult:
    """Run the grid ``axes`` over ``base``; ``client``: a dask.distributed Client (None: here).
    ``progress(done_lane_steps, total_lane_steps)`` is called as the work advances."""
    axes = tuple(axes)
    check_axes(axes)
    check_run(duration, transient, period, chunk)
    points = list(itertools.product(*(a.values for a in axes)))
    names = [a.name for a in axes]
    lanes, errors = [], {}
    for i, point in enumerate(points):
        try:
            lanes.append((i, apply(base, dict(zip(names, point)))))
        except ConfigError as exc:
            errors[i] = f"invalid parameters: {exc}"
    found = run_lanes([p for _, p in lanes], duration, transient, period=period, chunk=chunk,
                      progress=progress, client=client)
    rows = {i: r for (i, _), r in zip(lanes, found)}
    blank = {c: np.nan for c in BatchResult.COLUMNS} | {"valid": False, "detached": False,
                                                       "liftoffs": 0}
    table: dict[str, list] = {"lane": list(range(len(points)))}
    for k, name in enumerate(names):
        table[name] = [pt[k] for pt in points]
    table["f1_hz"], table["f2_hz"] = [], []
    freqs = {i: natural_frequencies(p) for i, p in lanes}
    for i in range(len(points)):
        f = freqs.get(i, (np.nan, np.nan))
        table["f1_hz"].append(f[0])
        table["f2_hz"].append(f[1])
    for col in BatchResult.COLUMNS:
        table[col] = [rows[i][col] if i in rows else (errors[i] if col == "status" else blank[col])
                      for i in range(len(points))]
    columns = {k: (np.array(v, dtype=object) if k == "status" else np.array(v))
               for k, v in table.items()}
    return SweepResult(axes, columns, float(duration), float(transient), float(period))


def connect(address: str, timeout: float = 10.0):
    """A dask.distributed Client for ``address`` (clear error if it cannot connect within
    ``timeout`` seconds)."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise ConfigError("--scheduler needs dask[distributed] (pip install 'dask[distributed]')") from exc
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from exc
