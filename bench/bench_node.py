"""Node benchmark: the sim at real-time factor 1, and as fast as possible, publishing.

Writes the ``node`` section of docs/performance.md (``--no-write``: print only). Run::

    python bench/bench_node.py                          # full run (about 3 minutes)
    python bench/bench_node.py --seconds 10 --no-write  # a quick look

1. Real time: ``sim`` (the installed script, default scenario, physics 1 kHz, publishing
   100 Hz) runs as a subprocess; this process subscribes odom and diagnostics. Over
   ``--seconds`` of wall time after a warm-up the node's own reports give the achieved
   real-time factor and CPU time (``time.process_time`` of the sim process, all its threads),
   step overruns, late publishes and the publish latency (how long after its wall-clock due
   time each publish happened: the publish jitter). The odom arrival times here give the
   jitter as a subscriber sees it (DDS and this process's scheduling included). The CPU
   from ``resource.getrusage(RUSAGE_CHILDREN)`` (start-up included) is the cross-check.
   Controls: a bare ``time.sleep`` loop at 100 Hz (no ROS) before and after, and under
   SCHED_FIFO; shorter runs of the sim with ``--executor events`` and under ``chrt -f 10``
   (where allowed).
2. As fast as possible: the same with ``--real-time-factor 0`` for ``--fast-seconds`` of sim
   time, every topic published (and odom received here).
3. Where the CPU goes: the physics step, one publish instant (7 messages), measured warm in
   a loop in this process; the rest is rclpy's executor, the DDS threads and cold caches.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
from vibro_ros.testing.isolation import script_domain  # noqa: E402

DOMAIN_ID, DOMAIN_LOCK = script_domain()   # a domain no test holds, for this run

import rclpy  # noqa: E402  (after the environment is set)
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402

from tools.reporting import machine_info, write_section  # noqa: E402

TARGETS = {"rtf": 0.01, "jitter_ms": 2.0, "overruns": 0, "cpu": 25.0, "fast": 10.0}
START_TIMEOUT = 60.0  # [s] for the sim to finish after its run


class Listener(Node):
    """Keeps odom arrival times (monotonic) with their stamps, and every diagnostics report."""

    def __init__(self, odom: bool = True) -> None:
        super().__init__("bench_node_listener")
        self.odom: list[tuple[float, float]] = []
        self.reports: list[dict[str, str]] = []
        if odom:
            self.create_subscription(Odometry, "odom", self.odom_callback, QoSProfile(depth=1000))
        self.create_subscription(DiagnosticArray, "diagnostics", self.diagnostics_callback, 10)

    def odom_callback(self, msg: Odometry) -> None:
        stamp = msg.header.stamp
        self.odom.append((time.monotonic(), stamp.sec + 1e-9 * stamp.nanosec))

    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        for status in msg.status:   # the simulation's status (not the sensors' events)
            if status.name.endswith(": simulation"):
                self.reports.append({kv.key: kv.value for kv in status.values})


def sim_command() -> list[str]:
    script = Path(sys.executable).parent / "vibro-sim"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "vibro_ros.ros.sim_node"]


def run_sim(args: list[str], listener: Listener, executor, prefix: tuple[str, ...] = ()) -> str:
    """Run the sim to its end (``--duration``), spinning ``listener``; return its output."""
    env = dict(os.environ, PYTHONPATH=str(REPO), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([*prefix, *sim_command(), *args], env=env, cwd=REPO, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        while proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        drain = time.monotonic() + 0.5  # what DDS delivered after the last spin
        while time.monotonic() < drain:
            executor.spin_once(timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=START_TIMEOUT)
    if proc.returncode != 0 or len(listener.reports) < 2:
        raise SystemExit(f"bench: the sim exited with {proc.returncode} after "
                         f"{len(listener.reports)} diagnostics reports:\n{out}")
    return out


def window(reports: list[dict[str, str]], start: float) -> tuple[dict, dict]:
    """The first report at or after ``start`` s of the node's wall time, and the last one."""
    first = next(r for r in reports if float(r["wall_time"]) >= start)
    return first, reports[-1]


def delta(a: dict, b: dict, key: str) -> float:
    return float(b[key]) - float(a[key])


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return 0.0
    return ordered[min(len(ordered) - 1, max(0, int(round(q * len(ordered))) - 1))]


