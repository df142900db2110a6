"""Speed-control benchmark: the speed controller's acceptance run over ROS at real-time factor 1.

Writes docs/img/speed_control.png and the ``speed-control`` section of docs/speed_control.md
(``--no-write``: print only). Run::

    python bench/bench_speed_control.py                 # about 3 minutes
    python bench/bench_speed_control.py --segment 6 --no-write
    python bench/bench_speed_control.py --exciter unbalanced    # about 8 minutes

``--exciter unbalanced`` runs config/unbalanced.yaml's rotors instead (bench/speed_rotors.py:
its own cases, section ``speed-control-unbalanced`` and figure).

The default scenario's speed map is computed once here (the function the node calls at start,
timed) and saved as CSV. Then, for the map's friction and for the sim's mu_s and mu_k 20 %
below and above it, the installed ``sim`` (real-time factor 1) and ``speed_controller``
(``use_sim_time``, loading the CSV) run as subprocesses in the namespace /robot1; this
process publishes the target steps 0 -> 0.10 -> 0.20 -> 0.05 -> 0 m/s on cmd_vel (every 0.05 s
of sim time, ``--segment`` s per step), then 0.10 m/s and silence (the command timeout), and
records odom, the feet (friction_state) and both nodes' diagnostics.

Per step it judges, with the offline evaluator (vibro_ros.control.judge), the measured speed
(odom over the loop's window of whole excitation periods; for a target of 0 over one period of
the slow mode, on which the body sways on its stuck feet) against +-10 % of the target (for
0: 10 % of the smallest target), within 3 s of the step (friction off: 5 s); and it reports
the mean speed from that limit to the next step.
"""

from __future__ import annotations

import argparse
import bisect
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
from vibro_ros.testing.isolation import script_domain  # noqa: E402

DOMAIN_ID, DOMAIN_LOCK = script_domain()   # a domain no test holds, for this run

import rclpy  # noqa: E402  (after the environment is set)
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Twist  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

import numpy as np  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from vibro_ros.config import load_scenario  # noqa: E402
from vibro_ros.control import Planner, SpeedLoop, judge  # noqa: E402
from vibro_ros.control.schedule import step_of  # noqa: E402
from tools.reporting import machine_info, write_section  # noqa: E402
from vibro_ros.ros.speed_controller import compute_speed_map  # noqa: E402

STEPS = (0.0, 0.10, 0.20, 0.05, 0.0)    # [m/s]
TOLERANCE = 0.10
ZERO_TOLERANCE = TOLERANCE * min(v for v in STEPS if v > 0)
CASES = (("map's friction", 1.0, 3.0), ("friction -20 %", 0.8, 5.0),
         ("friction +20 %", 1.2, 5.0))   # (label, mu factor, settle [s])
NAMESPACE = "/robot1"
COMMAND_PERIOD = 0.05                    # [s] sim time
TIMEOUT_RUN = 3.0                        # [s] at 0.10 m/s before the teleop goes silent
SILENCE = 3.0                            # [s] after it; measured over its last 1.5 s
START_TIMEOUT = 60.0                     # [s] wall
COMMAND_TIMEOUT = 0.5                    # [s] the controller's default


def within(target: float, mean: float) -> bool:
    return abs(mean - target) <= (TOLERANCE * target if target else ZERO_TOLERANCE)


