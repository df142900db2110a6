"""ROS 2 message definitions and their exact CDR encoding, shared by the ROS side and the recorder.

Modules: ``schema`` (ros2msg schema texts and field lists from the installed .msg files) and
``cdr`` (exact CDR encoders generated from those fields). Neither imports rclpy at import
time, so the recorder and the nodes' publishers use one encoder without depending on each
other. Nothing is imported here, so that importing one module does not load the others.
"""
