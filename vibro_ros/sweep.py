"""``vibro-sweep CONFIG -p NAME=SPEC ...``: speed maps over a grid of parameters.

Every grid point (a "lane") is the base scenario with the swept parameters changed; all lanes
run at once in the batch stepper (vibro_ros.model.batch), in chunks, from rest for
``--duration`` seconds; the figures are measured after ``--transient``. Results go to a CSV
(one row per lane) and, for one or two swept parameters, to a PNG of the mean speed, the
vertical amplitude and the detachment (line plots, or heat maps).

SPEC: ``START:STOP:NUM`` (evenly spaced), ``START:STOP:NUM:log`` (geometric), or a list
``V1,V2,...``; values may use ``pi`` (``-pi:pi:25``). NAME: a model parameter as in
``params_to_flat`` (``k1``, ``mu_s``, ``excitation.x.omega``, ...) or an alias (see
``--list``): ``omega``/``freq_hz`` (both axes), ``amplitude``, ``amp_x``/``amp_y``,
``phase_shift`` (phase of F1y minus phase of F1x), ``force``/``force_angle`` (amplitude norm
and direction of (F1x, F1y) amplitudes), ``c`` (c1 and c2).

A lane whose parameter combination is invalid (mu_k > mu_s, no stable rest state, a run the
model cannot continue) is reported in the CSV (``valid`` = False, ``status`` says why); bad
input (an unknown name, an empty range, a value outside its range) stops with an error that
names it. ``--scheduler ADDRESS`` runs the chunks on a Dask cluster; the results are the same
bits as a local run.
"""

from __future__ import annotations

import argparse
import ast
import csv
import itertools
import math
import operator
import sys
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from vibro_ros.exceptions import ConfigError, VibroError
from vibro_ros.model.batch import BatchResult, BatchStepper
from vibro_ros.model.params import MODEL_KEYS, SCALAR_RANGES, Params, params_from_flat, params_to_flat

DIRECT = tuple(sorted(MODEL_KEYS - {"allow_unstable"}))
# alias -> (flat names it sets, factor)
ALIASES: dict[str, tuple[tuple[str, ...], float]] = {
    "omega": (("excitation.x.omega", "excitation.y.omega"), 1.0),
    "freq_hz": (("excitation.x.omega", "excitation.y.omega"), 2.0 * math.pi),
    "amplitude": (("excitation.x.amplitude", "excitation.y.amplitude"), 1.0),
    "amp_x": (("excitation.x.amplitude",), 1.0),
    "amp_y": (("excitation.y.amplitude",), 1.0),
    "omega_x": (("excitation.x.omega",), 1.0),
    "omega_y": (("excitation.y.omega",), 1.0),
    "phase_x": (("excitation.x.phase",), 1.0),
    "phase_y": (("excitation.y.phase",), 1.0),
    "offset_x": (("excitation.x.offset",), 1.0),
    "offset_y": (("excitation.y.offset",), 1.0),
    "c": (("c1", "c2"), 1.0),
}
# Derived parameters, applied after the others: what they set.
DERIVED = {
    "phase_shift": ("excitation.y.phase",),
    "force": ("excitation.x.amplitude", "excitation.y.amplitude"),
    "force_angle": ("excitation.x.amplitude", "excitation.y.amplitude"),
}
UNITS = {"omega": "rad/s", "freq_hz": "Hz", "amplitude": "N", "amp_x": "N", "amp_y": "N",
         "omega_x": "rad/s", "omega_y": "rad/s", "phase_x": "rad", "phase_y": "rad",
         "offset_x": "N", "offset_y": "N", "c": "N*s/m", "phase_shift": "rad", "force": "N",
         "force_angle": "rad", "k1": "N/m", "k2": "N/m", "c1": "N*s/m", "c2": "N*s/m",
         "m1": "kg", "foot_mass": "kg", "mu_s": "-", "mu_k": "-"}