class Bench(Node):
    """cmd_vel from a schedule on sim time; odom and diagnostics recorded."""

    def __init__(self) -> None:
        super().__init__("bench_speed_control", namespace=NAMESPACE,
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.odom: list[tuple[float, float]] = []
        self.feet: list[tuple[float, float]] = []       # (t, feet position [m])
        self.gaits: list[tuple[float, float, float]] = []   # (t, x_amplitude, omega)
        self.rotor: list[tuple[float, float]] = []   # (t, rotor speed command [rad/s])
        self.controller: dict[str, str] = {}
        self.sim: dict[str, str] = {}
        self.speed: float | None = None
        self.sent: list[float] = []       # sim times [s] of the cmd_vel sent
        self.pub = self.create_publisher(Twist, "cmd_vel", 10)
        self.create_subscription(Odometry, "odom", self.odom_callback, 100)
        self.create_subscription(JointState, "friction_state", self.feet_callback, 100)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics_callback, 10)
        self.create_subscription(Float64MultiArray, "commands", self.rotor_callback, 100)
        self.create_timer(COMMAND_PERIOD, self.tick)

    def rotor_callback(self, msg: Float64MultiArray) -> None:
        self.rotor.append((self.now(), float(msg.data[0])))

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def tick(self) -> None:
        if self.speed is not None:
            msg = Twist()
            msg.linear.x = self.speed
            self.pub.publish(msg)
            self.sent.append(self.now())

    def odom_callback(self, msg: Odometry) -> None:
        self.odom.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                          msg.pose.pose.position.x))

    def feet_callback(self, msg: JointState) -> None:
        self.feet.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                          msg.position[0]))

    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name.endswith(": speed control"):
                self.controller = values
                if "excitation.x.amplitude" in values:
                        self.gaits.append((self.now(), float(values["excitation.x.amplitude"]),
                                       float(values["excitation.x.omega"])))
            elif status.name.endswith(": simulation"):
                self.sim = values

    def mean_speed(self, t0: float, t1: float, feet: bool = False) -> float:
        """Mean speed [m/s] of the body (odom) or the feet between the samples nearest
        inside [t0, t1]."""
        series = self.feet if feet else self.odom
        times = [t for t, _ in series]
        i, j = bisect.bisect_left(times, t0), bisect.bisect_right(times, t1) - 1
        (ta, xa), (tb, xb) = series[i], series[j]
        return (xb - xa) / (tb - ta)


