"""What the fallbacks of the two private-internals paths cost: the kernel on plain njit
(vibro_ros/model/jit.py) and the stock MCAP add_message (vibro_ros/recording/fastmcap.py).

Writes the ``fallbacks`` section of docs/performance.md. Run: ``python bench/bench_fallbacks.py``
(``--no-write`` prints only). The kernel figures are bench_model.py's (start of a fresh
interpreter, ``step()``, ``advance()`` in chunks of 1000, the bare kernel), in subprocesses
with the kernel's cache and borrowing and with ``VIBRO_ROS_PLAIN_NJIT=1``, alternating, best
of every run (the machine this runs on is shared: the best is the least disturbed). The
writer figure is the CPU time of one message written into a zstd-chunked MCAP file (the
recorder's default) for the sim's publish instants of 7 messages, by FastWriter's batched
path, its single-message path and the stock path it falls back to.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH))
sys.path.insert(0, str(ROOT))   # the repository root, for tools/

KERNEL_SCRIPT = """
import json, sys, time
t0 = time.perf_counter()
sys.path.insert(0, sys.argv[1])
from vibro_ros.model import jit
from vibro_ros.model.params import Params
from vibro_ros.model.stepper import Stepper
st = Stepper(Params())
st.step((1.0, 0.0))
st.advance(10)
start = time.perf_counter() - t0
from bench_model import chunked_speed, stepper_speed
from vibro_ros.model.batch import BatchStepper
p = Params()
seconds, repeats = float(sys.argv[2]), int(sys.argv[3])
# CPU time, not wall: on a shared machine the wall time mostly waits for a core
step_us = min(stepper_speed(p, seconds, 1, True)[2] for _ in range(repeats)) / 1e3
chunked = min(chunked_speed(p, seconds, 1, 1000)[1] for _ in range(repeats))
n = int(round(seconds / 1e-3))
bare = []
for _ in range(repeats):
    b = BatchStepper([p])
    b.step(10)
    cpu = time.process_time()
    b.step(n)
    bare.append((time.process_time() - cpu) / n * 1e9)
bare = min(bare)
print(json.dumps({"fallback": jit.FALLBACK, "start": start, "step_us": step_us,
                  "chunked": chunked, "bare": bare}))
