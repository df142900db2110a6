"""docs/speed_control.md's model-side section (``python -m tools.control --write``)."""
