"""Record the Stepper's trajectories as regression data for the physics kernel.

Run from the repository root: ``python test/model/data/make_regression.py COMMIT``.
Writes ``test/model/data/regression.npz``: per scenario, every 20th period of 2 s of the
trajectory columns (vibro_ros.model.simulate.COLUMNS) from rest, plus the source commit.
Scenarios: the default scenario, the cross-check's variants of it and the batch test's cases.
The data in the repository was recorded at commit 62ba947 (the pure-Python Stepper), when
config/default.yaml held the massless-feet set that config/massless.yaml holds now; the
scenarios are built from massless.yaml so that test_kernel.py rebuilds the same parameter sets.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.model.simulate import COLUMNS, simulate

ROOT = Path(__file__).resolve().parents[3]
EVERY = 20
DURATION = 2.0


def scenarios():
    base = load_scenario(ROOT / "config" / "massless.yaml").params
    ex = base.with_excitation
    return {
        "default": base,
        "omega25": ex(x_omega=25.0, y_omega=25.0),
        "omega40": ex(x_omega=40.0, y_omega=40.0),
        "amp60": ex(x_amplitude=60.0, y_amplitude=60.0),
        "amp150x": ex(x_amplitude=150.0),
        "phase90": ex(y_phase=math.pi / 2),
        "k1_2e4": base.replace(k1=2.0e4),
        "mu04_03": base.replace(mu_s=0.4, mu_k=0.3),
        "mu08_05": base.replace(mu_s=0.8),
        "omega20": ex(x_omega=20.0, y_omega=20.0),
        "slips_backward": ex(x_offset=-100.0, x_amplitude=60.0, y_amplitude=60.0, x_omega=10.0,
                             y_omega=10.0, y_phase=math.pi / 2),
        "flies": ex(y_amplitude=250.0, y_phase=math.pi),
        "two_frequencies": ex(y_omega=45.0, y_amplitude=150.0),
        "damped_legs": base.replace(c1=10.0, c2=80.0, mu_s=0.5, mu_k=0.4),
        "massive_flies": base.replace(foot_mass=1.0).with_excitation(y_amplitude=300.0),
        "massive_backward": base.replace(foot_mass=1.0).with_excitation(
            x_offset=-100.0, x_amplitude=60.0, x_omega=10.0, y_omega=10.0),
    }


def main(argv: list[str]) -> int:
    commit = argv[1] if len(argv) > 1 else "unknown"
    out = {"commit": np.array(commit), "columns": np.array(COLUMNS)}
    for name, params in scenarios().items():
        traj = simulate(params, DURATION)
        out[name] = traj.data[::EVERY]
        out[name + "_params"] = np.array(repr(params))
    np.savez_compressed(Path(__file__).with_name("regression.npz"), **out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
