"""Campaign attacks (ids 22.n) on bytes from outside and on actuators without a commander:
malformed messages into the sim, record and the speed controller, a hostile Foxglove client,
a killed controller, a driver with NaN forces, a full disk under a recording sim, a refused
start (22.1-22.4, 22.12-22.14, 22.16); see scripts/campaign.py."""

from __future__ import annotations

import math
import shutil
import signal
import subprocess
import time
from pathlib import Path

from campaign_core import BIN, START_TIMEOUT, Outcome, one_line_refusal
from campaign_sim import QUIET, Probe, with_sim
from campaign_tools import bag_messages
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile

from vibro_ros.ros import graph

FOUR = b"\x00\x01\x00\x00"
FOXGLOVE = Path(__file__).resolve().parent / "campaign_foxglove.py"
ISSUE = 22


def row(item: int, attack: str, expected: str, observed: str, held: bool) -> Outcome:
    return Outcome(item, attack, expected, observed, bool(held), ISSUE)


def status_of(probe: Probe, suffix: str) -> dict[str, str]:
    """The values of the latest /diagnostics status whose name ends with ``suffix``."""
    for msg in reversed(probe.received["/diagnostics"]):
        for status in msg.status:
            if status.name.endswith(suffix):
                return {kv.key: kv.value for kv in status.values} | {"message": status.message}
    return {}


def sim_status(probe: Probe) -> dict[str, str]:
    return status_of(probe, "vibro_sim: simulation")


def fresh(probe: Probe, key: str, check, timeout: float = START_TIMEOUT) -> bool:
    """Spin until the sim's diagnostics satisfy ``check(value of key)``."""
    return probe.spin_until(lambda: key in sim_status(probe) and check(sim_status(probe)[key]),
                            timeout)


def item1(procs, rng):
    out = []
    proc, probe = with_sim(procs, "--ros-args", *QUIET)
    pub = probe.node.create_publisher(WrenchStamped, "wrench", QoSProfile(depth=10))
    probe.spin_until(lambda: pub.get_subscription_count() > 0)
    for _ in range(20):
        pub.publish(FOUR)
        probe.spin_until(lambda: False, 0.05)
    counted = fresh(probe, "rejected_malformed", lambda v: int(v) > 0)
    alive = probe.clock_advances()
    rc, text = procs.finish(proc)
    probe.close()
    out.append(row(1, "raw CDR 00 01 00 00 as WrenchStamped on wrench (20 times)",
                   "refused and counted (rejected_malformed), sim runs on, exit 0",
                   f"rejected_malformed {'> 0' if counted else 'missing'}; /clock "
                   f"{'advancing' if alive else 'stopped'}; exit {rc}",
                   counted and alive and rc == 0))
    port = 30000 + rng.randrange(20000)
    proc, probe = with_sim(procs, "--ros-args", *QUIET, "-p", f"foxglove_port:={port}")
    raw: list[bytes] = []
    probe.node.create_subscription(WrenchStamped, "/wrench", raw.append, QoSProfile(depth=100),
                                   raw=True)
    client = procs.start("python", str(FOXGLOVE), "--url", f"ws://127.0.0.1:{port}", "--topic",
                         "/wrench", "--send", FOUR.hex(), "--repeat", "5")
    probe.spin_until(lambda: client.poll() is not None, 60.0)
    counted = fresh(probe, "rejected_malformed", lambda v: int(v) >= 5)
    alive = probe.clock_advances()
    rc_client, _ = procs.finish(client, None)
    rc, _ = procs.finish(proc)
    probe.close()
    out.append(row(1, "the same 4 bytes from a Foxglove client, 5 times",
                   "refused and counted, nothing republished on DDS, sim runs on",
                   f"client exit {rc_client}; rejected_malformed "
                   f"{'>= 5' if counted else 'short'}; {len(raw)} republished; exit {rc}",
                   counted and alive and not raw and rc == 0))
    return out


def item2(procs, rng):
    bag = procs.workdir / "malformed_bag"
    probe = Probe()
    pubs = [probe.node.create_publisher(cls, topic, QoSProfile(depth=100))
            for cls, topic in ((WrenchStamped, "/campaign22/wrench"), (Odometry, "/campaign22/odom"))]
    proc = procs.start("record", "-o", str(bag), "/campaign22/wrench", "/campaign22/odom")
    matched = probe.spin_until(lambda: all(p.get_subscription_count() for p in pubs))
    good = (WrenchStamped(), Odometry())
    for _ in range(3):
        for pub, msg in zip(pubs, good):
            pub.publish(FOUR)
            pub.publish(msg)
    probe.spin_until(lambda: False, 1.0)
    rc, text = procs.finish(proc)
    probe.close()
    count, _ = bag_messages(bag) if bag.is_dir() else (0, 0.0)
    return [row(2, "record; 00 01 00 00 on wrench and on odom (3 each, between good ones)",
                "no crash: the bytes recorded as they came, counted; the bag complete",
                f"matched {matched}; exit {rc}; {count} messages in the bag (12 sent, 3 /tf)",
                matched and rc == 0 and count == 15 and "Traceback" not in text)]


