"""The sim's parameters through rclpy's public hooks: the overrides rcl read (integers for
floating-point parameters taken as floats), unknown names refused or warned of, and every
refused run-time set counted once, whichever check refused it (rclpy's descriptors or the
sim's validation), with the values left as they were."""

from __future__ import annotations

import math

import pytest
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import ConfigError
from vibro_ros.ros import parameters
from vibro_ros.ros.sim_node import VibroSim


@pytest.fixture
def start_sim(ros_context):
    """``start_sim(*ros_args, **node_kwargs) -> VibroSim`` with ``ros_args`` as its own
    command line (rcl reads them, as it reads a process's ``--ros-args``)."""
    made = []

    def start(*ros_args: str, **node_kwargs) -> VibroSim:
        node = VibroSim(context=ros_context, run_timer=False,
                        cli_args=["--ros-args", "-p", "status_period:=0.0", *ros_args],
                        **node_kwargs)
        made.append(node)
        return node

    yield start
    for node in made:
        node.close()
        node.destroy_node()


def test_integers_for_floats_from_the_command_line_and_a_params_file(start_sim, tmp_path):
    ints = tmp_path / "ints.yaml"
    ints.write_text("vibro_sim:\n  ros__parameters:\n    k1: 12000\n"
                    "    ground.zones: [0, 1, 1, 1]\n    excitation:\n      x: {omega: 25}\n")
    sim = start_sim("--params-file", str(ints), "-p", "vibro_sim:m1:=35")
    for name, value in (("m1", 35.0), ("k1", 12000.0), ("excitation.x.omega", 25.0)):
        got = sim.get_parameter(name).value
        assert got == value and isinstance(got, float), name
        assert sim.describe_parameter(name).type == Parameter.Type.DOUBLE.value, name
    assert sim.get_parameter("ground.zones").value == [0.0, 1.0, 1.0, 1.0]
    assert (sim.stepper.params.m1, sim.stepper.params.k1) == (35.0, 12000.0)
    assert sim.stepper.params.excitation.x.omega == 25.0
    assert len(sim.stepper.params.ground.zones) == 1
    # the descriptors hold after the conversion: still read-only, still ranged
    assert sim.describe_parameter("m1").read_only
    assert not sim.set_parameters([Parameter("m1", value=40.0)])[0].successful
    assert sim.describe_parameter("excitation.x.omega").floating_point_range


@pytest.mark.parametrize("args, message", [
    (["-p", "m1:=fast"], "parameter 'm1' must be of type float (default 30.0), got string"),
    (["-p", "m1:=-1"], "parameter 'm1' = -1.0 is out of its range [0, 100000]"),
    (["-p", "m2:=1.0"], "unknown parameter(s) ['m2']"),
])
def test_a_bad_override_is_refused_with_one_line(start_sim, args, message):
    with pytest.raises(ConfigError) as info:
        start_sim(*args)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_unknown_names_for_the_sim_refused_shared_and_other_nodes_ignored(start_sim, tmp_path):
    own = tmp_path / "own.yaml"
    own.write_text("/**/vibro_sim:\n  ros__parameters: {m2: 1.0}\n")
    with pytest.raises(ConfigError, match=r"unknown parameter\(s\) \['m2'\]"):
        start_sim("--params-file", str(own))
    with pytest.raises(ConfigError, match=r"unknown parameter\(s\) \['m3'\]"):
        start_sim(parameter_overrides=[Parameter("m3", value=1.0)])
    shared = tmp_path / "shared.yaml"
    shared.write_text("/**:\n  ros__parameters: {robot_radius: 0.3, use_sim_time: false}\n")
    sim = start_sim("--params-file", str(shared), "-p", "other_node:m2:=1.0")
    assert not sim.has_parameter("robot_radius") and not sim.has_parameter("m2")


def test_overrides_given_reads_the_command_line_as_rcl_applies_it(tmp_path):
    shared = tmp_path / "shared.yaml"
    shared.write_text("/**:\n  ros__parameters: {robot_radius: 0.3}\n"
                      "/robot1/vibro_sim:\n  ros__parameters: {m1: 40.0}\n")
    # (a -p rule's node prefix names a node at the root: rcl's lexer takes no namespace)
    argv = ["sim", "--duration", "1", "--ros-args", "-p", "k1:=5", "-p", "drive:x.omega:=3.0",
            "-p", "vibro_sim:k2:=6", "--params-file", str(shared), "--", "-p", "m9:=1"]
    given, notes = parameters.overrides_given("/robot1/vibro_sim", argv,
                                              [Parameter("g", value=9.8)])
    assert given == {"k1": True, "robot_radius": False, "m1": True, "g": True}
    assert notes == []
    given, notes = parameters.overrides_given("/vibro_sim", argv)
    assert given == {"k1": True, "k2": True, "robot_radius": False}
    other = tmp_path / "other.yaml"
    other.write_text("drive:\n  ros__parameters: {rate: 10.0}\n")
    given, notes = parameters.overrides_given("/vibro_sim", ["--ros-args", "--params-file",
                                                             str(other)])
    assert given == {} and "has no section for /vibro_sim" in notes[0]


