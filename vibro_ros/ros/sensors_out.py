"""The robot's own sensors on ROS: ``imu`` (sensor_msgs/Imu, frame ``imu_link``), the exciter
rotor's encoder on ``joint_states`` (its own JointState messages, at the encoder's rate)
and ``tracked_pose`` (geometry_msgs/PoseWithCovarianceStamped), each at its own rate and
latency from :class:`~vibro_ros.sensors.suite.SensorSuite`; the injected faults, with an
event on /diagnostics at each fault's start and end, and the stuck rotor applied to the
model (the generator's amplitudes are zero while it lasts).

The stepping loop calls :meth:`SensorOutputs.at` whenever the step count reaches
:attr:`next_step`; messages are published as CDR bytes and recorded with the sim's recorder
(header stamp: when the sample was taken; bag log time: when it was delivered).
"""

from __future__ import annotations

import dataclasses

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseWithCovarianceStamped
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from vibro_ros.exceptions import RecordingError
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.state import State
from vibro_ros.model.stepper import Stepper
from vibro_ros.messages.cdr import CdrEncoders
from vibro_ros.ros import convert
from vibro_ros.ros.outputs import QOS
from vibro_ros.ros.robot_model import IMU_LINK, Frames
from vibro_ros.sensors.params import SensorParams
from vibro_ros.sensors.suite import SensorSuite

TOPICS = {"imu": ("imu", Imu), "encoder": ("joint_states", JointState),
          "tracked_pose": ("tracked_pose", PoseWithCovarianceStamped)}
DIAGNOSTICS_TOPIC = "/diagnostics"


def jammed_excitation(excitation: Excitation) -> Excitation:
    """The generator with its rotor stuck: no oscillating force (the offsets are no rotor's)."""
    return dataclasses.replace(excitation, **{
        axis: dataclasses.replace(getattr(excitation, axis), amplitude=0.0) for axis in "xy"})