def speed_map_csv(workdir: Path) -> Path:
    """A small speed map of the default scenario (one drive family), for the controller."""
    from vibro_ros.config import load_scenario
    from vibro_ros.control import ControlRanges, SpeedMap
    from vibro_ros.sweep import natural_frequencies
    from campaign_core import REPO
    path = workdir / "speed_map.csv"
    if not path.is_file():
        params = load_scenario(REPO / "config" / "default.yaml").params
        omega2 = 2 * math.pi * natural_frequencies(params)[1]
        ranges = ControlRanges((0.9 * omega2,), (math.radians(30.0),), (math.pi / 2,), 600.0,
                               (params.m1 + params.foot_mass) * params.g, 9)
        SpeedMap.compute(params, ranges).save(path)
    return path


def controller(procs, *params: str):
    return procs.start("speed_controller", "--ros-args", "-p", "use_sim_time:=true", "-p",
                       f"speed_map:={speed_map_csv(procs.workdir)}", *params)


def item3(procs, rng):
    probe = Probe()
    probe.listen("/diagnostics", DiagnosticArray)
    proc = controller(procs)
    pub = probe.node.create_publisher(Odometry, "/odom", QoSProfile(depth=10))
    probe.spin_until(lambda: pub.get_subscription_count() > 0)
    bad = Odometry()
    bad.pose.pose.position.x = math.nan
    for _ in range(5):
        pub.publish(bad)
        probe.spin_until(lambda: False, 0.1)
    refused = probe.spin_until(lambda: int(status_of(probe, "speed control").get(
        "odom_refused", 0) or 0) >= 1)
    alive = proc.poll() is None
    rc, text = procs.finish(proc)
    probe.close()
    return [row(3, "5 odom messages with position.x = NaN to speed_controller",
                "ignored and counted (odom_refused), the node runs on, exit 0",
                f"odom_refused {'counted' if refused else 'missing'}; running {alive}; exit {rc}",
                refused and alive and rc == 0 and "Traceback" not in text)]


def item4(procs, rng):
    port = 30000 + rng.randrange(20000)
    proc, probe = with_sim(procs, "--ros-args", *QUIET, "-p", f"foxglove_port:={port}")
    fresh(probe, "dropped_time", lambda v: True)
    before = float(sim_status(probe).get("dropped_time", "nan"))
    start, clock0 = time.monotonic(), probe.clock()
    client = procs.start("python", str(FOXGLOVE), "--url", f"ws://127.0.0.1:{port}", "--topic",
                         "/wrench", "--channels", "20000", "--send", FOUR.hex(), "--linger", "1")
    probe.spin_until(lambda: client.poll() is not None, 120.0)
    took = time.monotonic() - start
    pace = (probe.clock() - clock0) / took
    n = len(probe.received["/diagnostics"])
    probe.spin_until(lambda: len(probe.received["/diagnostics"]) >= n + 3, 20.0)
    after = float(sim_status(probe).get("dropped_time", "nan"))
    rc_client, _ = procs.finish(client, None)
    stop = time.monotonic()
    rc, _ = procs.finish(proc, signal.SIGINT, 20.0)
    stopped = time.monotonic() - stop
    probe.close()
    return [row(4, "a Foxglove client advertises 20,000 channels in one message",
                "no sim time dropped, /clock keeps pace; the client done well within 60 s; "
                "SIGINT works",
                f"client exit {rc_client} after {took:.1f} s (its start and 1 s linger "
                f"included); /clock {pace:.2f} x wall meanwhile; dropped {after - before:.3f} s; "
                f"sim exit {rc} {stopped:.1f} s after SIGINT",
                rc_client == 0 and took < 30.0 and pace > 0.95 and after - before == 0.0
                and rc == 0)]


