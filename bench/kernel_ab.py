"""The kernel's time per period in this tree against another revision, measured alternately.

``compare(rev)`` checks ``rev`` out into a temporary git worktree, then runs the same timing
script (:data:`TIMING`: one BatchStepper lane of that tree's config/default.yaml, nothing
recorded, best of a few runs of ``periods`` periods, in CPU time of the process: waiting for
a core is not counted) in a fresh interpreter of each tree, alternating A, B, A, B ... so that
both see the same machine load, and pairs each round's two figures. On a machine other people
load, wall-clock figures wander by a factor of two and more; CPU time wanders much less, and
the median of the paired ratios is what is robust. Used by ``bench/bench_model.py --compare``.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TIMING = """
import sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from vibro_ros.config import load_scenario
from vibro_ros.model.batch import BatchStepper
params = load_scenario(Path(sys.argv[1]) / "config" / "default.yaml").params
n, best = int(sys.argv[2]), float("inf")
for _ in range(int(sys.argv[3])):
    b = BatchStepper([params])
    b.step(10)
    t0 = time.process_time()
    b.step(n)
    best = min(best, (time.process_time() - t0) / n)
print(best * 1e9)
"""


def _time(tree: Path, script: Path, periods: int, runs: int) -> float:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, str(script), str(tree), str(periods), str(runs)],
                         capture_output=True, text=True, env=env, check=True, cwd=tree)
    return float(out.stdout.split()[-1])


def compare(rev: str, rounds: int = 16, periods: int = 100_000, runs: int = 3) -> dict:
    """ns per period of this tree and of ``rev`` in ``rounds`` alternating rounds: the per-round
    figures and the median, min and max of the paired ratios (this / rev)."""
    with tempfile.TemporaryDirectory(prefix="vibro_kernel_ab_") as tmp:
        other = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(other), rev],
                       check=True, capture_output=True)
        try:
            script = Path(tmp) / "timing.py"
            script.write_text(TIMING)
            for tree in (ROOT, other):          # compile (or load) each kernel once first
                _time(tree, script, 1000, 1)
            here, there = [], []
            for k in range(rounds):
                order = (ROOT, other) if k % 2 == 0 else (other, ROOT)
                got = {tree: _time(tree, script, periods, runs) for tree in order}
                here.append(got[ROOT])
                there.append(got[other])
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(other)],
                           check=False, capture_output=True)
    ratios = [a / b for a, b in zip(here, there)]
    return {"rev": rev, "here": here, "there": there, "ratio": statistics.median(ratios),
            "low": min(ratios), "high": max(ratios), "rounds": rounds, "periods": periods,
            "runs": runs}


if __name__ == "__main__":
    result = compare(sys.argv[1] if len(sys.argv) > 1 else "HEAD")
    print(result)
