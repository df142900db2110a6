"""Campaign attacks on the sim and drive executables (ids 15.3-15.6, 15.11, 15.12, 15.18-15.22),
driven over DDS from this process (see scripts/campaign.py)."""

from __future__ import annotations

import os
import signal
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import rclpy
from campaign_core import START_TIMEOUT, Outcome, one_line_refusal
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool

from vibro_ros.ros import graph

QUIET = ("-p", "status_period:=0.0")


class Probe:
    """A node in this process: listens, publishes, calls services (own context)."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("campaign_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: dict[str, list] = defaultdict(list)
        self.arrived: dict[str, list[float]] = defaultdict(list)   # time.monotonic() [s]

    def listen(self, topic: str, msg_type, depth: int = 1000) -> None:
        received, arrived = self.received[topic], self.arrived[topic]

        def keep(msg) -> None:
            received.append(msg)
            arrived.append(time.monotonic())

        self.node.create_subscription(msg_type, topic, keep, QoSProfile(depth=depth))

    def spin_until(self, predicate, timeout: float = START_TIMEOUT) -> bool:
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.01)
        return True

    def call(self, srv_type, name: str, request, timeout: float = 10.0):
        """(response or None, wall seconds)."""
        client = self.node.create_client(srv_type, name)
        try:
            if not self.spin_until(client.service_is_ready, timeout):
                return None, timeout
            start = time.monotonic()
            future = client.call_async(request)
            self.spin_until(future.done, timeout)
            return future.result(), time.monotonic() - start
        finally:
            self.node.destroy_client(client)

    def set(self, name: str, value, node: str = "/vibro_sim"):
        request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        response, _ = self.call(SetParameters, f"{node}/set_parameters", request)
        return response.results[0] if response else None

    def clock(self) -> float:
        msgs = self.received["/clock"]
        return msgs[-1].clock.sec + msgs[-1].clock.nanosec * 1e-9 if msgs else 0.0

    def clock_advances(self, by: float = 1.0, timeout: float = 10.0) -> bool:
        """True once /clock has moved ``by`` [s] of sim time past its value now (within
        ``timeout`` [s] wall): the sim still runs."""
        t = self.clock()
        return self.spin_until(lambda: self.clock() > t + by, timeout)

    def diagnostics(self) -> dict[str, str]:
        msgs = self.received["/diagnostics"]
        return {kv.key: kv.value for kv in msgs[-1].status[0].values} if msgs else {}

    def close(self) -> None:
        # (the node out of the executor before either goes: destroying a node a shut-down
        # executor still held crashed rclpy once, in destroy_node)
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown(timeout_sec=1.0)
        self.context.try_shutdown()


def with_sim(procs, *args: str, listen=(("/clock", Clock), ("/diagnostics", DiagnosticArray)),
             env: dict[str, str] | None = None, timeout: float = START_TIMEOUT):
    """A sim process (``env``: extra variables) and a probe that has seen its /clock (or the
    sim's exit)."""
    probe = Probe()
    for topic, msg_type in listen:
        probe.listen(topic, msg_type)
    proc = procs.start("sim", *args, env=env)
    probe.spin_until(lambda: probe.received["/clock"] or proc.poll() is not None, timeout)
    return proc, probe


def pause_latency(probe: Probe, calls: int = 3) -> float:
    """Longest wall time of ``calls`` ~/pause (false) calls; inf if one got no answer."""
    worst = 0.0
    for _ in range(calls):
        response, seconds = probe.call(SetBool, "/vibro_sim/pause", SetBool.Request(data=False))
        worst = max(worst, seconds if response is not None else float("inf"))
    return worst


def item3(procs, rng):
    out = []
    rc, text, _ = procs.run("sim", "--duration", "1", "--ros-args", "-p",
                            "excitation.y.offset:=1e200")
    held, seen = one_line_refusal(rc, text)
    out.append(Outcome(3, "-p excitation.y.offset:=1e200", "refused, exit 2", seen, held))
    proc, probe = with_sim(procs, "--ros-args", *QUIET)
    result = probe.set("max_force", 1e308)
    pub = probe.node.create_publisher(WrenchStamped, "wrench", 10)
    probe.spin_until(lambda: pub.get_subscription_count() > 0)
    msg = WrenchStamped()
    msg.wrench.force.x = 1e300
    pub.publish(msg)
    alive = probe.clock_advances()
    rc, text = procs.finish(proc)
    out.append(Outcome(3, "max_force 1e308 at run time, then a 1e300 N wrench",
                       "set refused, wrench rejected, sim runs on",
                       f"set {'refused' if result and not result.successful else 'accepted'}; "
                       f"/clock {'advancing' if alive else 'stopped'}; exit {rc}",
                       bool(result and not result.successful and alive and rc == 0)))
    probe.close()
    return out


def item4(procs, rng):
    proc, probe = with_sim(procs, "--ros-args", *QUIET)
    accepted = probe.set("real_time_factor", 1e6)
    worst = pause_latency(probe)
    back = probe.set("real_time_factor", 1.0)
    rc, _ = procs.finish(proc)
    probe.close()
    held = bool(accepted and accepted.successful and back and back.successful) and worst < 1.0
    return [Outcome(4, "real_time_factor 1e6 at run time", "services answer < 1 s, set back",
                    f"~/pause answered in <= {worst:.3f} s; set back "
                    f"{'ok' if back and back.successful else 'failed'}; exit {rc}",
                    held and rc == 0)]


def item5(procs, rng, runs: int = 8):
    bad = []
    variants = [("sim", "--ros-args", "-p", "real_time_factor:=0.0", *QUIET),
                ("sim", "--executor", "events", "--ros-args", "-p", "real_time_factor:=0.0"),
                ("sim", "--ros-args", *QUIET), ("drive",)]
    for run in range(runs):
        program, *args = variants[run % len(variants)]
        proc = procs.start(program, *args)
        first = proc.stdout.readline()                  # started: its handlers are in place
        time.sleep(rng.uniform(0.0, 1.5))               # the random moment
        rc, text = procs.finish(proc, signal.SIGINT)
        if rc != 0 or "Traceback" in first + text:
            bad.append(f"{program} exit {rc}")
    return [Outcome(5, f"SIGINT at random moments ({runs} runs: sim factor 0/events/1, drive)",
                    "exit 0, no traceback, every run",
                    f"{runs - len(bad)} of {runs} clean" + (f" ({', '.join(bad)})" if bad else ""),
                    not bad)]


def item6(procs, rng):
    proc, probe = with_sim(procs, "--ros-args", "-p", "real_time_factor:=0.0", "-p",
                           "publish_rate:=0.001", *QUIET, listen=())
    worst = pause_latency(probe)
    procs.finish(proc)
    probe.close()
    rc, text, _ = procs.run("sim", "--duration", "1", "--ros-args", "-p", "status_period:=1e-9")
    held, seen = one_line_refusal(rc, text)
    return [Outcome(6, "factor 0 with publish_rate 0.001", "services answer < 1 s",
                    f"~/pause answered in <= {worst:.3f} s", worst < 1.0),
            Outcome(6, "-p status_period:=1e-9", "refused, exit 2", seen, held)]


def item11(procs, rng):
    first, probe = with_sim(procs, "--ros-args", *QUIET)
    probe.spin_until(lambda: probe.clock() > graph.WINDOW + 1.0)   # past its start-up check
    rc, text, _ = procs.run("sim")
    held, seen = one_line_refusal(rc, text)
    rc1, _ = procs.finish(first)
    probe.close()
    return [Outcome(11, "a second sim in the same namespace and domain",
                    "the newcomer refuses (exit 2), the first runs on",
                    f"{seen}; first exit {rc1}", held and rc1 == 0)]


def item12(procs, rng):
    out = []
    empty = procs.workdir / "empty.yaml"
    empty.write_text("vibro_sim:\n  ros__parameters:\n")
    malformed = procs.workdir / "malformed.yaml"
    malformed.write_text("vibro_sim:\n  ros__parameters: {m1: [1,\n")
    for label, args in (("malformed params file", ["--params-file", str(malformed)]),
                        ("empty ros__parameters:", ["--params-file", str(empty)]),
                        ("-p record:=", ["-p", "record:="])):
        rc, text, _ = procs.run("sim", "--duration", "1", "--ros-args", *args)
        held, seen = one_line_refusal(rc, text)
        errors = [line for line in text.splitlines() if line.startswith(("sim: ", "vibro-sim: "))]
        out.append(Outcome(12, label, "one line, exit 2", seen, held and len(errors) == 1))
    return out


def item18(procs, rng):
    proc = procs.start("sim", "--duration", "inf", "--ros-args", *QUIET)
    proc.stdout.readline()
    rc, text = procs.finish(proc)
    return [Outcome(18, "sim --duration inf", "runs until SIGINT, exit 0",
                    f"exit {rc}{', traceback' if 'Traceback' in text else ''}",
                    rc == 0 and "Traceback" not in text)]


def item19_20(procs, rng):
    proc, probe = with_sim(procs, "--ros-args", *QUIET)
    probe.spin_until(lambda: probe.received["/diagnostics"])
    first = probe.diagnostics()
    result = probe.set("no_such_parameter", 1.0)
    reason = result.reason if result else "(no answer)"
    pub = probe.node.create_publisher(WrenchStamped, "wrench", 10)
    probe.spin_until(lambda: pub.get_subscription_count() > 0)
    msg = WrenchStamped()
    msg.wrench.force.x = 1000.0000001
    pub.publish(msg)
    probe.spin_until(lambda: False, 0.5)
    rc, text = procs.finish(proc)
    probe.close()
    keys = ("rejected_non_finite", "rejected_too_large", "rejected_non_planar",
            "publish_latency_max_total_ms", "model_failures", "auto_resets")
    missing = [k for k in keys if k not in first]
    refusal = [line for line in text.splitlines() if "rejected wrench" in line]
    digits = bool(refusal) and "1000.0000001" in refusal[0]
    return [Outcome(19, "set an undeclared parameter", "the reason names it", reason[:90],
                    "no_such_parameter" in reason),
            Outcome(20, "first diagnostics report", "every documented key present",
                    f"missing {missing}" if missing else "all present", not missing),
            Outcome(20, "a 1000.0000001 N wrench (max_force 1000)", "refusal prints the digits",
                    refusal[0].split("]: ")[-1][:90] if refusal else "no refusal logged", digits)]


def item21(procs, rng):
    proc, probe = with_sim(procs, "--ros-args", "-p", "real_time_factor:=0.0", *QUIET,
                           listen=(("/clock", Clock),))
    probe.listen("odom", Odometry, depth=100000)     # a subscriber that keeps up
    probe.spin_until(lambda: len(probe.received["odom"]) > 2000, 20.0)
    procs.finish(proc)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in probe.received["odom"]]
    probe.close()
    expected = round((stamps[-1] - stamps[0]) / 1e7) + 1 if stamps else 0
    missed = 1.0 - len(set(stamps)) / expected if expected else 1.0
    return [Outcome(21, "factor 0, one deep-queue subscriber (docs: keeps up -> every instant)",
                    "no odom instant missed", f"{len(stamps)} odom, missed {100 * missed:.1f} %",
                    expected > 0 and missed == 0.0)]


