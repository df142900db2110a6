"""vibro_ros's nodes use rclpy's public API only: no node reads or writes the private state
of rclpy's Node (``_parameter_overrides``, ``_parameters``, ``_clock``, ...), none overrides
its parameter API (``set_parameters``, ``declare_parameter``, ...) or calls it past an
override; parameters go through declare, descriptors and the pre-set, on-set and post-set
callbacks. A private name rclpy moves or changes in a later release must not break them."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import rclpy.node
from rclpy.node import Node

import vibro_ros

PACKAGE = Path(vibro_ros.__file__).resolve().parent


def _modules() -> list[tuple[Path, ast.Module]]:
    return [(path, ast.parse(path.read_text(), str(path))) for path in sorted(PACKAGE.rglob("*.py"))]


def _base_names(cls: ast.ClassDef) -> set[str]:
    return {b.attr if isinstance(b, ast.Attribute) else getattr(b, "id", "") for b in cls.bases}


def _node_classes(modules) -> list[tuple[Path, ast.ClassDef]]:
    """The package's rclpy Node subclasses and the mixins among their bases."""
    classes = [(path, n) for path, tree in modules for n in ast.walk(tree)
               if isinstance(n, ast.ClassDef)]
    nodes = {c.name for _, c in classes if "Node" in _base_names(c)}
    nodes |= {base for _, c in classes if c.name in nodes for base in _base_names(c)} - {"Node"}
    return [(path, c) for path, c in classes if c.name in nodes]


@pytest.fixture(scope="module")
def private_names() -> set[str]:
    """rclpy Node's private methods and attributes (those its methods set on an instance
    too, read from rclpy's source: no node needs to run)."""
    source = Path(rclpy.node.__file__).read_text()
    names = set(dir(Node)) | {n.attr for n in ast.walk(ast.parse(source))
                              if isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Store)
                              and isinstance(n.value, ast.Name) and n.value.id == "self"}
    names = {f"_Node{n}" if n.startswith("__") else n for n in names
             if n.startswith("_") and not n.endswith("__")}   # (self.__node is _Node__node)
    assert {"_parameter_overrides", "_clock", "_descriptors"} <= names   # the scan sees them
    return names


PARAMETER_API = {name for name in dir(Node)
                 if ("parameter" in name or "descriptor" in name) and not name.startswith("__")}


def test_the_scan_finds_the_nodes():
    names = {c.name for _, c in _node_classes(_modules())}
    assert {"VibroSim", "ParameterSets", "Drive", "Fleet", "Player", "RecordNode"} <= names


def test_no_node_touches_rclpy_private_state(private_names):
    found = [f"{path.relative_to(PACKAGE.parent)}:{n.lineno}: {cls.name} uses self.{n.attr}"
             for path, cls in _node_classes(_modules()) for n in ast.walk(cls)
             if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
             and n.value.id == "self" and n.attr in private_names]
    assert not found, "rclpy Node private state:\n" + "\n".join(found)


def test_no_module_reads_rclpy_private_parameter_state(private_names):
    """Not through another name either (``node._parameter_overrides``)."""
    private = {n for n in private_names if "parameter" in n or "descriptor" in n}
    found = []
    for path, tree in _modules():
        own = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        found += [f"{path.relative_to(PACKAGE.parent)}:{n.lineno}: .{n.attr}"
                  for n in ast.walk(tree)
                  if isinstance(n, ast.Attribute) and n.attr in private - own]
    assert not found, "rclpy private parameter state:\n" + "\n".join(found)


def test_no_node_overrides_or_bypasses_the_parameter_api(private_names):
    overridden = [f"{path.relative_to(PACKAGE.parent)}:{f.lineno}: {cls.name}.{f.name}"
                  for path, cls in _node_classes(_modules()) for f in cls.body
                  if isinstance(f, ast.FunctionDef)
                  and (f.name in PARAMETER_API or f.name in private_names)]
    assert not overridden, "overrides rclpy's Node:\n" + "\n".join(overridden)
    bypassed = [f"{path.relative_to(PACKAGE.parent)}:{n.lineno}: Node.{n.attr}"
                for path, tree in _modules() for n in ast.walk(tree)
                if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
                and n.value.id == "Node" and n.attr in PARAMETER_API]
    assert not bypassed, "calls rclpy's Node past the node's own methods:\n" + "\n".join(bypassed)
