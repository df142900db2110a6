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

A file in which no section matches the node configures nothing: that is an error for the
tools (:func:`node_parameters`; the sim would silently run on defaults). :func:`read_sections`
itself accepts what rcl accepts: an empty file, empty ``ros__parameters: {}`` sections (what
launch_ros writes for ``parameters=[{}]``), sections for other nodes.

This is the one reader of params files: the tools (:func:`node_parameters`), the sim's
check of its command line (vibro_ros.process) and its split of overrides into its own and
shared ones (vibro_ros.ros.parameters) all read through :func:`read_sections` and
:func:`matches`. A file larger than :data:`MAX_FILE_BYTES` or that is no regular file is
refused before anything parses it (rcl's parser is quadratic in the number of keys; a device
such as /dev/zero never ends).
"""

from __future__ import annotations

import math
import re
import stat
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
MAX_FILE_BYTES = 1 << 20      # [bytes] a params file larger than 1 MiB is refused unread
LISTED = 10                   # names an error line lists before "... and N more"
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


def listing(names: list[str], limit: int = LISTED) -> str:
    """``names`` for an error line: at most ``limit`` of them, then how many more."""
    shown = ", ".join(repr(name) for name in names[:limit])
    more = len(names) - limit
    return f"{shown}, ... and {more} more" if more > 0 else shown


def check_file(path: str | Path, what: str = "params file",
               limit: int = MAX_FILE_BYTES) -> None:
    """ConfigError (one line naming ``what`` and the path) unless ``path`` is a regular file of
    at most ``limit`` bytes: checked before anything reads it, so that a device (/dev/zero), a
    FIFO (whose open() blocks) or a huge file never reaches a parser."""
    path = Path(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ConfigError(f"cannot read {what} {str(path)!r}: it does not exist") from None
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {str(path)!r}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise ConfigError(f"{what} {str(path)!r} is {kind}")
    if info.st_size > limit:
        raise ConfigError(f"{what} {str(path)!r} has {info.st_size} bytes, more than the "
                          f"{limit} a {what} may have")


def read_text(path: str | Path) -> str:
    """The text of the params file ``path``; ConfigError (one line) if it does not exist,
    cannot be read, is no regular file, is larger than :data:`MAX_FILE_BYTES` (1 MiB) or is
    not UTF-8. Reads at most ``MAX_FILE_BYTES + 1`` bytes, so no file can exhaust memory."""
    path = Path(path)
    check_file(path)
    try:
        with path.open("rb") as stream:
            raw = stream.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read params file {str(path)!r}: "
                          f"{exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:     # it grew since the check
        raise ConfigError(f"params file {str(path)!r} has more than the {MAX_FILE_BYTES} "
                          "bytes a params file may have")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"params file {str(path)!r} is not a text (UTF-8) file: byte "
                          f"{exc.start} is {raw[exc.start]:#04x}") from None


def read_sections(path: str | Path) -> list[tuple[str, dict[str, Any]]]:
    """All node sections of a params file, in file order: (node name as written with a
    leading ``/``, flat parameters); ConfigError naming the file and line of a problem.
    An empty file (or one holding a bare scalar, which rcl ignores too) has no sections."""
    path = Path(path)
    text = read_text(path)
    source = str(path)
    try:
        root = yaml.compose(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a params file") from None
    if root is None or (isinstance(root, yaml.ScalarNode) and root.value != ""):
        return []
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
        names = listing([name for name, _ in sections]) or "none"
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
