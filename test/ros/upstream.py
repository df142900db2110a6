"""The real upstream ROS 2 packages in tests (launch, launch_ros, ros2cli,
simulation_interfaces, ...): where they come from, skipping where they are missing, and
driving the package as a ROS user does (``ros2 launch``, ``ros2 run``, ``ros2 param``,
``ros2 service call``, ``ros2 action``).

PyPI's Jazzy wheels lack these packages, so such tests need either a sourced ROS 2 Jazzy or the
project's upstream overlay (built from ../shared/ros-upstream over the venv). Where neither is
there they skip with a reason that names both (:func:`missing`, :func:`need`). Where
``VIBRO_REQUIRE_ROS=1`` they fail instead: CI's run with the overlay sourced (.ci/run, part 3)
sets it, so that run cannot pass with them skipped; the README's plain ``make test`` (CI's
part 1, CI=true too) is the machine of a user without ROS, where skipping is right.
Tests that need them are marked ``upstream`` (``pytest -m upstream`` selects them).

``ros_workspace`` builds this package with colcon into a temporary workspace once per session
(what ``make build`` does), and :func:`user_command` runs a shell command after sourcing its
``install/setup.bash``, as a user's terminal would.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent
HOW = ("a sourced ROS 2 Jazzy (source /opt/ros/jazzy/setup.bash) or the project's upstream "
       "overlay (P=$(../shared/ros-upstream/install.sh --venv .venv | tail -1); "
       "source $P/setup.sh)")
NOT_SOURCE = ("build", "install", "log", "bags", "__pycache__", "*.egg-info", ".*")
BUILD_TIMEOUT = 300.0   # [s] wall: colcon build of this package on a loaded 2-core box
STOP_GRACE = 15.0       # [s] wall: launch's own SIGTERM (5 s) and SIGKILL (10 s) escalation


def required() -> bool:
    """Whether a missing upstream package fails the test (CI's overlay run) or skips it."""
    return os.environ.get("VIBRO_REQUIRE_ROS") == "1"


def missing(what: str) -> None:
    """Skip (fail where :func:`required`) because ``what`` is not installed."""
    text = f"{what} is not installed: it needs {HOW}"
    if required():
        pytest.fail(f"VIBRO_REQUIRE_ROS=1: {text}", pytrace=False)
    pytest.skip(text)


def need(*modules: str, ros2: bool = False) -> None:
    """Skip (fail where :func:`required`) unless the Python ``modules`` import and, with
    ``ros2``, the ``ros2`` command is on PATH."""
    absent = [m for m in modules if importlib.util.find_spec(m) is None]
    if ros2 and shutil.which("ros2") is None:
        absent.append("the ros2 command (ros2cli)")
    if absent:
        missing(", ".join(absent))


def own_build_prefix() -> Path:
    """Where scripts/bootstrap.sh builds the project's own simulation_interfaces (in the venv)."""
    return Path(sys.prefix) / "opt" / "vibro_simulation_interfaces"


def upstream_package(name: str):
    """The module ``name`` from a real install (a sourced ROS or the overlay), not the venv's
    own build of it; skips (fails where :func:`required`) where there is none."""
    try:
        module = importlib.import_module(name)
    except ImportError:
        missing(f"the upstream package {name}")
    location = Path(module.__file__).resolve()
    if own_build_prefix() in location.parents:
        missing(f"the upstream package {name} (only the venv's own build, {location.parent}, is)")
    return module


def ros2() -> str:
    """The path of the ``ros2`` command (ros2cli); skips (fails where :func:`required`) where
    there is none."""
    path = shutil.which("ros2")
    if path is None:
        missing("ros2cli (the ros2 command)")
    return path


@pytest.fixture(scope="session")
def ros_workspace(tmp_path_factory) -> Path:
    """A colcon workspace with this source tree built into ``install/`` (``make build``)."""
    need("launch", "launch_ros", "ros2cli", ros2=True)
    ws = tmp_path_factory.mktemp("ros_ws")
    shutil.copytree(REPO_ROOT, ws / "src" / "vibro_ros", ignore=shutil.ignore_patterns(*NOT_SOURCE))
    # the example package would be built too; only vibro_ros is needed here
    shutil.rmtree(ws / "src" / "vibro_ros" / "examples", ignore_errors=True)
    cmd = [str(VENV_BIN / "colcon"), "--log-base", str(ws / "log"), "build",
           "--base-paths", str(ws / "src"), "--build-base", str(ws / "build"),
           "--install-base", str(ws / "install")]
    env = dict(os.environ, PATH=os.pathsep.join([str(VENV_BIN), os.environ.get("PATH", "")]))
    done = subprocess.run(cmd, cwd=ws, env=env, stdin=subprocess.DEVNULL, capture_output=True,
                          text=True, timeout=BUILD_TIMEOUT)
    assert done.returncode == 0, f"colcon build failed:\n{done.stdout}\n{done.stderr}"
    return ws


def user_script(ws: Path, command: str) -> list[str]:
    """``bash -c`` running ``command`` after ``source install/setup.bash`` of ``ws``."""
    return ["bash", "-c", f'source "{ws}/install/setup.bash" && {command}']


def user_command(ws: Path, command: str, env: dict[str, str], timeout: float = 120.0,
                 cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``command`` in a shell with the workspace sourced, in a process group of its own;
    its output as text. AssertionError if a process of the group outlives the command (a
    node left behind would publish into later tests' domains)."""
    proc = subprocess.Popen(user_script(ws, command), cwd=cwd or ws, env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    out, err = communicate_or_kill(proc, timeout, f"{command!r} still running after")
    assert_group_ended(proc.pid, f"{command!r}:\n{out}{err}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def communicate_or_kill(proc: subprocess.Popen, timeout: float, what: str) -> tuple[str, str]:
    """``proc.communicate()`` within ``timeout`` [s]; else the process group is killed and
    AssertionError says ``what``, the timeout and the output."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        raise AssertionError(f"{what} after {timeout:g} s:\n{out}{err or ''}") from None


def assert_group_ended(pgid: int, what: str, grace: float = STOP_GRACE) -> None:
    """AssertionError (after killing them) if processes of the group ``pgid`` still run
    ``grace`` [s] after its leader ended."""
    deadline = time.monotonic() + grace
    while True:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return
        if time.monotonic() > deadline:
            os.killpg(pgid, signal.SIGKILL)
            raise AssertionError(f"a process outlived {what}")
        time.sleep(0.1)   # polling for exits of processes that are not our children


def start_user_command(ws: Path, command: str, env: dict[str, str],
                       cwd: Path | None = None) -> subprocess.Popen:
    """Start ``command`` (workspace sourced) in its own session: a process group of its own,
    as a terminal gives a foreground job; its output (both streams) in ``stdout``."""
    return subprocess.Popen(user_script(ws, f"exec {command}"), cwd=cwd or ws, env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def interrupt_group(proc: subprocess.Popen, timeout: float) -> tuple[int, str]:
    """Ctrl-C as a terminal sends it (SIGINT to the whole process group); the exit status
    and the output. Kills the group if it has not ended after ``timeout`` [s]."""
    try:
        os.killpg(proc.pid, signal.SIGINT)
    except ProcessLookupError:
        pass
    out, _ = communicate_or_kill(proc, timeout, "still running, SIGINT sent")
    assert_group_ended(proc.pid, f"the stopped command:\n{out}")
    return proc.returncode, out
