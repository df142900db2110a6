"""The robot's sensors over ROS, through the lockstep harness: the imu topic as a driver
would publish it (REP-145, covariances from the noise model, frame imu_link), the encoder
in joint_states, the tracked pose, the faults (parameters, diagnostics, the bag), and the
same seed giving the same bag bit for bit (read back with mcap and rosbags, not vibro_ros)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mcap.reader import make_reader
from rclpy.parameter import Parameter
from rosbags.rosbag2 import Reader as RosbagsReader

from vibro_ros.exceptions import ConfigError
from vibro_ros.ros.sim_node import VibroSim
from vibro_ros.sensors.params import DEFAULT_SENSORS
from vibro_ros.testing.sensors import fault_parameters, inject_fault, read_sensors

ALL_ON = {"sensors.tracked_pose.enabled": True}
EXECUTOR = "single"      # rclpy's SingleThreadedExecutor (the harness runs both in the same order)
STATE_TOPICS = ("/odom", "/imu", "/joint_states", "/tracked_pose", "/contact", "/tf", "/clock")


def mcap_messages(bag) -> list[tuple[str, int, bytes]]:
    """(topic, log time [ns], CDR bytes) of every message, read with the mcap library."""
    out = []
    for path in sorted(bag.glob("*.mcap")):
        with open(path, "rb") as stream:
            for _, channel, message in make_reader(stream, validate_crcs=True).iter_messages(
                    log_time_order=True):
                out.append((channel.topic, message.log_time, bytes(message.data)))
    return out


def test_imu_follows_rep_145_with_covariances_from_the_noise_model(vibro_sim_factory):
    sim = vibro_sim_factory(executor=EXECUTOR, params=ALL_ON, bag=False)
    sensors = read_sensors(sim)
    imu_msgs = []
    sensors.create_subscription(type(sim.node.sensors.messages["imu"]), "imu", imu_msgs.append, 1000)
    sim.advance(1.0)
    assert len(sensors.imu) == 200                        # 200 Hz of sim time
    assert [s.t for s in sensors.imu] == pytest.approx([k / 200 for k in range(1, 201)], abs=1e-9)
    msg = imu_msgs[-1]
    assert msg.header.frame_id == "imu_link"
    assert msg.orientation_covariance[0] == -1.0         # REP-145: no orientation
    n = DEFAULT_SENSORS.imu
    accel = n.accel.noise_density ** 2 * n.rate + n.accel.resolution ** 2 / 12
    gyro = n.gyro.noise_density ** 2 * n.rate + n.gyro.resolution ** 2 / 12
    assert list(msg.linear_acceleration_covariance) == pytest.approx([accel, 0, 0, 0, accel, 0, 0, 0, accel])
    assert list(msg.angular_velocity_covariance) == pytest.approx([gyro, 0, 0, 0, gyro, 0, 0, 0, gyro])
    # walking: the specific force swings around g, the gyro reads its bias and noise
    z = np.array([s.accel[2] for s in sensors.imu])
    assert z.mean() == pytest.approx(9.81 + n.accel.bias[2], abs=0.3) and np.ptp(z) > 5.0
    w = np.array([s.gyro for s in sensors.imu])
    assert w.mean(axis=0) == pytest.approx(n.gyro.bias, abs=4 * math.sqrt(gyro / 200) + 1e-3)
    # the encoder (joint_states) and the tracked pose, each at its rate
    assert len(sensors.encoder) == 200 and sensors.encoder[-1].names == ("exciter_rotor",)
    assert sensors.encoder[-1].speeds[0] == pytest.approx(30.0, abs=1.0)
    assert len(sensors.poses) == 99                       # 100 Hz, 10 ms behind
    assert sensors.poses[-1].position[0] == pytest.approx(sim.odom.x, abs=0.01)


def test_noise_and_seeds_are_parameters(vibro_sim_factory):
    quiet = {f"sensors.imu.{kind}.{name}": 0.0 for kind in ("accel", "gyro")
             for name in ("noise_density", "bias_instability", "bias_random_walk", "bias.x",
                          "bias.y", "bias.z", "resolution")}
    sim = vibro_sim_factory(executor=EXECUTOR, params=quiet, bag=False)
    sensors = read_sensors(sim)
    sim.advance(0.2)
    # an ideal IMU reads the model's acceleration minus gravity exactly
    state = sim.node.loop.last_state
    assert sensors.imu[-1].accel == (state.ax, 0.0, state.ay + 9.81)
    assert sensors.imu[-1].gyro == (0.0, 0.0, 0.0)


def test_sensors_switch_off_and_bad_values_are_refused(vibro_sim_factory, ros_context):
    sim = vibro_sim_factory(executor=EXECUTOR, params={"sensors.imu.enabled": False, "sensors.encoder.enabled": False},
                            bag=False)
    sensors = read_sensors(sim)
    sim.advance(0.2)
    assert not sensors.imu and not sensors.encoder
    with pytest.raises(ConfigError, match=r"sensors.imu.accel.noise_density.*-1.0"):
        VibroSim(context=ros_context, run_timer=False, parameter_overrides=[
            Parameter("sensors.imu.accel.noise_density", value=-1.0)])
    result = sim.node.set_parameters([Parameter("sensors.faults.dropout.sensor", value="gps")])
    assert not result[0].successful and "one of" in result[0].reason
    result = sim.node.set_parameters([Parameter("sensors.imu.rate", value=100.0)])
    assert not result[0].successful and "read-only" in result[0].reason


def test_faults_on_demand_are_seen_in_diagnostics_and_in_the_bag(vibro_sim_factory):
    sim = vibro_sim_factory(executor=EXECUTOR, params=ALL_ON, bag=True)
    bag = sim.bag
    sensors = read_sensors(sim)
    sim.advance(0.5)
    inject_fault(sim, "dropout", sensor="imu", duration=0.25)
    inject_fault(sim, "latency_spike", sensor="tracked_pose", start=1.0, duration=0.2, latency=0.3)
    inject_fault(sim, "stuck_rotor", start=1.5, duration=0.3)
    sim.advance(1.5)
    imu_times = [s.t for s in sensors.imu]
    # from now (step 500, already sampled) for 0.25 s: the 49 samples after it are lost
    assert not [t for t in imu_times if 0.5 < t < 0.75] and len(imu_times) == 400 - 49
    stuck = [e.speeds[0] for e in sensors.encoder if 1.52 <= e.t < 1.8]
    assert stuck and max(map(abs, stuck)) < 1.0            # the rotor stands
    started = sensors.faults_reported()
    assert any("imu drops out" in t for t in started)
    assert any("tracked_pose +0.3 s latency" in t for t in started)
    assert any("exciter rotor stuck" in t for t in started)
    sim.close()
    messages = mcap_messages(bag)
    diagnostics = [data for topic, _, data in messages if topic == "/diagnostics"]
    assert any(b"imu drops out" in d for d in diagnostics)
    assert any(b"exciter rotor stuck" in d for d in diagnostics)
    # the delayed poses: logged 0.31 s after they were measured (their stamps)
    from rclpy.serialization import deserialize_message
    from geometry_msgs.msg import PoseWithCovarianceStamped
    delays = []
    for topic, log_time, data in messages:
        if topic == "/tracked_pose":
            stamp = deserialize_message(data[:], PoseWithCovarianceStamped).header.stamp
            delays.append((stamp.sec + 1e-9 * stamp.nanosec, log_time * 1e-9))
    late = [log - t for t, log in delays if 1.0 <= t < 1.2]
    assert late and late == pytest.approx([0.31] * len(late), abs=1e-6)


def test_a_stuck_rotor_stops_the_generator(vibro_sim_factory):
    sim = vibro_sim_factory(executor=EXECUTOR, params={"sensors.faults.stuck_rotor.start": 0.5,
                                    "sensors.faults.stuck_rotor.duration": 0.5}, bag=False)
    sim.advance(0.7)
    assert sim.node.stepper.params.excitation.x.amplitude == 0.0
    assert sim.node.loop.last_state.applied_force == (0.0, 0.0)
    sim.advance(0.4)
    assert sim.node.stepper.params.excitation.x.amplitude == 100.0
    # a parameter change while stuck waits for the rotor to come free
    inject_fault(sim, "stuck_rotor", duration=0.2)
    sim.node.set_parameters([Parameter("excitation.x.amplitude", value=50.0)])
    assert sim.node.stepper.params.excitation.x.amplitude == 0.0
    sim.advance(0.3)
    assert sim.node.stepper.params.excitation.x.amplitude == 50.0


def test_the_same_seed_gives_the_same_bag_bit_for_bit(vibro_sim_factory):
    """Every message of every topic but /diagnostics (whose reports carry wall and CPU time)
    is the same, bytes and log times; another seed changes the sensors and nothing else."""
    runs, bags = {}, {}
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        sim = vibro_sim_factory(executor=EXECUTOR, params={**ALL_ON, "sensors.seed": seed}, bag=True)
        sim.advance(1.0)
        sim.close()
        bags[name] = sim.bag
        runs[name] = [m for m in mcap_messages(sim.bag) if m[0] != "/diagnostics"]
    assert {topic for topic, _, _ in runs["a"]} >= set(STATE_TOPICS)
    assert runs["a"] == runs["b"]
    with RosbagsReader(bags["a"]) as reader:             # rosbags reads the same bag
        imu = [c for c in reader.connections if c.topic == "/imu"]
        assert imu and imu[0].msgtype == "sensor_msgs/msg/Imu"
        assert sum(1 for _ in reader.messages(connections=imu)) == 200
    differ = {topic for (topic, _, x), (_, _, y) in zip(runs["a"], runs["c"]) if x != y}
    assert differ == {"/imu", "/joint_states", "/tracked_pose"}


def test_setting_a_fault_again_fires_it_again(vibro_sim_factory):
    sim = vibro_sim_factory(executor=EXECUTOR, bag=False)
    sensors = read_sensors(sim)
    inject_fault(sim, "dropout", sensor="imu", duration=0.1)
    sim.advance(0.3)
    inject_fault(sim, "dropout", sensor="imu", duration=0.1)   # the same values, from now
    sim.advance(0.3)
    samples = [round(s.t * 200) for s in sensors.imu]          # sample numbers, 200 Hz
    assert not [k for k in samples if 0 < k < 20 or 60 < k < 80]
    assert len(samples) == 120 - 2 * 19 and sensors.faults_reported().count(
        "imu drops out until sim time 0.400 s") == 1


def test_the_unbalanced_exciters_rotors_have_an_encoder_each(vibro_sim_factory, config_dir):
    sim = vibro_sim_factory(executor=EXECUTOR, scenario=config_dir / "unbalanced.yaml", bag=False)
    sensors = read_sensors(sim)
    sim.advance(2.0)
    last = sensors.encoder[-1]
    assert last.names == ("exciter_rotor1", "exciter_rotor2")
    state = sim.node.loop.last_state
    assert last.speeds == pytest.approx(state.rotor_speed, abs=0.5)
    # a stuck rotor: the rotors stop at once, where they stand, and a command meanwhile waits
    inject_fault(sim, "stuck_rotor", duration=0.5)
    sim.advance(0.01)
    assert sim.node.loop.last_state.rotor_speed == (0.0, 0.0)
    angles = sim.node.loop.last_state.rotor_angle
    sim.node.loop.hold_rotors((40.0,), 10.0)          # as a `commands` message does
    sim.advance(0.3)
    state = sim.node.loop.last_state
    assert state.rotor_speed == (0.0, 0.0) and state.rotor_angle == angles
    assert max(abs(e.speeds[0]) for e in sensors.encoder if e.t > 2.03) < 1.0
    sim.advance(0.5)          # free from 2.5 s: the motor spins them up towards the held 40
    assert 25.0 < sim.node.loop.last_state.rotor_speed[0] < 40.0


@pytest.mark.vibro_sim(params=fault_parameters("dropout", sensor="imu", start=1.0, duration=0.5),
                       bag=False)
def test_the_sensors_of_a_sim_process(vibro_sim_process):
    """The sim in its own process (as a user runs it): the IMU read over DDS, a dropout
    scheduled in sim time from the params."""
    sensors = read_sensors(vibro_sim_process)
    vibro_sim_process.advance(2.0)
    stamps = np.array([s.t for s in sensors.imu])
    # on the 200 Hz grid of sim time (a subscriber in another process may miss a sample under
    # load: the sim's topics are keep-last 10)
    assert len(stamps) > 100 and np.allclose(stamps * 200, np.round(stamps * 200), atol=1e-6)
    assert not [t for t in stamps if 1.0 < t < 1.5] and stamps.max() > 1.6
