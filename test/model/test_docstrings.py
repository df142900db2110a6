"""The public API exported by vibro_ros.model documents itself in numpydoc: every function and
public method names each of its parameters under "Parameters" and what it gives under
"Returns"; every record lists its fields under "Attributes" (shapes and SI units are in those
entries, read by a person; what is checked here is that no parameter or field is left out)."""

from __future__ import annotations

import dataclasses
import inspect
import re

import pytest

import vibro_ros.model as model

PUBLIC = [getattr(model, name) for name in model.__all__]
CLASSES = [obj for obj in PUBLIC if inspect.isclass(obj) and not issubclass(obj, int)]
FUNCTIONS = [obj for obj in PUBLIC if inspect.isfunction(obj)]
METHODS = [(cls, name, member) for cls in CLASSES for name, member in vars(cls).items()
           if inspect.isfunction(member) and not name.startswith("_")]


def section(doc: str, title: str) -> list[str]:
    """The names documented under ``title`` ("x, y : float" gives x and y; "**changes" too)."""
    lines = inspect.cleandoc(doc).splitlines()
    for i, line in enumerate(lines[:-1]):
        if line.strip() == title and set(lines[i + 1].strip()) == {"-"}:
            names = []
            for entry in lines[i + 2:]:
                if entry and not entry.startswith(" "):
                    if set(entry.strip()) == {"-"}:
                        names.pop()          # that was the next section's title
                        break
                    names += [n.strip().lstrip("*") for n in entry.split(" : ")[0].split(",")]
            return names
    return []


def parameters(func) -> list[str]:
    return [p.name for p in inspect.signature(func).parameters.values() if p.name != "self"]


def returns_something(func) -> bool:
    annotation = inspect.signature(func).return_annotation
    return annotation not in (None, "None", inspect.Signature.empty)


def documented(func) -> tuple[str, str]:
    return func.__qualname__, inspect.getdoc(func) or ""


@pytest.mark.parametrize("func", FUNCTIONS + [m for _, _, m in METHODS],
                         ids=lambda f: f.__qualname__)
def test_every_parameter_and_the_result_are_documented(func):
    name, doc = documented(func)
    params = parameters(func)
    if params:
        assert sorted(section(doc, "Parameters")) == sorted(params), f"{name}: Parameters"
    if returns_something(func):
        assert section(doc, "Returns"), f"{name}: no Returns section"


@pytest.mark.parametrize("cls", [c for c in CLASSES if dataclasses.is_dataclass(c)],
                         ids=lambda c: c.__name__)
def test_every_field_of_a_record_is_documented(cls):
    fields = [f.name for f in dataclasses.fields(cls)]
    assert sorted(section(inspect.getdoc(cls) or "", "Attributes")) == sorted(fields), cls.__name__


@pytest.mark.parametrize("cls", [c for c in CLASSES if not dataclasses.is_dataclass(c)],
                         ids=lambda c: c.__name__)
def test_every_constructor_is_documented(cls):
    """Stepper, BatchStepper, Chunk: the class docstring documents __init__'s parameters."""
    params = parameters(cls.__init__)
    doc = inspect.getdoc(cls) or ""
    assert set(params) <= set(section(doc, "Parameters") + section(doc, "Attributes")), cls.__name__


def test_the_sections_are_read():
    """The reader above sees a known docstring's entries (guards against a vacuous pass)."""
    assert section(inspect.getdoc(model.Stepper.advance), "Parameters") == ["n", "external_force"]
    assert "applied_force" in section(inspect.getdoc(model.State), "Attributes")
    assert re.search(r"external_force : array_like, shape .*\(n, 2\)", inspect.getdoc(model.Stepper.advance))