class SensorOutputs:
    """Publishes the sensors of ``sensors`` for ``node`` (see the module docstring).

    ``outputs`` (the sim's SimOutputs, set after it exists) lends its recorder; ``stepper``
    takes the stuck rotor's excitation."""

    def __init__(self, node: Node, sensors: SensorParams, params: Params, physics_rate: float,
                 frames: Frames, stepper: Stepper, diagnostics_publisher) -> None:
        self.node = node
        self.stepper = stepper
        self.ns_per_step = 1e9 / physics_rate
        self.suite = SensorSuite(sensors, params, physics_rate)
        self._outputs = None
        self._diagnostics = diagnostics_publisher
        self.commanded_excitation = params.excitation
        self._jammed = False
        self._unbalanced = params.excitation.model == "unbalanced"
        self._held_rotors: tuple[float, ...] | float = ()
        self._active: dict[str, str] = {}
        self.publishers = {name: node.create_publisher(cls, topic, QOS)
                           for name, (topic, cls) in TOPICS.items() if name in self.suite.devices}
        self.messages = {name: self._message(name, frames) for name in self.publishers}
        cdr = CdrEncoders()
        self.encoders = {name: cdr.encoder(type(msg), rclpy=True)
                         for name, msg in self.messages.items()}
        self.status_name = f"{node.get_fully_qualified_name()}: sensors"

    def _message(self, name: str, frames: Frames):
        suite = self.suite
        if name == "imu":
            msg = Imu()
            msg.header.frame_id = frames.link(IMU_LINK)
            # REP-145: no orientation estimate.
            msg.orientation_covariance[0] = -1.0
            accel, gyro = suite.devices["imu"].covariances()
            for i in (0, 4, 8):
                msg.linear_acceleration_covariance[i] = accel
                msg.angular_velocity_covariance[i] = gyro
            return msg
        if name == "encoder":
            joints = suite.encoder_joints
            return JointState(name=list(joints), position=[0.0] * len(joints),
                              velocity=[0.0] * len(joints))
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = frames.odom
        position, orientation = suite.devices["tracked_pose"].covariance()
        for i in range(6):
            msg.pose.covariance[7 * i] = position if i < 3 else orientation
        return msg

    @property
    def outputs(self):
        """The sim's SimOutputs: its recorder records the samples, its ``tap`` (the live
        view) gets them too; it learns their topics' types (``sensor_types``)."""
        return self._outputs

    @outputs.setter
    def outputs(self, outputs) -> None:
        self._outputs = outputs
        outputs.sensor_types = {TOPICS[name][0]: TOPICS[name][1] for name in self.publishers}

    # ------------------------------------------------------------------ stepping
    @property
    def next_step(self) -> int:
        return self.suite.next_step

    def at(self, step: int, state: State) -> None:
        """Sample, deliver, and apply or lift the stuck rotor at step ``step``."""
        for delivery in self.suite.at(step, state):
            self._publish(delivery, step)
        self._faults_changed(step)

    def _publish(self, delivery, step: int) -> None:
        name, msg = delivery.sensor, self.messages[delivery.sensor]
        convert.to_stamp(round(delivery.stamp * self.ns_per_step), msg.header.stamp)
        if name == "imu":
            force, rate = delivery.data
            a, w = msg.linear_acceleration, msg.angular_velocity
            a.x, a.y, a.z = float(force[0]), float(force[1]), float(force[2])
            w.x, w.y, w.z = float(rate[0]), float(rate[1]), float(rate[2])
        elif name == "encoder":
            _, positions, speeds = delivery.data
            for i, (q, v) in enumerate(zip(positions, speeds)):
                msg.position[i], msg.velocity[i] = q, v
        else:
            x, y, z, qx, qy, qz, qw = delivery.data
            pose = msg.pose.pose
            pose.position.x, pose.position.y, pose.position.z = x, y, z
            q = pose.orientation
            q.x, q.y, q.z, q.w = qx, qy, qz, qw
        topic = TOPICS[name][0]
        recorder = self.outputs.recorder if self.outputs is not None else None
        if recorder is not None:
            try:
                data = recorder.encode(topic, msg)
                recorder.write_encoded(round(step * self.ns_per_step), {topic: data})
            except RecordingError as exc:
                self.outputs._stop_recording(exc)
                data = self.encoders[name](msg)
        else:
            data = self.encoders[name](msg)
        self.publishers[name].publish(data)
        tap = self.outputs.tap if self.outputs is not None else None
        if tap is not None:
            tap(round(step * self.ns_per_step), {topic: data})

    # ------------------------------------------------------------------ faults
    def set_sensors(self, sensors: SensorParams, step: int, names) -> None:
        """Parameters ``names`` changed at step ``step``: the faults they name are armed anew
        (from the set values: a start < 0 is now), the others stay as they are."""
        kinds = {name.split(".")[2] for name in names if name.startswith("sensors.faults.")}
        self.suite.set_faults(sensors, step, kinds)
        self._faults_changed(step)

    def command_excitation(self, excitation: Excitation) -> None:
        """The exciter the parameters command (applied unless the rotor is stuck)."""
        self.commanded_excitation = excitation
        self.suite.set_excitation(excitation)
        if self._unbalanced:
            self.stepper.set_excitation(excitation)
            if self._jammed:
                self._stop_rotors()
        else:
            self.stepper.set_excitation(jammed_excitation(excitation) if self._jammed
                                        else excitation)

    @property
    def rotors_stuck(self) -> bool:
        """Whether the unbalanced exciter's rotors are jammed now."""
        return self._jammed and self._unbalanced

    def hold_rotor_command(self, speeds) -> None:
        """A rotor speed command that came while the rotors are stuck: applied when they free."""
        self._held_rotors = speeds

    def after_reset(self) -> None:
        """The model was reset: rotors that are stuck stay stuck (at the reset's angle)."""
        if self.rotors_stuck:
            self._stop_rotors()

    def _stop_rotors(self) -> None:
        self._held_rotors = self.stepper.rotor_command
        self.stepper.stop_rotors()

    def _faults_changed(self, step: int) -> None:
        jammed = self.suite.jammed(step)
        if jammed != self._jammed:
            self._jammed = jammed
            excitation = self.commanded_excitation
            if not self._unbalanced:
                self.stepper.set_excitation(jammed_excitation(excitation) if jammed else excitation)
            elif jammed:
                self._stop_rotors()
            else:   # freed: the motor spins them up again to the last command
                self.stepper.set_rotor_speed(self._held_rotors or 0.0)
        active = self.suite.active(step)
        if active != self._active:
            started = [text for kind, text in active.items() if kind not in self._active]
            ended = [kind for kind in self._active if kind not in active]
            self._active = active
            self._event(step, started, ended)

    def _event(self, step: int, started: list[str], ended: list[str]) -> None:
        """One /diagnostics message at a fault's start or end (sim time stamp; recorded)."""
        msg = DiagnosticArray(status=[self.status(step, started=started, ended=ended)])
        stamp = round(step * self.ns_per_step)
        convert.to_stamp(stamp, msg.header.stamp)
        self._diagnostics.publish(msg)
        if self.outputs is not None:
            self.outputs.record(DIAGNOSTICS_TOPIC, msg, stamp)

    def status(self, step: int, started: list[str] = (), ended: list[str] = ()) -> DiagnosticStatus:
        """The sensors' DiagnosticStatus: WARN while a fault stands (the message names it)."""
        active = self.suite.active(step)
        problems = list(active.values())
        text = "; ".join(problems) if problems else "OK"
        if ended:
            text += f" (ended: {', '.join(ended)})"
        values = {"sim_time": f"{step * self.ns_per_step * 1e-9:.6f}",
                  "faults_active": ", ".join(sorted(active)),
                  "fault_started": "; ".join(started), "fault_ended": ", ".join(ended)}
        for name, counts in self.suite.counts.items():
            values[f"{name}_enabled"] = name in self.suite.devices
            for field in dataclasses.fields(counts):
                values[f"{name}_{field.name}"] = getattr(counts, field.name)
        return DiagnosticStatus(
            level=DiagnosticStatus.WARN if problems else DiagnosticStatus.OK,
            name=self.status_name, message=text,
            hardware_id=f"vibro_ros sensors {self.node.get_namespace()}",
            values=[KeyValue(key=k, value=str(v).lower() if isinstance(v, bool) else str(v))
                    for k, v in values.items()])
