"""Shared pieces of the command-line tools: loading a scenario with a clear exit on error."""

from __future__ import annotations

import argparse
import sys

from vibro_ros.config import Scenario, load_scenario
from vibro_ros.exceptions import VibroError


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


def fail(exc: BaseException, code: int = 2):
    print(f"error: {exc}", file=sys.stderr)
    raise SystemExit(code)
