"""Two pytest processes on one machine, each with a sim and a pusher running at the same
time, do not hear each other: each gets a domain of its own and sees exactly its own
traffic, and both see the same odom stream (the runs are deterministic)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
CASE = Path(__file__).with_name("parallel_case.py")
PYTEST_TIMEOUT = 300.0   # [s] wall for both pytest subprocesses on a busy 2-core box


def test_two_pytest_processes_in_parallel_do_not_interfere(tmp_path):
    procs = []
    for me, other in (("a", "b"), ("b", "a")):
        env = dict(os.environ, VIBRO_PARALLEL_ME=str(tmp_path / me),
                   VIBRO_PARALLEL_OTHER=str(tmp_path / other),
                   VIBRO_PARALLEL_OUT=str(tmp_path / f"{me}.json"))
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "--vibro-no-bag",
             "--basetemp", str(tmp_path / f"basetemp_{me}"), str(CASE)],
            cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
    outputs = [proc.communicate(timeout=PYTEST_TIMEOUT)[0] for proc in procs]
    for proc, output in zip(procs, outputs):
        assert proc.returncode == 0, output
    a, b = (json.loads((tmp_path / f"{me}.json").read_text()) for me in "ab")
    assert a["domain"] != b["domain"]
    for seen in (a, b):
        # 5 s at 100 Hz: every odom of its own sim and no other; every command its own
        assert seen["odom"] == 500 and seen["sent"] == seen["commands"] == 500
    assert a["digest"] == b["digest"]
