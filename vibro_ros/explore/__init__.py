"""``vibro-explore`` (``python -m vibro_ros.explore``): the speed maps of docs/exploration.md.

Runs four speed maps with the batch stepper (vibro_ros.sweep) and the optimum under the base's
force budget, and prints what they show (:func:`~vibro_ros.explore.cli.summary`); the report,
its findings and figures are written from the same runs by the repository's
``python -m tools.explore``. Modules: maps (the runs), cli (main).
"""

from vibro_ros.explore.cli import main

__all__ = ["main"]
