"""Shared fixtures: an isolated ROS context per test, its executor, and waiting helpers; the
shipped scenario files and their parameter sets (``config_dir``, ``default_params``,
``paper_params``).

At import this sets the process environment so that nothing in the test run talks DDS
beyond loopback or to another run: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a
ROS_DOMAIN_ID of this run's own (from the pid, 1..101; override with VIBRO_TEST_DOMAIN_ID).
Subprocesses get the same variables from the ``ros_env`` fixture.

Never sleep for a fixed time waiting on DDS: use ``spin_until`` (or ``wait_matched``).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import pytest

DOMAIN_ID = int(os.environ.get("VIBRO_TEST_DOMAIN_ID", 1 + os.getpid() % 101))
REPO_ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent  # console scripts of `pip install -e .` live here

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
_prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
if sys.prefix not in _prefixes:
    os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join(_prefixes + [sys.prefix])

import rclpy  # noqa: E402  (after the environment is set)
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from vibro_ros.config import load_scenario  # noqa: E402

DEFAULT_TIMEOUT = 10.0  # [s] wall time for any DDS wait; generous for a loaded 2-core CI box


def spin_until(executor, predicate: Callable[[], bool], timeout: float = DEFAULT_TIMEOUT,
               step: float = 0.01) -> bool:
    """Spin ``executor`` until ``predicate()`` is true; return False after ``timeout`` [s]."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=step)
    return True


def wait_matched(executor, endpoint, count: int = 1, timeout: float = DEFAULT_TIMEOUT) -> bool:
    """Spin until a publisher sees ``count`` subscriptions, or a subscription ``count`` publishers."""
    if hasattr(endpoint, "get_subscription_count"):
        matched = endpoint.get_subscription_count
    else:
        matched = endpoint.get_publisher_count
    return spin_until(executor, lambda: matched() >= count, timeout)


def work_tree_snapshot() -> str | None:
    """A digest of the work tree's uncommitted state: ``git status``, the diff of tracked files
    and the content of untracked (not ignored) files; None outside a git checkout."""
    def git(*args: str) -> bytes:
        return subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, check=True,
                              timeout=60).stdout
    try:
        digest = hashlib.sha256(git("status", "--porcelain", "--untracked-files=all"))
        digest.update(git("diff", "HEAD", "--binary"))
        for name in git("ls-files", "--others", "--exclude-standard", "-z").split(b"\0"):
            if name and (REPO_ROOT / name.decode()).is_file():
                digest.update(name + (REPO_ROOT / name.decode()).read_bytes())
    except (OSError, subprocess.SubprocessError):
        return None
    return digest.hexdigest()


@pytest.fixture(scope="session", autouse=True)
def work_tree_unchanged():
    """Tests write into tmp_path only: the run fails if it changed the work tree (a generated
    doc or plot rewritten, a stray output file left behind)."""
    before = work_tree_snapshot()
    yield
    after = work_tree_snapshot()
    assert before == after, (
        "the test run changed the work tree (see `git status` and `git diff`): tests must write "
        "into tmp_path only")


@pytest.fixture
def ros_context():
    """An rclpy context of its own, on this run's domain; shut down after the test."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    try:
        yield ctx
    finally:
        ctx.try_shutdown()


@pytest.fixture
def executor(ros_context):
    """A SingleThreadedExecutor on ``ros_context``. Tests add (and destroy) their own nodes."""
    ex = SingleThreadedExecutor(context=ros_context)
    try:
        yield ex
    finally:
        ex.shutdown(timeout_sec=1.0)


@pytest.fixture(name="spin_until")
def spin_until_fixture():
    """``spin_until(executor, predicate, timeout=10.0) -> bool``."""
    return spin_until


@pytest.fixture(name="wait_matched")
def wait_matched_fixture():
    """``wait_matched(executor, publisher_or_subscription, count=1, timeout=10.0) -> bool``."""
    return wait_matched


@pytest.fixture(scope="session")
def config_dir() -> Path:
    """The shipped scenario files."""
    return REPO_ROOT / "config"


@pytest.fixture(scope="session")
def default_params(config_dir):
    return load_scenario(config_dir / "default.yaml").params


@pytest.fixture(scope="session")
def massless_params(config_dir):
    """The paper's massless-feet model (config/massless.yaml), compared with the paper."""
    return load_scenario(config_dir / "massless.yaml").params


@pytest.fixture(scope="session")
def paper_params(config_dir):
    return load_scenario(config_dir / "paper.yaml").params


@pytest.fixture
def ros_env() -> dict[str, str]:
    """Environment for subprocesses (installed scripts, ``python -m ...``): same DDS isolation,
    AMENT_PREFIX_PATH, the venv's bin first on PATH, unbuffered output."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
    env["PATH"] = os.pathsep.join([str(VENV_BIN), env.get("PATH", "")])
    env["PYTHONUNBUFFERED"] = "1"
    return env
