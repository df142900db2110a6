"""``vibro-explore`` (``python -m vibro_ros.explore``): the exploration report.

Runs the speed maps of docs/exploration.md with the batch stepper (vibro_ros.sweep) and
prints the report; ``-o FILE`` writes it with img/explore_*.png beside it, ``--write``
regenerates the repository's docs/exploration.md. Every number and every finding in the
document is computed from these runs. ``--quick`` runs coarse grids (a smoke test).

Modules: maps (the runs), findings (the figures, one record per map), figures (the PNGs),
text (the Markdown sections), cli (main).
"""

from vibro_ros.explore.cli import main

__all__ = ["main"]