FLOODER = Path(__file__).resolve().parent / "campaign_flood.py"
FLOOD_LATE = 0.5       # [s] wall: latest publish the sim may report (sim time drops at 1 s)
FLOOD_GAP = 1.0        # [s] wall: longest /clock silence in this (loaded) process


def cpu_seconds(pid: int) -> float:
    """User + system CPU [s] of process ``pid`` so far (/proc)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def item22(procs, rng, seconds: float = 10.0):
    """Two flooder processes (reliable and best-effort) send wrenches with 30-64 kB frame ids
    of random letters as fast as they can; the sim runs at factor 1 on the default executor.
    /clock against this process's wall clock, and the sim's own diagnostics, during the flood."""
    proc, probe = with_sim(procs, "--ros-args", *QUIET)
    probe.spin_until(lambda: len(probe.received["/diagnostics"]) >= 2)
    floods = [procs.start("python", str(FLOODER), "--qos", qos, "--seconds", f"{seconds:g}",
                          "--seed", str(rng.randrange(1 << 30)))
              for qos in ("reliable", "best_effort")]
    # The flood has reached the sim once it refuses oversize commands (spinning meanwhile:
    # this process must not fall behind /clock).
    probe.spin_until(lambda: int(probe.diagnostics().get("rejected_oversize", 0)) > 0)
    cpu0, before = cpu_seconds(proc.pid), probe.diagnostics()
    n_diag, n_clock = len(probe.received["/diagnostics"]), len(probe.received["/clock"])
    wall0, clock0 = time.monotonic(), probe.clock()
    probe.spin_until(lambda: all(f.poll() is not None for f in floods), seconds + 30.0)
    wall, sim = time.monotonic() - wall0, probe.clock() - clock0
    cpu = 100.0 * (cpu_seconds(proc.pid) - cpu0) / wall
    probe.spin_until(lambda: len(probe.received["/diagnostics"]) >= n_diag + 2 + seconds)
    after = probe.diagnostics()
    arrived = probe.arrived["/clock"][n_clock:]
    gap = max((b - a for a, b in zip(arrived, arrived[1:])), default=float("inf"))
    late = max(float(kv.value) for m in probe.received["/diagnostics"][n_diag:]
               for kv in m.status[0].values if kv.key == "publish_latency_max_ms")
    sent = sum(int(procs.finish(f, None)[1].split("sent ")[-1].split()[0] or 0) for f in floods)
    procs.finish(proc)
    probe.close()
    dropped = float(after.get("dropped_time", "nan")) - float(before.get("dropped_time", "nan"))
    taken = int(after.get("commands_received", 0)) - int(before.get("commands_received", 0))
    oversize = int(after.get("rejected_oversize", 0)) - int(before.get("rejected_oversize", 0))
    held = (dropped == 0.0 and abs(sim / wall - 1.0) < 0.05 and late < 1e3 * FLOOD_LATE
            and gap < FLOOD_GAP)
    return [Outcome(22, f"2 flooder processes (reliable, best-effort), 30-64 kB frame ids, "
                        f"{seconds:g} s, sim at factor 1",
                    f"no sim time dropped; /clock/wall 1 +- 5 %; the sim's latest publish < "
                    f"{FLOOD_LATE:g} s; no /clock gap >= {FLOOD_GAP:g} s here",
                    f"{sent} sent, {taken} taken ({oversize} refused oversize); dropped "
                    f"{dropped:.3f} s; /clock {sim:.2f} s in {wall:.2f} s wall; longest /clock "
                    f"gap {gap:.3f} s; latest publish {late:.1f} ms; sim CPU {cpu:.0f} %", held)]


def item22_fresh(procs, rng):
    """A fresh install: numba has no cache and compiles the kernel at the sim's start."""
    with tempfile.TemporaryDirectory(prefix="vibro_numba_") as cache:
        proc, probe = with_sim(procs, "--ros-args", *QUIET, env={"NUMBA_CACHE_DIR": cache},
                               timeout=180.0)
        probe.spin_until(lambda: len(probe.received["/diagnostics"]) >= 3)
        report = probe.diagnostics()
        procs.finish(proc)
        probe.close()
    dropped = float(report.get("dropped_time", "nan"))
    return [Outcome(22, "sim start with an empty numba cache (the kernel compiles)",
                    "no sim time dropped at the first ticks",
                    f"dropped {dropped:.3f} s; real-time factor {report.get('real_time_factor')}",
                    dropped == 0.0)]


def item4_fleet(procs, rng, robots: int = 10):
    probe = Probe()
    probe.listen("/clock", Clock)
    proc = procs.start("fleet", "--robots", str(robots), "--prefix", "campaign_r",
                       "--real-time-factor", "1e6", "--ros-args", *QUIET)
    probe.spin_until(lambda: probe.received["/clock"] or proc.poll() is not None)
    worst = 0.0
    for _ in range(3):
        response, seconds = probe.call(SetBool, "/campaign_r1/vibro_sim/pause",
                                       SetBool.Request(data=False))
        worst = max(worst, seconds if response is not None else float("inf"))
    rc, _ = procs.finish(proc)
    probe.close()
    return [Outcome(4, f"fleet of {robots} robots at real-time factor 1e6",
                    "services answer < 1 s", f"~/pause answered in <= {worst:.3f} s; exit {rc}",
                    worst < 1.0 and rc == 0)]


ATTACKS = [(3, item3), (4, item4), (5, item5), (6, item6), (11, item11), (12, item12),
           (18, item18), (19, item19_20), (20, item19_20), (21, item21), (22, item22), (22, item22_fresh),
           (4, item4_fleet)]
