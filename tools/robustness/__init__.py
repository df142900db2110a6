"""docs/validation.md's robustness section (``python -m tools.robustness --write``)."""
