"""Start, spin and stop a ROS process cleanly: the one life cycle every executable shares
(sim, drive, speed_controller, record, play, fleet): :func:`run_process` is the whole ROS part
of their main.

rclpy's own signal handlers shut the context down the moment SIGINT arrives, whatever the
process is doing, so a publish or a wait in flight then fails with ``RCLError`` ("publisher's
context is invalid", "failed to initialize wait set") and the program exits 1 with a
traceback. :class:`RosProcess` instead initialises rclpy without signal handlers and installs
its own for SIGINT and SIGTERM that only set a flag. The spin loop checks that flag between
callbacks (at most ``SPIN_TIMEOUT`` later), the program then finishes its work with a valid
context (closes its bag, logs its summary, lets reliable subscribers take the last messages),
destroys its nodes, and the context is shut down last.

Repeated signals: a Ctrl-C in a terminal sends SIGINT to the whole process group, so a node
under ``ros2 launch`` gets two (the terminal's and the one launch forwards), and launch sends
SIGTERM 5 s later if the process still runs. None of these may interrupt the finishing work
(a ``KeyboardInterrupt`` inside ``destroy_node`` or a bag's close leaves a traceback and an
unfinished bag): while the process finishes, and within ``GRACE`` of the first signal, further
signals are only counted. A signal later than that while the work still runs (a callback that
does not return) raises ``KeyboardInterrupt`` there, for a user who does not want to wait; the
finishing work then still runs. After a stop signal the stop signals stay ignored, and a
program (``argv`` is its own command line) ends with ``os._exit`` once its work is finished,
without the interpreter's teardown, so that a late copy never meets Python's default handler
and no process lingers after launch has gone.

Usage::

    return run_process("sim", argv, build=lambda process: [VibroSim(...)],
                       executor=EventsExecutor, until=..., finish=..., exit_status=...)

This module imports no other part of vibro_ros except its exceptions and the params-file
reader, so the recording package and the ROS node both use it without importing each other.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import signal
import sys
import threading
import time
import warnings
from pathlib import Path
from typing import Callable, Sequence

import rclpy
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from vibro_ros.exceptions import ConfigError, VibroError
from vibro_ros.params_file import read_sections, read_text

SPIN_TIMEOUT = 0.1      # [s] longest wait of one spin_once: how late a signal is noticed
SIGNALS = (signal.SIGINT, signal.SIGTERM)
GRACE = 2.0             # [s] wall: repeated signals this soon after the first are its copies


def params_files(argv: Sequence[str]) -> list[str | None]:
    """The ``--params-file`` arguments among ``argv``'s ROS arguments, in order (None for a
    ``--params-file`` without a file name)."""
    args = list(argv)
    files: list[str | None] = []
    in_ros = False
    for i, arg in enumerate(args):
        if arg in ("--ros-args", "--"):
            in_ros = arg == "--ros-args"
        elif in_ros and arg == "--params-file":
            files.append(args[i + 1] if i + 1 < len(args) else None)
    return files


def ros_argument_error(argv: Sequence[str]) -> str | None:
    """Why a params file among ``argv``'s ROS arguments must not reach rcl, checked before rcl
    reads it: missing, unreadable, not a regular file (a FIFO or a device such as /dev/zero),
    larger than the reader's limit (rcl's parser is quadratic in the keys), not UTF-8. None
    when rcl may read them all; whether rcl accepts their content is rcl's decision
    (:func:`rcl_refusal` explains a refusal)."""
    for name in params_files(argv):
        if name is None:
            return "--params-file needs a file name"
        try:
            read_text(name)
        except ConfigError as exc:
            return str(exc)
    return None


def params_file_error(path: Path | str) -> str | None:
    """Why the reader (vibro_ros.params_file, rcl's rules) refuses the params file ``path``,
    or None when it reads. Empty files and empty ``ros__parameters: {}`` sections read, as
    in rcl."""
    try:
        read_sections(path)
    except ConfigError as exc:
        return str(exc)
    return None


def rcl_refusal(argv: Sequence[str], error: Exception) -> str:
    """One line saying why rcl refused ``argv``'s ROS arguments (``error``: its exception):
    the reader's own reason when one of the params files is the cause (it names the file
    and the line), else rcl's message without its C source locations."""
    for name in params_files(argv):
        reason = None if name is None else params_file_error(name)
        if reason is not None:
            return reason
    return clean_rcl_error(str(error))


