"""Rewrite the sample log bags/default_10s: 10 s of the default scenario recorded by the sim.

Runs the sim node itself in this process (``VibroSim(run_timer=False)`` with ``record``
set; no timer, so it steps only when told) and advances it 10 s of sim time as fast as it
can, calling its diagnostics report once per simulated second: the bag holds what the sim
records in-process (every topic it publishes, /tf, /diagnostics), with sim-time log and
publish times, so a rerun gives the same messages (the diagnostics' wall-time figures
aside). Usage::

    python bags/make_sample.py [OUT] [--seconds S]        # default: bags/default_10s, 10 s

This script sits above both the ROS node and the recorder, so that neither imports the other.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Sequence

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from vibro_ros.ros.sim_node import VibroSim

DEFAULT_OUTPUT = Path(__file__).resolve().parent / "default_10s"
SECONDS = 10.0
DIAGNOSTICS_PERIOD = 1.0  # [s] of sim time between diagnostics reports in the sample


def make_sample(output: str | Path, seconds: float = SECONDS, context: Context | None = None) -> None:
    """Record ``seconds`` of the default scenario from the sim node into the bag ``output``
    (which must not exist); ``context`` is an initialised rclpy context (one of its own when None)."""
    own = context is None
    if own:
        context = Context()
        rclpy.init(context=context)
    try:
        # real_time_factor 0: the sample is stepped as fast as it can go, and its diagnostics
        # say so (at the default 1 they would warn that the factor is missed).
        node = VibroSim(run_timer=False, context=context, parameter_overrides=[
            Parameter("record", value=str(output)), Parameter("real_time_factor", value=0.0)])
        try:
            for _ in range(math.ceil(seconds / DIAGNOSTICS_PERIOD - 1e-9)):
                node.advance(min(DIAGNOSTICS_PERIOD, seconds - node.sim_time))
                node.diagnostics_callback()
        finally:
            node.close()
            node.destroy_node()
    finally:
        if own:
            rclpy.try_shutdown(context=context)


def main(args: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("output", nargs="?", default=str(DEFAULT_OUTPUT), help="bag directory to (re)write")
    parser.add_argument("--seconds", type=float, default=SECONDS, help="sim time to record [s]")
    options = parser.parse_args(sys.argv[1:] if args is None else list(args))
    if not (math.isfinite(options.seconds) and options.seconds > 0):
        parser.error(f"--seconds must be a finite number > 0, got {options.seconds}")
    output = Path(options.output)
    if output.is_dir():  # replace the old sample: only bag files live there
        for entry in output.iterdir():
            if entry.name == "metadata.yaml" or entry.suffix == ".mcap":
                entry.unlink()
        output.rmdir()
    make_sample(output, options.seconds)
    size = sum(f.stat().st_size for f in output.iterdir())
    from vibro_ros.recording.metadata import read_metadata
    info = read_metadata(output)
    print(f"{output}: {info.message_count} messages, {size / 1e6:.2f} MB "
          f"({', '.join(f'{t.name} {t.message_count}' for t in info.topics)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
