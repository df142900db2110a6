"""Start, spin and stop a ROS process cleanly: the life cycle every executable shares (sim,
drive, record, play, speed_controller); :func:`run_node` is the whole main of a one-node
executable.

rclpy's own signal handlers shut the context down the moment SIGINT arrives, whatever the
process is doing, so a publish or a wait in flight then fails with ``RCLError`` ("publisher's
context is invalid", "failed to initialize wait set") and the program exits 1 with a
traceback. :class:`RosProcess` instead initialises rclpy without signal handlers and installs
its own for SIGINT and SIGTERM that only set a flag. The spin loop checks that flag between
callbacks (at most ``SPIN_TIMEOUT`` later), the program then finishes its work with a valid
context (closes its bag, logs its summary, lets reliable subscribers take the last messages),
destroys its nodes, and the context is shut down last. A second signal raises
``KeyboardInterrupt`` at once, for a user who does not want to wait for that.

Usage::

    options = parser.parse_args(program_arguments(argv))  # ConfigError: bad ROS arguments
    with RosProcess("sim", argv) as process:     # ConfigError for bad ROS arguments
        node = ...; executor.add_node(node)
        process.spin(executor, until=lambda: done.done())
        node.close(); node.destroy_node()

This module imports no other part of vibro_ros except its exceptions, so the recording
package and the ROS node both use it without importing each other.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import signal
import sys
import threading
import warnings
from pathlib import Path
from typing import Callable, Sequence

import rclpy
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
import yaml

from vibro_ros.exceptions import ConfigError, VibroError

SPIN_TIMEOUT = 0.1      # [s] longest wait of one spin_once: how late a signal is noticed
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def ros_argument_error(argv: Sequence[str]) -> str | None:
    """Why the params files among ``argv``'s ROS arguments cannot work, checked before rcl
    parses them (rcl's own error is a second log line with C source locations and, for an
    empty ``ros__parameters:``, misleading), or None when they look fine."""
    args = list(argv)
    in_ros = False
    for i, arg in enumerate(args):
        if arg in ("--ros-args", "--"):
            in_ros = arg == "--ros-args"
        elif in_ros and arg == "--params-file":
            if i + 1 >= len(args):
                return "--params-file needs a file name"
            reason = params_file_error(Path(args[i + 1]))
            if reason is not None:
                return reason
    return None


def params_file_error(path: Path) -> str | None:
    """Why ``path`` is no usable ROS 2 params file (missing, unreadable, not YAML, not a
    ``node: {ros__parameters: {...}}`` mapping), or None."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return f"params file {str(path)!r} does not exist"
    except UnicodeDecodeError:
        return f"params file {str(path)!r} is not a YAML text file (not UTF-8)"
    except OSError as exc:
        return f"params file {str(path)!r} cannot be read: {exc.strerror or exc}"
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        return f"params file {str(path)!r} is not valid YAML{where}: {problem}"
    if not isinstance(document, dict) or not document:
        return f"params file {str(path)!r} is not a mapping of node names to ros__parameters"
    return _section_error(path, document, "")


def _section_error(path: Path, sections: dict, prefix: str) -> str | None:
    """The first node section (possibly nested under namespace keys) without parameters."""
    for key, section in sections.items():
        name = f"{prefix}/{key}" if prefix else str(key)
        if isinstance(section, dict) and "ros__parameters" not in section and section:
            reason = _section_error(path, section, name)   # a namespace level
        elif not (isinstance(section, dict)
                  and isinstance(section.get("ros__parameters"), dict)
                  and section["ros__parameters"]):
            reason = (f"params file {str(path)!r}: {name!r} needs a non-empty "
                      "'ros__parameters:' mapping")
        else:
            reason = None
        if reason is not None:
            return reason
    return None


def program_arguments(argv: Sequence[str]) -> list[str]:
    """``argv`` without its ROS arguments and without ``argv[0]``, for the program's own
    parser; ConfigError (one line) when rcl cannot parse the ROS arguments."""
    reason = ros_argument_error(argv)
    if reason is not None:
        raise ConfigError(f"invalid ROS arguments: {reason}")
    try:
        return rclpy.utilities.remove_ros_args(list(argv))[1:]
    except RuntimeError as exc:  # RCLInvalidROSArgsError
        raise ConfigError(f"invalid ROS arguments: {clean_rcl_error(exc)}") from None


def parse_arguments(parser: argparse.ArgumentParser, argv: Sequence[str]) -> argparse.Namespace:
    """``parser``'s options from ``argv`` (ROS arguments removed); unparseable ROS arguments
    end the program with one line and exit status 2, as argparse does for its own. A
    ``--duration`` option, if the parser has one, must be >= 0 (``inf`` = no limit: None)."""
    try:
        args = parser.parse_args(program_arguments(argv))
    except ConfigError as exc:
        parser.exit(2, f"{parser.prog}: {exc}\n")
    duration = getattr(args, "duration", None)
    if duration is not None and not duration >= 0:
        parser.error(f"--duration must be >= 0, got {duration}")
    if duration == math.inf:
        args.duration = None
    return args


def clean_rcl_error(message: str) -> str:
    """rcl's error text on one line without its C source locations."""
    message = re.sub(r",? at [^,]*\.c:\d+", "", str(message))
    message = message.replace("Error: error not set", "")
    for prefix in ("failed to initialize rcl: ", "Failed to parse ROS arguments: "):
        message = message.replace(prefix, "")
    return " ".join(message.split())


