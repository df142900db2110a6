"""Recording benchmark: in-process cost at 1 kHz, record node throughput, bag size per minute.

Writes the ``recording`` section of docs/performance.md (``--no-write``: print only). Run::

    python bench/bench_recording.py                 # full run (about 2.5 minutes)
    python bench/bench_recording.py --node-seconds 10 --no-write   # a quick look

1. In-process: the sim node stepped in this process (no timer, real-time factor 0) with
   ``publish_rate`` 1000 Hz, so every topic is published at the full physics rate; CPU time
   per step without ``record``, with it, and with it but the recorder's writes discarded
   (the sim then still encodes and publishes the bytes): the last two differ by what
   recording itself costs (queue, writer thread, MCAP, compression, file).
2. Record node: a publisher process sends the sim's topic mix (odom, contact,
   friction_state, contact_mode, /clock in turn) at 5 kHz, reliable, for 60 s;
   ``ros2 run vibro_ros record`` (as ``python -m``) records it; drops = published - recorded.
3. Bag size per minute of the default scenario (publish rate 100 Hz and 1000 Hz) with zstd,
   lz4 and no chunk compression.
4. What one publish costs in rclpy: a message object, or its CDR bytes (encoded by the
   recorder's encoder), no subscriber: the saving open to a node that records in-process.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # the repository root, for tools/
from tools.reporting import machine_info  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PERFORMANCE = REPO / "docs" / "performance.md"
BEGIN, END = "<!-- recording:begin -->", "<!-- recording:end -->"
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
from vibro_ros.testing.isolation import script_domain  # noqa: E402

DOMAIN_ID, DOMAIN_LOCK = script_domain()   # a domain no test holds, for this run


def machine() -> str:
    load = ", load average %.1f at the start" % os.getloadavg()[0] if hasattr(os, "getloadavg") else ""
    return (machine_info(("mcap", "mcap-ros2-support", "zstandard", "lz4")) + load
            + ", ROS 2 Jazzy (rclpy wheels, Fast DDS)")


# --------------------------------------------------------------------- 1. in-process
def sim_cpu(record: str, seconds: float, publish_rate: float, compression: str = "zstd",
            discard: bool = False) -> float:
    """CPU seconds of stepping the sim node for ``seconds`` of sim time (recording or not;
    ``discard``: the recorder encodes but writes nothing)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    import vibro_ros.recording.sim_recorder as recorder_module
    from vibro_ros.recording.writer import BagOptions
    from vibro_ros.ros.sim_node import VibroSim

    original = recorder_module.open_sim_recorder

    def open_recorder(path, node, **kw):
        recorder = original(path, node, BagOptions(compression=compression), **kw)
        if discard:
            recorder.write_encoded = recorder.write_messages = lambda *args: None
        return recorder
    recorder_module.open_sim_recorder = open_recorder
    context = Context()
    rclpy.init(context=context)
    try:
        overrides = [Parameter("publish_rate", value=publish_rate),
                     Parameter("real_time_factor", value=0.0), Parameter("status_period", value=0.0)]
        if record:
            overrides.append(Parameter("record", value=record))
        node = VibroSim(run_timer=False, context=context, parameter_overrides=overrides)
        start = time.process_time()
        node.advance(seconds)
        node.close()
        used = time.process_time() - start
        node.destroy_node()
        return used
    finally:
        recorder_module.open_sim_recorder = original
        context.try_shutdown()


