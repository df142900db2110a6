"""docs/validation.md's MuJoCo cross-check section (``python -m tools.crosscheck --write``)."""
