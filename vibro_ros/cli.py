"""Shared pieces of the command-line tools: their one contract and vocabulary, loading a
scenario with a clear exit on error, and the up-front checks every tool makes before it
starts work.

The contract of every ``vibro-*`` tool: a bad option, value or file is one line on stderr
(``PROG: error: ...`` from the parser, ``error: ...`` from the checks) and exit status 2,
before any work, with no traceback and no usage text; nothing is created for a bad output
path; a reader that goes away (``| head``) ends the tool quietly; Ctrl-C is one line and
exit 130. The vocabulary: the scenario is the positional ``config``; ``-o/--output FILE`` the
file the tool writes; ``--json`` (a flag) prints the result as one JSON object; ``--quiet``
drops the progress lines on stderr (the results on stdout stay); a tool that can regenerate a
section of the repository's docs does it only when asked with ``--write``.
"""

from __future__ import annotations

import argparse
import errno
import functools
import json
import math
import os
import sys
from pathlib import Path
from typing import Callable

from vibro_ros.config import Scenario, load_scenario
from vibro_ros.exceptions import ConfigError, VibroError


def program_name(ros_name: str) -> str:
    """How the user called a ROS executable: ``vibro-sim`` from the venv's PATH, ``sim`` by
    ``ros2 run vibro_ros sim`` (lib/vibro_ros) or ``python -m`` (its ROS name)."""
    called = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    path_name = "vibro-" + ros_name.replace("_", "-")
    return called if called in (ros_name, path_name) else ros_name


class ToolParser(argparse.ArgumentParser):
    """argparse with the tools' contract: an error is one line and exit 2 (no usage dump)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see --help)\n")


def tool_parser(prog: str, description: str | None, *, raw: bool = False) -> ToolParser:
    """The parser of a ``vibro-*`` tool, with the shared ``--quiet``; ``raw``: keep the
    description's line breaks (a docstring with a layout)."""
    formatter = (argparse.RawDescriptionHelpFormatter if raw
                 else argparse.ArgumentDefaultsHelpFormatter)
    parser = ToolParser(prog=prog, description=description, formatter_class=formatter)
    parser.add_argument("--quiet", action="store_true",
                        help="no progress lines on stderr (results and errors stay)")
    return parser


def add_output(parser: argparse.ArgumentParser, what: str, default: str | None = None,
               old: tuple[str, ...] = (), **kwargs) -> None:
    """``-o/--output FILE``: the file the tool writes (``what``); ``old``: earlier names of the
    option, still accepted but not shown."""
    parser.add_argument("-o", "--output", metavar="FILE", default=default, help=what, **kwargs)
    for name in old:
        parser.add_argument(name, dest="output", help=argparse.SUPPRESS)


def add_write(parser: argparse.ArgumentParser, doc: str) -> None:
    """``--write``: a doc writer regenerates its section of the repository's ``doc``."""
    parser.add_argument("--write", action="store_true",
                        help=f"regenerate the repository's {doc} (its section of it)")


def checked_output(parser: argparse.ArgumentParser, args: argparse.Namespace,
                   doc: Path | None = None) -> Path | None:
    """The file the tool writes: ``doc`` with ``--write``, else ``-o FILE``, else None (it
    prints); one that cannot be written is refused now, before any work (exit 2)."""
    write = getattr(args, "write", False)
    if write and args.output:
        parser.error("give --write or --output, not both")
    out = doc if write else Path(args.output) if args.output else None
    if out is not None:
        try:
            check_writable(out, "--output")
        except VibroError as exc:
            fail(exc)
    return out


def progress(args: argparse.Namespace) -> Callable[[str], None]:
    """A function printing one progress line on stderr, silent with ``--quiet``."""
    if getattr(args, "quiet", False):
        return lambda line: None
    return lambda line: print(line, file=sys.stderr, flush=True)


