"""``vibro-optimize CONFIG -b NAME=LO:HI ...``: maximise the average forward speed.

Differential evolution (scipy.optimize.differential_evolution, vectorized: each generation's
whole population runs at once in the batch stepper) over bounded parameters, with the names
of ``vibro-sweep`` (``omega``, ``phase_shift``, ``force``, ``force_angle``, ``x_amplitude``,
``k1``, ...). Optional constraints: ``--budget F`` (amplitude norm sqrt(Ax^2 + Ay^2) of the periodic
force <= F newtons, a constraint the optimizer handles without simulating infeasible
candidates) and ``--no-detach`` (a candidate whose feet lift off after the transient is
ranked below every one that stays on the ground). Invalid candidates (no stable rest state,
a run the model cannot continue) rank last.

Prints the optimum and its gain over the base scenario (``config/default.yaml``: the paper's
excitation), confirms it with a run twice as long, and saves it as a scenario file
(``-o/--output``, ROS 2 params YAML keyed ``/**/vibro_sim`` so a sim in any namespace applies
it, loadable by every vibro_ros tool) plus a JSON summary beside it (the same name, ``.json``:
``feasible``, ``violations``; no NaN: a figure that does not exist is null); ``--json`` prints
that summary instead of the text lines.

If the best candidate breaks a constraint (a budget below every candidate's amplitude norm,
``--no-detach`` where every candidate hops, nothing the model can run) the answer is
infeasible: no scenario file is written, the JSON says why, and the exit status is 1. Bad
options exit with 2 before the search starts.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import yaml

from vibro_ros.config import NODE_NAME, Scenario
from vibro_ros.exceptions import ConfigError, VibroError
from vibro_ros.model.params import Params, params_to_flat
from vibro_ros.sweep import ALIASES, CHUNK, apply, check_value, connect, parse_number, run_lanes, targets

INVALID = 10.0       # objective of a candidate that cannot be simulated
DETACHED = 1.0       # objective offset of a detaching candidate under --no-detach (> any -speed)
BUDGET_RTOL = 1e-9   # relative slack of the budget check: rounding of cos/sin in apply()


@dataclass(frozen=True)
class Bound:
    """A bounded optimization variable (name as in vibro-sweep, SI units)."""

    name: str
    low: float
    high: float


def parse_bound(spec: str) -> Bound:
    """``NAME=LO:HI`` -> Bound; ConfigError naming the problem."""
    name, sep, rhs = spec.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ConfigError(f"bound {spec!r} must look like NAME=LO:HI")
    targets(name)
    parts = rhs.split(":")
    if len(parts) != 2:
        raise ConfigError(f"bound {name!r}: {rhs!r} must be LO:HI")
    lo, hi = (parse_number(v, f"bound {name!r}") for v in parts)
    if not lo < hi:
        raise ConfigError(f"bound {name!r}: empty range {lo:g}:{hi:g} (LO must be < HI)")
    check_value(name, lo)
    check_value(name, hi)
    return Bound(name, lo, hi)


def base_value(p: Params, name: str) -> float:
    """The value ``name`` (a vibro-sweep name) has in ``p``."""
    flat = params_to_flat(p)
    ex = p.excitation
    if name == "phase_shift":
        return ex.y.phase - ex.x.phase
    if name == "force":
        return amplitude_norm(p)
    if name == "force_angle":
        return math.atan2(ex.y.amplitude, ex.x.amplitude)
    if name in ALIASES:
        names, factor = ALIASES[name]
        return flat[names[0]] / factor
    return float(flat[name])


def amplitude_norm(p: Params) -> float:
    """sqrt(Ax^2 + Ay^2) of the periodic force [N]."""
    return math.hypot(p.excitation.x.amplitude, p.excitation.y.amplitude)


@dataclass(frozen=True)
class Optimum:
    """The optimizer's answer (SI): values per bound name, the optimum's parameters and
    figures, the base scenario's figures, and the search's counters."""

    values: dict
    params: Params
    mean_speed: float
    confirm_speed: float
    detached: bool
    base_speed: float
    amplitude_norm: float
    evaluations: int
    generations: int
    message: str
    violations: tuple[str, ...] = ()

    @property
    def feasible(self) -> bool:
        """True when the optimum meets every constraint and runs (``violations`` says why not)."""
        return not self.violations

    @property
    def gain(self) -> float:
        """Optimum speed / base speed (nan if the base does not move forward)."""
        return self.mean_speed / self.base_speed if self.base_speed > 0 else math.nan


class Objective:
    """Vectorized objective for differential evolution: x (n_bounds, S) -> (S,) values,
    minus the mean speed of each candidate, all candidates in one batch run."""

    def __init__(self, base: Params, bounds: Sequence[Bound], duration: float, transient: float,
                 *, no_detach: bool, period: float, client=None, chunk: int = CHUNK) -> None:
        self.base, self.bounds = base, list(bounds)
        self.duration, self.transient, self.period = duration, transient, period
        self.no_detach, self.client, self.chunk = no_detach, client, chunk
        self.evaluations = 0

    def candidate(self, x: Sequence[float]) -> Params:
        return apply(self.base, {b.name: float(v) for b, v in zip(self.bounds, x)})

    def rows(self, X: np.ndarray) -> list[dict | None]:
        """Batch-run the candidates (columns of X); None for an invalid parameter set."""
        lanes, where = [], []
        for k in range(X.shape[1]):
            try:
                lanes.append(self.candidate(X[:, k]))
                where.append(k)
            except ConfigError:
                pass
        out: list[dict | None] = [None] * X.shape[1]
        found = run_lanes(lanes, self.duration, self.transient, period=self.period,
                          chunk=self.chunk, client=self.client) if lanes else []
        for k, row in zip(where, found):
            out[k] = row
        self.evaluations += X.shape[1]
        return out

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float).T).T   # (n, S) even for one candidate
        values = np.empty(X.shape[1])
        for k, row in enumerate(self.rows(X)):
            if row is None or not row["valid"]:
                values[k] = INVALID
            elif self.no_detach and row["detached"]:
                values[k] = DETACHED + row["share_flight"]
            else:
                values[k] = -row["mean_speed"]
        return values

    def budget(self, X: np.ndarray) -> np.ndarray:
        """Amplitude norm of each candidate (constraint function), shape (1, S)."""
        X = np.atleast_2d(np.asarray(X, dtype=float).T).T
        out = []
        for k in range(X.shape[1]):
            try:
                out.append(amplitude_norm(self.candidate(X[:, k])))
            except ConfigError:
                out.append(math.inf)
        return np.array([out])


def optimize(base: Params, bounds: Sequence[Bound], *, duration: float = 3.0,
             transient: float = 1.0, budget: float | None = None, no_detach: bool = False,
             popsize: int = 10, maxiter: int = 20, tol: float = 0.01, seed: int = 0,
             period: float = 1e-3, client=None, log=None) -> Optimum:
    """Maximise the mean speed of ``base`` over ``bounds`` (see the module doc)."""
    from scipy.optimize import NonlinearConstraint, differential_evolution

    bounds = list(bounds)
    if not bounds:
        raise ConfigError("nothing to optimize: give at least one -b NAME=LO:HI")
    names = [b.name for b in bounds]
    if len(set(names)) != len(names):
        raise ConfigError(f"a bound is given twice: {names}")
    if budget is not None and not (math.isfinite(budget) and budget > 0):
        raise ConfigError(f"--budget must be a positive force [N], got {budget!r}")
    if not (math.isfinite(duration) and duration > 0 and 0 <= transient < duration):
        raise ConfigError(f"need duration > 0 and 0 <= transient < duration, got {duration!r}, "
                          f"{transient!r}")
    obj = Objective(base, bounds, duration, transient, no_detach=no_detach, period=period,
                    client=client)
    constraints = ()
    if budget is not None:
        constraints = (NonlinearConstraint(obj.budget, -np.inf, budget),)
    state = {"gen": 0}
    # The base scenario is one of the first candidates (where it lies inside the bounds), so
    # the optimum is never worse than the base.
    x0 = np.array([base_value(base, b.name) for b in bounds])
    inside = all(b.low <= v <= b.high for b, v in zip(bounds, x0))

    def callback(intermediate_result):
        state["gen"] += 1
        if log:
            x = ", ".join(f"{n} = {v:.5g}" for n, v in zip(names, intermediate_result.x))
            log(f"generation {state['gen']:3d}: best {-intermediate_result.fun:.4f} m/s at {x}")

    res = differential_evolution(obj, [(b.low, b.high) for b in bounds], popsize=popsize,
                                 maxiter=maxiter, tol=tol, seed=seed, vectorized=True,
                                 updating="deferred", polish=False, constraints=constraints,
                                 callback=callback, x0=x0 if inside else None)
    best = obj.candidate(res.x)
    check = run_lanes([best, base], duration, transient, period=period, client=client)
    long = run_lanes([best], 2 * duration, transient, period=period, client=client)[0]
    speed = check[0]["mean_speed"] if check[0]["valid"] else math.nan
    norm = amplitude_norm(best)
    # Checked here on the answer itself: differential evolution returns its best candidate
    # even when no candidate met the constraints.
    violations = []
    if not check[0]["valid"]:
        violations.append(f"no candidate could be simulated ({check[0]['status']})")
    elif not long["valid"]:
        violations.append(f"the optimum fails over {2 * duration:g} s ({long['status']})")
    if budget is not None and norm > budget * (1 + BUDGET_RTOL):
        violations.append(f"amplitude norm {norm:.6g} N exceeds the budget {budget:g} N")
    if no_detach and check[0]["valid"] and check[0]["detached"]:
        violations.append("the optimum lifts off: no candidate found stays on the ground "
                          "(--no-detach)")
    return Optimum(values=dict(zip(names, map(float, res.x))), params=best, mean_speed=speed,
                   confirm_speed=long["mean_speed"] if long["valid"] else math.nan,
                   detached=bool(check[0]["detached"]), base_speed=check[1]["mean_speed"],
                   amplitude_norm=norm, evaluations=obj.evaluations,
                   generations=state["gen"], message=str(res.message),
                   violations=tuple(violations))


def scenario_document(params: Params, scenario: Scenario, comment: str) -> str:
    """A ROS 2 params-file YAML of ``params`` with ``scenario``'s node settings."""
    flat = params_to_flat(params)
    tree: dict = {}
    for key, value in flat.items():
        node = tree
        *path, leaf = key.split(".")
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = value
    tree.update(dataclasses.asdict(scenario.settings))
    # "/**/vibro_sim": the sim in any namespace applies it (a bare "vibro_sim" is /vibro_sim only).
    body = yaml.safe_dump({f"/**/{NODE_NAME}": {"ros__parameters": tree}}, sort_keys=False)
    return "".join(f"# {line}\n" for line in comment.splitlines()) + body


