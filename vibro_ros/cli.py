"""Shared pieces of the command-line tools: loading a scenario with a clear exit on error, and
the up-front checks every tool makes before it starts work (one line on stderr, exit 2)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from vibro_ros.config import Scenario, load_scenario
from vibro_ros.exceptions import ConfigError, VibroError


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="scenario file (ROS 2 params YAML), e.g. config/default.yaml")
    parser.add_argument("--allow-unstable", action="store_true",
                        help="run a configuration without a stable rest state anyway")


def scenario_or_exit(args: argparse.Namespace) -> Scenario:
    """Load ``args.config``; on a bad file print the error (it names the problem) and exit 2."""
    try:
        scenario = load_scenario(args.config)
        if getattr(args, "allow_unstable", False):
            scenario = Scenario(scenario.params.replace(allow_unstable=True), scenario.settings,
                                scenario.source)
        return scenario
    except VibroError as exc:
        fail(exc)


def fail(exc: BaseException | str, code: int = 2):
    """Print ``error: ...`` as one line on stderr and exit with ``code``."""
    print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
    raise SystemExit(code)


def positive_seconds(value: float, option: str) -> float:
    """``value`` if it is a finite number of seconds > 0, else ConfigError naming ``option``."""
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                       and value > 0):
        raise ConfigError(f"{option} must be a finite number of seconds > 0, got {value!r}")
    return float(value)


def physics_period(period: float | None, scenario: Scenario) -> float:
    """``--period`` if given (checked), else 1/physics_rate of the scenario [s]."""
    if period is None:
        return 1.0 / scenario.settings.physics_rate
    return positive_seconds(period, "--period")


def check_writable(path: str | os.PathLike, option: str) -> None:
    """Fail now, not after the work, if ``path`` cannot be written; creates and truncates
    nothing (an existing file keeps its content until the tool replaces it)."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ConfigError(f"{option} {str(path)!r} is a directory")
    if not parent.is_dir():
        raise ConfigError(f"{option} {str(path)!r}: the directory {str(parent)!r} does not exist")
    if p.exists() and not os.access(p, os.W_OK):
        raise ConfigError(f"{option} {str(path)!r} is not writable")
    if not p.exists() and not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {str(path)!r}: the directory {str(parent)!r} is not writable")


def finite_or_none(value):
    """``value`` (nested dicts/lists/tuples) with every non-finite number replaced by None."""
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(value, **kwargs) -> str:
    """Strict JSON of ``value`` (JSON has no NaN or Infinity: a figure that does not exist is
    null); numpy scalars and arrays become numbers and lists."""
    def plain(obj):
        if hasattr(obj, "tolist"):
            return obj.tolist()
        raise TypeError(f"{type(obj).__name__} is not JSON")
    # Through JSON once so numpy values are plain numbers, then NaN/inf -> null.
    plain_value = json.loads(json.dumps(value, default=plain))
    return json.dumps(finite_or_none(plain_value), allow_nan=False, **kwargs)