def tool_main(main: Callable[..., int]) -> Callable[..., int]:
    """Wrap a tool's ``main(argv) -> status``: a closed stdout (``vibro-analyze --json | head``)
    ends it quietly (status 1: its output was cut), Ctrl-C is one line and status 130."""
    @functools.wraps(main)
    def wrapper(argv: list[str] | None = None) -> int:
        try:
            status = main(argv)
            sys.stdout.flush()      # a broken pipe shows here, not at the interpreter's exit
            return status
        except BrokenPipeError:
            try:   # the interpreter flushes stdout again at exit: give it somewhere to go
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            return 1
        except KeyboardInterrupt:
            print("interrupted", file=sys.stderr)
            return 130
    return wrapper


def add_scenario_argument(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    """The positional scenario file (``default``: optional, this file when left out)."""
    if default is None:
        parser.add_argument("config", help="scenario file (ROS 2 params YAML), e.g. "
                                           "config/default.yaml")
    else:
        parser.add_argument("config", nargs="?", default=default, help="scenario file (ROS 2 "
                                                                       "params YAML)")
    parser.add_argument("--allow-unstable", action="store_true",
                        help="run a configuration without a stable rest state anyway")


def scenario_or_exit(args: argparse.Namespace) -> Scenario:
    """Load ``args.config``; on a bad file print the error (it names the problem) and exit 2."""
    try:
        scenario = load_scenario(args.config)
        if getattr(args, "allow_unstable", False):
            scenario = Scenario(scenario.params.replace(allow_unstable=True), scenario.settings,
                                scenario.source)
        return scenario
    except VibroError as exc:
        fail(exc)


def fail(exc: BaseException | str, code: int = 2):
    """Print ``error: ...`` as one line on stderr and exit with ``code``."""
    print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
    raise SystemExit(code)


def positive_seconds(value: float, option: str) -> float:
    """``value`` if it is a finite number of seconds > 0, else ConfigError naming ``option``."""
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                       and value > 0):
        raise ConfigError(f"{option} must be a finite number of seconds > 0, got {value!r}")
    return float(value)


def physics_period(period: float | None, scenario: Scenario) -> float:
    """``--period`` if given (checked), else 1/physics_rate of the scenario [s]."""
    if period is None:
        return 1.0 / scenario.settings.physics_rate
    return positive_seconds(period, "--period")


def check_writable(path: str | os.PathLike, option: str) -> None:
    """Fail now, not after the work, if ``path`` cannot be written; creates and truncates
    nothing (an existing file keeps its content until the tool replaces it)."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ConfigError(f"{option} {str(path)!r} is a directory")
    if not parent.is_dir():
        raise ConfigError(f"{option} {str(path)!r}: the directory {str(parent)!r} does not exist")
    if p.exists() and not os.access(p, os.W_OK):
        raise ConfigError(f"{option} {str(path)!r} is not writable")
    if p.is_fifo():   # opening it would wait for a reader for ever
        try:
            os.close(os.open(p, os.O_WRONLY | os.O_NONBLOCK))
        except OSError as exc:
            if exc.errno == errno.ENXIO:
                raise ConfigError(f"{option} {str(path)!r} is a FIFO with no reader: start "
                                  "the reader first") from None
            raise ConfigError(f"{option} {str(path)!r}: {exc.strerror or exc}") from None
    if not p.exists() and not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {str(path)!r}: the directory {str(parent)!r} is not writable")


def finite_or_none(value):
    """``value`` (nested dicts/lists/tuples) with every non-finite number replaced by None."""
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(value, **kwargs) -> str:
    """Strict JSON of ``value`` (JSON has no NaN or Infinity: a figure that does not exist is
    null); numpy scalars and arrays become numbers and lists."""
    def plain(obj):
        if hasattr(obj, "tolist"):
            return obj.tolist()
        raise TypeError(f"{type(obj).__name__} is not JSON")
    # Through JSON once so numpy values are plain numbers, then NaN/inf -> null.
    plain_value = json.loads(json.dumps(value, default=plain))
    return json.dumps(finite_or_none(plain_value), allow_nan=False, **kwargs)
