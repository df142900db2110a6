"""Exact CDR encoding of ROS 2 messages, generated from their ``.msg`` definitions.

``rclpy.serialization.serialize_message`` may return a few bytes beyond the CDR data (its
buffer is sized by an estimate), which strict readers such as ``rosbags`` reject. This
module writes plain little-endian CDR (XCDR1, as Fast DDS sends it): a 4-byte
encapsulation header, then every field aligned to its size (at most 8) relative to the
end of that header, strings as ``uint32 length+1``, bytes and a NUL, sequences as a
``uint32`` count and their elements, padding as zero bytes. A message with no fields is
one zero byte.

For each type an encoder function is generated and compiled once: consecutive fixed-size
fields are packed with one ``struct.Struct``, alignment is worked out while generating
wherever the offset is known, numeric arrays are copied with ``tobytes()``. The encoder
reads fields as attributes, so it accepts rclpy messages and any object with the same
attribute names (``types.SimpleNamespace`` for a type that is not installed).
"""

from __future__ import annotations

import array
import importlib
import struct
from typing import Any, Callable

import numpy

from vibro_ros.exceptions import RecordingError
from vibro_ros.messages.schema import Field, MessageDefinitions, normalize_type_name

ENCAPSULATION_LE = b"\x00\x01\x00\x00"

# primitive -> (struct code, size); byte/char are single octets.
_PRIMITIVES = {
    "bool": ("?", 1), "byte": ("B", 1), "char": ("B", 1), "int8": ("b", 1), "uint8": ("B", 1),
    "int16": ("h", 2), "uint16": ("H", 2), "int32": ("i", 4), "uint32": ("I", 4),
    "int64": ("q", 8), "uint64": ("Q", 8), "float32": ("f", 4), "float64": ("d", 8),
}
_ARRAY_TYPECODES = {1: "bB", 2: "hH", 4: "iIlL", 8: "lLqQ"}
_PAD = tuple(bytes(n) for n in range(8))
_U32 = struct.Struct("<I")

Encoder = Callable[[Any], bytes]


def _byte(value: Any) -> int:
    return value[0] if isinstance(value, (bytes, bytearray)) else value


def _raw(values: Any, code: str, size: int, length: int | None = None) -> bytes:
    """Little-endian bytes of a primitive array (numpy, array.array, bytes or a sequence)."""
    if length is not None and len(values) != length:
        raise RecordingError(f"array of {length} {code!r} values has {len(values)}: {values!r}")
    kind = type(values)
    if kind is bytes or kind is bytearray:
        if size != 1:
            raise RecordingError(f"bytes given for an array of {code!r}: {values!r}")
        return bytes(values)
    if kind is array.array:
        if code in "fd":
            ok = values.typecode == code
        else:
            ok = values.typecode in _ARRAY_TYPECODES[size] and values.itemsize == size
        if ok:
            return values.tobytes()
    elif kind is numpy.ndarray and values.dtype.itemsize == size and values.dtype.byteorder in "=<|":
        if values.dtype.kind in ("b" if code == "?" else "f" if code in "fd" else "iu"):
            return values.tobytes()
    if size == 1 and values and isinstance(values[0], (bytes, bytearray)):
        return b"".join(values)
    return struct.pack(f"<{len(values)}{code}", *values)


STRING_CACHE_SIZE = 4096  # distinct strings kept encoded per CdrEncoders (frame ids, names...)


def _string(text: str, cache: dict[str, bytes]) -> bytes:
    """The CDR form of a string (uint32 length with the NUL, UTF-8, NUL), cached if room."""
    raw = text.encode()
    data = _U32.pack(len(raw) + 1) + raw + b"\x00"
    if len(cache) < STRING_CACHE_SIZE:
        cache[text] = data
    return data


def _meet(a: tuple[int, int], b: tuple[int, int]) -> tuple[int, int]:
    """The alignment knowledge common to two states (modulus, offset mod modulus)."""
    mod = min(a[0], b[0])
    while mod > 1 and a[1] % mod != b[1] % mod:
        mod //= 2
    return mod, a[1] % mod