def windowed(odom: list[tuple[float, float]], window: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, mean speed over the ``window`` [s] before t) at every odom sample a window in."""
    t, x = np.array(odom).T
    keep = t >= t[0] + window
    back = np.interp(t[keep] - window, t, x)
    return t[keep], (x[keep] - back) / window


def spin_for(executor, node: Bench, seconds: float) -> None:
    """Spin until ``seconds`` of sim time have passed."""
    end = node.now() + seconds
    while node.now() < end:
        executor.spin_once(timeout_sec=0.05)


def friction(scenario: Path, factor: float) -> dict[str, str]:
    """The sim's parameter overrides for its friction ``factor`` times the scenario's."""
    params = load_scenario(scenario).params
    return {"mu_s": repr(params.mu_s * factor), "mu_k": repr(params.mu_k * factor)}


def run_case(scenario: Path, csv: Path, overrides: dict[str, str], settle: float,
             segment: float, log: Path, steps=STEPS, controller_args: dict[str, str] = {}) -> dict:
    """One case: the sim (``overrides``: its ROS parameters) and the controller
    (``controller_args``: its parameters besides the map) as processes, the program ``steps``
    (targets [m/s], ``segment`` [s] each), then the command timeout."""
    bin_dir = Path(sys.executable).parent
    ros = ["-r", f"__ns:={NAMESPACE}"]
    sim = [str(bin_dir / "vibro-sim"), "--ros-args", "--params-file", str(scenario),
           *(a for k, v in overrides.items() for a in ("-p", f"{k}:={v}")),
           "-p", "status_period:=0.0", "-p", "real_time_factor:=1.0", *ros]
    controller = [str(bin_dir / "vibro-speed-controller"), "--ros-args", "-p", "use_sim_time:=true",
                  "-p", f"speed_map:={csv}", "-p", "diagnostics_rate:=10.0",
                  *(a for k, v in controller_args.items() for a in ("-p", f"{k}:={v}")), *ros]
    rclpy.init()
    node, procs = Bench(), []
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        with open(log, "w") as out:
            procs = [subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
                     for cmd in (sim, controller)]
        deadline = time.monotonic() + START_TIMEOUT
        while not (node.controller.get("sim_ready") == "True" and node.odom
                   and node.pub.get_subscription_count()):
            if time.monotonic() > deadline or any(p.poll() is not None for p in procs):
                raise RuntimeError(f"sim and controller did not come up (see {log})")
            executor.spin_once(timeout_sec=0.1)
        start, rows = node.now(), []
        for k, target in enumerate(steps):
            node.speed = target
            spin_for(executor, node, segment)
            t_step = start + k * segment
            mean = node.mean_speed(t_step + settle, t_step + segment, feet=target == 0.0)
            rows.append({"start": t_step, "target": target, "mean": mean,
                         "amplitude": float(node.controller.get("excitation.x.amplitude", "nan")),
                         "rotor": float(node.controller.get("rotor_speed_command", "nan")),
                         "saturated": node.controller["saturated"]})
        node.speed = 0.10
        spin_for(executor, node, TIMEOUT_RUN)
        node.speed, silent = None, node.now()
        spin_for(executor, node, SILENCE)
        stopped = node.mean_speed(silent + SILENCE / 2, silent + SILENCE, feet=True)
        spin_for(executor, node, 0.3)   # a last diagnostics report of both
        return {"rows": rows, "stopped": stopped, "start": start, "end": start + len(steps) * segment,
                "settle": settle, "odom": list(node.odom), "feet": list(node.feet),
                "gaits": list(node.gaits), "rotor": list(node.rotor), "failures": int(node.sim.get("model_failures", -1)),
                "timeouts": int(node.controller["command_timeouts"]),
                "refused": int(node.controller["parameter_sets_refused"]),
                "gap": float(np.max(np.diff(node.sent))),
                "rtf": float(node.sim.get("real_time_factor_total", "nan")),
                "twin": {k: v for k, v in node.controller.items() if k.startswith("twin_")}}
    finally:
        for proc in procs:
            proc.send_signal(signal.SIGINT)
        for proc in procs:
            proc.wait(timeout=30)
        node.destroy_node()
        rclpy.shutdown()


def judged(res: dict, window: float, stop_window: float) -> list:
    """The run's steps judged by vibro_ros.control.judge on the measured speed: over
    ``window`` [s] while the target moves the robot, over ``stop_window`` [s] while it is 0."""
    t, moving = windowed(res["odom"], window)
    t0, still = windowed(res["odom"], stop_window)
    steps = [(row["start"], row["target"]) for row in res["rows"]]
    targets = np.array([row["target"] for row in res["rows"]])
    which = step_of(steps, t)   # the step judge counts each sample to (its window too)
    measured = np.where(targets[which] == 0.0, np.interp(t, t0, still), moving)
    res["measured"] = (t, measured)
    return judge(t, measured, steps, res["end"], limit=res["settle"])


def plot(results: dict, segment: float, window: float, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_v, ax_a) = plt.subplots(2, 1, figsize=(9, 6), sharex=True,
                                     gridspec_kw={"height_ratios": [2, 1]})
    for label, res in results.items():
        t, measured = res["measured"]
        ax_v.plot(t - res["start"], measured, lw=1, label=label)
        ax_a.step([t - res["start"] for t, _, _ in res["gaits"]], [a for _, a, _ in res["gaits"]],
                  where="post", lw=1, label=label)
    edges = [k * segment for k in range(len(STEPS) + 1)]
    target_t = [t for k in range(len(STEPS)) for t in (edges[k], edges[k + 1])]
    target_v = [v for v in STEPS for _ in (0, 1)]
    ax_v.plot(target_t, target_v, "k--", lw=1, label="target")
    ax_v.set_ylabel(f"measured speed [m/s] ({window:.3f} s windows)")
    ax_a.set_ylabel("excitation.x.amplitude [N]")
    ax_a.set_xlabel("sim time since the first step [s] (then 0.10 m/s and silence: the timeout)")
    ax_v.legend(loc="upper right", fontsize=8)
    ax_v.grid(alpha=0.3)
    ax_a.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def report(results: dict, verdicts: dict, speed_map, window: float, stop_window: float,
           segment: float, image: str) -> str:
    lines = ["## Acceptance run over ROS (bench)", "",
             f"`python bench/bench_speed_control.py --segment {segment:g}`: the sim at real-time "
             "factor 1 and `speed_controller` (use_sim_time, namespace /robot1) as processes, "
             f"{segment:g} s per step; machine: {machine_info()}. The default scenario's map "
             f"({len(speed_map)} gaits, the node's default) took {speed_map.wall_time:.1f} s to "
             "compute here. Measured speed: odom over "
             f"{window:.3f} s (whole excitation periods; for a target of 0 over {stop_window:.3f} "
             "s, one period of the slow mode), judged as the offline loop is "
             "(`vibro_ros.control.judge`); the mean is over the step from the limit on (for 0: "
             "of the feet).", "",
             f"![speed steps over ROS]({image})", "",
             "| sim friction / map's | limit [s] | target [m/s] | in the band after [s] | "
             "worst after the limit [mm/s] | mean from the limit [m/s] | excitation.x.amplitude [N] | "
             "verdict |", "|---|---:|---:|---:|---:|---:|---:|---|"]
    for (label, factor, settle), res in zip(CASES, results.values()):
        for row, v in zip(res["rows"], verdicts[label]):
            lines.append(f"| {factor:g} | {settle:g} | {row['target']:.2f} | "
                         f"{v.settled_after:.2f} | {1000 * v.worst:.1f} | {row['mean']:.4f} | "
                         f"{row['amplitude']:.1f} | {'meets' if v.meets else 'misses'} |")
    lines.append("")
    total = sum(len(v) for v in verdicts.values())
    met = sum(v.meets for vs in verdicts.values() for v in vs)
    means = sum(within(r["target"], r["mean"]) for res in results.values() for r in res["rows"])
    lines.append(f"{met} of {total} steps meet their limit"
                 + ("." if met == total else "; the others **miss**.")
                 + f" The mean from the limit on is within ±10 % on {means} of {total} steps.")
    lines.append("")
    for (label, _, _), res in zip(CASES, results.values()):
        stopped = abs(res["stopped"]) <= ZERO_TOLERANCE
        if res["timeouts"] == 1:
            timeouts = "1 timeout: the final silence"
        else:
            timeouts = (f"{res['timeouts']} timeouts: besides the final silence, gaps in this "
                        f"process's cmd_vel, the longest {res['gap']:.2f} s of sim time against "
                        f"the command_timeout of {COMMAND_TIMEOUT:g} s")
        lines.append(
            f"- {label}: the command timeout {'stops' if stopped else '**does not stop**'} "
            f"the robot (feet {1000 * res['stopped']:+.2f} mm/s {SILENCE / 2:g} to {SILENCE:g} "
            f"s after the last cmd_vel; {timeouts}); model failures {res['failures']}, "
            f"excitation changes refused {res['refused']}, achieved real-time factor "
            f"{res['rtf']:.3f}.")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exciter", choices=("force", "unbalanced"), default="force",
                        help="the ideal generator (config/default.yaml) or the unbalanced "
                             "rotors (config/unbalanced.yaml, bench/speed_rotors.py)")
    parser.add_argument("--segment", type=float, default=8.0, help="sim seconds per step")
    parser.add_argument("--scenario", type=Path, default=None)
    parser.add_argument("--output", type=Path, default=REPO / "docs" / "speed_control.md")
    parser.add_argument("--image", type=Path, default=None)
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    if args.exciter == "unbalanced":
        from speed_rotors import main as rotors_main
        return rotors_main(args, sys.modules[__name__])
    args.scenario = args.scenario or REPO / "config" / "default.yaml"
    args.image = args.image or REPO / "docs" / "img" / "speed_control.png"
    longest = max(settle for _, _, settle in CASES)
    if not args.segment > longest + 0.5:
        parser.error(f"--segment must exceed the longest limit {longest:g} s by 0.5 s, got "
                     f"{args.segment:g}")
    speed_map = compute_speed_map(load_scenario(args.scenario))
    loop = SpeedLoop(Planner(speed_map))
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "speed_map.csv"
        speed_map.save(csv)
        for label, factor, settle in CASES:
            print(f"bench_speed_control: {label} ...", flush=True)
            log = Path(tmp) / "nodes.log"
            try:
                results[label] = run_case(args.scenario, csv, friction(args.scenario, factor),
                                          settle, args.segment, log)
            except RuntimeError:
                print(log.read_text(), file=sys.stderr)
                raise
    verdicts = {label: judged(res, loop.window, loop.stop_window)
                for label, res in results.items()}
    image = args.image if not args.no_write else Path(tempfile.gettempdir()) / args.image.name
    plot(results, args.segment, loop.window, image)
    body = report(results, verdicts, speed_map, loop.window, loop.stop_window, args.segment,
                  os.path.relpath(args.image, args.output.parent))
    print(body)
    if not args.no_write:
        write_section(args.output, "speed-control", body, title="# Speed control")
        print(f"bench_speed_control: wrote {args.image} and the 'speed-control' section of "
              f"{args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