def program_arguments(argv: Sequence[str]) -> list[str]:
    """``argv`` without its ROS arguments and without ``argv[0]``, for the program's own
    parser; ConfigError (one line) when rcl cannot parse the ROS arguments."""
    reason = ros_argument_error(argv)
    if reason is not None:
        raise ConfigError(f"invalid ROS arguments: {reason}")
    try:
        return rclpy.utilities.remove_ros_args(list(argv))[1:]
    except RuntimeError as exc:  # RCLInvalidROSArgsError, RCLError: rcl refused them
        raise ConfigError(f"invalid ROS arguments: {rcl_refusal(argv, exc)}") from None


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
    """rcl's error text on one line without its C source locations (for display only: no
    decision depends on the wording)."""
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
        self.repeated = 0                      # stop signals after the first one
        self._first = 0.0                      # [s] monotonic time of the first signal
        self._finishing = False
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
            raise ConfigError(f"invalid ROS arguments: {rcl_refusal(self.argv, exc)}") from None
        return self

    def __exit__(self, *exc_info) -> None:
        self._finishing = True
        try:
            rclpy.try_shutdown()
        finally:
            if self.signal is None:
                self._restore()
            else:
                # The process is ending: late copies of the stop signal are ignored. Python's
                # finalization resets every handler but SIG_IGN to SIG_DFL, and its teardown
                # (the DDS participant, numba) takes some 0.5 s: a copy arriving then would
                # kill the process (exit -15) or raise at exit.
                for signum in SIGNALS:
                    signal.signal(signum, signal.SIG_IGN)
                self._previous.clear()

    def _restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def _on_signal(self, signum: int, frame) -> None:
        now = time.monotonic()
        if not self._stop.is_set() or self.signal is None:
            self.signal, self._first = signum, now
            self._stop.set()
            return
        self.repeated += 1
        if not self._finishing and now - self._first > GRACE:
            raise KeyboardInterrupt(f"signal {signum} again: stopping the work at once")

    # ------------------------------------------------------------------ while running
    @property
    def stopping(self) -> bool:
        """True once SIGINT/SIGTERM arrived or :meth:`request_stop` was called."""
        return self._stop.is_set()

    def request_stop(self) -> None:
        """Stop the spin loop as a signal would (e.g. from a callback)."""
        self._stop.set()

    def finishing(self) -> None:
        """The work is over: from now on stop signals are only counted, never raised, so that
        closing bags and destroying nodes always completes."""
        self._finishing = True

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


Nodes = Sequence[Node]


def run_process(prog: str, argv: Sequence[str], build: Callable[[RosProcess], Node | Nodes], *,
                executor: Callable[[], Executor] = SingleThreadedExecutor,
                until: Callable[[Nodes], Callable[[], bool] | None] | None = None,
                work: Callable[[RosProcess, Executor, Nodes], None] | None = None,
                finish: Callable[[Node], int | None] | None = None,
                close: Callable[[Nodes], int | None] | None = None,
                exit_status: Callable[[Nodes], int] | None = None) -> int:
    """The ROS life cycle of an executable: start rclpy in a :class:`RosProcess`, build the
    nodes, serve them until a stop signal (or ``until``), finish and destroy them, shut down.

    Parameters
    ----------
    prog : str
        The program's name (error prefix).
    argv : sequence of str
        The full command line, ROS arguments included.
    build : callable
        ``build(process)`` makes the node or nodes (after ``rclpy.init``). A ConfigError (or
        any VibroError) or a ``ParameterException`` (a value out of range or of a wrong type)
        is a bad-argument error: one line, exit status 2.
    executor : callable
        The executor factory (SingleThreadedExecutor by default); every node is added to it.
    until : callable, optional
        ``until(nodes)`` returns the spin's stop condition, or None to spin until a signal.
    work : callable, optional
        ``work(process, executor, nodes)`` replaces the spin (e.g. a player publishing from
        the main thread); it returns when done or when ``process.ok()`` turns false.
    finish : callable, optional
        ``finish(node)`` for each node before it is destroyed (close a bag, log a summary),
        while stop signals are only counted; it may return an exit status (e.g. 1 when the
        bag could not be finished), the highest one wins.
    close : callable, optional
        ``close(nodes)`` instead of ``finish`` and ``destroy_node`` for each: finishes and
        destroys every node itself (a fleet whose robots changed while it ran); it may
        return an exit status.
    exit_status : callable, optional
        ``exit_status(nodes)`` after the work: the exit status (0 by default); a VibroError
        raised there is reported as a bad-argument error (exit status 2).

    Returns
    -------
    int
        0; the status ``exit_status`` or ``finish`` gave; 2 after one line on stderr for bad
        arguments, parameters or a refused start.
    """
    nodes: list[Node] = []
    status = 0
    process = RosProcess(prog, argv)
    try:
        with process:
            try:
                try:
                    with creating_node():   # a bad or too long node name: one line
                        built = build(process)
                except ParameterException as exc:
                    raise ConfigError(" ".join(str(exc).split())) from None
                nodes.extend(built if isinstance(built, (list, tuple)) else [built])
                served = executor()
                for node in nodes:
                    served.add_node(node)
                if work is not None:
                    work(process, served, nodes)
                else:
                    process.spin(served, until=None if until is None else until(nodes))
                process.finishing()
                if exit_status is not None:
                    status = exit_status(nodes)
            except (KeyboardInterrupt, ExternalShutdownException):
                pass
            finally:
                process.finishing()
                closed = _finish(nodes, finish) if close is None else close(nodes)
                status = max(status, closed or 0)
    except VibroError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    if process.signal is not None and list(argv) == sys.argv:
        # The program itself (not a call in-process) was stopped by a signal and has
        # finished its work: end now, without the interpreter's teardown (the DDS
        # participant, every module: ~0.5 s), during which the stop signals' late copies
        # could only be ignored, or the process lingered after launch had gone.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status


def _finish(nodes: Sequence[Node], finish: Callable[[Node], int | None] | None) -> int:
    """Finish and destroy every node, each even if another's finish failed; the highest
    status a finish returned."""
    status = 0
    for node in nodes:
        try:
            if finish is not None:
                status = max(status, finish(node) or 0)
        finally:
            node.destroy_node()
    return status


def log_summary(node: Node) -> None:
    """A ``finish`` for nodes with a ``summary()``: log it under the node's logger."""
    rclpy.logging.get_logger(node.get_logger().name).info(node.summary())
