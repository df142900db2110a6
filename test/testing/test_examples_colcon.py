"""``colcon test`` on the example package runs its tests (a package without pytest as its test
dependency gets a silent "0 tests"), in a colcon workspace outside the repository."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = REPO_ROOT / "examples" / "vibro_examples"
VENV_BIN = Path(sys.executable).parent
COLCON_TIMEOUT = 600.0   # [s] wall on a busy 2-core box


def colcon(ws: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=os.pathsep.join([str(VENV_BIN), os.environ.get("PATH", "")]),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run([str(VENV_BIN / "colcon"), "--log-base", str(ws / "log"), *args],
                          cwd=ws, env=env, stdin=subprocess.DEVNULL, capture_output=True,
                          text=True, timeout=COLCON_TIMEOUT)


def test_colcon_test_runs_the_examples_tests(tmp_path):
    ws = tmp_path / "ws"
    shutil.copytree(EXAMPLE, ws / "src" / "vibro_examples",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", ".*"))
    paths = ("--base-paths", str(ws / "src"), "--build-base", str(ws / "build"),
             "--install-base", str(ws / "install"))
    built = colcon(ws, "build", *paths)
    assert built.returncode == 0, built.stdout + built.stderr
    tested = colcon(ws, "test", *paths, "--test-result-base", str(ws / "results"),
                    "--pytest-args", "-k", "zero_target")
    assert tested.returncode == 0, tested.stdout + tested.stderr
    reports = list((ws / "results").rglob("pytest.xml"))
    assert len(reports) == 1, f"colcon test ran no pytest: {tested.stdout}"
    (report,) = reports
    suite = ET.parse(report).getroot()
    suite = suite if suite.tag == "testsuite" else suite.find("testsuite")
    assert int(suite.get("tests")) == 1 and int(suite.get("failures")) == 0, \
        ET.tostring(suite, encoding="unicode")
