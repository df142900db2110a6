"""vibro_ros: a ROS 2 simulator of the vibration-driven robot's suspension model.

Layout: ``model/`` is the physics (numpy/scipy only, no ROS), ``ros/`` the thin rclpy
node layer, ``recording/`` MCAP logging and replay, ``crosscheck/`` the comparison with an
independent MuJoCo model (``python -m vibro_ros.crosscheck``), and the top-level command
modules (``analyze``, ``run``, ``validate``, ``sweep``, ``optimize``) drive the model.
"""

__version__ = "0.1.0"