"""
INSTANT_SIZES = (732, 64, 56, 60, 292, 188, 420)   # [B] seven messages of one publish instant


def kernel_figures(seconds: float, repeats: int, rounds: int) -> dict[str, dict]:
    """bench_model's figures, best of ``repeats`` runs in each process and of ``rounds``
    rounds that alternate the modes (so that a change of the machine's load hits both): with
    the kernel's cache and borrow (warm cache; ``cold`` is its first start) and on the
    plain-njit fallback (which compiles at every start)."""
    best: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        base = {k: v for k, v in os.environ.items() if k != "VIBRO_ROS_PLAIN_NJIT"}
        base["NUMBA_CACHE_DIR"] = str(Path(tmp) / "cache")
        cmd = [sys.executable, "-c", KERNEL_SCRIPT, str(BENCH), str(seconds), str(repeats)]
        runs = [("cold", base)] + [("cached", base), ("fallback", {**base, "VIBRO_ROS_PLAIN_NJIT": "1"})] * rounds
        for name, env in runs:
            done = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env,
                                  cwd=ROOT)
            got = json.loads(done.stdout.splitlines()[-1])
            old = best.get(name)
            best[name] = got if old is None else {
                "fallback": got["fallback"], "start": min(old["start"], got["start"]),
                "step_us": min(old["step_us"], got["step_us"]),
                "chunked": min(old["chunked"], got["chunked"]), "bare": min(old["bare"], got["bare"])}
    return best


def _instants(count: int) -> list[tuple[int, list[bytes]]]:
    rng = random.Random(1)
    return [(i * 1_000_000, [bytes(rng.getrandbits(8) for _ in range(8)) * (n // 8)
                             for n in INSTANT_SIZES]) for i in range(count)]


def _write(instants, way: str) -> float:
    """CPU seconds (this thread's) to write ``instants`` into an in-memory zstd-chunked MCAP
    file ``way``."""
    from mcap.writer import CompressionType

    from vibro_ros.recording import fastmcap

    saved = fastmcap.FALLBACK
    fastmcap.FALLBACK = "benchmark" if way == "stock" else ""
    try:
        writer = fastmcap.FastWriter(io.BytesIO(), compression=CompressionType.ZSTD)
        assert writer.fast == (way != "stock")
        writer.start(profile="ros2", library="bench")
        schema = writer.register_schema("std_msgs/msg/ByteMultiArray", "ros2msg", b"uint8[] data\n")
        channels = [writer.register_channel(f"/t{i}", "cdr", schema)
                    for i in range(len(INSTANT_SIZES))]
        start = time.thread_time()
        for t, datas in instants:
            if way == "batched":
                writer.add_messages(t, t, list(zip(channels, datas)))
            else:
                for c, data in zip(channels, datas):
                    writer.add_message(c, t, data, t)
        writer.finish()
        return time.thread_time() - start
    finally:
        fastmcap.FALLBACK = saved


def writer_figures(count: int, repeats: int) -> dict[str, float]:
    """Best CPU time per message [us] of each way of writing, the ways alternating."""
    instants = _instants(count)
    messages = count * len(INSTANT_SIZES)
    ways = ("batched", "single", "stock")
    times = {way: [] for way in ways}
    for _ in range(repeats):
        for way in ways:
            times[way].append(_write(instants, way))
    return {way: min(times[way]) / messages * 1e6 for way in ways}


def report(kernel: dict, writer: dict, machine: str, seconds: float, count: int) -> str:
    cached, fallback, cold = kernel["cached"], kernel["fallback"], kernel["cold"]
    rows = [
        ("start: fresh interpreter to the first steps",
         f"{cached['start']:.2f} s (cached; {cold['start']:.1f} s the first time)",
         f"{fallback['start']:.1f} s (compiles at every start)"),
        ("one `step()` from Python, CPU time", f"{cached['step_us']:.2f} us",
         f"{fallback['step_us']:.2f} us"),
        ("`advance()` in chunks of 1000 periods, CPU time per period",
         f"{cached['chunked']:.0f} ns", f"{fallback['chunked']:.0f} ns"),
        ("the bare kernel (one BatchStepper lane), CPU time per period",
         f"{cached['bare']:.0f} ns", f"{fallback['bare']:.0f} ns"),
    ]
    lines = [
        "## Fallbacks of the private-internals paths (bench/bench_fallbacks.py)",
        "",
        f"Machine: {machine}.",
        "",
        "The kernel's cache and `borrow` use numba internals, FastWriter mcap's; an untested "
        "version of either (or `VIBRO_ROS_PLAIN_NJIT=1`, `VIBRO_ROS_STOCK_MCAP=1`) falls back "
        "to the public path, with the same results bit for bit and byte for byte "
        "(test/model/test_jit.py, test/recording/test_recording_writer.py). What that costs, "
        f"measured here (kernel: bench_model.py's runs of {seconds:g} simulated seconds, "
        "default scenario, one core, CPU time (the start: wall time), the best of every run; "
        "the modes alternate):",
        "",
        "| figure | kernel cache + borrow | plain njit (fallback) |",
        "|---|---:|---:|",
    ]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    ratio = fallback["chunked"] / cached["chunked"]
    lines += [
        "",
        f"So the chunked stepper costs {ratio:.2f}x the CPU time per period on the fallback, "
        "and every start compiles the kernel.",
        "",
        f"MCAP writing, {count:,} publish instants of {len(INSTANT_SIZES)} messages "
        f"({sum(INSTANT_SIZES)} B), zstd chunks, best CPU time per message:",
        "",
        "| path | per message |",
        "|---|---:|",
        f"| FastWriter, one `add_messages` per instant (the recorder's) | {writer['batched']:.2f} us |",
        f"| FastWriter, one `add_message` each | {writer['single']:.2f} us |",
        f"| stock `add_message` (the fallback) | {writer['stock']:.2f} us |",
        "",
        f"The stock path costs {writer['stock'] / writer['batched']:.1f}x the batched one; at "
        "the sim's 7 messages per publish instant and 1 kHz that is "
        f"{(writer['stock'] - writer['batched']) * 7000 / 1e4:.1f} % more of a core.",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per kernel run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds of the kernel modes")
    parser.add_argument("--instants", type=int, default=20000)
    parser.add_argument("--no-write", action="store_true", help="print, do not write the doc")
    args = parser.parse_args(argv)
    from tools.reporting import machine_info, write_section

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    machine = (machine_info(("numpy", "numba", "mcap", "zstandard"))
               + f"; load average {load:.1f} at the start (a shared machine: figures vary)")
    kernel = kernel_figures(args.seconds, args.repeats, args.rounds)
    writer = writer_figures(args.instants, args.repeats)
    text = report(kernel, writer, machine, args.seconds, args.instants)
    print(text)
    if not args.no_write:
        write_section(ROOT / "docs" / "performance.md", "fallbacks", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
