"""Message definitions for MCAP schemas, built the way rosbag2 builds them.

A schema (encoding ``ros2msg``) is the top-level type's ``.msg`` text followed, for every
nested type once, by a line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's text.
Dependencies are found with rosbag2's rule (the first word of each non-comment line,
dependencies of one text visited in sorted order, depth first), so the text is byte for
byte what ``ros2 bag record`` stores. Texts come from the installed ``share/<pkg>/msg``
files; ``tf2_msgs/msg/TFMessage`` is embedded, as tf2_msgs is often not installed.

Type names are accepted as ``pkg/msg/Type``, ``pkg/Type`` or a message class and
normalised to ``pkg/msg/Type``.
"""

from __future__ import annotations

import json
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from vibro_ros.exceptions import RecordingError

SEPARATOR = "=" * 80

# The field types that are not messages (rosbag2's list, plus wstring).
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})

# rosbag2's dependency pattern: the first word of a line, an optional array suffix, spaces.
_DEPENDENCY = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_NAME})/(?:({_NAME})/)?({_NAME})$")


@dataclass(frozen=True)
class EmbeddedType:
    """A message type whose definition ships with vibro_ros (its package may be absent)."""

    text: str
    type_hash: str


# tf2_msgs/msg/TFMessage as in ROS 2 Jazzy; the hash is its RIHS01 type hash (test-checked).
EMBEDDED_TYPES = {
    "tf2_msgs/msg/TFMessage": EmbeddedType(
        text="geometry_msgs/TransformStamped[] transforms\n",
        type_hash="RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
    ),
}


class UnknownTypeError(RecordingError, LookupError):
    """A message type has no definition here (names the type and where it was looked for)."""


def normalize_type_name(type_name: object) -> str:
    """Return ``pkg/msg/Type`` for ``pkg/msg/Type``, ``pkg/Type`` or a message class/instance."""
    if not isinstance(type_name, str):
        cls = type_name if isinstance(type_name, type) else type(type_name)
        module = getattr(cls, "__module__", "")
        parts = module.split(".")
        if len(parts) < 2 or parts[1] != "msg":
            raise UnknownTypeError(f"not a ROS message class: {type_name!r}")
        return f"{parts[0]}/msg/{cls.__name__}"
    match = _TYPE_NAME.match(type_name)
    if not match or match.group(2) not in (None, "msg"):
        raise UnknownTypeError(
            f"invalid message type name {type_name!r} (expected 'pkg/msg/Type' or 'pkg/Type')")
    return f"{match.group(1)}/msg/{match.group(3)}"


def share_prefixes() -> list[Path]:
    """The install prefixes searched for ``share/<pkg>/msg``: AMENT_PREFIX_PATH, then sys.prefix."""
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(Path(sys.prefix))
    unique: list[Path] = []
    for prefix in prefixes:
        if prefix not in unique:
            unique.append(prefix)
    return unique


