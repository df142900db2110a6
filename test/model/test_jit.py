"""The kernel's compiler: one cache for every install of the same sources, one line when it
compiles, and the plain-njit fallback for an untested numba giving the same bits."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from vibro_ros.model import jit
from vibro_ros.model.params import Params
from vibro_ros.model.stepper import Stepper

TIMEOUT = 600   # [s] wall: a compile without cache on a busy 2-core box
USER_MODULE = '''
from vibro_ros.model.jit import jit

@jit
def twice(x):
    return 2.0 * x
'''
RUN_MODULE = '''
import sys
sys.path.insert(0, sys.argv[1])
import user_kernel
print(user_kernel.twice(1.25))
'''


def clean_env(tmp_path: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT", jit.PLAIN_ENV)}
    return dict(env, XDG_CACHE_HOME=str(tmp_path / "cache"), **extra)


def run_copy(tmp_path: Path, where: str, source: str = USER_MODULE):
    folder = tmp_path / where
    folder.mkdir()
    (folder / "user_kernel.py").write_text(source)
    script = tmp_path / "run.py"
    script.write_text(RUN_MODULE)
    return subprocess.run([sys.executable, str(script), str(folder)], env=clean_env(tmp_path),
                          capture_output=True, text=True, timeout=TIMEOUT, check=True)


@pytest.mark.skipif(bool(jit.FALLBACK), reason="the fallback has no on-disk cache")
def test_two_installs_of_the_same_sources_share_one_compile(tmp_path):
    first = run_copy(tmp_path, "venv_site_packages")
    assert first.stdout.strip() == "2.5"
    (line,) = first.stderr.splitlines()
    assert line.startswith(jit.COMPILING) and str(tmp_path / "cache" / "vibro_ros") in line
    second = run_copy(tmp_path, "colcon_install")     # other path, same sources: loaded
    assert second.stdout.strip() == "2.5" and second.stderr == ""
    edited = run_copy(tmp_path, "edited", USER_MODULE.replace("2.0 * x", "3.0 * x"))
    assert edited.stdout.strip() == "3.75" and jit.COMPILING in edited.stderr
    assert list((tmp_path / "cache" / "vibro_ros").glob("kernel-*/user_kernel.twice-*.nbi"))


def test_only_the_newest_kernel_caches_are_kept(tmp_path):
    for i in range(jit.KEEP_CACHES + 3):
        folder = tmp_path / f"kernel-0.68.1-{i:016x}"
        folder.mkdir()
        os.utime(folder, (1000.0 + i, 1000.0 + i))
    (tmp_path / "foxglove-client-1").mkdir()          # not a kernel cache: kept
    jit._prune(tmp_path)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ["foxglove-client-1"] + [f"kernel-0.68.1-{i:016x}"
                                            for i in range(3, jit.KEEP_CACHES + 3)]


def test_an_untested_numba_gets_the_fallback(monkeypatch):
    monkeypatch.delenv(jit.PLAIN_ENV, raising=False)
    monkeypatch.setattr(numba, "__version__", "99.1.0")
    assert "numba 99.1.0 is not a tested version" in jit._fallback_reason()
    monkeypatch.setattr(numba, "__version__", "%d.%d.0" % jit.TESTED_NUMBA[-1])
    assert jit._fallback_reason() == ""
    monkeypatch.setenv(jit.PLAIN_ENV, "1")
    assert jit._fallback_reason() == f"{jit.PLAIN_ENV}=1"


def test_the_plain_njit_fallback_gives_the_same_bits(tmp_path):
    """No private numba parts (no cache classes, no borrow): the kernel compiled anew gives
    the same trajectory bit for bit (feet flying, the floor hit, a held force)."""
    script = tmp_path / "run.py"
    script.write_text(
        "import sys, numpy as np\n"
        "from vibro_ros.model import jit\n"
        "from vibro_ros.model.params import Params\n"
        "from vibro_ros.model.stepper import Stepper\n"
        "assert jit.FALLBACK, 'not the fallback'\n"
        "p = Params().with_excitation(y_amplitude=700.0, x_omega=20.0, y_omega=20.0)\n"
        "st = Stepper(p)\n"
        "st.advance(150)\n"
        "np.save(sys.argv[1], st.advance(100, (-300.0, -200.0)).data)\n")
    out = tmp_path / "plain.npy"
    done = subprocess.run([sys.executable, str(script), str(out)],
                          env=clean_env(tmp_path, **{jit.PLAIN_ENV: "1"}),
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert "plain njit" in done.stderr and jit.COMPILING not in done.stderr
    assert not (tmp_path / "cache").exists()             # nothing cached by the fallback
    st = Stepper(Params().with_excitation(y_amplitude=700.0, x_omega=20.0, y_omega=20.0))
    st.advance(150)
    np.testing.assert_array_equal(np.load(out), st.advance(100, (-300.0, -200.0)).data)