NONNEGATIVE = {"omega", "freq_hz", "omega_x", "omega_y", "force", "excitation.x.omega",
               "excitation.y.omega", "c"}
CHUNK = 256          # lanes per batch (and per Dask task)
MAX_LANES = 1_000_000


def known_names() -> list[str]:
    return sorted(DIRECT) + sorted(ALIASES) + sorted(DERIVED)


def targets(name: str) -> tuple[str, ...]:
    """Flat parameter names that ``name`` sets; ConfigError for an unknown name."""
    if name in ALIASES:
        return ALIASES[name][0]
    if name in DERIVED:
        return DERIVED[name]
    if name in DIRECT:
        return (name,)
    raise ConfigError(f"unknown sweep parameter {name!r}; known: {', '.join(known_names())}")


# ----------------------------------------------------------------- grid input
_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
        ast.Div: operator.truediv, ast.USub: operator.neg, ast.UAdd: operator.pos}


def parse_number(text: str, what: str) -> float:
    """A finite number from ``text``: a literal or arithmetic with ``pi`` (e.g. ``-pi/2``)."""
    def ev(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id == "pi":
            return math.pi
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.operand))
        raise ValueError
    try:
        value = ev(ast.parse(text.strip(), mode="eval").body)
    except (SyntaxError, ValueError, ZeroDivisionError, TypeError):
        raise ConfigError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ConfigError(f"{what}: {text!r} is not finite")
    return value


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its name (as given) and its values."""

    name: str
    values: tuple[float, ...]

    @property
    def label(self) -> str:
        unit = UNITS.get(self.name)
        return f"{self.name} [{unit}]" if unit else self.name


def parse_axis(spec: str) -> Axis:
    """``NAME=START:STOP:NUM[:log]`` or ``NAME=V1,V2,...`` -> Axis (ConfigError naming it)."""
    name, sep, rhs = spec.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ConfigError(f"sweep parameter {spec!r} must look like NAME=START:STOP:NUM or "
                          "NAME=V1,V2,...")
    targets(name)
    rhs = rhs.strip()
    what = f"sweep parameter {name!r}"
    if not rhs:
        raise ConfigError(f"{what}: empty range")
    if ":" in rhs:
        parts = rhs.split(":")
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3].strip() != "log"):
            raise ConfigError(f"{what}: range {rhs!r} must be START:STOP:NUM or START:STOP:NUM:log")
        start, stop = parse_number(parts[0], what), parse_number(parts[1], what)
        try:
            num = int(parts[2])
        except ValueError:
            raise ConfigError(f"{what}: NUM {parts[2]!r} must be a whole number") from None
        if num < 1:
            raise ConfigError(f"{what}: empty range ({num} values)")
        if len(parts) == 4:
            if start <= 0 or stop <= 0:
                raise ConfigError(f"{what}: a log range needs positive ends, got {start:g}:{stop:g}")
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
    else:
        items = [v for v in rhs.split(",") if v.strip()]
        if not items:
            raise ConfigError(f"{what}: empty range")
        values = np.array([parse_number(v, what) for v in items])
    for v in values:
        check_value(name, float(v))
    return Axis(name, tuple(float(v) for v in values))


def check_value(name: str, value: float) -> None:
    """A single value's own range (combinations are judged per lane)."""
    for target in (name,) + targets(name):
        if target in SCALAR_RANGES:
            lower, upper, inclusive, what = SCALAR_RANGES[target]
            if (value < lower if inclusive else value <= lower) or value >= upper:
                raise ConfigError(f"sweep parameter {name!r} = {value:g} is outside the range of "
                                  f"{target!r} ({what}): {'[' if inclusive else '('}{lower:g}, "
                                  f"{upper:g})")
    if (name in NONNEGATIVE or any(t in NONNEGATIVE for t in targets(name))) and value < 0:
        raise ConfigError(f"sweep parameter {name!r} = {value:g} must be >= 0")


