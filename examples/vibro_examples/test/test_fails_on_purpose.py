"""A test that fails on purpose, to show what a failing test leaves behind: the bag of its
run, with the path in the failure report ("vibro_ros bag"), ready for Foxglove.

Skipped unless VIBRO_EXAMPLES_FAIL_ON_PURPOSE=1, so that CI stays green; vibro_ros's own
suite (test/testing/test_plugin.py) runs it in a pytest subprocess and opens the bag.
"""

from __future__ import annotations

import os

import pytest

from vibro_examples.pusher import Pusher


@pytest.mark.skipif(os.environ.get("VIBRO_EXAMPLES_FAIL_ON_PURPOSE") != "1",
                    reason="fails on purpose; set VIBRO_EXAMPLES_FAIL_ON_PURPOSE=1 to see it")
@pytest.mark.vibro_sim(params={"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0})
def test_expects_the_pusher_to_reach_twice_its_target(vibro_sim):
    pusher = vibro_sim.add_node(Pusher(**vibro_sim.node_options(target_speed=0.1, force=200.0)))
    vibro_sim.advance(3.0)
    assert pusher.pushes > 0
    # Wrong on purpose: a bang-bang controller stays below its target speed.
    assert vibro_sim.mean_speed(2.0) > 0.2