def _probes(name: str, default, desc: ParameterDescriptor) -> list[Parameter]:
    """Values around ``desc``'s range ends (inside and outside rclpy's tolerance), of every
    other type, and not finite."""
    values = [default, "fast", True, 7, 7.5, math.nan, math.inf, -math.inf, [1.0, 2.0]]
    for r in desc.floating_point_range:
        for end in (r.from_value, r.to_value):
            scale = max(abs(end), 1.0)
            values += [end, end + 1e-7 * scale, end - 1e-7 * scale,
                       end + 1e-4 * scale, end - 1e-4 * scale]
    for r in desc.integer_range:
        values += [r.from_value, r.to_value, r.from_value - 1, r.to_value + 1,
                   (r.from_value + r.to_value) // 2, float(r.from_value)]
    return [Parameter(name, value=v) for v in values]


def test_the_pre_set_judgement_is_rclpy_own(ros_context):
    """parameters.refusal, by which the sim counts the sets rclpy refuses before any
    callback, refuses exactly what rclpy refuses, for every sim parameter: on a plain node
    with the sim's descriptors (writable, so that the ranges and types decide)."""
    defaults = parameters.scenario_defaults(load_scenario(parameters.default_scenario_path()))
    descs = parameters.descriptors()
    node = Node("refusal_mirror", context=ros_context)
    try:
        disagree, reasons = [], set()
        for name, default in defaults.items():
            desc = descs[name]
            desc.read_only = False
            node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY if isinstance(default, list)
                                   else default, desc)
            for p in _probes(name, default, descs[name]):
                accepted = node.set_parameters([p])[0].successful
                reason = parameters.refusal(p, node.describe_parameter(name))
                reasons.add(("range" if "range" in reason else "type" if "type" in reason
                             else reason, p.type_.name))
                if accepted != (reason == ""):
                    disagree.append((name, p.value, accepted))
        assert not disagree
        # every kind of refusal was tried, and values accepted at the ends
        assert {("range", "DOUBLE"), ("range", "INTEGER"), ("type", "STRING"),
                ("", "DOUBLE"), ("", "INTEGER")} <= reasons, reasons
        # and a read-only parameter: refused whatever the value
        node.declare_parameter("fixed", 1.0, ParameterDescriptor(read_only=True))
        p = Parameter("fixed", value=1.0)
        assert not node.set_parameters([p])[0].successful
        assert "read-only" in parameters.refusal(p, node.describe_parameter("fixed"))
    finally:
        node.destroy_node()


def test_every_refused_set_is_counted_once_and_changes_nothing(make_sim):
    sim = make_sim()
    before = dict(sim._flat)
    # rclpy's refusals (read-only, range, type): no on-set callback sees them
    results = sim.set_parameters([Parameter("m1", value=40.0),
                                  Parameter("excitation.x.omega", value=-1.0),
                                  Parameter("excitation.y.phase", value="fast")])
    assert [r.successful for r in results] == [False, False, False]
    assert sim.stats.refused_parameters == 3
    # one atomic set is one refusal, whichever of its parameters is refused
    assert not sim.set_parameters_atomically([Parameter("excitation.x.omega", value=-1.0),
                                              Parameter("max_force", value=-5.0)]).successful
    assert sim.stats.refused_parameters == 4
    # the sim's own validation (a constraint between parameters), after rclpy's checks
    result = sim.set_parameters_atomically([Parameter("excitation.x.amplitude", value=math.nan)])
    assert not result.successful and "finite" in result.reason
    assert sim.stats.refused_parameters == 5
    with pytest.raises(ParameterNotDeclaredException, match=r"no parameter\(s\) \['m9'\]"):
        sim.set_parameters([Parameter("m9", value=1.0)])
    assert sim.stats.refused_parameters == 6
    assert sim._flat == before and sim.stepper.params.excitation.x.omega == 30.0
    # accepted sets are not counted, and take effect
    assert sim.set_parameters([Parameter("excitation.x.omega", value=20)])[0].successful
    assert sim.stats.refused_parameters == 6 and sim.stepper.params.excitation.x.omega == 20.0
