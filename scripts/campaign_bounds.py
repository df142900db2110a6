"""Campaign attacks (ids 22.n) on requests whose size or duration comes from outside, and on
the tools' faults: huge step requests, ranges, params files, fleets, splits, loops, service
bursts, recover on a full or read-only disk and run twice at once, long names (22.5-22.11,
22.15, 22.17); see scripts/campaign.py."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from campaign_core import REPO, Outcome, one_line_refusal
from campaign_messages import can_mount, controller, row, status_of
from campaign_sim import QUIET, Probe, with_sim
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from std_msgs.msg import UInt8
from std_srvs.srv import SetBool

DEFAULT = str(REPO / "config" / "default.yaml")


def refusals(procs, item: int, runs) -> list[Outcome]:
    """One row per (label, program, args) run: refused with one line and exit 2."""
    out = []
    for label, program, args in runs:
        rc, text, wall = procs.run(program, *args, timeout=60.0)
        held, seen = one_line_refusal(rc, text)
        out.append(row(item, label, "refused, one line, exit 2", f"{seen} ({wall:.1f} s)", held))
    return out


def item5(procs, rng):
    out = refusals(procs, 5, [("sim -p step_periods:=1000000000", "sim",
                               ["--duration", "1", "--ros-args", "-p", "step_periods:=1000000000"])])
    proc, probe = with_sim(procs, "--ros-args", *QUIET)
    result = probe.set("step_periods", 1_000_000_000)
    stop = time.monotonic()
    rc, _ = procs.finish(proc, signal.SIGINT, 20.0)
    probe.close()
    out.append(row(5, "set step_periods 1e9 at run time, then SIGINT",
                   "set refused; the first SIGINT stops the sim",
                   f"set {'refused' if result and not result.successful else 'accepted'}; exit "
                   f"{rc} {time.monotonic() - stop:.1f} s after SIGINT",
                   bool(result and not result.successful) and rc == 0))
    return out


def item6(procs, rng):
    return refusals(procs, 6, [
        ("sim -p excitation.x.omega:=1.0e308", "sim",
         ["--duration", "1", "--ros-args", "-p", "excitation.x.omega:=1.0e308"]),
        ("drive -p x.omega:=1.0e308", "drive", ["--duration", "1", "--ros-args", "-p",
                                                "x.omega:=1.0e308"]),
        ("sim -p publish_rate:=1.0e-300", "sim",
         ["--duration", "1", "--ros-args", "-p", "publish_rate:=1.0e-300"])])


def item7(procs, rng):
    big = procs.workdir / "huge_params.yaml"
    with big.open("w") as f:
        f.write("vibro_sim:\n  ros__parameters:\n")
        for i in range(500_000):
            f.write(f"    k{i}: 1.0\n")
    out = refusals(procs, 7, [
        (f"sim --params-file of {big.stat().st_size / 1e6:.0f} MB (500,000 keys)", "sim",
         ["--duration", "1", "--ros-args", "--params-file", str(big)]),
        ("sim --params-file /dev/zero", "sim", ["--duration", "1", "--ros-args",
                                                "--params-file", "/dev/zero"]),
        ("vibro-run /dev/zero", "vibro-run", ["/dev/zero", "--duration", "0.5"])])
    return out


def item8(procs, rng):
    return refusals(procs, 8, [("fleet --robots 100000", "fleet", ["--robots", "100000"])])


def item9(procs, rng):
    return refusals(procs, 9, [
        (f"record {' '.join(args)}", "record", ["-o", str(procs.workdir / f"split{i}"), *args])
        for i, args in enumerate((["--split-size", "1"], ["--split-duration", "1e-9"]))])


def item10(procs, rng):
    from vibro_ros.recording.recorder import Recorder
    bag = procs.workdir / "zero_span"
    with Recorder(bag, background=False, derive_tf=False) as recorder:
        for i in range(3):
            recorder.record("/campaign_same_instant", UInt8(data=i), 1_000_000)
    probe = Probe()
    probe.listen("/campaign_same_instant", UInt8, depth=100000)
    proc = procs.start("play", str(bag), "--loop")
    probe.spin_until(lambda: probe.received["/campaign_same_instant"], 30.0)
    n0, t0 = len(probe.received["/campaign_same_instant"]), time.monotonic()
    probe.spin_until(lambda: False, 3.0)
    rate = (len(probe.received["/campaign_same_instant"]) - n0) / (time.monotonic() - t0)
    rc, _ = procs.finish(proc)
    probe.close()
    return [row(10, "play --loop of a bag of 3 messages at one instant",
                "at most 1/0.1 s passes a second (30 messages/s)",
                f"{rate:.0f} messages/s (was 38,000); exit {rc}", rate <= 33.0 and rc == 0)]


def item11(procs, rng, calls: int = 100):
    proc, probe = with_sim(procs, "--ros-args", *QUIET)
    # (a caller's own response queue must hold its burst too: rclpy's default keeps 10)
    client = probe.node.create_client(SetBool, "/vibro_sim/pause",
                                      qos_profile=QoSProfile(depth=calls))
    probe.spin_until(client.service_is_ready)
    futures = [client.call_async(SetBool.Request(data=False)) for _ in range(calls)]
    probe.spin_until(lambda: all(f.done() for f in futures), 30.0)
    answered = sum(f.done() for f in futures)
    rc, _ = procs.finish(proc)
    probe.close()
    return [row(11, f"a burst of {calls} ~/pause calls from one client (response depth {calls})",
                "every call answered", f"{answered} of {calls} answered; exit {rc}",
                answered == calls and rc == 0)]


def unfinished_bag(workdir: Path) -> Path:
    """What a SIGKILL leaves: a copy of a live split bag (files unfinished, lock unlocked)."""
    from vibro_ros.recording.recorder import Recorder
    from vibro_ros.recording.writer import BagOptions
    live, copy = workdir / "live_split", workdir / "killed_split"
    recorder = Recorder(live, BagOptions(split_duration=50_000_000), background=False,
                        derive_tf=False).open()
    for i in range(120):                      # 0.12 s: two files finished, the third open
        recorder.record("/campaign_counter", UInt8(data=i % 256), i * 1_000_000)
    recorder.flush()
    shutil.copytree(live, copy)
    recorder.close()
    return copy


def recover_on_mount(procs, bag: Path, then: str, name: str) -> tuple[int, str]:
    mount = procs.workdir / name
    mount.mkdir()
    script = (f"M={mount}; mount -t tmpfs -o size=4m tmpfs $M && cp -a {bag} $M/bag && {then}; "
              f"exec {Path(sys.executable).parent / 'vibro-recover'} $M/bag")
    done = subprocess.run(["unshare", "-Urm", "sh", "-c", script], capture_output=True,
                          text=True, timeout=120)
    return done.returncode, done.stdout + done.stderr


def item15(procs, rng):
    bag = unfinished_bag(procs.workdir)
    out = []
    if can_mount():
        for label, then, name in (
                ("recover on a full disk", "dd if=/dev/zero of=$M/fill bs=4k 2>/dev/null; true",
                 "full"),
                ("recover on a read-only filesystem", "mount -o remount,ro $M", "readonly")):
            rc, text = recover_on_mount(procs, bag, then, name)
            lines = [line for line in text.splitlines() if line.strip()]
            tail = lines[-1][:110] if lines else ""
            out.append(row(15, label, "one line with the reason, exit 1, the bag unchanged",
                           f"exit {rc}: {tail}", rc == 1 and len(lines) == 1
                           and "Traceback" not in text))
    else:
        out.append(row(15, "recover on a full or read-only disk", "one line, exit 1",
                       "not run: no mount namespace here (unshare -Urm)", False))
    runs = [procs.start("recover", str(bag)) for _ in range(2)]
    results = [procs.finish(p, None, 60.0) for p in runs]
    from vibro_ros.recording.metadata import read_metadata
    try:
        count = read_metadata(bag).message_count
    except Exception as exc:  # noqa: BLE001 - what the race left is the finding
        count = f"no metadata ({type(exc).__name__})"
    codes = sorted(rc for rc, _ in results)
    clean = all("Traceback" not in text for _, text in results)
    out.append(row(15, "two recover runs on one unfinished bag at once",
                   "one recovers, the other refuses (exit 2) or finds it whole; metadata, no lock",
                   f"exits {codes}; {count} messages in metadata; lock "
                   f"{'left' if (bag / '.recording.lock').exists() else 'gone'}",
                   codes in ([0, 0], [0, 2]) and count == 120 and clean
                   and not (bag / ".recording.lock").exists()))
    return out


def item17(procs, rng):
    long = "n" * 300
    out = refusals(procs, 17, [
        ("sim -r __node:=<300 characters>", "sim", ["--duration", "1", "--ros-args", "-r",
                                                    f"__node:={long}"]),
        ("sim -r __ns:=/<300 characters>", "sim", ["--duration", "1", "--ros-args", "-r",
                                                   f"__ns:=/{long}"]),
        *[(f"fleet --prefix {p!r}", "fleet", ["--robots", "2", "--prefix", p])
          for p in ("robot-", "", "1robot", "/abs")]])
    fifo = procs.workdir / "rows.fifo"
    os.mkfifo(fifo)
    rc, text, wall = procs.run("vibro-run", DEFAULT, "--duration", "1", "--csv", str(fifo),
                               timeout=30.0)
    held, seen = one_line_refusal(rc, text)
    out.append(row(17, "vibro-run --csv FIFO with no reader", "refused at once, exit 2",
                   f"{seen} ({wall:.1f} s)", held and wall < 20.0))
    proc = procs.start("vibro-sweep", DEFAULT, "-p", "k1=1e4:2e4:999000", "--duration", "2",
                       "--transient", "0.5", "--quiet")
    time.sleep(5.0)                                    # well into the 999,000 lanes
    rc, text = procs.finish(proc, signal.SIGINT, 30.0)
    out.append(row(17, "vibro-sweep of 999,000 lanes, SIGINT", "one line, no traceback",
                   f"exit {rc}, {'traceback' if 'Traceback' in text else 'no traceback'}: "
                   f"{(text.strip().splitlines() or [''])[-1][:80]}",
                   rc is not None and "Traceback" not in text))
    probe = Probe()
    ctl = controller(procs)
    pub = probe.node.create_publisher(Twist, "/cmd_vel", QoSProfile(depth=10))
    odom = probe.node.create_publisher(Odometry, "/odom", QoSProfile(depth=10))
    probe.listen("/diagnostics", DiagnosticArray)
    probe.spin_until(lambda: pub.get_subscription_count() > 0 and odom.get_subscription_count() > 0)
    fast, sample = Twist(), Odometry()
    fast.linear.x = 1e308

    def planned() -> bool:              # the loop plans at each odom sample
        sample.header.stamp.nanosec = (sample.header.stamp.nanosec + 10_000_000) % 1_000_000_000
        sample.header.stamp.sec += sample.header.stamp.nanosec == 0
        pub.publish(fast)
        odom.publish(sample)
        return status_of(probe, "speed control").get("saturated") == "True"
    probe.spin_until(planned, 30.0)
    target = status_of(probe, "speed control").get("target_speed", "")
    rc, text = procs.finish(ctl)
    probe.close()
    lines = [line for line in text.splitlines() if "out of reach" in line]
    longest = max((len(line) for line in lines), default=0)
    out.append(row(17, "cmd_vel linear.x = 1e308 to speed_controller",
                   "a short warning line and diagnostics value",
                   f"{len(lines)} warnings, the longest {longest} characters; target_speed "
                   f"{target!r}; exit {rc}",
                   bool(lines) and longest < 300 and 0 < len(target) < 20 and rc == 0))
    return out


ATTACKS = [(5, item5), (6, item6), (7, item7), (8, item8), (9, item9), (10, item10),
           (11, item11), (15, item15), (17, item17)]
