"""MCAP recording and replay in rosbag2's format (see docs/recording.md).

Modules: ``schema`` (ros2msg schema texts from the installed .msg files), ``cdr`` (exact CDR
encoders), ``qos`` and ``metadata`` (rosbag2 QoS profiles and metadata.yaml, version 9),
``writer`` (the bag writer) with ``fastmcap``, ``recorder`` (in-process recording for the
sim), ``derive`` (/tf from odometry, message stamps), ``reader`` (strict and salvaging
readers); the commands ``record_node``, ``play`` and ``recover``; ``sample`` (bags/).
Nothing is imported here, so that importing one module does not load ROS.
"""