def bench_in_process(seconds: float, repeats: int, tmp: Path) -> dict[str, float]:
    steps = seconds * 1000
    base, rec, discarded = [], [], []
    for i in range(repeats):
        base.append(sim_cpu("", seconds, 1000.0))
        path = tmp / f"inproc_{i}"
        rec.append(sim_cpu(str(path), seconds, 1000.0))
        messages = sum(1 for _ in _messages(path))
        shutil.rmtree(path)
        discarded.append(sim_cpu(str(path), seconds, 1000.0, discard=True))
        shutil.rmtree(path)
    base_us, rec_us, enc_us = (min(v) / steps * 1e6 for v in (base, rec, discarded))
    return {"base_us": base_us, "rec_us": rec_us, "enc_us": enc_us, "extra_us": rec_us - enc_us,
            "on_us": rec_us - base_us, "on_core": (rec_us - base_us) * 1000 / 1e6,
            "extra_core": (rec_us - enc_us) * 1000 / 1e6,
            "vs_base": (rec_us - base_us) / base_us, "messages_per_step": messages / steps}


def _messages(path: Path):
    from vibro_ros.recording.reader import BagReader
    with BagReader(path) as bag:
        yield from bag.messages()


# --------------------------------------------------------------------- 2. record node
PUBLISHER = r'''
import sys, time
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt8
rate, seconds = float(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = Node("bench_publisher")
qos = QoSProfile(depth=1000)
mix = [(node.create_publisher(Odometry, "odom", qos), Odometry()),
       (node.create_publisher(WrenchStamped, "contact", qos), WrenchStamped()),
       (node.create_publisher(JointState, "friction_state", qos),
        JointState(name=["feet_slide"], position=[0.0], velocity=[0.0], effort=[0.0])),
       (node.create_publisher(UInt8, "contact_mode", qos), UInt8()),
       (node.create_publisher(Clock, "/clock", qos), Clock())]
while any(p.get_subscription_count() < 1 for p, _ in mix):
    rclpy.spin_once(node, timeout_sec=0.05)
total = int(rate * seconds)
start = time.monotonic()
for i in range(total):
    publisher, msg = mix[i % len(mix)]
    publisher.publish(msg)
    wait = start + (i + 1) / rate - time.monotonic()
    if wait > 0.0005:
        time.sleep(wait)
elapsed = time.monotonic() - start
for publisher, _ in mix:
    publisher.wait_for_all_acked(Duration(seconds=10))
print(f"PUBLISHED {total} {elapsed:.3f}", flush=True)
'''


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench_record_node(rate: float, seconds: float, tmp: Path) -> dict[str, float]:
    bag = tmp / "node"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    recorder = subprocess.Popen(
        [sys.executable, "-m", "vibro_ros.recording.record_node", "-o", str(bag), "--no-tf",
         "odom", "contact", "friction_state", "contact_mode", "/clock"],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    publisher = subprocess.Popen([sys.executable, "-c", PUBLISHER, str(rate), str(seconds)],
                                 cwd=REPO, env=env, stdout=subprocess.PIPE, text=True)
    # the recorder's CPU while the publisher runs (its start-up excluded)
    while not (bag / f"{bag.name}_0.mcap").exists():
        time.sleep(0.05)
    cpu0, wall0 = _cpu_seconds(recorder.pid), time.monotonic()
    out, _ = publisher.communicate(timeout=seconds * 3 + 60)
    cpu1, wall1 = _cpu_seconds(recorder.pid), time.monotonic()
    recorder.send_signal(signal.SIGINT)
    log, _ = recorder.communicate(timeout=60)
    match = re.search(r"PUBLISHED (\d+) ([\d.]+)", out)
    if not match or recorder.returncode != 0:
        raise RuntimeError(f"record node bench failed:\n{out}\n{log}")
    published, elapsed = int(match.group(1)), float(match.group(2))
    from vibro_ros.recording.metadata import read_metadata
    recorded = read_metadata(bag).message_count
    return {"published": published, "recorded": recorded, "drops": published - recorded,
            "rate": published / elapsed, "seconds": elapsed,
            "cpu": (cpu1 - cpu0) / (wall1 - wall0), "bytes": sum(f.stat().st_size for f in bag.iterdir())}


# --------------------------------------------------------------------- 4. publish cost
def bench_publish(repeats: int = 3000) -> list[tuple[str, float, float, float]]:
    import timeit

    import rclpy
    from rclpy.context import Context

    from vibro_ros.messages.cdr import CdrEncoders
    from vibro_ros.ros import convert
    from vibro_ros.ros.sim_node import VibroSim
    context = Context()
    rclpy.init(context=context)
    rows = []
    try:
        sim = VibroSim(run_timer=False, context=context)
        sim.advance(0.5)
        state, geometry = sim.stepper.state, sim.geometry
        messages = {"odom": convert.odometry(state, 1, geometry), "contact": convert.contact(state, 1),
                    "friction_state": convert.friction_state(state, 1),
                    "contact_mode": convert.contact_mode(state), "robot_markers": convert.markers(state, 1, geometry),
                    "clock": convert.clock(1)}
        encoders = CdrEncoders()
        for topic, msg in messages.items():
            publisher = sim.create_publisher(type(msg), f"bench_{topic}", 10)
            encode = encoders.encoder(type(msg), rclpy=True)
            as_msg = min(timeit.repeat(lambda: publisher.publish(msg), number=repeats, repeat=3)) / repeats
            enc = min(timeit.repeat(lambda: encode(msg), number=repeats, repeat=3)) / repeats
            data = encode(msg)
            as_bytes = min(timeit.repeat(lambda: publisher.publish(data), number=repeats, repeat=3)) / repeats
            rows.append((topic, as_msg * 1e6, enc * 1e6, as_bytes * 1e6))
        sim.close()
        sim.destroy_node()
    finally:
        context.try_shutdown()
    return rows


# --------------------------------------------------------------------- 3. sizes
def bench_sizes(seconds: float, tmp: Path) -> list[tuple[float, str, float, int]]:
    rows = []
    for publish_rate in (100.0, 1000.0):
        for compression in ("zstd", "lz4", "none"):
            path = tmp / f"size_{int(publish_rate)}_{compression}"
            sim_cpu(str(path), seconds, publish_rate, compression)
            size = sum(f.stat().st_size for f in path.glob("*.mcap"))
            count = sum(1 for _ in _messages(path))
            rows.append((publish_rate, compression, size / seconds * 60 / 2**20, count))
            shutil.rmtree(path)
    return rows


def report(inproc: dict | None, node: dict | None, sizes: list | None, publish: list | None,
           args: argparse.Namespace) -> str:
    lines = [BEGIN, "## Recording (bench/bench_recording.py)", "", f"Machine: {args.machine}.", ""]
    if inproc is not None:
        lines += [
            f"**In-process recording at 1 kHz.** The sim node stepped in-process for {args.sim_seconds:g} s "
            f"of sim time with `publish_rate` 1000 Hz (every topic at the physics rate: "
            f"{inproc['messages_per_step']:.0f} messages per step, /tf and joint_states included), best of "
            f"{args.repeats}; CPU time of the whole process, the recorder's writer thread included.", "",
            "| | CPU per 1 ms step | CPU at 1 kHz real time |", "|---|---:|---:|",
            f"| sim, not recording (publishes the CDR bytes of its encoders) | {inproc['base_us']:.0f} us | "
            f"{inproc['base_us'] / 10:.1f} % of a core |",
            f"| sim, recording (zstd): encodes once, publishes the bytes, records them | "
            f"{inproc['rec_us']:.0f} us | {inproc['rec_us'] / 10:.1f} % of a core |",
            f"| the same with the recorder's writes discarded | {inproc['enc_us']:.0f} us | "
            f"{inproc['enc_us'] / 10:.1f} % of a core |",
            f"| recording itself (the last two rows' difference) | {inproc['extra_us']:.0f} us | "
            f"{100 * inproc['extra_core']:.1f} % of a core |",
            f"| **switching recording on** (what a user pays: the second row minus the first) | "
            f"**{inproc['on_us']:.0f} us** | **{100 * inproc['on_core']:.1f} % of a core** |", "",
            f"Switching recording on costs {100 * inproc['on_core']:.1f} % of a core at 1 kHz: "
            f"{'meets' if inproc['on_core'] < 0.10 else '**misses**'} the target of under 10 % "
            f"extra CPU of a core; {100 * inproc['extra_core']:.1f} % of it is the recorder's "
            "writes (queue, writer thread, MCAP, compression, file). Relative to the CPU of the sim "
            f"not recording that is {100 * inproc['vs_base']:+.0f} % (the rows differ by "
            "run-to-run noise as well as by the recorder).", ""]
    if node is not None:
        lines += [
            f"**Record node.** A publisher process sent the sim's topic mix at {node['rate']:,.0f} "
            f"messages/s for {node['seconds']:.0f} s (reliable, depth 1000); `record` subscribed raw. "
            f"Published {node['published']:,}, recorded {node['recorded']:,}: "
            f"**{node['drops']} dropped**. The record node used {100 * node['cpu']:.0f} % of a core "
            f"meanwhile; the bag is {node['bytes'] / 2**20:.1f} MiB (zstd).", ""]
    if sizes is not None:
        lines += [f"**Bag size per minute** of the default scenario (in-process recording of "
                  f"{args.size_seconds:g} s of sim time, scaled to 60 s; every topic the sim publishes):", "",
                  "| publish rate | chunk compression | MiB per minute | messages per minute |",
                  "|---:|---|---:|---:|"]
        for rate, compression, mib, count in sizes:
            lines.append(f"| {rate:.0f} Hz | {compression} | {mib:.2f} | "
                         f"{count / args.size_seconds * 60:,.0f} |")
        lines.append("")
    if publish is not None:
        total = [sum(r[i] for r in publish) for i in (1, 2, 3)]
        lines += ["**Publishing a message object or its bytes** (rclpy, no subscriber; the sim's messages "
                  "after 0.5 s of the default scenario): a node that encodes once with the recorder's "
                  "encoder, publishes the bytes and records the same bytes (`SimRecorder.encode` / "
                  "`write_encoded`) pays the encode column once instead of the first column.", "",
                  "| topic | publish(message) | encode (exact CDR) | publish(bytes) |", "|---|---:|---:|---:|"]
        lines += [f"| {t} | {a:.1f} us | {e:.1f} us | {b:.1f} us |" for t, a, e, b in publish]
        lines += [f"| all six | {total[0]:.0f} us | {total[1]:.0f} us | {total[2]:.0f} us |", ""]
    lines.append(END)
    return "\n".join(lines)


def write_section(text: str) -> None:
    old = PERFORMANCE.read_text() if PERFORMANCE.exists() else "# Performance\n"
    if BEGIN in old and END in old:
        new = old[:old.index(BEGIN)] + text + old[old.index(END) + len(END):]
    else:
        new = old.rstrip("\n") + "\n\n" + text + "\n"
    PERFORMANCE.write_text(new)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sim-seconds", type=float, default=10.0, help="sim time per in-process run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--node-rate", type=float, default=5000.0, help="messages/s to the record node")
    parser.add_argument("--node-seconds", type=float, default=60.0)
    parser.add_argument("--size-seconds", type=float, default=10.0)
    parser.add_argument("--skip", nargs="*", default=[], choices=["inproc", "node", "sizes", "publish"])
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args()
    args.machine = machine()
    with tempfile.TemporaryDirectory(prefix="vibro_bench_") as tmp_name:
        tmp = Path(tmp_name)
        inproc = None if "inproc" in args.skip else bench_in_process(args.sim_seconds, args.repeats, tmp)
        node = None if "node" in args.skip else bench_record_node(args.node_rate, args.node_seconds, tmp)
        sizes = None if "sizes" in args.skip else bench_sizes(args.size_seconds, tmp)
    publish = None if "publish" in args.skip else bench_publish()
    text = report(inproc, node, sizes, publish, args)
    print(text)
    if not args.no_write:
        write_section(text)
        print(f"wrote the recording section of {PERFORMANCE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
