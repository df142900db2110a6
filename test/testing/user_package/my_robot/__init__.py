"""A user's package outside vibro_ros, tested through its public harness only."""
