"""A hostile Foxglove WebSocket client of the campaign (attacks 22.1 and 22.4), a process of
its own: connects to the sim's live view, advertises ``--channels`` client channels in ONE
advertise message (the first on ``--topic``, encoding cdr, the others on topics of their
own), then sends each ``--send HEX`` payload ``--repeat`` times on the first channel.

    .venv/bin/python scripts/campaign_foxglove.py --url ws://127.0.0.1:8765 \\
        --topic /wrench --channels 20000 --send 00010000

Prints ``advertised N in S s`` and ``sent M`` (one line each), then waits ``--linger`` s
with the connection open (the server works on what it got) and closes. Loopback only: the
URL must name 127.0.0.1 or localhost.
"""

from __future__ import annotations

import argparse
import json
import struct
import sys
import time

from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"           # what the SDK's server speaks
CLIENT_MESSAGE_DATA = 0x01          # binary opcode of the Foxglove protocol (client -> server)
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"


def advertise(topic: str, channels: int) -> str:
    """One advertise message: channel 1 on ``topic`` (cdr), channels 2.. on /flood_<id>."""
    return json.dumps({"op": "advertise", "channels": [
        {"id": i, "topic": topic if i == 1 else f"/flood_{i}", "encoding": "cdr",
         "schemaName": WRENCH_TYPE} for i in range(1, channels + 1)]})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", required=True)
    parser.add_argument("--topic", required=True, help="the sim's wrench topic (absolute)")
    parser.add_argument("--channels", type=int, default=1)
    parser.add_argument("--send", action="append", default=[], metavar="HEX",
                        help="a payload to send on channel 1 (hex); may repeat")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--linger", type=float, default=1.0)
    args = parser.parse_args(argv)
    host = args.url.split("//", 1)[-1].split(":", 1)[0]
    if host not in ("127.0.0.1", "localhost"):
        parser.error(f"loopback only: {args.url}")
    with connect(args.url, subprotocols=[SUBPROTOCOL], open_timeout=30,
                 max_size=None) as ws:
        ws.recv(timeout=30)                             # serverInfo
        start = time.monotonic()
        ws.send(advertise(args.topic, args.channels))
        print(f"advertised {args.channels} in {time.monotonic() - start:.3f} s", flush=True)
        sent = 0
        for _ in range(args.repeat):
            for payload in args.send:
                ws.send(struct.pack("<BI", CLIENT_MESSAGE_DATA, 1) + bytes.fromhex(payload))
                sent += 1
        print(f"sent {sent}", flush=True)
        deadline = time.monotonic() + args.linger
        while time.monotonic() < deadline:   # take what the server sends meanwhile
            try:
                ws.recv(timeout=max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                break
    return 0


if __name__ == "__main__":
    sys.exit(main())
