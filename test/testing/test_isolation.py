"""Isolation: a domain of one's own while held, loopback discovery, shutdown on failure."""

from __future__ import annotations

import subprocess
import sys

import pytest

from vibro_ros.testing import RosIsolation
from vibro_ros.testing.isolation import (LeftProcessWarning, acquire_domain,
                                         processes_on_domain, subprocess_env)


def test_isolations_held_together_get_different_domains_and_free_them():
    with RosIsolation() as one, RosIsolation(one.domain_id) as two:
        assert one.domain_id != two.domain_id      # asked for the same id: it was taken
        assert one.env["ROS_DOMAIN_ID"] == str(one.domain_id)
        assert one.env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
        held = one.domain_id
    with RosIsolation(held) as again:
        assert again.domain_id == held             # released by close


def test_the_context_is_shut_down_even_when_the_test_fails():
    with pytest.raises(RuntimeError, match="test failed"):
        with RosIsolation() as iso:
            assert iso.context.ok()
            raise RuntimeError("test failed")
    assert not iso.context.ok()
    iso.close()                                    # safe twice


def test_the_plugin_imports_no_ros_until_a_fixture_is_used():
    """Installed with vibro_ros, the plugin loads in every pytest run: it must cost nothing."""
    code = ("import sys, vibro_ros.testing.plugin, vibro_ros.testing; "
            "print(sorted(m for m in ('rclpy', 'vibro_ros.ros.sim_node') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True)
    assert out.stdout.strip() == "[]"


def _sleeper(env: dict[str, str]) -> subprocess.Popen:
    """A process on ``env``'s domain that runs until it is ended; returned once it is up
    (it said so), so that /proc shows its environment."""
    proc = subprocess.Popen([sys.executable, "-c", "import time; print('up', flush=True); "
                             "time.sleep(600)"], env=env, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "up", proc.poll()
    return proc


def test_one_isolation_after_another_gets_a_fresh_domain():
    """A participant killed at a test's end stays in the graph for its DDS lease (Fast DDS:
    20 s): the next test must not get the same domain (it got it every time before)."""
    with RosIsolation() as first:
        pass
    with RosIsolation() as second:
        assert second.domain_id != first.domain_id


def test_a_domain_with_a_process_still_on_it_is_passed_over():
    domain, lock = acquire_domain()
    proc = _sleeper(subprocess_env(domain))    # left behind, the lock freed under it
    lock.close()
    try:
        again, held = acquire_domain(domain)   # asked for it: still not given
        held.close()
        assert again != domain, (proc.poll(), processes_on_domain(domain))
    finally:
        proc.kill()
        proc.wait()


def test_a_process_a_test_left_on_its_domain_is_ended_and_named():
    iso = RosIsolation()
    proc = _sleeper(iso.env)
    other = _sleeper(subprocess_env(iso.domain_id))    # on the domain, not started by the test
    try:
        with pytest.warns(LeftProcessWarning, match=rf"left running on ROS domain "
                                                    rf"{iso.domain_id}.* pid {proc.pid}: "
                                                    r".*time.sleep\(600\)") as caught:
            iso.close()
        assert proc.wait(timeout=30) is not None     # ended (SIGTERM) by close
        assert other.poll() is None and str(other.pid) not in str(caught[0].message)
    finally:
        other.kill()
        other.wait()
