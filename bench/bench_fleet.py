"""Fleet benchmark: 1, 2 and 10 robots in one ``fleet`` process at real-time factor 1.

Writes the ``fleet`` section of docs/performance.md (``--no-write``: print only). Run::

    python bench/bench_fleet.py                   # about 1 minute
    python bench/bench_fleet.py --seconds 3 --no-write

For each robot count, the installed ``fleet`` runs as a subprocess (default scenario, physics
1 kHz, every robot publishing its topics at 100 Hz, /clock from robot 1). After a warm-up,
over ``--seconds`` of wall time, this process reads /clock (the achieved real-time factor =
sim time advanced / wall time) and the fleet's CPU time (psutil: user + system of the
process, all its threads), and reports CPU per robot in % of one core.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
from vibro_ros.testing.isolation import script_domain  # noqa: E402

DOMAIN_ID, DOMAIN_LOCK = script_domain()   # a domain no test holds, for this run

import psutil  # noqa: E402
import rclpy  # noqa: E402  (after the environment is set)
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from tools.reporting import machine_info, write_section  # noqa: E402

COUNTS = (1, 2, 10)
RTF_TOLERANCE = 0.05     # "keeps real time": achieved factor within 5 % of 1
START_TIMEOUT = 60.0     # [s] wall for the first /clock


def measure(count: int, seconds: float, warmup: float) -> dict:
    """Run a fleet of ``count`` robots; CPU and achieved real-time factor over ``seconds``."""
    rclpy.init()
    node = Node("bench_fleet_listener")
    clock = []
    node.create_subscription(Clock, "/clock", lambda m: clock.append(
        (time.monotonic(), m.clock.sec + 1e-9 * m.clock.nanosec)), 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    proc = subprocess.Popen([str(Path(sys.executable).parent / "vibro-fleet"), "--robots", str(count),
                             "--ros-args", "-p", "status_period:=0.0"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not clock:
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError(f"fleet of {count} published no /clock")
            executor.spin_once(timeout_sec=0.1)
        end = time.monotonic() + warmup
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
        ps = psutil.Process(proc.pid)
        cpu0, wall0, sim0 = sum(ps.cpu_times()[:2]), clock[-1][0], clock[-1][1]
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
        cpu1, wall1, sim1 = sum(ps.cpu_times()[:2]), clock[-1][0], clock[-1][1]
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=START_TIMEOUT)
        node.destroy_node()
        rclpy.shutdown()
    wall = wall1 - wall0
    cpu = 100.0 * (cpu1 - cpu0) / wall
    return {"robots": count, "rtf": (sim1 - sim0) / wall, "cpu": cpu, "cpu_per_robot": cpu / count}


def report(rows: list[dict], seconds: float) -> str:
    lines = ["## Fleet (several robots on one clock)", "",
             f"`python bench/bench_fleet.py --seconds {seconds:g}`: the `fleet` executable with N robots "
             "(default scenario, physics 1 kHz, each robot's topics at 100 Hz), real-time factor 1; "
             f"machine: {machine_info()}.", "",
             "| robots | achieved real-time factor | fleet CPU [% of a core] | CPU per robot [%] |",
             "|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['robots']} | {r['rtf']:.3f} | {r['cpu']:.1f} | {r['cpu_per_robot']:.1f} |")
    kept = [r["robots"] for r in rows if abs(r["rtf"] - 1.0) <= RTF_TOLERANCE]
    missed = [r["robots"] for r in rows if abs(r["rtf"] - 1.0) > RTF_TOLERANCE]
    lines.append("")
    if kept:
        lines.append(f"Real time (within {RTF_TOLERANCE:.0%}) is met with {', '.join(map(str, kept))} robot(s).")
    if missed:
        lines.append(f"Real time misses with {', '.join(map(str, missed))} robot(s): one process "
                     "steps every robot, so the fleet needs about the per-robot CPU times N of one core.")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="measured wall seconds per run")
    parser.add_argument("--warmup", type=float, default=3.0, help="wall seconds before measuring")
    parser.add_argument("--output", type=Path, default=REPO / "docs" / "performance.md")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    rows = [measure(n, args.seconds, args.warmup) for n in COUNTS]
    body = report(rows, args.seconds)
    print(body)
    if not args.no_write:
        write_section(args.output, "fleet", body)
        print(f"bench_fleet: wrote the 'fleet' section of {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
