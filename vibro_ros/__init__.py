"""vibro_ros: a ROS 2 simulator of the vibration-driven robot's suspension model.

Layout (README, "Layout"): ``model/`` is the physics at the bottom (numpy/scipy/numba, no
ROS; its public API is exported from ``vibro_ros.model``), ``config`` / ``params_file`` load
scenarios above it, ``ros/`` is the thin rclpy node layer, ``recording/`` MCAP logging and
replay, and the studies sit side by side on the model: ``sweep/``, ``optimize``,
``explore/``, ``crosscheck/`` (an independent MuJoCo model), ``robustness/``, ``control/``;
``testing/`` is the public test harness. The top-level command modules (``analyze``,
``run``, ``validate``) drive the model.
"""

__version__ = "0.1.0"
