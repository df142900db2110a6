"""Test-harness benchmark: wall time of 10 s of sim time with a user node in the loop, and
whether the same test run twice gives the same odom stream, bit for bit.

Writes the ``harness`` section of docs/performance.md and of docs/testing.md
(``--no-write``: print only). Run::

    python bench/bench_harness.py                 # about half a minute
    python bench/bench_harness.py --repeats 2 --no-write

Workload: :class:`vibro_ros.testing.SimHarness` on the default scenario with the built-in
excitation off, and the example pusher (examples/vibro_examples: a bang-bang speed
controller answering every odom message with a wrench) in the same executor, in lockstep:
physics 1000 Hz, publishing 100 Hz, so 1000 publish instants of seven topics each, 1000
commands back. Timed: ``sim.advance(10.0)`` alone (set-up excluded), best and median of
``--repeats`` runs, for each executor, without and with the bag the pytest fixtures record
(on by default, kept when a test fails); and the sim alone (no user node) for comparison.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from vibro_examples.pusher import Pusher  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # the repository root, for tools/
from tools.reporting import machine_info, write_section  # noqa: E402
from vibro_ros.testing import RosIsolation, SimHarness  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
GENERATOR_OFF = {"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0}
SIM_SECONDS = 10.0
TARGET_WALL = 1.0     # [s] "well under a second" for 10 s of sim time


def run(executor: str, user_node: bool, bag: Path | None) -> tuple[float, bytes, int]:
    """(wall time of advance [s], sha256 of the odom stream, commands the sim received)."""
    with RosIsolation() as iso, SimHarness(iso.context, params=GENERATOR_OFF, bag=bag,
                                           executor=executor) as sim:
        if user_node:
            sim.add_node(Pusher(**sim.node_options(target_speed=0.1, force=200.0)))
        start = time.perf_counter()
        sim.advance(SIM_SECONDS)
        wall = time.perf_counter() - start
        digest = hashlib.sha256(b"".join(sim.odom_stream)).digest()
        assert len(sim.odom_stream) == round(SIM_SECONDS * 100), len(sim.odom_stream)
        return wall, digest, sim.node.stats.commands


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per case (default 5)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    load = os.getloadavg()[0]
    cases = [("events", True, False), ("events", True, True), ("single", True, False),
             ("single", True, True), ("events", False, False)]
    rows, digests, commands = [], set(), set()
    with tempfile.TemporaryDirectory() as tmp:
        for executor, user_node, with_bag in cases:
            walls = []
            for k in range(args.repeats):
                bag = Path(tmp) / f"{executor}-{user_node}-{with_bag}-{k}" if with_bag else None
                wall, digest, received = run(executor, user_node, bag)
                walls.append(wall)
                if user_node:
                    digests.add(digest)
                    commands.add(received)
            rows.append((executor, user_node, with_bag, min(walls), statistics.median(walls)))
            print(f"{executor:6} node={user_node!s:5} bag={with_bag!s:5} best {min(walls):.3f} s "
                  f"median {statistics.median(walls):.3f} s", file=sys.stderr)
    runs = args.repeats * sum(1 for case in cases if case[1])
    identical = len(digests) == 1
    default = rows[0]
    verdict = "meets" if default[3] < TARGET_WALL else "misses"
    table = ["| executor | user node | bag | wall time, best | wall time, median | sim time per wall second (best) |",
             "|---|---|---|---:|---:|---:|"]
    for executor, user_node, with_bag, best, median in rows:
        table.append(f"| {executor} | {'pusher' if user_node else 'none'} | "
                     f"{'recorded' if with_bag else 'off'} | {best:.3f} s | {median:.3f} s | "
                     f"{SIM_SECONDS / best:.1f} |")
    same = (f"**identical**: all {runs} runs with the pusher (both executors, with and without "
            f"the bag) gave the same odom stream, {round(SIM_SECONDS * 100)} messages, bit for bit "
            f"(sha256 {digests.pop().hex()[:16]}...)" if identical else
            f"**not identical**: {runs} runs with the pusher gave {len(digests)} different odom "
            "streams")
    body = "\n".join([
        "## Test harness (bench/bench_harness.py)", "",
        f"Machine: {machine_info()}; load average {load:.1f} at the start.", "",
        f"Workload: `SimHarness` with the example pusher in the loop (lockstep: every odom "
        f"answered by a wrench the sim takes before it steps on), {SIM_SECONDS:g} s of sim time, "
        f"physics 1000 Hz, publishing 100 Hz; {args.repeats} runs per row, set-up excluded.", "",
        *table, "",
        f"{SIM_SECONDS:g} s of sim time with a user node in the loop take {default[3]:.3f} s of "
        f"wall time (best; median {default[4]:.3f} s) with the default executor: this "
        f"{verdict} the target of well under a second ({TARGET_WALL:g} s). Commands received "
        f"by the sim per run: {', '.join(str(c) for c in sorted(commands))}.", "",
        f"Repeatability: {same}.",
    ])
    print(body)
    if not args.no_write:
        write_section(REPO / "docs" / "performance.md", "harness", body)
        write_section(REPO / "docs" / "testing.md", "harness", body,
                      title="# Testing your nodes against the virtual robot")
    return 0


if __name__ == "__main__":
    sys.exit(main())