def check_axes(axes: Sequence[Axis]) -> None:
    """No parameter twice, no two names setting the same model parameter."""
    if not axes:
        raise ConfigError("nothing to sweep: give at least one -p NAME=SPEC")
    owner: dict[str, str] = {}
    for ax in axes:
        for t in targets(ax.name):
            pair = {ax.name, owner.get(t, ax.name)}
            if t in owner and pair != {"force", "force_angle"}:
                raise ConfigError(f"sweep parameters {owner[t]!r} and {ax.name!r} both set {t!r}")
            owner.setdefault(t, ax.name)
    lanes = math.prod(len(ax.values) for ax in axes)
    if lanes > MAX_LANES:
        raise ConfigError(f"the grid has {lanes} lanes, more than {MAX_LANES}: coarsen it")


def apply(base: Params, values: dict[str, float]) -> Params:
    """``base`` with the swept ``values`` (names as in :func:`known_names`); ConfigError if the
    combination is invalid."""
    flat: dict[str, float] = {}
    for name, v in values.items():
        if name in ALIASES:
            names, factor = ALIASES[name]
            flat.update({t: v * factor for t in names})
        elif name in DIRECT:
            flat[name] = v
    merged = {**params_to_flat(base), **flat}
    if "phase_shift" in values:
        flat["excitation.y.phase"] = merged["excitation.x.phase"] + values["phase_shift"]
    if "force" in values or "force_angle" in values:
        ax, ay = merged["excitation.x.amplitude"], merged["excitation.y.amplitude"]
        f = values.get("force", math.hypot(ax, ay))
        a = values.get("force_angle", math.atan2(ay, ax))
        flat["excitation.x.amplitude"] = f * math.cos(a)
        flat["excitation.y.amplitude"] = f * math.sin(a)
    return params_from_flat(flat, base)


# ------------------------------------------------------------------- running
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


def sweep(base: Params, axes: Sequence[Axis], duration: float = 4.0, transient: float = 1.0, *,
          period: float = 1e-3, chunk: int = CHUNK, progress: Callable | None = None,
          client=None) -> SweepResult:
    """Run the grid ``axes`` over ``base``; ``client``: a dask.distributed Client (None: here).
    ``progress(done_lane_steps, total_lane_steps)`` is called as the work advances."""
    axes = tuple(axes)
    check_axes(axes)
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ConfigError(f"chunk must be a whole number >= 1, got {chunk!r}")
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration must be > 0 s, got {duration!r}")
    if not (math.isfinite(transient) and 0 <= transient < duration):
        raise ConfigError(f"transient must be in [0, duration), got {transient!r}")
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


# -------------------------------------------------------------------- output
def write_csv(result: SweepResult, path: str) -> None:
    """One row per lane: lane, the swept values, natural frequencies, BatchResult.COLUMNS."""
    names = list(result.columns)
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        for i in range(len(result.columns["lane"])):
            row = []
            for n in names:
                v = result.columns[n][i]
                row.append(repr(float(v)) if isinstance(v, (float, np.floating)) else
                           (str(bool(v)).lower() if isinstance(v, (bool, np.bool_)) else v))
            writer.writerow(row)


