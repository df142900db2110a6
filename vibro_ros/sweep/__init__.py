"""Speed maps over a grid of parameters (``vibro-sweep``; the CLI's help in
:mod:`vibro_ros.sweep.cli`).

Modules: ``names`` (parameter names, aliases, :func:`apply`), ``expr`` (numbers with ``pi``),
``axes`` (:func:`parse_axis`, grid checks), ``runner`` (:func:`run_lanes`, :func:`sweep`, Dask),
``table`` (CSV), ``plot`` (PNG maps), ``progress`` (progress bar), ``cli`` (:func:`main`).
"""

from vibro_ros.sweep.axes import MAX_LANES, Axis, check_axes, parse_axis
from vibro_ros.sweep.cli import main
from vibro_ros.sweep.expr import parse_number
from vibro_ros.sweep.names import ALIASES, DERIVED, DIRECT, apply, check_value, known_names, targets
from vibro_ros.sweep.plot import plot
from vibro_ros.sweep.progress import Progress
from vibro_ros.sweep.runner import CHUNK, SweepResult, connect, natural_frequencies, run_lanes, sweep
from vibro_ros.sweep.table import read_csv, write_csv

__all__ = ["ALIASES", "CHUNK", "DERIVED", "DIRECT", "MAX_LANES", "Axis", "Progress", "SweepResult",
           "apply", "check_axes", "check_value", "connect", "known_names", "main",
           "natural_frequencies", "parse_axis", "parse_number", "plot", "read_csv", "run_lanes",
           "sweep", "targets", "write_csv"]
