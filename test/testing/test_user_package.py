"""The harness from a user's own package outside the repository (a copy of user_package/ in
tmp_path): plain ``pytest`` without AMENT_PREFIX_PATH, the marker's namespace reaching the
user's node, the cmd_vel fixture with one speed map per session, and the bag path of a failed
test in the JUnit XML with either junit family."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

TEMPLATE = Path(__file__).resolve().parent / "user_package"
PYTEST_TIMEOUT = 600.0   # [s] wall for a pytest subprocess on a busy 2-core box


@pytest.fixture
def user_package(tmp_path) -> Path:
    """The user's package, outside the repository; its tests as pytest collects them."""
    root = tmp_path / "my_ws" / "src" / "my_robot"
    shutil.copytree(TEMPLATE, root)
    (root / "test" / "my_tests.py").rename(root / "test" / "test_my_robot.py")
    return root


def user_pytest(root: Path, *args: str, fail: bool = False) -> subprocess.CompletedProcess:
    """``python -m pytest`` in ``root`` as a user runs it: no AMENT_PREFIX_PATH, nothing of
    the repository on the path."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH", "COLCON_PREFIX_PATH")}
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", MY_ROBOT_FAIL="1" if fail else "0")
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q",
                           "--basetemp", str(root.parent / "basetemp"), *args],
                          cwd=root, env=env, capture_output=True, text=True,
                          timeout=PYTEST_TIMEOUT)


def test_a_users_package_runs_with_plain_pytest(user_package):
    result = user_pytest(user_package, "-rs")
    out = result.stdout + result.stderr
    assert result.returncode == 0, out
    # the namespace test, the two cmd_vel tests (one map), the sim process; the one that fails
    # on purpose skipped
    assert "4 passed, 1 skipped" in result.stdout, out
    assert "AMENT_PREFIX_PATH" not in out


@pytest.mark.parametrize("family", ["xunit1", "xunit2"])
def test_the_bag_of_a_failed_test_is_a_junit_property(user_package, family):
    report = user_package.parent / f"{family}.xml"
    result = user_pytest(user_package, "-k", "fails_on_purpose or namespace",
                         f"--junitxml={report}", "-o", f"junit_family={family}", fail=True)
    assert result.returncode == 1, result.stdout + result.stderr
    cases = {case.get("name"): case for case in ET.parse(report).iter("testcase")}
    failed = cases["test_fails_on_purpose"]
    assert failed.find("failure") is not None
    (bag,) = [p.get("value") for p in failed.iter("property") if p.get("name") == "vibro_ros_bag"]
    assert (Path(bag) / "metadata.yaml").is_file()     # kept, and where the property says
    passed = cases["test_pusher_drives_the_robot_in_its_namespace"]
    assert passed.find("failure") is None and not list(passed.iter("property"))
