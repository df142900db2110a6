"""Example user nodes tested against the vibro_ros virtual robot (see docs/testing.md)."""
