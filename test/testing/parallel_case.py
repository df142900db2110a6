"""Run by test_parallel.py in two pytest processes at once (not collected by itself: the
file name does not start with test_). Each process meets the other at two barriers, so both
sims run at the same time, then writes what it saw to $VIBRO_PARALLEL_OUT."""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

from vibro_examples.pusher import Pusher

BARRIER_TIMEOUT = 120.0   # [s] wall: the other process may still be importing on a busy box


def barrier(name: str) -> None:
    me, other = Path(os.environ["VIBRO_PARALLEL_ME"]), Path(os.environ["VIBRO_PARALLEL_OTHER"])
    me.with_name(f"{me.name}.{name}").touch()
    deadline = time.monotonic() + BARRIER_TIMEOUT
    while not other.with_name(f"{other.name}.{name}").exists():
        assert time.monotonic() < deadline, f"the other process never reached {name}"
        time.sleep(0.05)


def test_pusher_run(vibro_sim, vibro_isolation):
    pusher = vibro_sim.add_node(Pusher(**vibro_sim.node_options(target_speed=0.1, force=200.0)))
    barrier("ready")
    vibro_sim.advance(5.0)
    barrier("done")
    out = {"domain": vibro_isolation.domain_id,
           "odom": len(vibro_sim.odom_stream),
           "digest": hashlib.sha256(b"".join(vibro_sim.odom_stream)).hexdigest(),
           "sent": pusher.pushes + pusher.releases,
           "commands": vibro_sim.node.stats.commands}
    Path(os.environ["VIBRO_PARALLEL_OUT"]).write_text(json.dumps(out))
