"""Old path of :mod:`vibro_ros.messages.cdr`, kept while docs/ros_interface.md names it."""

from vibro_ros.messages.cdr import CdrEncoders  # noqa: F401
