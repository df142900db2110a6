"""ROS 2 params files read the way the sim node reads them (rcl_yaml_param_parser + rclpy).

Every tool reads scenario files through :func:`node_parameters`, so a file means the same to
``vibro-run`` as to ``ros2 run vibro_ros sim --ros-args --params-file FILE``:

- Scalars are typed by rcl's rules, not by YAML 1.1's: unquoted ``true/yes/on/y`` (and their
  capitalised forms) are booleans, then a whole ``strtol(base 0)`` parse is an integer
  (``0x10`` = 16, ``010`` = 8), then a whole ``strtod`` parse (``2e4``, ``.inf``, ``nan``) is a
  float, else it is a string. A float outside the double range (``1e400``) is a string, as
  strtod's ERANGE makes it in rcl. Quoted scalars are always strings.
- Aliases are refused, sequences hold one scalar type, an unquoted empty value is an error.
- Node sections: ``ns: node: ros__parameters:`` nests into ``ns/node``; a name without a
  leading ``/`` gets one; ``*`` matches one name token and ``**`` any number (``/**`` matches
  every node, ``/**/vibro_sim`` the sim in any namespace). Every matching section applies,
  in file order, later values overriding earlier ones.

A file in which no section matches the node configures nothing: that is an error here (the
sim would silently run on defaults).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import yaml

from vibro_ros.exceptions import ConfigError

PARAMS_KEY = "ros__parameters"
_TRUE = {"Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}
_YAML_SPECIAL = {".nan", ".NaN", ".NAN", ".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF",
                 "-.inf", "-.Inf", "-.INF"}
# C strtol(base 0) / strtod over the whole string (leading C whitespace is skipped by both).
_WS = "[ \t\n\v\f\r]*"
_INT = re.compile(_WS + r"([+-]?)(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)\Z")
_DEC = re.compile(_WS + r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_HEX = re.compile(_WS + r"[+-]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)"
                  r"(?:[pP][+-]?[0-9]+)?\Z")
_NAMED = re.compile(_WS + r"[+-]?(?:inf|infinity|nan(?:\([0-9A-Za-z_]*\))?)\Z", re.IGNORECASE)
INT64 = (-2 ** 63, 2 ** 63 - 1)
SMALLEST_NORMAL = 2.2250738585072014e-308


def _strtol(text: str) -> int | None:
    m = _INT.match(text)
    if not m:
        return None
    digits = m.group(2)
    base = 16 if digits[:2] in ("0x", "0X") else 8 if len(digits) > 1 and digits[0] == "0" else 10
    value = int(digits, base) * (-1 if m.group(1) == "-" else 1)
    return value if INT64[0] <= value <= INT64[1] else None      # ERANGE: not an integer


def _strtod(text: str) -> float | None:
    body = text.lstrip(" \t\n\v\f\r")
    if _DEC.match(text):
        value = float(body)
    elif _HEX.match(text):
        value = _from_hex(body)
    elif _NAMED.match(text):
        return float(re.sub(r"\(.*\)", "", body))
    else:
        return None
    mantissa = re.split(r"[eEpP]", body)[0]
    nonzero = any(c not in "0.+-xX" for c in mantissa)
    if math.isinf(value) or (nonzero and abs(value) < SMALLEST_NORMAL):
        return None                                               # ERANGE: a string in rcl
    return value


def _from_hex(body: str) -> float:
    try:
        return float.fromhex(body if "p" in body.lower() else body + "p0")
    except OverflowError:
        return math.inf


def scalar_value(text: str, quoted: bool, where: str) -> Any:
    """One scalar typed as rcl's ``get_value`` does (see the module doc)."""
    if quoted:
        return text
    if text == "":
        raise ConfigError(f"{where}: no value")
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    as_int = _strtol(text)
    if as_int is not None:
        return as_int
    if text in _YAML_SPECIAL:
        value = float(text.lstrip("+-."))
        return -value if text.startswith("-") else value
    as_float = _strtod(text)
    return text if as_float is None else as_float


