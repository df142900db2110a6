"""Run-time parameter sets of the sim node: validation, application and the count of refusals.

:class:`ParameterSets` is a mixin for the node: it registers rclpy's three parameter hooks.
rclpy decides some refusals itself (read-only, type, range, undeclared) before any on-set
callback and reports them to the caller only, so the pre-set callback, the first to see
every set, judges those by the same descriptors (parameters.refusal) to count and log them;
the on-set callback validates the rest (constraints between parameters, finiteness) and
counts its own refusals; the post-set callback, called only once a set is accepted by
every check, applies it. The node provides ``_flat`` (name -> current value), ``stats``
and ``apply_parameters(scenario, changes)``.
"""

from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.parameter import Parameter

from vibro_ros.ros import parameters


class UndeclaredParameters(ParameterNotDeclaredException):
    """A set names parameters the sim does not have; the message names them (rclpy's says
    "Invalid access to undeclared parameter(s): []")."""

    def __init__(self, names: list[str]) -> None:
        super().__init__(names)
        self.names = names

    def __str__(self) -> str:
        return f"the sim has no parameter(s) {self.names} (see ros2 param list)"


class ParameterSets:
    """Mixin of the sim node handling run-time parameter sets (see the module docstring)."""

    def _register_parameter_callbacks(self) -> None:
        self.add_pre_set_parameters_callback(self.pre_set_callback)
        self.add_on_set_parameters_callback(self.parameters_callback)
        self.add_post_set_parameters_callback(self.parameters_applied_callback)

    def pre_set_callback(self, changes: list[Parameter]) -> list[Parameter]:
        """Before rclpy's own checks, once per set (``set_parameters``: per parameter):
        integers for floating-point parameters become floats (``ros2 param set ... 25``); a
        set rclpy will refuse by its descriptors is counted and logged. Undeclared names
        raise what rclpy would raise next (ParameterNotDeclaredException; the parameter
        services answer its message), only naming them."""
        undeclared = [p.name for p in changes if not self.has_parameter(p.name)]
        if undeclared:
            exc = UndeclaredParameters(undeclared)
            self._refused(str(exc))
            raise exc
        changes = [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                   if p.type_ == Parameter.Type.INTEGER and isinstance(self._flat.get(p.name), float)
                   else p for p in changes]
        for p in changes:
            reason = parameters.refusal(p, self.describe_parameter(p.name))
            if reason:   # rclpy refuses the whole set at its first such parameter
                self._refused(reason)
                break
        return changes

    def parameters_callback(self, changes: list[Parameter]) -> SetParametersResult:
        """Validate a run-time parameter change (only once rclpy's descriptors allow it);
        refuse it with the reason. Validation only: the post-set callback applies it."""
        changes = [p for p in changes if p.name in self._flat]
        if not changes:
            return SetParametersResult(successful=True)
        scenario, reason = parameters.check_change(self._flat, changes)
        if scenario is None:
            self._refused(reason)
        return SetParametersResult(successful=scenario is not None, reason=reason)

    def _refused(self, reason: str) -> None:
        self.stats.refused_parameters += 1
        self.get_logger().warning(f"refused parameter change ({self.stats.refused_parameters} so "
                                  f"far): {reason}")

    def parameters_applied_callback(self, changes: list[Parameter]) -> None:
        """Apply an accepted change: new excitation now, new settings from now on."""
        if any(p.name == "use_sim_time" and p.value for p in changes):
            self.get_logger().warning("use_sim_time set to true, but the sim is the clock "
                                      "source: its pacing uses the wall clock regardless")
        changes = [p for p in changes if p.name in self._flat]
        if not changes:
            return
        changed = []   # (a commander renewing its lease sets the same values again: not logged)
        for p in changes:
            is_float = isinstance(self._flat[p.name], float)
            value = float(p.value) if is_float else p.value
            if value != self._flat[p.name]:
                changed.append(p)
            self._flat[p.name] = value
        self.apply_parameters(parameters.check(self._flat), changes)
        if changed:
            self.get_logger().info("parameters changed: "
                                   + ", ".join(f"{p.name}={p.value!r}" for p in changed))
