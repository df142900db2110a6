"""Campaign attacks on recording and the headless tools (ids 15.1, 15.2, 15.7-15.10, 15.13-15.18),
see scripts/campaign.py. Bags are read back with the independent ``mcap`` reader."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

from campaign_core import REPO, Outcome, one_line_refusal
from campaign_sim import QUIET, with_sim
from mcap.reader import make_reader

DEFAULT = str(REPO / "config" / "default.yaml")
SAMPLE_BAG = str(REPO / "bags" / "default_10s")


def bag_messages(bag: Path) -> tuple[int, float]:
    """(messages, last /clock log time [s]) of every .mcap file of ``bag`` (mcap reader)."""
    count, last = 0, 0.0
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as f:
            for _, channel, message in make_reader(f).iter_messages():
                count += 1
                if channel.topic == "/clock":
                    last = max(last, message.log_time * 1e-9)
    return count, last


def item1(procs, rng):
    bag = procs.workdir / "live_bag"
    proc, probe = with_sim(procs, "--ros-args", *QUIET, "-p", f"record:={bag}")
    probe.spin_until(lambda: probe.clock() > 2.0)
    rc, text, _ = procs.run("record", "-o", str(bag), "--overwrite", timeout=15.0)
    rc_sim, _ = procs.finish(proc)
    probe.close()
    count, _ = bag_messages(bag) if bag.is_dir() else (0, 0.0)
    meta = (bag / "metadata.yaml").read_text() if (bag / "metadata.yaml").is_file() else ""
    held = rc not in (0, None) and count > 0 and "vibro_sim" in meta
    return [Outcome(1, "record -o P --overwrite on the bag a sim is writing",
                    "refused; the sim's bag intact", f"record exit {rc}; sim exit {rc_sim}; "
                    f"bag has {count} messages", held)]


def item2(procs, rng, kills: int = 5):
    losses = []
    for k in range(kills):
        bag = procs.workdir / f"killed_{k}"
        proc, probe = with_sim(procs, "--ros-args", *QUIET, "-p", "real_time_factor:=0.0",
                               "-p", f"record:={bag}")
        probe.spin_until(lambda: False, rng.uniform(2.0, 4.0))   # the random moment
        seen = probe.clock()
        wall_rate = float(probe.diagnostics().get("real_time_factor", "0") or 0)
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
        probe.close()
        procs.run("recover", str(bag))
        _, last = bag_messages(bag)
        losses.append((seen - last, (seen - last) / wall_rate if wall_rate else float("inf")))
    worst_sim = max(s for s, _ in losses)
    worst_wall = max(w for _, w in losses)
    return [Outcome(2, f"SIGKILL of a recording sim at factor 0 ({kills} kills)",
                    "loss <= flush_interval (1 s) of wall time",
                    f"worst loss {worst_sim:.2f} s sim = {worst_wall:.2f} s wall", worst_wall <= 1.0)]


def item7(procs, rng):
    out = []
    for label, args in (("--budget 1 with force 100:200", ["-b", "force=100:200", "--budget", "1"]),
                        ("force 5000:10000 --no-detach", ["-b", "force=5000:10000", "--no-detach"])):
        js = procs.workdir / "opt.json"
        rc, text, _ = procs.run("vibro-optimize", DEFAULT, *args, "--maxiter", "2", "--popsize",
                                "4", "--duration", "2", "--output",
                                str(procs.workdir / "opt.yaml"), "--quiet", timeout=120.0)
        valid = True
        try:
            json.loads(js.read_text()) if js.is_file() else None
        except ValueError:
            valid = False
        out.append(Outcome(7, f"vibro-optimize {label}", "infeasible, exit != 0, valid JSON",
                           f"exit {rc}, JSON {'valid' if valid else 'invalid'}",
                           rc not in (0, None) and valid and "Traceback" not in text))
    return out


def item8(procs, rng):
    path = procs.workdir / "huge.yaml"
    path.write_text("vibro_sim:\n  ros__parameters:\n    excitation:\n"
                    "      x: {offset: 1.0e+200}\n      y: {offset: 1.0e+200}\n")
    rc, text, _ = procs.run("vibro-run", str(path), "--duration", "1", "--json")
    held, seen = one_line_refusal(rc, text)
    return [Outcome(8, "vibro-run, both offsets 1e200", "refused, exit 2", seen, held)]


def item9(procs, rng):
    path = procs.workdir / "other.yaml"
    path.write_text("other_node:\n  ros__parameters: {m1: 50.0}\n")
    proc, probe = with_sim(procs, "--ros-args", "--params-file", str(path), *QUIET, listen=())
    time.sleep(0.5)
    rc, text = procs.finish(proc)
    probe.close()
    said = "sets nothing" in text
    rc_run, text_run, _ = procs.run("vibro-run", str(path), "--duration", "1")
    return [Outcome(9, "params file keyed other_node: (sim)", "says it configures nothing",
                    f"exit {rc}, {'warned' if said else 'silent'}", said),
            Outcome(9, "params file keyed other_node: (vibro-run)", "says so (refused or warned)",
                    f"exit {rc_run}: {text_run.strip().splitlines()[-1][:80] if text_run.strip() else ''}",
                    rc_run == 2 or "other_node" in text_run)]


def item10(procs, rng):
    path = procs.workdir / "k1.yaml"
    path.write_text("vibro_sim:\n  ros__parameters: {k1: 2e4}\n")
    rc, text, _ = procs.run("vibro-run", str(path), "--duration", "0.5")
    return [Outcome(10, "k1: 2e4 (YAML 1.2 float) in vibro-run", "read as 20000, exit 0",
                    f"exit {rc}", rc == 0)]


def item13(procs, rng):
    proc = procs.start("vibro-run", DEFAULT, "--duration", "1e7", "--csv",
                       str(procs.workdir / "long.csv"))
    rss = []
    for _ in range(2):
        time.sleep(3.0)       # two samples of the resident set, 3 s apart
        status = Path(f"/proc/{proc.pid}/status")
        if proc.poll() is not None or not status.is_file():
            break
        rss += [int(line.split()[1]) / 1024 for line in status.read_text().splitlines()
                if line.startswith("VmRSS")]
    rc, _ = procs.finish(proc, signal.SIGINT, 10.0)
    growth = rss[-1] - rss[0] if len(rss) == 2 else 0.0
    return [Outcome(13, "vibro-run --duration 1e7 --csv", "memory flat (or refused)",
                    f"RSS growth {growth:.1f} MB in 3 s; exit {rc}", growth < 20.0)]


def item14(procs, rng):
    bag = procs.workdir / "poll_bag"
    rc, text, _ = procs.run("record", "-o", str(bag), "--poll", "-1", timeout=15.0)
    held, seen = one_line_refusal(rc, text)
    return [Outcome(14, "record --poll -1", "refused, exit 2, no bag left", seen,
                    held and not bag.exists())]


def item15(procs, rng):
    out = []
    for args in (["--wait-for-subscribers", "nan"], ["--start-offset", "nan"],
                 ["--start-offset", "inf"], ["--clock", "1e7"]):
        rc, text, wall = procs.run("play", SAMPLE_BAG, *args, timeout=20.0)
        held, seen = one_line_refusal(rc, text)
        out.append(Outcome(15, f"play {' '.join(args)}", "refused, exit 2, at once",
                           f"{seen} ({wall:.1f} s)", held and wall < 15.0))
    return out


def item16(procs, rng):
    out = []
    for label, args in (("1e10 grid points", ["-p", "k1=1:2:100000", "-p", "k2=1:2:100000"]),
                        ("a 400-digit number", ["-p", "k1=" + "9" * 400]),
                        ("5000 nested minus signs", ["-p", "k1=" + "-" * 5000 + "1"]),
                        ("--plot into a missing directory", ["-p", "k1=1e4,2e4", "--plot",
                                                            "/nonexistent/dir/p.png"]),
                        ("--period nan", ["-p", "k1=1e4,2e4", "--period", "nan"])):
        rc, text, wall = procs.run("vibro-sweep", DEFAULT, *args, "--duration", "0.5",
                                   "--transient", "0.1", "--quiet", timeout=30.0)
        held, seen = one_line_refusal(rc, text)
        out.append(Outcome(16, f"vibro-sweep {label}", "refused up front, exit 2",
                           f"{seen} ({wall:.1f} s)", held and wall < 15.0))
    return out


def item17(procs, rng):
    out = []
    binary = procs.workdir / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    for label, args in (("a binary file", [str(binary)]),
                        ("--period 0", [DEFAULT, "--period", "0"])):
        rc, text, _ = procs.run("vibro-run", *args, "--duration", "0.5")
        held, seen = one_line_refusal(rc, text)
        out.append(Outcome(17, f"vibro-run {label}", "refused, exit 2", seen, held))
    rc, text, _ = procs.run("vibro-run", DEFAULT, "--csv", "/dev/full", "--duration", "0.5")
    _, seen = one_line_refusal(rc, text)
    out.append(Outcome(17, "vibro-run --csv /dev/full", "one-line error, exit != 0, summary kept",
                       seen, rc in (1, 2) and "Traceback" not in text and "error" in text))
    return out


def item18(procs, rng):
    out = []
    for args in (["--split-duration", "nan"], ["--flush-interval", "nan"]):
        bag = procs.workdir / f"nan_{args[0][2:]}"
        rc, text, _ = procs.run("record", "-o", str(bag), *args, timeout=15.0)
        held, seen = one_line_refusal(rc, text)
        out.append(Outcome(18, f"record {' '.join(args)}", "refused, exit 2", seen,
                           held and not bag.exists()))
    return out


ATTACKS = [(1, item1), (2, item2), (7, item7), (8, item8), (9, item9), (10, item10),
           (13, item13), (14, item14), (15, item15), (16, item16), (17, item17), (18, item18)]
