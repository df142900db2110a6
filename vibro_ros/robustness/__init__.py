"""The robustness campaign (``python -m vibro_ros.robustness``): seeded random command
programs and excitations on one scenario, checked for model failures, non-finite values,
ground penetration, legs past their stops and energy residuals.

Modules: :mod:`.programs` (random command programs and excitations), :mod:`.campaign` (one
run, the parallel campaign, its checks), :mod:`.report` (the section of docs/validation.md),
:mod:`.cli` (:func:`main`). The node soak run is :mod:`vibro_ros.ros.soak`.
"""