class _Gen:
    """Generates the body of an encoder; tracks the offset modulo ``mod`` as ``rem``."""

    def __init__(self, defs: MessageDefinitions, consts: dict[str, Any], counter: list[int],
                 state: tuple[int, int], indent: int, slots: Callable[[str], bool]) -> None:
        self.defs, self.consts, self.counter, self.slots = defs, consts, counter, slots
        self.mod, self.rem = state
        self.indent = indent
        self.lines: list[str] = []
        self.fmt: list[str] = []
        self.args: list[str] = []

    def var(self, prefix: str) -> str:
        self.counter[0] += 1
        return f"{prefix}{self.counter[0]}"

    def const(self, prefix: str, value: Any) -> str:
        name = self.var(prefix)
        self.consts[name] = value
        return name

    def emit(self, line: str) -> None:
        self.lines.append("    " * self.indent + line)

    def flush(self) -> None:
        if self.args:
            packer = self.const("_S", struct.Struct("<" + "".join(self.fmt)))
            self.emit(f"b += {packer}.pack({', '.join(self.args)})")
        elif self.fmt:
            self.emit(f"b += {self.const('_Z', struct.calcsize('<' + ''.join(self.fmt)) * bytes(1))}")
        self.fmt, self.args = [], []

    def align(self, size: int) -> None:
        if size == 1:
            return
        if self.mod >= size:
            pad = -self.rem % size
            if pad:
                self.fmt.append(f"{pad}x")
                self.rem = (self.rem + pad) % self.mod
        else:
            self.flush()
            self.emit(f"b += _PAD[(4 - len(b)) & {size - 1}]")
            self.mod, self.rem = size, 0

    def advance(self, nbytes: int) -> None:
        self.rem = (self.rem + nbytes) % self.mod

    def scalar(self, code: str, size: int, expr: str) -> None:
        self.align(size)
        self.fmt.append(code)
        self.args.append(expr)
        self.advance(size)

    def string(self, expr: str) -> None:
        """A string: its whole CDR form (length, UTF-8, NUL) from a cache of recent strings."""
        self.align(4)
        self.flush()
        text = self.var("t")
        self.emit(f"{text} = _SC.get({expr})")
        self.emit(f"if {text} is None: {text} = _string({expr}, _SC)")
        self.emit(f"b += {text}")
        self.mod, self.rem = 1, 0

    def message(self, type_name: str, expr: str, depth: int = 0) -> None:
        if depth > 30:
            raise RecordingError(f"message type {type_name!r} nests too deeply to encode")
        fields = self.defs.fields(type_name)
        if not fields:
            self.fmt.append("x")  # an empty struct is one zero octet
            self.advance(1)
            return
        trusted = self.slots(type_name)  # an rclpy class: its setters checked every value
        for field in fields:
            self.field(type_name, field, f"{expr}.{'_' if trusted else ''}{field.name}", depth, trusted)

    def field(self, owner: str, field: Field, expr: str, depth: int, trusted: bool = False) -> None:
        if field.type == "wstring":
            raise RecordingError(f"wstring fields are not supported: {owner}.{field.name}")
        if field.array == "":
            if field.type == "string":
                self.string(expr)
            elif field.is_primitive:
                code, size = _PRIMITIVES[field.type]
                self.scalar(code, size, f"_byte({expr})" if field.type == "byte" else expr)
            else:
                value = self.var("v")
                self.emit(f"{value} = {expr}")
                self.message(field.type, value, depth + 1)
            return
        items = self.var("s")
        self.emit(f"{items} = {expr}")
        if field.array == "sequence":
            self.scalar("I", 4, f"len({items})")
        if field.is_primitive and field.type != "string":
            self.primitive_array(field, items, trusted)
        else:
            self.loop(field, items, depth)

    def primitive_array(self, field: Field, items: str, trusted: bool = False) -> None:
        code, size = _PRIMITIVES[field.type]
        # rclpy keeps numeric arrays as numpy arrays (fixed) or array.array (sequences) of
        # the field's own type, so their bytes can be taken as they are.
        length = f", {field.length}" if field.array == "fixed" else ""
        copy = (f"{items}.tobytes()" if trusted and field.type not in ("bool", "byte", "char")
                else f"_raw({items}, {code!r}, {size}{length})")
        if field.array == "fixed":
            self.align(size)
            self.flush()
            self.emit(f"b += {copy}")
            self.advance(size * (field.length or 0))
            return
        before = (self.mod, self.rem)
        self.flush()
        if self.mod >= size:
            pad = -self.rem % size
            self.emit(f"if {items}: b += {copy}" if not pad else
                      f"if {items}: b += {self.const('_Z', bytes(pad))} + {copy}")
            self.rem = (self.rem + pad) % self.mod
        else:
            self.emit(f"if {items}: b += _PAD[(4 - len(b)) & {size - 1}] + {copy}")
            self.mod, self.rem = size, 0
        mod = min(self.mod, size)
        self.mod, self.rem = _meet(before, (mod, self.rem % mod))

    def loop(self, field: Field, items: str, depth: int) -> None:
        self.flush()
        element = self.var("e")
        state = (self.mod, self.rem)
        while True:
            body = _Gen(self.defs, self.consts, self.counter, state, self.indent + 1, self.slots)
            if field.type == "string":
                body.string(element)
            else:
                body.message(field.type, element, depth + 1)
            body.flush()
            joined = _meet(state, (body.mod, body.rem))
            if joined == state:
                break
            state = joined
        self.emit(f"for {element} in {items}:")
        self.lines.extend(body.lines or ["    " * (self.indent + 1) + "pass"])
        self.mod, self.rem = state


