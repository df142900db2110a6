"""Isolation: a domain of one's own while held, loopback discovery, shutdown on failure."""

from __future__ import annotations

import subprocess
import sys

import pytest

from vibro_ros.testing import RosIsolation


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
