"""The sim's own recording when things go wrong: a full disk shows in /diagnostics
at ERROR with what was recorded, and a start refused for a name conflict leaves no
bag behind.

The full disk is a real one where the machine allows it: a 20 MB tmpfs mounted in a mount
namespace of the sim's own (``unshare -Urm``: nothing is mounted for anyone else), filled by
``dd`` once the sim records. Where user namespaces are not allowed, that test is skipped and
the stand-in test (a writer that fails with the error a full disk gives) still runs.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rosgraph_msgs.msg import Clock
from simcheck import diagnostics_values, finish, sim_command

from vibro_ros.exceptions import RecordingError
from vibro_ros.ros import graph, reports

START_TIMEOUT = 60.0   # [s] wall


def status(sim) -> DiagnosticStatus:
    return reports.diagnostic_status(sim.stats, sim._diag_window, sim.stats.window(sim.distance),
                                     sim.settings, sim.condition(), name="sim", hardware_id="x")


def test_a_failing_writer_turns_the_diagnostics_to_error(make_sim, tmp_path, monkeypatch):
    """Stand-in for a full disk: the bag's writer fails with ENOSPC at the next instant."""
    sim = make_sim(record=str(tmp_path / "bag"))
    sim.advance(0.5)
    sim.outputs.recorder.flush()
    before = status(sim)
    values = {kv.key: kv.value for kv in before.values}
    assert before.level != DiagnosticStatus.ERROR and values["recording"] == "recording"
    assert int(values["recorded_messages"]) > 0 and int(values["recorded_bytes"]) > 0

    def full(*args, **kwargs):
        raise RecordingError(f"writing bag_0.mcap failed: {os.strerror(errno.ENOSPC)}")
    monkeypatch.setattr(sim.outputs.recorder._writer, "write_instant", full)
    for _ in range(500):      # the writer thread meets the error within a few of its wake-ups
        sim.advance(0.01)
        if sim.outputs.recorder is None:      # the next instant found the failure
            break
        time.sleep(0.01)
    after = status(sim)
    values = {kv.key: kv.value for kv in after.values}
    assert after.level == DiagnosticStatus.ERROR and values["recording"] == "stopped"
    assert "No space left on device" in values["recording_error"]
    assert after.message.startswith("recording stopped:")
    assert sim.fault is None                    # the sim itself runs on


def test_a_full_disk_shows_in_the_diagnostics_at_error(can_mount, tmp_path, ros_env, executor,
                                                       probe, spin_until, wait_matched):
    mount = tmp_path / "disk"
    mount.mkdir()
    script = (f"mount -t tmpfs -o size=20m tmpfs {mount} && "
              f"(until [ -e {mount}/bag/bag_0.mcap ]; do sleep 0.2; done; sleep 1; "
              f"dd if=/dev/zero of={mount}/fill bs=1M count=64 2>/dev/null) & "
              f"exec {' '.join(sim_command())} --ros-args -p record:={mount}/bag "
              "-p status_period:=0.0")
    proc = subprocess.Popen(["unshare", "-Urm", "sh", "-c", script], env=ros_env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        probe.listen("/clock", Clock)
        diagnostics = probe.listen("/diagnostics", DiagnosticArray)
        assert wait_matched(executor, diagnostics, timeout=START_TIMEOUT)

        def stopped() -> bool:
            got = probe.received["/diagnostics"]
            return bool(got) and diagnostics_values(got[-1])["recording"] == "stopped"
        assert spin_until(executor, stopped, timeout=START_TIMEOUT), proc.poll()
        last = probe.received["/diagnostics"][-1]
        values = diagnostics_values(last)
        assert last.status[0].level == DiagnosticStatus.ERROR
        assert "No space left on device" in values["recording_error"]
        assert int(values["recorded_bytes"]) > 0 and int(values["recorded_messages"]) > 0
        clock = probe.received["/clock"][-1].clock.sec
        assert spin_until(executor, lambda: probe.received["/clock"][-1].clock.sec > clock)
    finally:
        rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out


def test_a_start_refused_for_a_name_conflict_leaves_no_bag(executor, probe, spin_until,
                                                           sim_process, tmp_path):
    first = sim_process("--ros-args", "-p", "status_period:=0.0")
    probe.listen("/clock", Clock)
    assert spin_until(executor, lambda: probe.received["/clock"] or first.poll() is not None,
                      timeout=START_TIMEOUT)
    # (past the first one's own start-up check: graph.WINDOW of wall, in sim time at factor 1)
    assert spin_until(executor, lambda: probe.received["/clock"][-1].clock.sec > graph.WINDOW,
                      timeout=START_TIMEOUT)
    bag = tmp_path / "second_bag"
    rc, out = finish(sim_process("--ros-args", "-p", f"record:={bag}"), None)
    assert rc == 2 and "already runs" in out, out
    assert not bag.exists()                  # it used to hold a one-message bag
    rc, out = finish(first, signal.SIGINT)
    assert rc == 0, out
