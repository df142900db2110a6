"""One table of ranges: the tools (load_scenario, SimSettings, Params) and the sim node accept
and refuse the same values, every bound is finite, and docs/ros_interface.md shows the table."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from rclpy.parameter import Parameter

from vibro_ros.config import SETTING_INFO, load_scenario, scenario_from_flat
from vibro_ros.exceptions import VibroError
from vibro_ros.model.stepper import Stepper
from vibro_ros.ros import parameters
from vibro_ros.ros.sim_node import VibroSim

ROOT = Path(__file__).resolve().parents[1]
DEFAULTS = parameters.scenario_defaults(load_scenario(ROOT / "config" / "default.yaml"))
RANGES = {name: allowed for name, (_, allowed) in parameters.parameter_ranges().items()
          if allowed is not None}


def probes(name, allowed):
    """(value, inside the range's own bounds) at and just beyond each finite end."""
    lo, up = allowed.lower, allowed.upper
    if allowed.integer:
        return [(int(lo) - 1, False), (int(lo), True), (int(up), True), (int(up) + 1, False)]
    out = []
    if math.isfinite(lo):
        out += [(math.nextafter(lo, -math.inf), False), (lo, allowed.lower_inclusive)]
    if math.isfinite(up):
        out += [(up, allowed.upper_inclusive), (math.nextafter(up, math.inf), False)]
    return out


CASES = [(name, value, inside) for name, allowed in RANGES.items()
         for value, inside in probes(name, allowed)]
# What a hostile campaign found inside the old, open ranges: an overflowing omega*t, a timer period of
# 1e300 s, a ~/step that never ends.
HOSTILE = [("excitation.x.omega", 1e308), ("excitation.y.phase", 1e300),
           ("publish_rate", 1e-300), ("diagnostics_rate", 1e-300), ("command_timeout", 1e308),
           ("status_period", 1e308), ("step_periods", 10 ** 12), ("k1", 1e300), ("m1", 1e300)]


def tools_verdict(name, value) -> str | None:
    """What vibro-run makes of the value: the scenario, then the stepper (its rest state)."""
    try:
        scenario = scenario_from_flat({**DEFAULTS, name: value})
        Stepper(scenario.params, 1.0 / scenario.settings.physics_rate)
        return None
    except VibroError as exc:
        return str(exc)


def node_verdict(ros_context, name, value) -> str | None:
    try:
        node = VibroSim(context=ros_context, run_timer=False,
                        parameter_overrides=[Parameter(name, value=value),
                                             Parameter("status_period", value=0.0)]
                        if name != "status_period" else [Parameter(name, value=value)])
    except VibroError as exc:
        return str(exc)
    node.destroy_node()
    return None


def test_every_range_is_finite():
    for name, allowed in RANGES.items():
        assert math.isfinite(allowed.lower) and math.isfinite(allowed.upper), name
    # Every number of the node has a range (a bool or a string has none).
    unbounded = {n for n, (_, a) in parameters.parameter_ranges().items() if a is None}
    assert {n for n in unbounded if isinstance(DEFAULTS[n], (int, float))
            and not isinstance(DEFAULTS[n], bool)
            and n != "excitation.unbalanced.rotors"} == {   # rotors: a choice, 1 or 2
        f"excitation.{axis}.{f}" for axis in "xy" for f in ("amplitude", "offset")}


def test_descriptors_carry_the_table():
    descs = parameters.descriptors()
    for name, allowed in RANGES.items():
        d = descs[name]
        (r,) = d.integer_range if allowed.integer else d.floating_point_range
        assert (r.from_value, r.to_value) == (allowed.lower, allowed.upper), name


@pytest.mark.parametrize("name,value,inside", CASES, ids=[f"{n}={v!r}" for n, v, _ in CASES])
def test_the_tools_and_the_node_agree_at_every_bound(ros_context, name, value, inside):
    tools, node = tools_verdict(name, value), node_verdict(ros_context, name, value)
    assert (tools is None) == (node is None), (tools, node)
    if not inside:
        assert tools is not None and name in tools, tools
        assert name in node, node


@pytest.mark.parametrize("name,value", HOSTILE, ids=[f"{n}={v!r}" for n, v in HOSTILE])
def test_values_the_model_or_the_timers_cannot_serve_are_refused_by_both(ros_context, name,
                                                                          value):
    tools, node = tools_verdict(name, value), node_verdict(ros_context, name, value)
    assert tools is not None and name in tools, tools
    assert node is not None and name in node, node
    assert "\n" not in tools and "\n" not in node


def test_settings_table_covers_every_setting():
    from vibro_ros.config import SETTINGS_KEYS
    assert set(SETTING_INFO) == SETTINGS_KEYS


def test_the_docs_table_is_current():
    from tools.parameters_table import DOC, SECTION, table
    text = DOC.read_text()
    begin, end = f"<!-- {SECTION}:begin -->\n", f"\n<!-- {SECTION}:end -->"
    assert begin in text and end in text
    shown = text.split(begin, 1)[1].split(end, 1)[0]
    assert shown == table(), "docs/ros_interface.md: run python -m tools.parameters_table --write"
