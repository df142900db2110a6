"""What ``vibro-run`` is given besides the scenario: parameter overrides (``-p``), an initial
state (``--initial``) and an external force program (``--force``), each parsed and checked
before the run, with a ConfigError naming the bad option.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import Params, force_limit
from vibro_ros.sweep.axes import check_axes, parse_axis
from vibro_ros.sweep.expr import parse_number
from vibro_ros.sweep.names import apply

INITIAL_NAMES = ("x", "y", "vx", "vy")    # Stepper.reset: body offset [m], velocity [m/s]
MAX_FORCE_ROWS = 1_000_000                 # a force CSV longer than this is refused unread
MAX_FORCE_BYTES = 64 * 1024 * 1024


def with_overrides(base: Params, specs: Sequence[str]) -> Params:
    """``base`` with ``-p NAME=VALUE`` applied: the names of vibro-sweep (``k1``,
    ``excitation.x.omega``, ``omega``, ``phase_shift``, ...), one value each."""
    if not specs:
        return base
    axes = []
    for spec in specs:
        name, sep, value = spec.partition("=")
        if not sep or "," in value or ":" in value:
            raise ConfigError(f"-p {spec!r} must be NAME=VALUE (one value; vibro-sweep takes ranges)")
        axes.append(parse_axis(spec))
    check_axes(axes)
    try:
        return apply(base, {axis.name: axis.values[0] for axis in axes})
    except ConfigError as exc:
        raise ConfigError(f"-p: {exc}") from exc


def initial_state(specs: Sequence[str]) -> dict[str, float]:
    """``--initial NAME=VALUE`` -> Stepper.reset keywords: x, y [m] (body offset from rest),
    vx, vy [m/s] (body velocity); the feet start at rest."""
    out: dict[str, float] = {}
    for spec in specs:
        name, sep, value = spec.partition("=")
        name = name.strip()
        if not sep or name not in INITIAL_NAMES:
            raise ConfigError(f"--initial {spec!r} must be NAME=VALUE with NAME one of "
                              f"{', '.join(INITIAL_NAMES)}")
        if name in out:
            raise ConfigError(f"--initial {name} given twice")
        out[name] = parse_number(value, f"--initial {name}")
    return out


@dataclass(frozen=True)
class ForceProgram:
    """An external force on the body, held piecewise constant: ``steps[i]`` is the first
    physics step at which ``forces[i]`` = (fx, fy) [N] (paper axes: forward, up) acts; none
    before ``steps[0]``."""

    steps: tuple[int, ...]
    forces: tuple[tuple[float, float], ...]

    def at(self, step: int) -> tuple[tuple[float, float], int | None]:
        """The force acting at ``step`` and the step of the next change (None: none)."""
        force, following = (0.0, 0.0), None
        for k, f in zip(self.steps, self.forces):
            if k <= step:
                force = f
            else:
                following = k
                break
        return force, following


def _check_force(fx: float, fy: float, limit: float, where: str) -> tuple[float, float]:
    for v in (fx, fy):
        if not math.isfinite(v) or abs(v) > limit:
            raise ConfigError(f"--force {where}: {v!r} N is not a finite force within the "
                              f"model's limit of {limit:.6g} N per axis")
    return fx, fy


def force_program(spec: str | None, params: Params, period: float) -> ForceProgram | None:
    """``--force FX,FY`` (constant, [N]) or ``--force FILE.csv`` (header ``t,fx,fy``; each row's
    force held from its time t [s] on, t increasing from 0, as the sim holds a wrench command)."""
    if spec is None:
        return None
    limit = force_limit(params)
    parts = spec.split(",")
    if len(parts) == 2 and not Path(spec).exists():
        fx, fy = (parse_number(p, "--force") for p in parts)
        return ForceProgram((0,), (_check_force(fx, fy, limit, repr(spec)),))
    path = Path(spec)
    if not path.is_file():
        raise ConfigError(f"--force {spec!r} is neither FX,FY nor a CSV file")
    if path.stat().st_size > MAX_FORCE_BYTES:
        raise ConfigError(f"--force {spec!r} is larger than {MAX_FORCE_BYTES // 2**20} MiB")
    steps: list[int] = []
    forces: list[tuple[float, float]] = []
    try:
        with open(path, newline="") as fh:
            rows = csv.reader(fh)
            header = [h.strip() for h in next(rows, [])]
            if header != ["t", "fx", "fy"]:
                raise ConfigError(f"--force {spec!r}: the header must be t,fx,fy, got "
                                  f"{','.join(header)[:80]!r}")
            for line, row in enumerate(rows, start=2):
                if not row:
                    continue
                if len(steps) >= MAX_FORCE_ROWS:
                    raise ConfigError(f"--force {spec!r}: more than {MAX_FORCE_ROWS} rows")
                where = f"{spec!r} line {line}"
                if len(row) != 3:
                    raise ConfigError(f"--force {where}: 3 columns expected, got {len(row)}")
                t, fx, fy = (parse_number(v, f"--force {where}") for v in row)
                step = math.ceil(t / period - 1e-9)     # the first step at or after t
                if t < 0 or (steps and step <= steps[-1]):
                    raise ConfigError(f"--force {where}: t = {t!r} s must be >= 0 and later "
                                      "than the row before by at least a physics period")
                steps.append(step)
                forces.append(_check_force(fx, fy, limit, where))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--force {spec!r}: cannot read it ({exc})") from exc
    if not steps:
        raise ConfigError(f"--force {spec!r} has no rows")
    return ForceProgram(tuple(steps), tuple(forces))