def wakeup_control(seconds: float) -> dict:
    """The machine's own timer latency: a bare ``time.sleep`` loop at 100 Hz, no ROS."""
    late, start = [], time.monotonic()
    for k in range(1, round(seconds * 100) + 1):
        due = start + 0.01 * k
        pause = due - time.monotonic()
        if pause > 0:
            time.sleep(pause)
        late.append(time.monotonic() - due)
    return {"p50_ms": 1e3 * percentile(late, 0.5), "p99_ms": 1e3 * percentile(late, 0.99),
            "max_ms": 1e3 * max(late), "over_20ms": sum(x > 0.02 for x in late), "n": len(late)}


CONTROL_SCRIPT = """
import sys, time
late, start = [], time.monotonic()
for k in range(1, round(float(sys.argv[1]) * 100) + 1):
    due = start + 0.01 * k
    pause = due - time.monotonic()
    if pause > 0:
        time.sleep(pause)
    late.append(time.monotonic() - due)
late.sort()
print(1e3 * late[len(late) // 2], 1e3 * late[int(0.99 * len(late)) - 1], 1e3 * late[-1])
"""


def wakeup_control_fifo(seconds: float) -> dict | None:
    """The control loop under SCHED_FIFO (``chrt -f 10``), where that is allowed."""
    chrt = shutil.which("chrt")
    if chrt is None:
        return None
    run = subprocess.run([chrt, "-f", "10", sys.executable, "-c", CONTROL_SCRIPT, str(seconds)],
                         capture_output=True, text=True, timeout=seconds + START_TIMEOUT)
    if run.returncode != 0:
        return None
    p50, p99, worst = (float(v) for v in run.stdout.split())
    return {"p50_ms": p50, "p99_ms": p99, "max_ms": worst}


