"""The package builds with colcon (from the venv) and its installed scripts run.

This is the ROS-native workflow of the README: ``colcon build``, ``source install/setup.bash``,
then the executables in ``install/vibro_ros/lib/vibro_ros`` (what ``ros2 run vibro_ros sim``
starts), with the venv's Python.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent
EXECUTABLES = ("sim", "drive", "record", "play")
# `ros2 run vibro_ros NAME` names; on the venv's PATH the same programs are vibro-NAME.
ROS_NAMES = {"sim", "drive", "fleet", "speed_controller", "record", "play", "recover"}
NOT_SOURCE = ("build", "install", "log", "bags", "__pycache__", "*.egg-info", ".*")


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """A colcon workspace with a copy of this source tree, built once for the module."""
    ws = tmp_path_factory.mktemp("colcon_ws")
    shutil.copytree(REPO_ROOT, ws / "src" / "vibro_ros", ignore=shutil.ignore_patterns(*NOT_SOURCE))
    cmd = [str(VENV_BIN / "colcon"), "--log-base", str(ws / "log"), "build",
           "--base-paths", str(ws / "src"), "--build-base", str(ws / "build"),
           "--install-base", str(ws / "install"), "--event-handlers", "console_direct+"]
    env = dict(os.environ, PATH=os.pathsep.join([str(VENV_BIN), os.environ.get("PATH", "")]))
    done = subprocess.run(cmd, cwd=ws, env=env, stdin=subprocess.DEVNULL, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, f"colcon build failed:\n{done.stdout}\n{done.stderr}"
    return ws


def in_workspace(ws, command, env, timeout=60):
    """Run a shell ``command`` after sourcing the workspace's install/setup.bash."""
    script = f'source "{ws}/install/setup.bash" && {command}'
    return subprocess.run(["bash", "-c", script], cwd=ws, env=env, stdin=subprocess.DEVNULL,
                          capture_output=True, text=True, timeout=timeout)


def test_install_layout(workspace):
    prefix = workspace / "install" / "vibro_ros"
    assert (prefix / "share/ament_index/resource_index/packages/vibro_ros").is_file()
    assert (prefix / "share/vibro_ros/package.xml").is_file()
    assert (prefix / "share/vibro_ros/config/default.yaml").is_file()
    assert (prefix / "share/vibro_ros/launch/sim.launch.py").is_file()
    # PEP 561 marker next to the installed modules: type checkers use the inline hints.
    assert [p.parent.name for p in prefix.rglob("site-packages/vibro_ros/py.typed")] == ["vibro_ros"]
    for name in EXECUTABLES:
        exe = prefix / "lib" / "vibro_ros" / name
        assert exe.is_file() and os.access(exe, os.X_OK), exe
        shebang = exe.read_text().splitlines()[0]
        assert Path(shebang[2:].strip()).parent == VENV_BIN, f"{exe} runs {shebang!r}"


def test_lib_has_the_ros_names_and_the_tools(workspace):
    """lib/vibro_ros (what `ros2 run` searches) has the ROS names, no vibro-sim twin; the
    tools (vibro-run, ...) have their one name there too; no bin/ on the workspace's PATH."""
    prefix = workspace / "install" / "vibro_ros"
    names = {p.name for p in (prefix / "lib" / "vibro_ros").iterdir()}
    others = names - ROS_NAMES
    assert ROS_NAMES <= names, sorted(names)
    assert others and all(n.startswith("vibro-") for n in others), sorted(others)
    assert not {"vibro-" + n.replace("_", "-") for n in ROS_NAMES} & names, sorted(names)
    assert not (prefix / "bin").exists()


def test_ament_index_resolves_the_installed_package(workspace, ros_env):
    """What ``ros2 run vibro_ros sim`` does to find the executable, and the code that runs."""
    probe = ("from ament_index_python.packages import get_package_prefix as p, "
             "get_package_share_directory as s; import vibro_ros; "
             "print(p('vibro_ros')); print(s('vibro_ros')); print(vibro_ros.__file__)")
    done = in_workspace(workspace, f'"{sys.executable}" -c "{probe}"', ros_env)
    assert done.returncode == 0, done.stderr
    prefix, share, module = done.stdout.split()
    install = workspace / "install" / "vibro_ros"
    assert Path(prefix) == install
    assert Path(share) == install / "share" / "vibro_ros"
    assert Path(module).is_relative_to(install), module


def test_the_install_finds_its_config_without_a_sourced_workspace(workspace, ros_env):
    """A user's plain ``pytest`` with the colcon install on the path but nothing sourced:
    the default scenario comes from the install's share/, not from the source tree."""
    (site,) = (workspace / "install" / "vibro_ros").rglob("site-packages")
    probe = ("from vibro_ros.ros.parameters import default_scenario_path as d; "
             "import vibro_ros; print(d()); print(vibro_ros.__file__)")
    env = {k: v for k, v in ros_env.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH")}
    done = subprocess.run([sys.executable, "-c", probe], env={**env, "PYTHONPATH": str(site)},
                          cwd=workspace, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    config, module = done.stdout.split()
    install = workspace / "install" / "vibro_ros"
    assert Path(module).is_relative_to(install), module
    assert Path(config) == install / "share" / "vibro_ros" / "config" / "default.yaml"


def test_sim_help(workspace, ros_env):
    prefix = workspace / "install" / "vibro_ros"
    done = in_workspace(workspace, f'"{prefix}/lib/vibro_ros/sim" --help', ros_env)
    assert done.returncode == 0, done.stderr
    text = done.stdout + done.stderr
    assert "--duration" in text and "real_time_factor" in text, text


def test_sim_short_run(workspace, ros_env):
    """One simulated second as fast as possible on the installed default scenario: exit 0."""
    prefix = workspace / "install" / "vibro_ros"
    params = prefix / "share" / "vibro_ros" / "config" / "default.yaml"
    done = in_workspace(workspace, f'"{prefix}/lib/vibro_ros/sim" --duration 1.0 '
                        f'--real-time-factor 0 --ros-args --params-file "{params}"', ros_env)
    assert done.returncode == 0, f"{done.stdout}\n{done.stderr}"
    assert "Traceback" not in done.stderr, done.stderr