def item12(procs, rng):
    proc, probe = with_sim(procs, "--ros-args", *QUIET, "-p", "excitation.x.amplitude:=0.0",
                           "-p", "excitation.y.amplitude:=0.0")
    ctl = controller(procs, "-p", "excitation_lease:=1.0")
    pub = probe.node.create_publisher(Twist, "cmd_vel", QoSProfile(depth=10))
    forward = Twist()
    forward.linear.x = 0.1

    def walking() -> bool:
        pub.publish(forward)
        v = sim_status(probe)
        return bool(v) and float(v["distance"]) > 0.3
    walked = probe.spin_until(walking, 90.0)
    ctl.send_signal(signal.SIGKILL)
    ctl.communicate()
    expired = fresh(probe, "excitation_lease_expiries", lambda v: v == "1")
    at, t0 = float(sim_status(probe).get("distance", "nan")), probe.clock()
    probe.spin_until(lambda: probe.clock() > t0 + 10.0, 30.0)
    moved = float(sim_status(probe).get("distance", "nan")) - at
    rc, _ = procs.finish(proc)
    probe.close()
    return [row(12, "SIGKILL of speed_controller while the robot walks (lease 1 s)",
                "the sim turns its generator off after the lease; visible in diagnostics",
                f"walked {walked}; lease expired {expired}; then {moved:.3f} m in 10 s of "
                f"sim time (was 9.18 -> 9.89 m); exit {rc}",
                walked and expired and abs(moved) < 0.05 and rc == 0)]


def item13(procs, rng):
    out = []
    for value in (".nan", "1.0e308"):
        rc, text, _ = procs.run("drive", "--duration", "1", "--ros-args", "-p",
                                f"x.amplitude:={value}")
        held, seen = one_line_refusal(rc, text)
        out.append(row(13, f"drive -p x.amplitude:={value}", "refused, exit 2", seen, held))
    return out


def can_mount() -> bool:
    return shutil.which("unshare") is not None and subprocess.run(
        ["unshare", "-Urm", "sh", "-c", "mount -t tmpfs -o size=1m tmpfs /mnt"],
        capture_output=True).returncode == 0


def item14(procs, rng):
    if not can_mount():
        return [row(14, "a recording sim on a full disk", "diagnostics ERROR",
                    "not run: no mount namespace here (unshare -Urm)", False)]
    mount = procs.workdir / "full_disk"
    mount.mkdir()
    probe = Probe()
    probe.listen("/diagnostics", DiagnosticArray)
    script = (f"mount -t tmpfs -o size=20m tmpfs {mount} && (until [ -e {mount}/bag/bag_0.mcap ]; "
              f"do sleep 0.2; done; sleep 1; dd if=/dev/zero of={mount}/fill bs=1M count=64 "
              f"2>/dev/null) & exec {BIN / 'vibro-sim'} --ros-args -p record:={mount}/bag "
              "-p status_period:=0.0")
    proc = subprocess.Popen(["unshare", "-Urm", "sh", "-c", script], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    procs.started.append(proc)
    stopped = probe.spin_until(lambda: sim_status(probe).get("recording") == "stopped", 90.0)
    level = next((s.level for m in reversed(probe.received["/diagnostics"]) for s in m.status
                  if s.name.endswith("vibro_sim: simulation")), b"?")
    values = sim_status(probe)
    error = values.get("recording_error", "")
    rc, _ = procs.finish(proc)
    probe.close()
    return [row(14, "a recording sim on a 20 MB tmpfs that fills (mount namespace)",
                "diagnostics ERROR: recording stopped, with bytes, messages and the error",
                f"recording {values.get('recording')}, level {int.from_bytes(level, 'little')}, "
                f"{values.get('recorded_bytes')} bytes; error: "
                f"{error[error.find('failed after'):][:50]}; exit {rc}",
                stopped and level == b"\x02" and "No space" in values.get("recording_error", "")
                and rc == 0)]


def item16(procs, rng):
    first, probe = with_sim(procs, "--ros-args", *QUIET)
    probe.spin_until(lambda: probe.clock() > graph.WINDOW + 1.0)   # past its start-up check
    bag = procs.workdir / "refused_bag"
    rc, text, _ = procs.run("sim", "--ros-args", "-p", f"record:={bag}")
    held, seen = one_line_refusal(rc, text)
    rc1, _ = procs.finish(first)
    probe.close()
    return [row(16, "a second sim of the same name with -p record:=BAG",
                "refused (exit 2) and no bag left behind",
                f"{seen}; bag {'left' if bag.exists() else 'none'}; first exit {rc1}",
                held and not bag.exists() and rc1 == 0)]


ATTACKS = [(1, item1), (2, item2), (3, item3), (4, item4), (12, item12), (13, item13),
           (14, item14), (16, item16)]
