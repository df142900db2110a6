"""The venv's own simulation_interfaces (interfaces/simulation_interfaces, built by
scripts/bootstrap.sh) against the real package (a sourced ROS 2 Jazzy, or the ros-upstream
overlay): every type hash the build generated (each message, service, its request, response and
event, the action and its parts, and every type they refer to) is the real one, and every
definition has the real constants and defaults (which the hashes do not cover). Marked
``upstream``: where VIBRO_REQUIRE_ROS=1 (CI's overlay run) it must find both."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from upstream import missing, own_build_prefix, required


pytestmark = pytest.mark.upstream

SOURCES = Path(__file__).resolve().parents[2] / "interfaces" / "simulation_interfaces"
KINDS = ("msg", "srv", "action")


def real_share() -> Path:
    """The real package's share directory (the ament index: a sourced ROS or the overlay; the
    venv's own build is not in it)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        share = Path(get_package_share_directory("simulation_interfaces"))
    except PackageNotFoundError:
        missing("the upstream package simulation_interfaces")
    if own_build_prefix() in share.resolve().parents:
        missing("the upstream package simulation_interfaces (the ament index has only the "
                "venv's own build)")
    return share


def own_share() -> Path:
    share = own_build_prefix() / "share" / "simulation_interfaces"
    if not share.is_dir():
        text = (f"the venv has no own simulation_interfaces build ({share}): scripts/bootstrap.sh "
                "builds none where one was installed when it ran")
        if required():
            pytest.fail(f"VIBRO_REQUIRE_ROS=1: {text}")
        pytest.skip(text)
    return share


def hashes(path: Path) -> dict[str, str]:
    return {t["type_name"]: t["hash_string"] for t in json.loads(path.read_text())["type_hashes"]}


def test_every_type_hash_is_the_real_packages():
    own, real = own_share(), real_share()
    built = sorted(p.relative_to(own) for kind in KINDS for p in (own / kind).glob("*.json"))
    sources = sorted(Path(kind) / f"{p.stem}.json" for kind in KINDS
                     for p in (SOURCES / kind).iterdir())
    assert built == sources          # the build made every definition, and only those
    compared = 0
    for rel in built:
        mine, theirs = hashes(own / rel), hashes(real / rel)
        for name, value in mine.items():
            assert theirs.get(name) == value, f"{rel}: {name}"
            compared += 1
    assert compared > len(built)     # each file covers its type and the types it refers to


def definition(path: Path):
    from rosidl_adapter.parser import parse_action_file, parse_message_file, parse_service_file
    kind = path.parent.name
    if kind == "msg":
        return [parse_message_file("simulation_interfaces", str(path))]
    if kind == "srv":
        srv = parse_service_file("simulation_interfaces", str(path))
        return [srv.request, srv.response]
    action = parse_action_file("simulation_interfaces", str(path))
    return [action.goal, action.result, action.feedback]


def test_every_constant_and_default_is_the_real_packages():
    real = real_share()
    for kind in KINDS:
        for path in sorted((SOURCES / kind).iterdir()):
            for mine, theirs in zip(definition(path), definition(real / kind / path.name)):
                assert [(c.type, c.name, c.value) for c in mine.constants] == [
                    (c.type, c.name, c.value) for c in theirs.constants], path.name
                assert [(str(f.type), f.name, f.default_value) for f in mine.fields] == [
                    (str(f.type), f.name, f.default_value) for f in theirs.fields], path.name


def test_a_sourced_package_takes_precedence_over_the_venvs_own(ros_context):
    # Both installed: the real one imports (PYTHONPATH comes before the .pth), and none of the
    # venv build's libraries is loaded, not even for the type support a service needs.
    from upstream import upstream_package
    upstream_package("simulation_interfaces")
    from rclpy.node import Node
    from simulation_interfaces.srv import GetSimulatorFeatures
    node = Node("precedence_probe", context=ros_context)
    try:
        node.create_service(GetSimulatorFeatures, "~/features", lambda req, resp: resp)
        node.create_client(GetSimulatorFeatures, "~/features")
    finally:
        node.destroy_node()
    maps = Path("/proc/self/maps").read_text()
    own = str(own_build_prefix())
    assert "libsimulation_interfaces__" in maps
    assert own not in maps
