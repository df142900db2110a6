"""The sample log: 10 s of the default scenario as the sim would record it in-process.

Steps the model :class:`~vibro_ros.model.stepper.Stepper` here (no ROS node, no DDS) at
the scenario's physics rate, and at each publish instant (the sim's schedule) converts the
state with the sim's own :mod:`vibro_ros.ros.convert` and records odom, contact,
friction_state, contact_mode, robot_markers and /clock, plus /tf derived from odom. Log
and publish times are the sim time, so a rerun gives the same messages. Run::

    python bags/make_sample.py                  # writes bags/default_10s (replaces it)
    python -m vibro_ros.recording.sample OUT --seconds 10 --scenario config/default.yaml
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Sequence

from rclpy.qos import QoSProfile

from vibro_ros.config import load_scenario
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.stepper import Stepper
from vibro_ros.recording.recorder import SimRecorder
from vibro_ros.ros import convert

REPO = Path(__file__).resolve().parents[2]
DEFAULT_SCENARIO = REPO / "config" / "default.yaml"
DEFAULT_OUTPUT = REPO / "bags" / "default_10s"
SECONDS = 10.0


def make_sample(output: str | Path, seconds: float = SECONDS, scenario: str | Path = DEFAULT_SCENARIO,
                overwrite: bool = False) -> dict[str, int]:
    """Write the sample bag; returns the messages per topic."""
    sc = load_scenario(scenario)
    rate, publish_rate = sc.settings.physics_rate, sc.settings.publish_rate
    stepper = Stepper(sc.params, period=1.0 / rate)
    geometry = rest_geometry(sc.params)
    odom_frame, base_frame = convert.frame_names("/")
    qos = {topic: QoSProfile(depth=10) for topic in
           ("odom", "contact", "friction_state", "contact_mode", "robot_markers", "/clock")}
    recorder = SimRecorder(output, overwrite=overwrite, background=False, qos=qos,
                           custom_data={"recorded_by": "vibro_ros.recording.sample",
                                        "scenario": Path(scenario).name})
    recorder.open()
    state = stepper.state
    messages = {
        "odom": convert.odometry(state, 0, geometry, None, odom_frame, base_frame),
        "contact": convert.contact(state, 0, None, odom_frame),
        "friction_state": convert.friction_state(state, 0),
        "contact_mode": convert.contact_mode(state),
        "robot_markers": convert.markers(state, 0, geometry, None, odom_frame),
        "/clock": convert.clock(0),
    }
    try:
        steps, index = round(seconds * rate), 1
        next_publish = math.ceil(index * rate / publish_rate - 1e-9)
        for step in range(1, steps + 1):
            state = stepper.step((0.0, 0.0), record=step == next_publish)
            if step != next_publish:
                continue
            stamp = round(step * 1e9 / rate)
            convert.odometry(state, stamp, geometry, messages["odom"], odom_frame, base_frame)
            convert.contact(state, stamp, messages["contact"], odom_frame)
            convert.friction_state(state, stamp, messages["friction_state"])
            convert.contact_mode(state, messages["contact_mode"])
            convert.markers(state, stamp, geometry, messages["robot_markers"], odom_frame)
            convert.clock(stamp, messages["/clock"])
            recorder.write_state(state, stamp, messages)
            index += 1
            next_publish = math.ceil(index * rate / publish_rate - 1e-9)
    finally:
        recorder.close()
    return recorder.written()


def main(args: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("output", nargs="?", default=str(DEFAULT_OUTPUT), help="bag directory to (re)write")
    parser.add_argument("--seconds", type=float, default=SECONDS, help="sim time to record")
    parser.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario file")
    options = parser.parse_args(sys.argv[1:] if args is None else list(args))
    counts = make_sample(options.output, options.seconds, options.scenario, overwrite=True)
    size = sum(f.stat().st_size for f in Path(options.output).iterdir())
    print(f"{options.output}: {sum(counts.values())} messages, {size / 1e6:.2f} MB "
          f"({', '.join(f'{t} {n}' for t, n in counts.items())})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