class _Loader(yaml.SafeLoader):
    """PyYAML's composer without aliases (rcl refuses them)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise ConfigError(f"line {mark.line + 1}: YAML aliases are not supported by ROS 2 "
                              "params files")
        return super().compose_node(parent, index)


def _where(source: str, node: yaml.Node) -> str:
    return f"{source}, line {node.start_mark.line + 1}"


def _value(node: yaml.Node, source: str) -> Any:
    if isinstance(node, yaml.ScalarNode):
        return scalar_value(node.value, node.style in ("'", '"'), _where(source, node))
    if isinstance(node, yaml.SequenceNode):
        items = []
        for item in node.value:
            if not isinstance(item, yaml.ScalarNode):
                raise ConfigError(f"{_where(source, item)}: a list may hold only plain values")
            items.append(_value(item, source))
        if len({type(v) for v in items}) > 1:
            raise ConfigError(f"{_where(source, node)}: a list must hold values of one type, "
                              f"got {items!r}")
        return items
    raise ConfigError(f"{_where(source, node)}: unexpected {type(node).__name__}")


def _parameters(node: yaml.Node, source: str, prefix: str, out: dict[str, Any]) -> None:
    if not isinstance(node, yaml.MappingNode):
        raise ConfigError(f"{_where(source, node)}: '{PARAMS_KEY}' must be a mapping of "
                          "parameter names to values")
    for key, value in node.value:
        name = f"{prefix}{_key(key, source)}"
        if isinstance(value, yaml.MappingNode):
            _parameters(value, source, f"{name}.", out)
        else:
            out[name] = _value(value, source)


def _key(node: yaml.Node, source: str) -> str:
    if not isinstance(node, yaml.ScalarNode) or node.value == "":
        raise ConfigError(f"{_where(source, node)}: a key must be a non-empty name")
    return node.value


def _sections(node: yaml.Node, source: str, path: tuple[str, ...],
              out: list[tuple[str, dict[str, Any]]]) -> None:
    if not isinstance(node, yaml.MappingNode):
        got = "a list" if isinstance(node, yaml.SequenceNode) else f"the value {node.value!r}"
        raise ConfigError(f"{_where(source, node)}: expected a mapping 'NODE_NAME: {PARAMS_KEY}: "
                          f"...', got {got} before '{PARAMS_KEY}'")
    for key, value in node.value:
        name = _key(key, source)
        if name.startswith(PARAMS_KEY):      # rcl compares the prefix only
            if not path:
                raise ConfigError(f"{_where(source, key)}: no node name before '{PARAMS_KEY}'")
            params: dict[str, Any] = {}
            _parameters(value, source, "", params)
            out.append(("/".join(path), params))
        else:
            _sections(value, source, path + (name,), out)


def read_sections(path: str | Path) -> list[tuple[str, dict[str, Any]]]:
    """All node sections of a params file, in file order: (node name as written with a
    leading ``/``, flat parameters); ConfigError naming the file and line of a problem."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read scenario file {str(path)!r}: {exc.strerror}") from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a text (UTF-8) file: byte {exc.start} is "
                          f"{raw[exc.start]:#04x}") from None
    source = str(path)
    try:
        root = yaml.compose(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a params file") from None
    if root is None:
        raise ConfigError(f"{path}: empty file; expected 'NODE_NAME: {PARAMS_KEY}: ...'")
    sections: list[tuple[str, dict[str, Any]]] = []
    try:
        _sections(root, source, (), sections)
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a params file") from None
    return [(name if name.startswith("/") else f"/{name}", params) for name, params in sections]


def matches(pattern: str, node_fqn: str) -> bool:
    """Whether the params-file node name ``pattern`` applies to the node ``node_fqn`` (rclpy's
    rule: ``/*`` is one name token, ``/**`` any number of them)."""
    parts = re.split(r"(/\*\*|/\*)", pattern)
    regex = "".join("(/\\w+)*" if p == "/**" else "(/\\w+)" if p == "/*" else re.escape(p)
                    for p in parts)
    return re.fullmatch(regex, node_fqn) is not None


def node_parameters(path: str | Path, node_fqn: str) -> dict[str, Any]:
    """The flat parameters a params file gives the node ``node_fqn`` (e.g. ``/vibro_sim``):
    every matching section merged in file order. ConfigError if none matches (the file would
    configure nothing) or the matching sections are empty."""
    sections = read_sections(path)
    found = [params for name, params in sections if matches(name, node_fqn)]
    if not found:
        names = ", ".join(repr(name) for name, _ in sections) or "none"
        raise ConfigError(f"{path}: configures nothing for the node {node_fqn!r}: no section "
                          f"matches it (sections: {names}); use '{node_fqn.rsplit('/', 1)[-1]}:', "
                          f"'/**/{node_fqn.rsplit('/', 1)[-1]}:' or '/**:'")
    merged: dict[str, Any] = {}
    for params in found:
        merged.update(params)
    if not merged:
        raise ConfigError(f"{path}: configures nothing for the node {node_fqn!r}: its "
                          f"'{PARAMS_KEY}' section is empty")
    return merged
