"""The import graph of vibro_ros has no cycles: none between modules at import time, none
between packages even through imports inside functions, and the model imports nothing above
it. Read from the sources (ast), so a cycle is caught before anything imports it."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "vibro_ros"


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imported(name: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The vibro_ros modules ``node`` (in module ``name``) imports: for ``from P import X`` the
    submodule P.X where X is one, else P."""
    if isinstance(node, ast.Import):
        targets = [alias.name for alias in node.names]
    else:
        base = node.module or ""
        if node.level:
            package = name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]
            for _ in range(node.level - 1):
                package = package.rpartition(".")[0]
            base = f"{package}.{base}" if base else package
        targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
                   for alias in node.names]
    out = []
    for target in targets:
        while target and target not in MODULES:     # `import vibro_ros.model.params as p`
            target = target.rpartition(".")[0]
        if target.startswith("vibro_ros") and target != name:
            out.append(target)
    return out


def imports(name: str) -> tuple[set[str], set[str]]:
    """(imported when ``name`` is imported, imported anywhere in it incl. inside functions);
    imports under ``if TYPE_CHECKING:`` never run and are left out."""
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    top: set[str] = set()
    everywhere: set[str] = set()

    def visit(node: ast.AST, at_import_time: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and is_type_checking(child):
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                found = imported(name, child)
                everywhere.update(found)
                if at_import_time:
                    top.update(found)
            inner = at_import_time and not isinstance(
                child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            visit(child, inner)

    visit(tree, True)
    return top, everywhere


GRAPH = {name: imports(name) for name in MODULES}


def package_of(module: str) -> str:
    """vibro_ros.model.stepper -> vibro_ros.model; top-level modules are their own unit."""
    return ".".join(module.split(".")[:2])


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            strong(v)
    return found


def test_the_graph_is_read():
    """The parser sees the imports the package is known to have (guards the checks below
    against passing on an empty graph)."""
    assert "vibro_ros.model.params" in GRAPH["vibro_ros.model.stepper"][0]
    assert "vibro_ros.model.layout" in GRAPH["vibro_ros.model.stepper"][0]   # `import layout as L`
    assert "vibro_ros.model.stepper" in GRAPH["vibro_ros.model"][0]          # the package's exports
    assert len(GRAPH) > 50


def test_no_import_cycle_between_modules():
    """Modules never import each other in a circle when they load."""
    assert cycles({name: top for name, (top, _) in GRAPH.items()}) == []


def test_no_import_cycle_between_packages_even_inside_functions():
    """model, ros, recording, sweep, explore, crosscheck, ... (and each top-level module)
    depend on each other in one direction only, counting the imports inside functions too."""
    edges: dict[str, set[str]] = {}
    for name, (_, everywhere) in GRAPH.items():
        source = package_of(name)
        edges.setdefault(source, set()).update(
            package_of(t) for t in everywhere if package_of(t) != source)
    edges.pop("vibro_ros", None)   # the root package only names its subpackages
    for targets in edges.values():
        targets.discard("vibro_ros")
    assert cycles(edges) == []


@pytest.mark.parametrize("name", sorted(n for n in GRAPH if package_of(n) == "vibro_ros.model"))
def test_the_model_imports_nothing_above_it(name):
    """The model is the bottom layer: it uses only itself and vibro_ros.exceptions."""
    above = {t for t in GRAPH[name][1]
             if package_of(t) not in ("vibro_ros.model", "vibro_ros.exceptions")}
    assert above == set()


def test_the_public_api_is_exported_and_the_reference_solver_loads_on_use():
    """``from vibro_ros.model import ...`` gives every public name; the reference solver (and
    scipy.integrate, ~1 s to import) loads only when asked for, so the node starts without it."""
    script = ("import sys, vibro_ros.model as m\n"
              "assert 'scipy.integrate' not in sys.modules, 'scipy.integrate imported eagerly'\n"
              "missing = [n for n in m.__all__ if getattr(m, n, None) is None]\n"
              "assert not missing, missing\n"
              "from vibro_ros.model import Params, Stepper, BatchStepper, simulate, solve_reference, analyze\n"
              "assert solve_reference.__module__ == 'vibro_ros.model.reference'\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
