"""MCAP recording and replay in rosbag2's format (see docs/recording.md).

Modules (message schemas and CDR encoders live in :mod:`vibro_ros.messages`): ``qos`` and
``metadata`` (rosbag2 QoS profiles and metadata.yaml, version 9, and the ``rosbag2`` MCAP
record), ``writer`` (the bag writer, ``BagOptions``) with
``fastmcap``, ``lock`` (the lock file of a bag being recorded), ``recorder`` (in-process
recording for the sim), ``derive`` (/tf from odometry, message stamps), ``reader`` (the strict
reader for play), ``scan`` (the checking, salvaging reader for recover); the commands
``record_node``, ``play`` and ``recover``. The sample bag's script is bags/make_sample.py:
it runs the sim node, which imports this package, never the other way round.
Nothing is imported here, so that importing one module does not load ROS.
"""