def executor_baseline(seconds: float = 5.0) -> float:
    """CPU [% of a core] of a bare rclpy node whose only work is a 100 Hz steady timer."""
    from rclpy.clock import Clock, ClockType

    rclpy.init()
    node = Node("bench_executor_baseline")
    node.create_timer(0.01, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    cpu, start = time.process_time(), time.monotonic()
    while time.monotonic() - start < seconds:
        executor.spin_once(timeout_sec=0.1)
    used = 100.0 * (time.process_time() - cpu) / (time.monotonic() - start)
    node.destroy_node()
    rclpy.shutdown()
    return used


def fifo_prefix() -> tuple[str, ...] | None:
    """``chrt -f 10`` where SCHED_FIFO is allowed, else None."""
    chrt = shutil.which("chrt")
    if chrt is None or subprocess.run([chrt, "-f", "10", "true"]).returncode != 0:
        return None
    return (chrt, "-f", "10")


# The sensors (docs/model.md, "Sensors"): config/default.yaml has the IMU and the encoder on,
# the tracked pose off; "all on" adds the tracked pose, "off" switches all three off.
SENSORS = {"all on": ["-p", "sensors.tracked_pose.enabled:=true"],
           "off": ["-p", "sensors.imu.enabled:=false", "-p", "sensors.encoder.enabled:=false"]}
SENSOR_CPU = 15.0            # [% of a core] target at real time with all sensors on


def real_time(seconds: float, warmup: float, prefix: tuple[str, ...] = (),
              executor_name: str = "single", extra: list[str] = ()) -> dict:
    rclpy.init()
    listener = Listener()
    executor = SingleThreadedExecutor()
    executor.add_node(listener)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.monotonic()
    out = run_sim(["--duration", f"{warmup + seconds + 1.5:g}", "--executor", executor_name,
                   "--ros-args", "-p", "status_period:=0.0", *extra], listener, executor, prefix)
    wall_total = time.monotonic() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    executor.remove_node(listener)
    listener.destroy_node()
    rclpy.shutdown()
    a, b = window(listener.reports, warmup)
    wall = delta(a, b, "wall_time")
    # Subscriber-side jitter: arrival minus stamp, relative to its median, in the window.
    t0 = float(a["sim_time"])
    t1 = float(b["sim_time"])
    lags = [arrived - stamp for arrived, stamp in listener.odom if t0 <= stamp <= t1]
    median = percentile(lags, 0.5)
    jitter = [abs(x - median) for x in lags]
    cpu_children = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return {
        "wall": wall, "sim": delta(a, b, "sim_time"), "rtf": delta(a, b, "sim_time") / wall,
        "cpu": 100.0 * delta(a, b, "cpu_time") / wall, "overruns": delta(a, b, "step_overruns"),
        "late": delta(a, b, "late_publishes"), "publishes": delta(a, b, "publishes"),
        "dropped": delta(a, b, "dropped_time"),
        "node_p99_ms": float(b["publish_latency_p99_total_ms"]),
        "node_p50_ms": float(b["publish_latency_p50_total_ms"]),
        "window_p99_max_ms": max(float(r["publish_latency_p99_ms"]) for r in listener.reports
                                 if float(r["wall_time"]) > float(a["wall_time"])),
        "window_max_ms": max(float(r["publish_latency_max_ms"]) for r in listener.reports
                             if float(r["wall_time"]) > float(a["wall_time"])),
        "sub_p99_ms": 1e3 * percentile(jitter, 0.99), "sub_max_ms": 1e3 * max(jitter),
        "sub_p50_ms": 1e3 * percentile(jitter, 0.5),
        "odom": len(lags), "cpu_total": 100.0 * cpu_children / wall_total, "wall_total": wall_total,
        "summary": next((line for line in out.splitlines() if "stopped at sim time" in line), ""),
    }


def fast(sim_seconds: float, subscribe: bool) -> dict:
    rclpy.init()
    listener = Listener(odom=subscribe)
    executor = SingleThreadedExecutor()
    executor.add_node(listener)
    run_sim(["--duration", f"{sim_seconds:g}", "--real-time-factor", "0", "--ros-args",
             "-p", "status_period:=0.0", "-p", "diagnostics_rate:=10.0"], listener, executor)
    executor.remove_node(listener)
    listener.destroy_node()
    rclpy.shutdown()
    a, b = window(listener.reports, 0.5)
    wall = delta(a, b, "wall_time")
    if wall <= 0:
        raise SystemExit("bench: the fast run was too short to measure; raise --fast-seconds")
    return {"rtf": delta(a, b, "sim_time") / wall, "cpu": 100.0 * delta(a, b, "cpu_time") / wall,
            "wall": wall, "received": len(listener.odom), "published": round(sim_seconds * 100)}


def breakdown() -> dict:
    """Warm per-operation costs in this process (best of 3): a physics step, a publish instant."""
    from rclpy.parameter import Parameter

    from vibro_ros.ros.sim_node import VibroSim

    rclpy.init()
    node = VibroSim(run_timer=False, parameter_overrides=[Parameter("status_period", value=0.0)])
    node.advance(1.0)
    stepper, state = node.stepper, node.stepper.state

    def best(run, n: int) -> float:  # best of 3: the least disturbed by the shared machine
        times = []
        for _ in range(3):
            t = time.process_time()
            for _ in range(n):
                run()
            times.append((time.process_time() - t) / n)
        return min(times)

    step = best(lambda: stepper.step((0.0, 0.0), record=False), 3000)
    stamp_ns = node.sim_time_ns
    publish = best(lambda: node._publish(state, stamp_ns), 1000)
    node.destroy_node()
    rclpy.shutdown()
    return {"step_us": 1e6 * step, "publish_us": 1e6 * publish,
            "executor_pct": executor_baseline(),
            "physics_pct": 100.0 * step * 1000.0, "publish_pct": 100.0 * publish * 100.0}


def versions() -> str:
    out = []
    for dist in ("rclpy", "ros-jazzy-rclpy", "ros-rmw-fastrtps-cpp"):
        try:
            out.append(f"{dist} {metadata.version(dist)}")
        except metadata.PackageNotFoundError:
            pass
    rmw = os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp (default)")
    return ", ".join(out) + f", RMW {rmw}"


def mark(ok: bool) -> str:
    return "yes" if ok else "**no**"


def report(rt: dict, rt_events: dict, rt_fifo: dict | None, fast_runs: dict, bd: dict,
           controls: list[dict], fifo: dict | None, load: float, seconds: float) -> str:
    t = TARGETS
    fa, fs = fast_runs["alone"], fast_runs["subscribed"]
    control = max(controls, key=lambda c: c["p99_ms"])
    rows = [
        ("achieved real-time factor", f"{rt['rtf']:.4f}", "1 +- 1 %",
         mark(abs(rt["rtf"] - 1) <= t["rtf"])),
        ("publish jitter, node side: latency after the due time, p50 / p99",
         f"{rt['node_p50_ms']:.1f} / {rt['node_p99_ms']:.1f} ms (worst 1-s window: p99 "
         f"{rt['window_p99_max_ms']:.2f}, max {rt['window_max_ms']:.2f} ms)", "p99 < 2 ms",
         mark(rt["node_p99_ms"] < t["jitter_ms"])),
        ("publish jitter, subscriber side: odom arrivals, p50 / p99",
         f"{rt['sub_p50_ms']:.2f} / {rt['sub_p99_ms']:.2f} ms (max {rt['sub_max_ms']:.2f} ms)",
         "(p99 < 2 ms)", mark(rt["sub_p99_ms"] < t["jitter_ms"])),
        ("control: a bare `time.sleep` loop at 100 Hz, lateness p50 / p99 (worst of "
         f"{len(controls)} runs of 10 s)", f"{control['p50_ms']:.2f} / {control['p99_ms']:.2f} ms "
         f"(max {control['max_ms']:.1f} ms, {control['over_20ms']} wake-ups > 20 ms late)",
         "", ""),
        ("the same under SCHED_FIFO (`chrt -f 10`)",
         f"{fifo['p50_ms']:.2f} / {fifo['p99_ms']:.2f} ms (max {fifo['max_ms']:.1f} ms)"
         if fifo else "not allowed here", "", ""),
        ("the sim itself under SCHED_FIFO: publish latency p50 / p99; overruns",
         f"{rt_fifo['node_p50_ms']:.1f} / {rt_fifo['node_p99_ms']:.1f} ms; "
         f"{rt_fifo['overruns']:.0f} in {rt_fifo['wall']:.0f} s (real-time factor "
         f"{rt_fifo['rtf']:.4f}, CPU {rt_fifo['cpu']:.1f} %)" if rt_fifo else "not run", "", ""),
        ("step overruns (ticks that ended with the physics behind the wall clock)", f"{rt['overruns']:.0f}", "0",
         mark(rt["overruns"] == 0)),
        ("late publishes (> 5 ms after due)", f"{rt['late']:.0f} of {rt['publishes']:.0f}", "", ""),
        ("sim time dropped", f"{rt['dropped']:.3f} s", "0", mark(rt["dropped"] == 0)),
        ("CPU (node's process_time, all threads; default executor)",
         f"{rt['cpu']:.1f} % of a core", "< 25 %",
         mark(rt["cpu"] < t["cpu"])),
        (f"CPU with `--executor events` ({rt_events['wall']:.0f} s; real-time factor "
         f"{rt_events['rtf']:.4f}, latency p50 / p99 {rt_events['node_p50_ms']:.1f} / "
         f"{rt_events['node_p99_ms']:.1f} ms)", f"{rt_events['cpu']:.1f} % of a core", "< 25 %",
         mark(rt_events["cpu"] < t["cpu"])),
        ("CPU incl. start-up (getrusage of the child)",
         f"{rt['cpu_total']:.1f} % over {rt['wall_total']:.0f} s", "", ""),
        ("as fast as possible, publishing (no subscriber)",
         f"{fa['rtf']:.1f}x real time (the sim got {fa['cpu']:.0f} % of a core)", ">= 10x",
         mark(fa["rtf"] >= t["fast"])),
        ("as fast as possible, publishing, odom subscribed here",
         f"{fs['rtf']:.1f}x real time ({fs['cpu']:.0f} % of a core; {fs['received']} of "
         f"{fs['published']} odom received)", ">= 10x", mark(fs["rtf"] >= t["fast"])),
    ]
    table = ["| measure | result | target | met |", "|---|---|---|---|"]
    table += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    other = rt["cpu"] - bd["physics_pct"] - bd["publish_pct"]
    per_core = fa["rtf"] * 100.0 / max(fa["cpu"], 1e-9)
    fifo_note = (f"; under SCHED_FIFO {fifo['p99_ms']:.0f} ms" if fifo else
                 "; a higher priority was not allowed here")
    machine_bound = control["p99_ms"] > t["jitter_ms"]
    tracks = rt["node_p99_ms"] <= 1.5 * control["p99_ms"]
    paced = abs(rt["rtf"] - 1) <= t["rtf"] and rt["dropped"] == 0
    machine_note = (
        (f"**The machine limits the jitter here.** A bare sleep loop with no ROS at all (the "
         f"control rows) wakes up {control['p99_ms']:.0f} ms late at its p99{fifo_note}, above the "
         f"{t['jitter_ms']:g} ms target by itself. " if machine_bound else
         f"A bare sleep loop with no ROS at all (the control rows) wakes up "
         f"{control['p99_ms']:.1f} ms late at its p99{fifo_note}, within the {t['jitter_ms']:g} ms "
         "target: the node's own jitter is its own. ")
        + (f"The node's p99 ({rt['node_p99_ms']:.0f} ms) is within 1.5x of the control's. "
           if tracks else
           f"The node's p99 ({rt['node_p99_ms']:.0f} ms) is {rt['node_p99_ms'] / control['p99_ms']:.1f}x "
           "the control's: the node adds to the machine's stalls. ")
        + (f"The pacing absorbs the stalls: the real-time factor is {rt['rtf']:.4f} and no sim "
           "time is dropped. " if paced else
           f"The pacing does not absorb them: real-time factor {rt['rtf']:.4f}, "
           f"{rt['dropped']:.3f} s of sim time dropped. ")
        + f"The fast runs are bounded by the CPU share the sim got: per full core that is about "
        f"{per_core:.0f}x real time.")
    return "\n".join([
        "## Sim node (bench/bench_node.py)",
        "",
        f"Machine: {machine_info(('numpy', 'scipy'))}; load average {load:.1f} at the start; "
        f"{versions()}.",
        "",
        f"Workload: `sim` as a subprocess on the default scenario, physics 1000 Hz, publishing "
        f"odom, contact, friction_state, contact_mode, robot_markers and /clock at 100 Hz "
        f"(sim time), its IMU and encoder at 200 Hz each (config/default.yaml; the section "
        f"below compares the sensors on and off), diagnostics at 1 Hz; {seconds:g} s of wall "
        f"time measured after a warm-up, "
        "from the node's own reports, with a subscriber in the bench process. Then the same as "
        "fast as possible (`--real-time-factor 0`), without and with an odom subscriber.",
        "",
        *table,
        "",
        machine_note,
        "",
        f"Where the CPU at real time goes (warm, in a loop): a physics step {bd['step_us']:.1f} us "
        f"(x 1000/s = {bd['physics_pct']:.1f} % of a core), one publish instant "
        f"{bd['publish_us']:.1f} us (7 messages as CDR bytes, x 100/s = "
        f"{bd['publish_pct']:.1f} %); the remaining {max(other, 0.0):.1f} % is rclpy's executor "
        "(it rebuilds its wait set on every wake-up: a bare rclpy node with nothing but a "
        f"100 Hz timer uses {bd['executor_pct']:.1f} % of a core on this machine), Fast DDS's "
        "threads and running each 10 ms batch with cold caches. rclpy's C++ EventsExecutor "
        f"(`--executor events`, experimental in rclpy) uses {rt_events['cpu']:.1f} % against "
        f"{rt['cpu']:.1f} % of a core. The node publishes CDR bytes made by the recorder's "
        "encoders (the recording section's last table compares publishing a message object with "
        "publishing its bytes).",
        "",
        f"Sim log: `{rt['summary'].split(']: ')[-1]}`",
    ])


def sensors_report(all_runs: dict, load: float, seconds: float) -> str:
    """The ``node_sensors`` section: CPU at real time with all sensors on, the default set and
    none, each in runs of ``seconds`` of the sim alone (default executor), interleaved; the
    table gives each one's runs and the verdict takes the worst."""
    runs = {name: max(rs, key=lambda r: r["cpu"]) for name, rs in all_runs.items()}
    cpus = {name: " / ".join(f"{r['cpu']:.1f}" for r in rs) for name, rs in all_runs.items()}
    on, default, off = runs["all on"], runs["default"], runs["off"]
    ok = on["cpu"] < SENSOR_CPU
    lines = [
        "## Sim node with its sensors (bench/bench_node.py --sensors-only)", "",
        f"Machine: {machine_info()}; load average {load:.1f} at the start (other work ran on "
        f"the machine meanwhile); {versions()}.", "",
        f"Workload: `vibro-sim` at real-time factor 1 on the default scenario for {seconds:g} s "
        "of wall time after a warm-up (CPU from the node's own diagnostics: process_time of all "
        "its threads over wall time), with: all sensors on (IMU 200 Hz, encoder 200 Hz, "
        "tracked pose 100 Hz); config/default.yaml's (IMU and encoder); none.", "",
        f"| sensors | CPU [% of a core], each run | real-time factor (worst run) | step overruns "
        "| target | met |",
        "|---|---:|---:|---:|---|---|",
        f"| all on | {cpus['all on']} | {on['rtf']:.4f} | {on['overruns']:.0f} | "
        f"< {SENSOR_CPU:g} % | {mark(ok)} |",
        f"| default (IMU, encoder) | {cpus['default']} | {default['rtf']:.4f} | "
        f"{default['overruns']:.0f} | | |",
        f"| off | {cpus['off']} | {off['rtf']:.4f} | {off['overruns']:.0f} | | |", "",
        f"All sensors on (worst run) against none (worst run): {on['cpu'] - off['cpu']:+.1f} % "
        "of a core for 500 more messages per second of sim time.", ""]
    return "\n".join(lines)


def sensor_runs(seconds: float, warmup: float, repeats: int) -> dict:
    runs: dict[str, list] = {"all on": [], "default": [], "off": []}
    for _ in range(repeats):   # interleaved: a burst of other load hits every set alike
        for name, extra in (("all on", SENSORS["all on"]), ("default", []),
                            ("off", SENSORS["off"])):
            run = real_time(seconds, warmup, extra=extra)
            runs[name].append(run)
            print(f"  sensors {name}: cpu {run['cpu']:.1f} %, rtf {run['rtf']:.4f}", flush=True)
    return runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=60.0,
                        help="measured wall time at real time [s]")
    parser.add_argument("--warmup", type=float, default=2.0, help="wall time before measuring [s]")
    parser.add_argument("--fast-seconds", type=float, default=120.0,
                        help="sim time of each fast run [s]")
    parser.add_argument("--events-seconds", type=float, default=30.0,
                        help="a real-time run with --executor events [s]")
    parser.add_argument("--fifo-seconds", type=float, default=20.0,
                        help="a second real-time run under SCHED_FIFO (chrt -f 10) [s]; 0 = none")
    parser.add_argument("--output", type=Path, default=REPO / "docs" / "performance.md")
    parser.add_argument("--no-write", action="store_true", help="print only")
    parser.add_argument("--sensors-seconds", type=float, default=30.0,
                        help="each real-time run with the sensors all on, default, off [s]")
    parser.add_argument("--sensors-repeats", type=int, default=2,
                        help="runs of each sensor set (interleaved)")
    parser.add_argument("--sensors-only", action="store_true",
                        help="only the sensor runs (the node_sensors section)")
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    sensors = sensor_runs(args.sensors_seconds, args.warmup, max(1, args.sensors_repeats))
    sensors_body = sensors_report(sensors, load, args.sensors_seconds)
    print(sensors_body)
    if not args.no_write:
        write_section(args.output, "node_sensors", sensors_body)
    if args.sensors_only:
        return 0 if max(r["cpu"] for r in sensors["all on"]) < SENSOR_CPU else 1
    print(f"bench_node: load {load:.2f}; control, then real time for {args.seconds:g} s ...",
          flush=True)
    controls = [wakeup_control(10.0)]
    fifo = wakeup_control_fifo(10.0)
    rt = real_time(args.seconds, args.warmup)
    prefix = fifo_prefix()
    rt_events = real_time(args.events_seconds, args.warmup, executor_name="events")
    rt_fifo = None
    if prefix and args.fifo_seconds > 0:
        rt_fifo = real_time(args.fifo_seconds, args.warmup, prefix)
    controls.append(wakeup_control(10.0))
    print(f"  rtf {rt['rtf']:.4f}, cpu {rt['cpu']:.1f} %, overruns {rt['overruns']:.0f}, "
          f"node p50/p99 {rt['node_p50_ms']:.1f}/{rt['node_p99_ms']:.1f} ms, control p99 "
          f"{max(c['p99_ms'] for c in controls):.1f} ms", flush=True)
    fast_runs = {"alone": fast(args.fast_seconds, subscribe=False),
                 "subscribed": fast(args.fast_seconds, subscribe=True)}
    print("  fast: " + ", ".join(f"{k} {v['rtf']:.1f}x ({v['cpu']:.0f} % CPU)"
                                 for k, v in fast_runs.items()), flush=True)
    bd = breakdown()
    body = report(rt, rt_events, rt_fifo, fast_runs, bd, controls, fifo, load, args.seconds)
    print(body)
    if not args.no_write:
        write_section(args.output, "node", body)
        print(f"bench_node: wrote the 'node' section of {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
