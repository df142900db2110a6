"""Scale and structure: the starts on a Dask scheduler give the same fit as here, and the fit
package runs without ROS."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from vibro_ros.fit.names import parse_free
from vibro_ros.fit.pipeline import FitOptions, fit
from vibro_ros.fit.synth import model_log
from vibro_ros.model import Params


def test_starts_on_a_dask_scheduler_match_the_local_fit():
    distributed = pytest.importorskip("distributed")
    truth = Params().replace(c2=57.0, mu_k=0.46)
    log = model_log(truth, 5.0, seed=2)
    free = parse_free("c2,mu_k", Params())
    options = FitOptions(starts=2, jobs=1)
    here = fit(log, Params(), free, options)
    with distributed.LocalCluster(host="127.0.0.1", protocol="tcp", n_workers=1, threads_per_worker=1,
                                  processes=False, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        there = fit(log, Params(), free, options, client=client)
    assert there.converged and here.converged
    for a, b in zip(here.estimates, there.estimates):
        assert a.value == pytest.approx(b.value, rel=1e-6)


def test_the_fit_package_never_imports_rclpy(tmp_path):
    script = tmp_path / "check.py"
    script.write_text(
        "import json, sys\n"
        "import vibro_ros.fit, vibro_ros.fit.cli, vibro_ros.fit.campaign, vibro_ros.fit.report\n"
        "from vibro_ros.fit import fit, parse_free, read_log\n"
        "from vibro_ros.fit.synth import model_log\n"
        "from vibro_ros.model import Params\n"
        "fit(model_log(Params(), 2.0), Params(), parse_free('c2', Params()))\n"
        "print(json.dumps(sorted(m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.'))))\n")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
