"""Old path of :mod:`vibro_ros.messages.schema`, kept while vibro_ros/ros/live_view.py imports it."""

from vibro_ros.messages.schema import MessageDefinitions, normalize_type_name  # noqa: F401