def _rclpy_slots(definitions: MessageDefinitions, type_name: str) -> bool:
    """Whether the type's Python class keeps every field in a ``_<name>`` slot (rclpy's do)."""
    package, _, name = type_name.split("/")
    try:
        cls = getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError):
        return False
    slots = set(getattr(cls, "__slots__", ()))
    return all(f"_{field.name}" in slots for field in definitions.fields(type_name))


class CdrEncoders:
    """Builds and caches one exact-CDR encoder per message type.

    ``encoder(type, rclpy=True)`` gives an encoder for instances of the type's rclpy class
    that reads the ``_<field>`` slots behind its properties (about three times faster); the
    default one reads plain attributes and takes any object with the field names.
    """

    def __init__(self, definitions: MessageDefinitions | None = None) -> None:
        self.definitions = definitions or MessageDefinitions()
        self._encoders: dict[tuple[str, bool], Encoder] = {}
        self._slots: dict[str, bool] = {}
        self._strings: dict[str, bytes] = {}

    def encoder(self, type_name: object, rclpy: bool = False) -> Encoder:
        """The encoder of a type: ``encode(message) -> bytes`` (CDR with its header)."""
        key = (normalize_type_name(type_name), rclpy)
        if key not in self._encoders:
            self._encoders[key] = self._build(*key)
        return self._encoders[key]

    def encode(self, message: Any, type_name: object | None = None) -> bytes:
        """Encode one message (its type taken from its class unless given)."""
        return self.encoder(type_name if type_name is not None else message)(message)

    def source(self, type_name: object, rclpy: bool = False) -> str:
        """The generated Python source of a type's encoder (for inspection and tests)."""
        return self._generate(normalize_type_name(type_name), rclpy)[0]

    def _uses_slots(self, type_name: str) -> bool:
        if type_name not in self._slots:
            self._slots[type_name] = _rclpy_slots(self.definitions, type_name)
        return self._slots[type_name]

    def _generate(self, name: str, rclpy: bool) -> tuple[str, dict[str, Any]]:
        consts: dict[str, Any] = {"_PAD": _PAD, "_raw": _raw, "_byte": _byte, "_string": _string,
                                  "_SC": self._strings}
        slots = self._uses_slots if rclpy else (lambda _name: False)
        gen = _Gen(self.definitions, consts, [0], (8, 0), 1, slots)
        gen.message(name, "m")
        gen.flush()
        head = f"def encode(m):  # {name}\n    b = bytearray({ENCAPSULATION_LE!r})\n"
        return head + "\n".join(gen.lines + ["    return bytes(b)"]) + "\n", consts

    def _build(self, name: str, rclpy: bool) -> Encoder:
        source, namespace = self._generate(name, rclpy)
        exec(compile(source, f"<cdr encoder {name}>", "exec"), namespace)  # noqa: S102
        encode = namespace["encode"]

        def checked(message: Any) -> bytes:
            try:
                return encode(message)
            except (AttributeError, TypeError, struct.error, UnicodeError, OverflowError) as err:
                raise RecordingError(
                    f"cannot encode {type(message).__name__} as {name}: {err}") from err

        checked.__name__ = f"encode_{name.replace('/', '_')}"
        return checked
