"""The speed controller's output to the ideal generator: the wanted gait as the sim's
generator parameters (``excitation.x.*``, ``excitation.y.*``), one SetParametersAtomically
call at a time on ``<sim>/set_parameters_atomically``. The force is then made inside the sim,
in sim time, exact at any real-time factor and independent of DDS latency. A gait the sim
refused is not sent again; with ``excitation_lease`` (ros/lease.py) the applied gait is sent
again with the lease every quarter of it, and a sim without the lease is driven without one.
"""

from __future__ import annotations

import time

from rcl_interfaces.srv import SetParametersAtomically
from rclpy.exceptions import NameValidationException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vibro_ros.control import Gait
from vibro_ros.exceptions import ConfigError
from vibro_ros.ros.speed_parameters import LEASE_SETTING

LOG_THROTTLE = 2.0        # [s] wall between repeated warnings
CALL_TIMEOUT = 5.0        # [s] wall: a parameter call unanswered this long is dropped


class ParameterOutput:
    """Sets ``node``'s wanted gait on the sim ``sim`` (a node name, relative or absolute),
    counting in ``counters`` (parameter_sets, parameter_sets_refused, lease_renewals);
    ``lease`` [s] the excitation lease to set with each gait (0: none).

    Raises
    ------
    ConfigError
        ``sim`` is no valid node name.
    """

    def __init__(self, node: Node, sim: str, counters, lease: float) -> None:
        try:
            self.client = node.create_client(SetParametersAtomically,
                                             f"{sim}/set_parameters_atomically")
        except NameValidationException as exc:
            reason = str(exc).splitlines()[0].rstrip(":")
            raise ConfigError(f"parameter sim: {sim!r} is no valid node name ({reason})") from None
        self.node, self.counters, self.lease = node, counters, float(lease)
        self.service = self.client.srv_name
        self.wanted: Gait | None = None
        self.applied: Gait | None = None        # what the sim accepted last
        self.refused: Gait | None = None        # a gait the sim refused (not sent again)
        self._in_flight: tuple[Gait, object, float] | None = None   # (gait, future, wall)
        self._lease_sent_ns = -(1 << 62)      # node clock of the last set sent with the lease

    @property
    def ready(self) -> bool:
        """The sim's parameter service is there."""
        return self.client.service_is_ready()

    def send(self, wanted: Gait) -> None:
        """Ask the sim for ``wanted`` (or renew the lease on it): one call at a time."""
        self.wanted = wanted
        if self._in_flight is not None:
            _, future, sent = self._in_flight
            if future.done() or time.monotonic() - sent < CALL_TIMEOUT:
                return
            future.cancel()   # the sim went away: try again
            self._in_flight = None
        if not self.ready:
            # a sim that comes (back) gets the gait anew: a restarted one runs its defaults
            self.applied = self.refused = None
            self.node.get_logger().warning(f"waiting for {self.service}",
                                           throttle_duration_sec=LOG_THROTTLE)
            return
        now = self.node.get_clock().now().nanoseconds
        renew = (self.lease > 0.0 and wanted == self.applied
                 and now - self._lease_sent_ns >= self.lease / 4.0 * 1e9)
        if wanted in (self.applied, self.refused) and not renew:
            return
        values = wanted.parameters()
        if self.lease > 0.0:
            values[LEASE_SETTING] = self.lease
        request = SetParametersAtomically.Request(
            parameters=[Parameter(name, value=float(v)).to_parameter_msg()
                        for name, v in values.items()])
        future = self.client.call_async(request)
        self._in_flight = (wanted, future, time.monotonic())
        self._lease_sent_ns = now
        future.add_done_callback(lambda done: self._answered(wanted, done))
        if renew:
            self.counters.lease_renewals += 1
        else:
            self.counters.parameter_sets += 1

    def _answered(self, gait: Gait, future) -> None:
        if future.cancelled():      # dropped by send; another call may be in flight
            return
        self._in_flight = None
        result = future.result().result
        log = self.node.get_logger()
        if result.successful:
            self.applied = gait
        elif LEASE_SETTING in result.reason and self.lease > 0.0:
            self.lease = 0.0      # a sim without the lease: drive it without one
            log.warning(f"{self.service} holds no {LEASE_SETTING} ({result.reason}): "
                        "driving it without a lease")
        else:
            self.refused = gait
            self.counters.parameter_sets_refused += 1
            log.warning(f"{self.service} refused the excitation: {result.reason}",
                        throttle_duration_sec=LOG_THROTTLE)
        self.send(self.wanted)


__all__ = ["ParameterOutput", "CALL_TIMEOUT"]
