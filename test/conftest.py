"""Shared fixtures: an isolated ROS context per test, its executor, and waiting helpers; the
shipped scenario files and their parameter sets (``config_dir``, ``default_params``,
``paper_params``).

The isolation is the public harness's (vibro_ros.testing, docs/testing.md): ``ros_context`` is
the context of its ``vibro_isolation`` fixture, on a DDS domain id no other test process on the
machine holds at the same time (file locks), loopback discovery; ``ros_env`` is the matching
environment for subprocesses. For code that makes its own context from the environment (a
``main()`` called in-process), ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST is set at import and
ROS_DOMAIN_ID names a domain locked for the whole session, or the test's own while it holds
``ros_context``.

Never sleep for a fixed time waiting on DDS: use ``spin_until`` (or ``wait_matched``).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Callable

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
_prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
if sys.prefix not in _prefixes:
    os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join(_prefixes + [sys.prefix])

from rclpy.executors import SingleThreadedExecutor  # noqa: E402  (after the environment is set)

from vibro_ros.config import load_scenario  # noqa: E402
from vibro_ros.testing import lockstep  # noqa: E402
from vibro_ros.testing.isolation import acquire_domain  # noqa: E402

DEFAULT_TIMEOUT = 10.0  # [s] wall time for any DDS wait; generous for a loaded 2-core CI box


def spin_until(executor, predicate: Callable[[], bool], timeout: float = DEFAULT_TIMEOUT) -> bool:
    """Spin ``executor`` until ``predicate()`` is true; return False after ``timeout`` [s]."""
    return lockstep.spin_until(executor, predicate, timeout)


def wait_matched(executor, endpoint, count: int = 1, timeout: float = DEFAULT_TIMEOUT) -> bool:
    """Spin until a publisher sees ``count`` subscriptions, or a subscription ``count`` publishers."""
    return lockstep.wait_matched(executor, endpoint, count, timeout)


@pytest.fixture(scope="session", autouse=True)
def session_domain():
    """A domain for the session's default contexts, held (file lock) until the run ends."""
    domain_id, lock = acquire_domain()
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    try:
        yield domain_id
    finally:
        lock.close()


# Skips that CI's run with the upstream overlay must not have (VIBRO_REQUIRE_ROS=1, .ci/run):
# a test skipped because a real upstream ROS package or the ros2 command is missing fails there,
# whichever helper or importorskip skipped it. Outside that run they skip, naming the package.
UPSTREAM = ("launch", "ros2", "simulation_interfaces", "rosidl_runtime_py",
            "composition_interfaces", "ament index", "upstream")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if (os.environ.get("VIBRO_REQUIRE_ROS") == "1" and report.skipped
            and not hasattr(report, "wasxfail")):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        if any(name in reason for name in UPSTREAM):
            report.outcome = "failed"
            report.longrepr = f"VIBRO_REQUIRE_ROS=1: this test must not skip here: {reason}"


def pytest_configure(config):
    """Hypothesis keeps its caches (constants, unicode data) in a temp dir removed at the end,
    not in ./.hypothesis of the work tree; the property tests use no example database."""
    from hypothesis.configuration import set_hypothesis_home_dir
    home = tempfile.mkdtemp(prefix="vibro_ros-hypothesis-")
    set_hypothesis_home_dir(home)
    config.add_cleanup(lambda: shutil.rmtree(home, ignore_errors=True))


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
def ros_context(vibro_isolation, monkeypatch):
    """An rclpy context of its own on a domain of its own; shut down after the test. While the
    test runs, ROS_DOMAIN_ID names that domain too."""
    monkeypatch.setenv("ROS_DOMAIN_ID", str(vibro_isolation.domain_id))
    return vibro_isolation.context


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


@pytest.fixture(scope="module")
def can_mount():
    """Skips unless unshare(1) can mount a tmpfs in a user namespace (full or read-only disks)."""
    if shutil.which("unshare") is None:
        pytest.skip("no unshare(1)")
    trial = subprocess.run(["unshare", "-Urm", "sh", "-c", "mount -t tmpfs -o size=1m tmpfs /mnt"],
                           capture_output=True, text=True, timeout=30)
    if trial.returncode != 0:
        pytest.skip(f"no mount namespace here: {trial.stderr.strip()}")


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
def ros_env(vibro_isolation) -> dict[str, str]:
    """Environment for subprocesses (installed scripts, ``python -m ...``) on the test's domain:
    loopback discovery, AMENT_PREFIX_PATH, the venv's bin first on PATH, unbuffered output."""
    return dict(vibro_isolation.env)
