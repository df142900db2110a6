"""Numbers on the command line: literals or arithmetic with ``pi`` (``-pi/2``), evaluated
without ``eval``."""

from __future__ import annotations

import ast
import math
import operator

from vibro_ros.exceptions import ConfigError

# Longer text is refused before parsing: a number needs far fewer characters, and a bound
# keeps hostile input (400-digit literals, thousands of nested signs) out of the parser.
MAX_CHARS = 100
_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
        ast.Div: operator.truediv, ast.USub: operator.neg, ast.UAdd: operator.pos}


def parse_number(text: str, what: str) -> float:
    """A finite number from ``text``: a literal or arithmetic with ``pi`` (e.g. ``-pi/2``);
    ConfigError starting with ``what`` otherwise."""
    def ev(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id == "pi":
            return math.pi
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.operand))
        raise ValueError
    text = text.strip()
    if len(text) > MAX_CHARS:
        raise ConfigError(f"{what}: {text[:20]!r}... is too long for a number ({len(text)} "
                          f"characters, at most {MAX_CHARS})")
    try:
        value = ev(ast.parse(text, mode="eval").body)
    except (SyntaxError, ValueError, ZeroDivisionError, TypeError, OverflowError, RecursionError,
            MemoryError):
        raise ConfigError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ConfigError(f"{what}: {text!r} is not finite")
    return value
