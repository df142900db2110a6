"""The real upstream ROS packages in tests (simulation_interfaces, ros2cli, ...): where they
come from, and skipping where they are missing.

PyPI's ROS wheels lack some packages that a full ROS 2 Jazzy install has. A test that needs the
real ones is marked ``upstream`` (``pytest -m upstream`` selects them) and calls
:func:`require`: without them it skips with a reason that names both ways to get them; in CI
(``CI=true``) it fails instead, so that the CI run with the overlay sourced never skips them.
"""

from __future__ import annotations

import importlib
import os
import shutil
import sys
from pathlib import Path

import pytest

HOW = ("a sourced ROS 2 Jazzy (source /opt/ros/jazzy/setup.bash) or the ros-upstream overlay "
       "(P=$(../shared/ros-upstream/install.sh --venv .venv | tail -1); source $P/setup.sh)")


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def missing(what: str) -> None:
    """Skip (fail in CI) because ``what`` is not installed."""
    text = f"{what} is not installed: it needs {HOW}"
    if in_ci():
        pytest.fail(f"CI=true: {text}")
    pytest.skip(text)


def own_build_prefix() -> Path:
    """Where scripts/bootstrap.sh builds the project's own simulation_interfaces (in the venv)."""
    return Path(sys.prefix) / "opt" / "vibro_simulation_interfaces"


def upstream_package(name: str):
    """The module ``name`` from a real install (a sourced ROS or the overlay), not the venv's
    own build of it; skips (fails in CI) where there is none."""
    try:
        module = importlib.import_module(name)
    except ImportError:
        missing(f"the upstream package {name}")
    location = Path(module.__file__).resolve()
    if own_build_prefix() in location.parents:
        missing(f"the upstream package {name} (only the venv's own build, {location.parent}, is)")
    return module


def ros2() -> str:
    """The path of the ``ros2`` command (ros2cli); skips (fails in CI) where there is none."""
    path = shutil.which("ros2")
    if path is None:
        missing("ros2cli (the ros2 command)")
    return path