class MessageDefinitions:
    """Reads, caches and combines message definitions.

    Parameters
    ----------
    prefixes : install prefixes to search (default :func:`share_prefixes`).
    embedded : definitions used when a type's package is not installed.
    """

    def __init__(self, prefixes: Sequence[Path] | None = None,
                 embedded: dict[str, EmbeddedType] | None = None) -> None:
        self._prefixes = list(prefixes) if prefixes is not None else share_prefixes()
        self._embedded = dict(EMBEDDED_TYPES if embedded is None else embedded)
        self._texts: dict[str, str] = {}
        self._paths: dict[str, Path | None] = {}
        self._schemas: dict[str, str] = {}
        self._hashes: dict[str, str] = {}
        self._fields: dict[str, tuple[Field, ...]] = {}

    def _msg_path(self, type_name: str) -> Path | None:
        if type_name not in self._paths:
            package, _, name = type_name.split("/")
            found = None
            for prefix in self._prefixes:
                candidate = prefix / "share" / package / "msg" / f"{name}.msg"
                if candidate.is_file():
                    found = candidate
                    break
            self._paths[type_name] = found
        return self._paths[type_name]

    def has(self, type_name: object) -> bool:
        """Whether a definition of this type is available."""
        try:
            self.msg_text(type_name)
        except UnknownTypeError:
            return False
        return True

    def msg_text(self, type_name: object) -> str:
        """The type's own ``.msg`` text, exactly as in its file."""
        name = normalize_type_name(type_name)
        if name not in self._texts:
            path = self._msg_path(name)
            if path is not None:
                self._texts[name] = path.read_text(encoding="utf-8")
            elif name in self._embedded:
                self._texts[name] = self._embedded[name].text
            else:
                searched = ", ".join(str(p / "share") for p in self._prefixes)
                raise UnknownTypeError(
                    f"no definition of message type {name!r} "
                    f"(looked for {name.split('/')[0]}/msg/{name.split('/')[2]}.msg in {searched})")
        return self._texts[name]

    def dependencies(self, type_name: object) -> list[str]:
        """Nested types named in the type's text, as written (``pkg/Type``), sorted like rosbag2."""
        name = normalize_type_name(type_name)
        package = name.split("/")[0]
        deps = set()
        for word in _DEPENDENCY.findall(self.msg_text(name)):
            if word in PRIMITIVE_TYPES:
                continue
            deps.add(word if "/" in word else f"{package}/{word}")
        return sorted(deps)

    def schema_text(self, type_name: object) -> str:
        """The full ``ros2msg`` schema text of the type (cached)."""
        name = normalize_type_name(type_name)
        if name not in self._schemas:
            seen: set[str] = set()
            self._schemas[name] = self._full_text(name, seen, depth=50)
        return self._schemas[name]

    def _full_text(self, name: str, seen: set[str], depth: int) -> str:
        if depth <= 0:
            raise UnknownTypeError(f"message type {name!r} nests too deeply (a cycle?)")
        parts = [self.msg_text(name)]
        for dep in self.dependencies(name):
            if dep in seen:
                continue
            seen.add(dep)
            parts.append(f"\n{SEPARATOR}\nMSG: {dep}\n")
            parts.append(self._full_text(normalize_type_name(dep), seen, depth - 1))
        return "".join(parts)

    def type_hash(self, type_name: object) -> str:
        """The RIHS01 type description hash from ``share/<pkg>/msg/<Type>.json`` ('' if unknown)."""
        name = normalize_type_name(type_name)
        if name not in self._hashes:
            value = ""
            path = self._msg_path(name)
            if path is not None and path.with_suffix(".json").is_file():
                try:
                    data = json.loads(path.with_suffix(".json").read_text(encoding="utf-8"))
                    for entry in data.get("type_hashes", []):
                        if entry.get("type_name") == name:
                            value = str(entry.get("hash_string", ""))
                            break
                except (OSError, ValueError):
                    value = ""
            elif path is None and name in self._embedded:
                value = self._embedded[name].type_hash
            self._hashes[name] = value
        return self._hashes[name]

    def fields(self, type_name: object) -> tuple["Field", ...]:
        """The type's fields in order (constants left out), parsed from its text."""
        name = normalize_type_name(type_name)
        if name not in self._fields:
            self._fields[name] = parse_fields(self.msg_text(name), name.split("/")[0], context=name)
        return self._fields[name]


@dataclass(frozen=True)
class Field:
    """One field of a message definition.

    type: a primitive name (see PRIMITIVE_TYPES) or a message type ``pkg/msg/Type``.
    array: '' for a single value, 'fixed' for ``T[N]``, 'sequence' for ``T[]`` / ``T[<=N]``.
    length: N of a fixed array or the bound of a bounded sequence, else None.
    """

    name: str
    type: str
    array: str = ""
    length: int | None = None

    @property
    def is_primitive(self) -> bool:
        return self.type in PRIMITIVE_TYPES


_CONSTANT = re.compile(r"^\s*\S+\s+[A-Za-z][A-Za-z0-9_]*\s*=")
_FIELD = re.compile(r"^([a-zA-Z0-9_/]+)(?:<=\d+)?(?:\[(<=)?(\d*)\])?$")


def parse_fields(text: str, package: str, context: str = "") -> tuple[Field, ...]:
    """Parse the fields of a ``.msg`` text (``package`` resolves unqualified nested types)."""
    fields: list[Field] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        if _CONSTANT.match(raw):
            continue
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        words = line.split()
        match = _FIELD.match(words[0])
        if len(words) < 2 or not match:
            raise UnknownTypeError(f"cannot parse line {number} of {context or package!r}: {raw!r}")
        base, bounded, size = match.groups()
        if base not in PRIMITIVE_TYPES:
            base = normalize_type_name(base if "/" in base else f"{package}/{base}")
        if "[" not in words[0]:
            array, length = "", None
        elif bounded or not size:
            array, length = "sequence", int(size) if size else None
        else:
            array, length = "fixed", int(size)
        fields.append(Field(words[1], base, array, length))
    return tuple(fields)