def main(argv: list[str] | None = None) -> int:
    from vibro_ros.cli import tool_main
    return tool_main(_main)(argv)


def _main(argv: list[str] | None) -> int:
    from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail,
                               json_text, physics_period, progress, scenario_or_exit,
                               tool_parser)

    parser = tool_parser("vibro-optimize", __doc__, raw=True)
    add_scenario_argument(parser)
    parser.add_argument("-b", "--bound", action="append", default=[], metavar="NAME=LO:HI",
                        help="an optimization variable and its bounds (repeat)")
    parser.add_argument("--budget", type=float, help="amplitude norm limit of the periodic force [N]")
    parser.add_argument("--no-detach", action="store_true", help="the feet must stay on the ground")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time per candidate [s] (3)")
    parser.add_argument("--transient", type=float, default=1.0, help="time before measuring [s] (1)")
    parser.add_argument("--popsize", type=int, default=10, help="population per variable (10)")
    parser.add_argument("--maxiter", type=int, default=20, help="generations at most (20)")
    parser.add_argument("--tol", type=float, default=0.01, help="relative convergence tolerance (0.01)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (0)")
    parser.add_argument("--period", type=float, default=None, help="physics period [s]")
    add_output(parser, "scenario file of the optimum; its JSON summary goes beside it "
               "(optimum.yaml)", default="optimum.yaml", old=("--out",))
    parser.add_argument("--json", action="store_true", help="print the JSON summary")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="evaluate on this Dask scheduler")
    args = parser.parse_args(argv)
    scenario = scenario_or_exit(args)
    json_path = args.output.rsplit(".", 1)[0] + ".json"
    client = None
    try:   # every check before the search: a bad option never costs a search
        bounds = [parse_bound(spec) for spec in args.bound]
        period = physics_period(args.period, scenario)
        if not (args.popsize >= 1 and args.maxiter >= 1 and math.isfinite(args.tol) and args.tol > 0):
            raise ConfigError(f"--popsize and --maxiter must be >= 1 and --tol a finite number "
                              f"> 0, got {args.popsize}, {args.maxiter}, {args.tol}")
        check_writable(args.output, "--output")
        check_writable(json_path, "--output's summary")
        client = connect(args.scheduler) if args.scheduler else None
        log = None if args.quiet else progress(args)
        opt = optimize(scenario.params, bounds, duration=args.duration, transient=args.transient,
                       budget=args.budget, no_detach=args.no_detach, popsize=args.popsize,
                       maxiter=args.maxiter, tol=args.tol, seed=args.seed, period=period,
                       client=client, log=log)
    except (VibroError, ValueError, OSError) as exc:
        fail(exc)
    finally:
        if client is not None:
            client.close()
    values = ", ".join(f"{k} = {v:.6g}" for k, v in opt.values.items())
    gain = f"{opt.gain:.2f}x" if math.isfinite(opt.gain) else "n/a (the base does not walk forward)"
    def speed(v: float) -> str:
        return f"{v:.4f} m/s" if math.isfinite(v) else "n/a (the run fails)"
    lines = [f"{'optimum' if opt.feasible else 'best infeasible candidate'}: {values}",
             f"mean speed {speed(opt.mean_speed)} (over {args.duration:g} s; "
             f"{speed(opt.confirm_speed)} over {2 * args.duration:g} s), "
             f"{'detaches' if opt.detached else 'no detachment'}, "
             f"amplitude norm {opt.amplitude_norm:.1f} N",
             f"base scenario ({scenario.source}): {speed(opt.base_speed)}; gain {gain}",
             f"{opt.evaluations} candidates in {opt.generations} generations ({opt.message})"]
    summary = {"scenario": scenario.source, "bounds": {b.name: [b.low, b.high] for b in bounds},
               "budget": args.budget, "no_detach": args.no_detach, "duration": args.duration,
               "transient": args.transient, "feasible": opt.feasible,
               "violations": list(opt.violations), "optimum": opt.values,
               "mean_speed": opt.mean_speed, "confirm_speed": opt.confirm_speed,
               "detached": opt.detached, "amplitude_norm": opt.amplitude_norm,
               "base_speed": opt.base_speed, "gain": opt.gain,
               "evaluations": opt.evaluations, "generations": opt.generations,
               "message": opt.message, "params": params_to_flat(opt.params)}
    try:
        if opt.feasible:   # an infeasible answer is no scenario to run: the JSON says why
            constraints = ", ".join(filter(None, [
                f"budget {args.budget:g} N" if args.budget else "",
                "no detachment" if args.no_detach else ""])) or "none"
            comment = (f"Written by vibro-optimize from {scenario.source}: maximum mean speed "
                       "over " + ", ".join(f"{b.name} in [{b.low:g}, {b.high:g}]" for b in bounds)
                       + f"; constraints: {constraints}.\n" + "\n".join(lines))
            with open(args.output, "w") as fh:
                fh.write(scenario_document(opt.params, scenario, comment))
        with open(json_path, "w") as fh:
            fh.write(json_text(summary, indent=2) + "\n")
    except OSError as exc:
        fail(f"cannot save the result: {exc}", code=1)
    print(json_text(summary, indent=2) if args.json else "\n".join(lines))
    if not opt.feasible:
        progress(args)(f"saved {json_path} (no scenario: infeasible)")
        fail(f"infeasible: {'; '.join(opt.violations)}", code=1)
    progress(args)(f"saved {args.output} and {json_path}")
    return 0

if __name__ == "__main__":
    sys.exit(main())