def read_csv(path: str) -> dict[str, np.ndarray]:
    """A sweep CSV back as columns (numbers as floats, flags as bools, status as text)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = {}
    for name in rows[0] if rows else []:
        col = [r[name] for r in rows]
        if name == "status":
            out[name] = np.array(col, dtype=object)
        elif name in ("valid", "detached"):
            out[name] = np.array([c == "true" for c in col])
        else:
            out[name] = np.array([float(c) for c in col])
    return out


def plot(result: SweepResult, path: str, *, marks: dict[str, float] | None = None,
         title: str | None = None, overlay: Callable | None = None) -> str | None:
    """PNG of mean speed, vertical amplitude and flight share over one or two swept axes
    (line plots / heat maps); invalid lanes grey. ``marks``: vertical lines (label -> x);
    ``overlay(ax)``: drawn on every panel. Returns the path, or None for more than two axes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = result.axes
    if len(axes) > 2:
        return None
    valid = result.grid("valid").astype(bool)
    panels = (("mean_speed", "mean speed [m/s]", "RdBu_r"),
              ("y_amplitude", "vertical amplitude [mm]", "viridis"),
              ("share_flight", "share of time in flight [-]", "magma"))
    if len(axes) == 1:
        fig, subs = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        x = np.array(axes[0].values)
        for ax, (col, label, _) in zip(subs, panels):
            y = result.grid(col).astype(float) * (1e3 if col == "y_amplitude" else 1.0)
            ax.plot(x, np.where(valid, y, np.nan), "o-", ms=3)
            det = valid & result.grid("detached").astype(bool)
            if col != "share_flight" and det.any():
                ax.plot(x[det], y[det], "o", color="tab:red", ms=4, label="detaches")
                ax.legend(loc="best", fontsize=8)
            if (~valid).any():
                ax.plot(x[~valid], np.zeros((~valid).sum()), "x", color="grey", label="invalid")
            for name, xv in (marks or {}).items():
                ax.axvline(xv, color="k", ls="--", lw=0.8)
                ax.text(xv, ax.get_ylim()[1], f"{name} ", va="top", ha="right", fontsize=8,
                        rotation=90)
            if col == "mean_speed":
                ax.axhline(0.0, color="k", lw=0.5)
            if overlay:
                overlay(ax)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        subs[-1].set_xlabel(axes[0].label)
    else:
        fig, subs = plt.subplots(1, 3, figsize=(16, 4.6))
        xa, ya = np.array(axes[1].values), np.array(axes[0].values)
        for ax, (col, label, cmap) in zip(subs, panels):
            z = result.grid(col).astype(float) * (1e3 if col == "y_amplitude" else 1.0)
            z = np.ma.masked_where(~valid, z)
            kw = {}
            if col == "mean_speed":
                lim = float(np.nanmax(np.abs(z.filled(np.nan)))) if z.count() else 1.0
                kw = dict(vmin=-lim, vmax=lim)
            ax.set_facecolor("0.8")
            mesh = ax.pcolormesh(xa, ya, z, shading="nearest", cmap=cmap, **kw)
            fig.colorbar(mesh, ax=ax, label=label)
            if col == "mean_speed" and z.count() and np.nanmin(z.filled(np.nan)) < 0 < np.nanmax(z.filled(np.nan)):
                ax.contour(xa, ya, z.filled(0.0), levels=[0.0], colors="k", linewidths=1.0)
            det = result.grid("detached").astype(float)
            if 0 < np.nansum(det[valid]) < valid.sum():
                ax.contour(xa, ya, np.where(valid, det, 0.0), levels=[0.5], colors="w",
                           linewidths=1.0, linestyles="--")
            for name, xv in (marks or {}).items():
                ax.axvline(xv, color="k", ls="--", lw=0.8)
            if overlay:
                overlay(ax)
            ax.set_xlabel(axes[1].label)
            ax.set_ylabel(axes[0].label)
    import textwrap
    text = (title or f"vibro_ros sweep ({result.duration:g} s, after {result.transient:g} s)") \
        + ("; grey: invalid lanes" if (~valid).any() else "")
    fig.suptitle(textwrap.fill(text, 90 if len(axes) == 1 else 180), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


class Progress:
    """A one-line progress bar on stderr (tqdm is not required): redrawn in place on a
    terminal, one line per 10 % otherwise; silent when ``enabled`` is False."""

    def __init__(self, label: str = "sweep", enabled: bool = True, stream=None) -> None:
        self.label, self.enabled = label, enabled
        self.stream = stream or sys.stderr
        self.start = time.monotonic()
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self._last = -1

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        frac = min(1.0, done / total) if total else 1.0
        tenth = int(frac * 10)
        if not self.tty and tenth == self._last:
            return
        self._last = tenth
        elapsed = time.monotonic() - self.start
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(frac * 30) + "." * (30 - int(frac * 30))
        line = f"{self.label}: [{bar}] {frac:6.1%} {elapsed:6.1f} s, ETA {eta:5.1f} s"
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and frac >= 1.0:
            self.stream.write("\n")
        self.stream.flush()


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


# ----------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> int:
    from vibro_ros.cli import add_scenario_argument, fail, scenario_or_exit

    parser = argparse.ArgumentParser(prog="vibro-sweep", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_argument(parser)
    parser.add_argument("-p", "--param", action="append", default=[], metavar="NAME=SPEC",
                        help="a swept parameter (repeat for a grid)")
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time per lane [s] (4)")
    parser.add_argument("--transient", type=float, default=1.0,
                        help="time before the figures are measured [s] (1)")
    parser.add_argument("--period", type=float, default=None,
                        help="physics period [s] (default: 1/physics_rate of the scenario)")
    parser.add_argument("--csv", default="sweep.csv", help="results file (sweep.csv)")
    parser.add_argument("--plot", default=None, help="PNG path (default: the CSV's name, .png)")
    parser.add_argument("--no-plot", action="store_true", help="write no PNG")
    parser.add_argument("--chunk", type=int, default=CHUNK, help=f"lanes per batch / Dask task ({CHUNK})")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="run the chunks on this Dask scheduler")
    parser.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                        help="seconds to wait for the Dask scheduler (10)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--list", action="store_true", help="list the parameter names and exit")
    parser.add_argument("--report", nargs="?", const="docs/exploration.md", metavar="PATH",
                        help="run the exploration maps from CONFIG and write the report "
                             "(docs/exploration.md + img/explore_*.png; see vibro_ros.explore)")
    if "--list" in (sys.argv[1:] if argv is None else argv):   # needs no scenario
        for name in known_names():
            print(f"{name:28s} sets {', '.join(targets(name))}")
        return 0
    args = parser.parse_args(argv)
    scenario = scenario_or_exit(args)
    if args.report:
        from vibro_ros.explore import main as explore_main
        return explore_main(["--config", args.config, "--out", args.report]
                            + (["--quiet"] if args.quiet else []))
    period = args.period or 1.0 / scenario.settings.physics_rate
    client = None
    try:
        axes = [parse_axis(spec) for spec in args.param]
        check_axes(axes)
        client = connect(args.scheduler, args.connect_timeout) if args.scheduler else None
        open(args.csv, "w").close()       # fail before the run, not after it
        result = sweep(scenario.params, axes, args.duration, args.transient, period=period,
                       chunk=args.chunk, client=client, progress=Progress(enabled=not args.quiet))
    except (VibroError, ValueError, OSError) as exc:
        fail(exc)
    finally:
        if client is not None:
            client.close()
    write_csv(result, args.csv)
    valid = result["valid"].astype(bool)
    print(f"{len(valid)} lanes ({int((~valid).sum())} invalid) -> {args.csv}")
    if valid.any():
        speed = np.where(valid, result["mean_speed"], -np.inf)
        best = int(np.argmax(speed))
        point = ", ".join(f"{a.name} = {result[a.name][best]:.6g}" for a in axes)
        print(f"fastest: {speed[best]:.4f} m/s at {point}; detached in "
              f"{int(result['detached'][valid].sum())} of {int(valid.sum())} valid lanes")
    if not args.no_plot:
        path = args.plot or (args.csv.rsplit(".", 1)[0] + ".png")
        if plot(result, path) is None:
            print("no plot: more than two swept parameters (the CSV has them all)")
        else:
            print(f"plot -> {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
