"""vibro_ros against an independent MuJoCo model (``python -m vibro_ros.crosscheck``).

The same mechanism is rebuilt in MuJoCo from each parameter set (:mod:`.mjcf`) and
both are run from the static rest state on the default scenario and on variants of it
(excitation frequency, amplitude, phase, k1, friction). Compared after a transient: average
speed (x(T) - x(t0))/(T - t0), vertical amplitude (half the peak-to-peak of y) and the share
of time in each contact mode.

MuJoCo has one friction coefficient and soft contacts, and it needs a feet mass, so each
scenario runs:

* ``model``: vibro_ros as shipped (massless feet, mu_s / mu_k);
* ``mj_k``, ``mj_s``: MuJoCo with mu = mu_k and mu = mu_s (the bracket), feet mass m_f;
* ``twin_k``, ``twin_s``: vibro_ros with MuJoCo's physics choices (m_f, mu_s = mu_k = mu):
  the exact counterpart of each MuJoCo run, which isolates the engines' difference;
* ``model_k``: vibro_ros with massless feet and mu_s = mu_k (isolates the effect of mu_s).

The difference model -> mj_k is then split exactly into friction law (model -> model_k),
feet mass (model_k -> twin_k) and engine (twin_k -> mj_k).

Modules: :mod:`.mjcf` (the MJCF text and the MuJoCo settings; ``mujoco`` imported lazily, a
dev extra), :mod:`.mujoco_model` (the compiled twin and its stepping), :mod:`.mujoco_run` (one
sampled run), :mod:`.probes` (MuJoCo's stick creep, throughput), :mod:`.scenarios` (scenarios, windows, MuJoCo settings variants), :mod:`.runs` (one
run of either engine and its :class:`~.runs.Metrics`; the process pool), :mod:`.compute`
(every comparison -> :class:`~.compute.Results`), :mod:`.verdicts` (acceptance rules),
:mod:`.report` (terminal table, the Markdown section of docs/validation.md, the plot),
:mod:`.cli` (:func:`main`).
"""

from vibro_ros.crosscheck.cli import main
from vibro_ros.crosscheck.compute import compute
from vibro_ros.crosscheck.verdicts import verdicts

__all__ = ["main", "compute", "verdicts"]
