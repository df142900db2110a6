"""docs/exploration.md: the text, findings and figures made from vibro_ros.explore's maps.

``python -m tools.explore`` prints the report; ``--write`` regenerates docs/exploration.md and
docs/img/explore_*.png, ``-o FILE`` writes it elsewhere; ``--quick`` runs coarse grids.
Modules: findings (the figures, one record per map), figures (the PNGs), text (the Markdown).
"""
