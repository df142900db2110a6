"""Params files read as the sim node reads them: scalar typing, sections, refusals.

The reference is rclpy itself: a node started with ``--params-file`` on the same file must see
the same parameters (names, Python types, values) as :func:`node_parameters` returns.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import rclpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.context import Context
from rclpy.node import Node

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import ConfigError
from vibro_ros.params_file import LISTED, matches, node_parameters, read_sections, scalar_value

ROOT = Path(__file__).resolve().parents[1]

# Scalars whose type differs between YAML 1.1 (PyYAML) and rcl, and the edge cases of rcl's
# strtol/strtod typing.
TRICKY = {"exp_no_dot": "2e4", "hex": "0x10", "octal": "010", "underscore": "1_000",
          "sexagesimal": "1:30", "overflow": "1e400", "underflow": "1e-400", "yaml_inf": "-.inf",
          "c_inf": "inf", "dot_end": "1.", "plus": "+3", "yes": "yes", "Off": "Off",
          "tilde": "~", "big_int": "99999999999999999999", "hexfloat": "0x1p3",
          "quoted": "'2e4'", "date": "2024-01-01", "null_word": "null"}


def write(tmp_path: Path, text: str, name: str = "p.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def rclpy_parameters(path: Path, node_name: str, namespace: str) -> dict:
    """What an rclpy node named ``namespace/node_name`` gets from ``--params-file path``."""
    ctx = Context()
    rclpy.init(args=["--ros-args", "--params-file", str(path)], context=ctx)
    try:
        node = Node(node_name, namespace=namespace, context=ctx,
                    automatically_declare_parameters_from_overrides=True)
        try:
            return {name: p.value for name, p in node._parameters.items()
                    if name not in ("use_sim_time", "start_type_description_service")}
        finally:
            node.destroy_node()
    finally:
        ctx.try_shutdown()


def test_scalars_are_typed_like_rclpy(tmp_path):
    body = "\n".join(f"    {k}: {v}" for k, v in TRICKY.items())
    path = write(tmp_path, f"/**/vibro_sim:\n  ros__parameters:\n{body}\n")
    ours = node_parameters(path, "/vibro_sim")
    theirs = rclpy_parameters(path, "vibro_sim", "/")
    assert set(ours) == set(theirs) == set(TRICKY)
    for name in TRICKY:
        assert type(ours[name]) is type(theirs[name]), name
        assert ours[name] == theirs[name] or (ours[name] != ours[name] and theirs[name] != theirs[name])
    assert ours["exp_no_dot"] == 20000.0 and ours["hex"] == 16 and ours["octal"] == 8
    assert ours["underscore"] == "1_000" and ours["overflow"] == "1e400"


# Unquoted scalars as people type them: integers of any size (decimal, hex, octal), floats as
# Python prints them and as typed by hand (exponents without a dot, a trailing dot, hex
# floats), the words rcl or YAML give a meaning to, and odd strings.
TYPED_SCALARS = st.one_of(
    st.integers(-2 ** 70, 2 ** 70).map(str),
    st.integers(0, 2 ** 66).map(lambda i: f"{i:#x}"), st.integers(0, 2 ** 66).map(lambda i: f"0{i:o}"),
    st.floats(allow_nan=False).map(repr),
    st.from_regex(r"\A[+-]?([0-9]{1,4}\.?[0-9]{0,3}|\.[0-9]{1,3})([eE][+-]?[0-9]{1,3})?\Z"),
    st.from_regex(r"\A[+-]?0[xX][0-9a-f]{1,3}(\.[0-9a-f]{0,2})?[pP][+-]?[0-9]{1,4}\Z"),
    st.sampled_from(sorted({"yes", "No", "on", "OFF", "y", "N", "True", "false", ".inf", "-.Inf",
                            ".nan", "nan", "NaN", "inf", "-infinity", "null", "~", "1_0",
                            "1:30", "0x", "08", "1e", "2024-01-01"})),
)


@settings(max_examples=25, derandomize=True, database=None, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(TYPED_SCALARS, min_size=1, max_size=20))
def test_any_scalars_are_typed_like_rclpy(tmp_path, texts):
    """Property (seeded examples: the same every run): whatever unquoted scalars a file holds,
    the tools read the same Python values and types from it as the sim node (rclpy) does."""
    body = "\n".join(f"    p{i}: {text}" for i, text in enumerate(texts))
    path = write(tmp_path, f"/**/vibro_sim:\n  ros__parameters:\n{body}\n")
    ours = node_parameters(path, "/vibro_sim")
    theirs = rclpy_parameters(path, "vibro_sim", "/")
    assert set(ours) == set(theirs)
    for name, value in ours.items():
        same = value == theirs[name] or (value != value and theirs[name] != theirs[name])
        assert type(value) is type(theirs[name]) and same, (name, texts[int(name[1:])], value, theirs[name])


@pytest.mark.parametrize("namespace", ["/", "/robot1", "/a/b"])
def test_sections_match_like_rclpy(tmp_path, namespace):
    path = write(tmp_path, "/**:\n  ros__parameters: {m1: 1.0, k1: 1.0}\n"
                           "vibro_sim:\n  ros__parameters: {k1: 2.0}\n"
                           "/*/vibro_sim:\n  ros__parameters: {c1: 3.0}\n"
                           "/**/vibro_sim:\n  ros__parameters: {c2: 4.0}\n"
                           "robot1:\n  vibro_sim:\n    ros__parameters: {mu_s: 5.0}\n"
                           "other_node:\n  ros__parameters: {g: 6.0}\n")
    fqn = namespace.rstrip("/") + "/vibro_sim"
    assert node_parameters(path, fqn) == rclpy_parameters(path, "vibro_sim", namespace)


@pytest.mark.parametrize("text", [
    "/vibro_sim:\n  ros__parameters: {}\n",
    "/other:\n  ros__parameters: {}\n/**/vibro_sim:\n  ros__parameters: {k1: 2e4}\n",
    "robot1:\n  vibro_sim:\n    ros__parameters: {}\n/**:\n  ros__parameters: {m1: 2.0}\n",
    "", "# nothing\n", "3\n",
])
def test_files_with_empty_sections_read_as_rclpy_reads_them(tmp_path, text):
    """What rcl accepts (launch_ros's ``parameters=[{}]``, a stack file's empty sections, an
    empty file) the reader accepts, with the same parameters."""
    path = write(tmp_path, text)
    merged: dict = {}
    for name, params in read_sections(path):
        if matches(name, "/vibro_sim"):
            merged.update(params)
    assert merged == rclpy_parameters(path, "vibro_sim", "/")


def test_an_error_line_caps_the_names_it_lists(tmp_path):
    path = write(tmp_path, "vibro_sim:\n  ros__parameters:\n" + "".join(
        f"    unknown_{i}: 1.0\n" for i in range(5000)))
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    message = str(err.value)
    assert "'unknown_0'" in message and f"and {5000 - LISTED} more" in message
    assert len(message) < 2000 and "\n" not in message


def test_matching_rule():
    assert matches("/**/vibro_sim", "/vibro_sim") and matches("/**/vibro_sim", "/r1/vibro_sim")
    assert matches("/**", "/a/b/c") and matches("/*", "/vibro_sim")
    assert not matches("/*/vibro_sim", "/vibro_sim") and not matches("/vibro_sim", "/r1/vibro_sim")
    assert not matches("/vibro.sim", "/vibroXsim")          # a dot is a dot, not a wildcard


def test_scalar_rules():
    assert scalar_value("2e4", False, "x") == 20000.0
    assert scalar_value("2e4", True, "x") == "2e4"
    assert math.isnan(scalar_value(".nan", False, "x"))
    assert scalar_value("0x", False, "x") == "0x"
    with pytest.raises(ConfigError, match="no value"):
        scalar_value("", False, "where")


@pytest.mark.parametrize("text,match", [
    ("other_node:\n  ros__parameters: {k1: 2e4}\n", "configures nothing for the node '/vibro_sim'"),
    ("vibro_sim:\n  ros__parameters: {}\n", "section is empty"),
    ("vibro_sim:\n  ros__parameters:\n", "must be a mapping"),
    ("vibro_sim: 5\n", "got the value '5' before 'ros__parameters'"),
    ("ros__parameters: {k1: 1.0}\n", "no node name before"),
    ("vibro_sim:\n  ros__parameters: {k1: &a 1.0, k2: *a}\n", "aliases are not supported"),
    ("vibro_sim:\n  ros__parameters: {k1: [1, 2.0]}\n", "one type"),
    ("vibro_sim:\n  ros__parameters: {k1: }\n", "line 2: no value"),
    ("vibro_sim: [\n", "not valid YAML"),
    ("", "configures nothing for the node '/vibro_sim': no section matches it .sections: none"),
    ("[" * 5000 + "]" * 5000, "nested too deeply"),
])
def test_bad_files_name_the_problem(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        node_parameters(write(tmp_path, text), "/vibro_sim")


def test_binary_and_missing_files(tmp_path):
    binary = tmp_path / "b.yaml"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(ConfigError, match="not a text"):
        load_scenario(binary)
    with pytest.raises(ConfigError, match="missing.yaml': it does not exist"):
        load_scenario(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="'/dev/zero' is not a regular file"):
        load_scenario("/dev/zero")


def test_scenario_from_a_namespaced_section(tmp_path):
    path = write(tmp_path, "robot1:\n  vibro_sim:\n    ros__parameters: {k1: 2e4}\n")
    assert load_scenario(path, namespace="/robot1").params.k1 == 20000.0
    with pytest.raises(ConfigError, match="configures nothing"):
        load_scenario(path)


@pytest.mark.parametrize("tool", ["vibro_ros.run", "vibro_ros.analyze"])
def test_tools_read_an_exponent_without_dot_as_a_number(tmp_path, tool):
    """The campaign's case: ``k1: 2e4`` is 20000 to the sim, so every tool must agree."""
    path = write(tmp_path, "vibro_sim:\n  ros__parameters:\n    k1: 2e4\n")
    args = ["--duration", "0.05", "--json"] if tool == "vibro_ros.run" else ["--json"]
    out = subprocess.run([sys.executable, "-m", tool, str(path), *args], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr


@pytest.mark.parametrize("tool", ["vibro_ros.run", "vibro_ros.analyze", "vibro_ros.sweep",
                                  "vibro_ros.optimize"])
def test_tools_refuse_a_file_that_configures_nothing(tmp_path, tool):
    path = write(tmp_path, "other_node:\n  ros__parameters:\n    k1: 2e4\n")
    out = subprocess.run([sys.executable, "-m", tool, str(path)], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "configures nothing for the node '/vibro_sim'" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("tool", ["vibro_ros.run", "vibro_ros.analyze"])
def test_tools_refuse_a_device_in_one_line(tmp_path, tool):
    """``vibro-run /dev/zero`` ended in a MemoryError traceback: refused before reading."""
    out = subprocess.run([sys.executable, "-m", tool, "/dev/zero"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
    assert "'/dev/zero' is not a regular file" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_a_speed_map_that_is_no_regular_file_is_refused_unread(tmp_path):
    """``speed_controller -p speed_map:=/dev/zero`` read forever and ignored SIGINT."""
    from vibro_ros.control.speed_map import SpeedMap
    params = load_scenario(ROOT / "config" / "default.yaml").params
    fifo = tmp_path / "map.csv"
    os.mkfifo(fifo)                      # open() would block: refused before opening
    for path in ("/dev/zero", fifo):
        with pytest.raises(ConfigError, match="is not a regular file"):
            SpeedMap.load(path, params)