class RosProcess:
    """The ROS life cycle of one executable, as a context manager (see the module docstring).

    Parameters
    ----------
    prog : str
        The program's name, for messages.
    argv : sequence of str
        The full command line (``sys.argv``), ROS arguments included.
    """

    def __init__(self, prog: str, argv: Sequence[str]) -> None:
        self.prog = prog
        self.argv = list(argv)
        self.signal: int | None = None         # the first stop signal received, if any
        self._stop = threading.Event()
        self._previous: dict[int, object] = {}

    # ------------------------------------------------------------------ life cycle
    def __enter__(self) -> RosProcess:
        reason = ros_argument_error(self.argv)
        if reason is not None:
            raise ConfigError(f"invalid ROS arguments: {reason}")
        for signum in SIGNALS:
            self._previous[signum] = signal.signal(signum, self._on_signal)
        try:
            rclpy.init(args=self.argv, signal_handler_options=SignalHandlerOptions.NO)
        except RuntimeError as exc:  # RCLError: unparseable -p, params file rcl refuses
            self._restore()
            raise ConfigError(f"invalid ROS arguments: {clean_rcl_error(exc)}") from None
        return self

    def __exit__(self, *exc_info) -> None:
        try:
            rclpy.try_shutdown()
        finally:
            self._restore()

    def _restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def _on_signal(self, signum: int, frame) -> None:
        if self._stop.is_set():
            raise KeyboardInterrupt(f"signal {signum} again: stopping at once")
        self.signal = signum
        self._stop.set()

    # ------------------------------------------------------------------ while running
    @property
    def stopping(self) -> bool:
        """True once SIGINT/SIGTERM arrived or :meth:`request_stop` was called."""
        return self._stop.is_set()

    def request_stop(self) -> None:
        """Stop the spin loop as a signal would (e.g. from a callback)."""
        self._stop.set()

    def ok(self) -> bool:
        """Neither a stop request nor a shut-down context: go on working."""
        return not self._stop.is_set() and rclpy.ok()

    def sleep(self, seconds: float) -> bool:
        """Wait ``seconds`` [s] or until a stop request; True if the full time passed."""
        return not self._stop.wait(max(seconds, 0.0))

    def spin(self, executor: Executor, until: Callable[[], bool] | None = None,
             timeout: float = SPIN_TIMEOUT) -> None:
        """Serve ``executor``'s callbacks until a stop request or ``until()`` turns true.

        Uses ``spin_once`` in a loop (``spin()`` of the EventsExecutor does not return on a
        signal); each wait lasts at most ``timeout`` [s].
        """
        while self.ok() and not (until is not None and until()):
            executor.spin_once(timeout_sec=timeout)


def node_refused(exc: BaseException) -> ConfigError | None:
    """A node that rclpy or rcl would not create (``-r __node:=`` or ``__ns:=`` of 300
    characters, a namespace with a '-') as one line, or None for any other error."""
    text = str(exc)
    if isinstance(exc, NameValidationException) or (
            isinstance(exc, RuntimeError) and "error creating node" in text):
        first = clean_rcl_error(text.splitlines()[0] if text else type(exc).__name__)
        first = re.sub(r",? at \S+\.cpp:\d+", "", first).replace("error creating node: ", "")
        return ConfigError(f"the node cannot be created: {first.rstrip(':')[:200]} (check "
                           "the node name and namespace, -r __node:= and -r __ns:=, at most "
                           "255 characters together)")
    return None


@contextlib.contextmanager
def creating_node():
    """Around a node's construction: a node rclpy or rcl refuses becomes one ConfigError
    line (:func:`node_refused`), without the RuntimeWarning rclpy prints while it cleans up
    the half-made node."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Failed to fini", category=RuntimeWarning)
        try:
            yield
        except (RuntimeError, NameValidationException) as exc:
            refused = node_refused(exc)
            if refused is None:
                raise
            raise refused from None


def run_node(prog: str, argv: Sequence[str], make_node: Callable[[], Node],
             until: Callable[[Node], Callable[[], bool] | None] | None = None) -> int:
    """The main of a one-node executable: start rclpy in a :class:`RosProcess`, build the
    node, spin it on a single-threaded executor until a stop signal (or ``until(node)()``
    turns true), log the node's ``summary()`` and destroy it.

    Parameters
    ----------
    prog : str
        The program's name (log and error prefix).
    argv : sequence of str
        The full command line, ROS arguments included.
    make_node : callable
        Builds the node (after ``rclpy.init``); a ``ParameterException`` (a value out of range
        or of a wrong type) is a bad-argument error.
    until : callable, optional
        ``until(node)`` returns the spin's stop condition, or None to spin until a signal.

    Returns
    -------
    int
        The exit status: 0, or 2 after one line on stderr for bad arguments or parameters.
    """
    node = None
    try:
        with RosProcess(prog, argv) as process:
            try:
                try:
                    with creating_node():
                        node = make_node()
                except ParameterException as exc:
                    raise ConfigError(" ".join(str(exc).split())) from None
                executor = SingleThreadedExecutor()
                executor.add_node(node)
                process.spin(executor, until=None if until is None else until(node))
            except (KeyboardInterrupt, ExternalShutdownException):
                pass
            finally:
                if node is not None:
                    rclpy.logging.get_logger(node.get_logger().name).info(node.summary())
                    node.destroy_node()
    except VibroError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    return 0
