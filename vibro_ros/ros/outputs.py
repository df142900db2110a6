"""The sim's outputs at each publish instant: its publishers, the messages they reuse, the
CDR encoders that turn those into bytes, and the in-process recorder (``record`` setting);
robot_description once at the start.

Publishing a message's CDR bytes costs a fraction of rclpy's conversion of a message object
(docs/performance.md); the encoders are the recorder's (vibro_ros.messages.cdr), so a
recording sim encodes once, publishes the bytes and records the same bytes.
"""

from __future__ import annotations

from geometry_msgs.msg import TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from vibro_ros.exceptions import RecordingError
from vibro_ros.model.ground import Ground
from vibro_ros.model.state import State
from vibro_ros.messages.cdr import CdrEncoders
from vibro_ros.ros import convert, robot_model
from vibro_ros.ros.reports import RecordingState
from vibro_ros.ros.robot_model import Frames, RobotModel

QOS = QoSProfile(depth=10)          # reliable, volatile, keep last 10: the ROS default
TF_QOS = QoSProfile(depth=100)
# What robot_state_publisher offers: a late subscriber (a viewer) still gets the model.
LATCHED_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class SimOutputs:
    """Publishes one publish instant of ``node`` (and records it when ``record`` is a path).

    Topics: odom, contact, friction_state, contact_mode, robot_markers, joint_states (relative
    names), /clock when ``publish_clock``, /tf (odom -> body and the links of ``model``), and
    robot_description (latched) with the URDF of ``model`` in ``frames``; ``ground``'s zones
    and incline in robot_markers; the rotors' joints in joint_states if ``rotor_states``.
    """

    def __init__(self, node: Node, model: RobotModel, frames: Frames, state: State, *,
                 publish_clock: bool, record: str = "", ground: Ground = Ground(),
                 rotor_states: bool = True) -> None:
        self.node = node
        # The rotors in joint_states: the sim's truth, unless the rotor's encoder publishes
        # them there (what a robot's driver would); /tf has their links either way.
        self.rotor_states = rotor_states
        self.model = model
        self.geometry = model.geometry
        self.frames = frames
        self.odom_frame, self.base_frame = frames.odom, frames.base
        types = {"odom": Odometry, "contact": WrenchStamped, "friction_state": JointState,
                 "contact_mode": UInt8, "robot_markers": MarkerArray, "joint_states": JointState,
                 "/tf": TFMessage}
        if publish_clock:
            types["/clock"] = Clock
        self.publishers = {
            topic: node.create_publisher(cls, topic, TF_QOS if topic == "/tf" else QOS)
            for topic, cls in types.items()}
        self.messages = self._fill(state, 0, {})
        self.messages["robot_markers"].markers.extend(convert.ground_markers(ground))
        convert.markers(state, 0, self.geometry, self.messages["robot_markers"], self.odom_frame)
        self.encoders = self._new_encoders()
        self.description = String(data=robot_model.urdf(model, frames))
        self.description_publisher = node.create_publisher(String, "robot_description", LATCHED_QOS)
        self.description_publisher.publish(self.description)
        self.tap = None     # tap(stamp_ns, {topic: CDR bytes}) at every publish instant
        self.recorder = None
        self.record_path = record
        self._stopped: RecordingState | None = None   # how the recording ended, if it did
        if record:
            from vibro_ros.recording.sim_recorder import open_sim_recorder

            self.recorder = open_sim_recorder(record, node)
            self.record("robot_description", self.description, 0)

    def _fill(self, state: State, stamp: int, m: dict) -> dict:
        """The messages of one instant, filled in place in ``m`` (made when missing)."""
        geo, odom, base = self.geometry, self.odom_frame, self.base_frame
        out = {
            "odom": convert.odometry(state, stamp, geo, m.get("odom"), odom, base),
            "contact": convert.contact(state, stamp, m.get("contact"), odom),
            "friction_state": convert.friction_state(state, stamp, m.get("friction_state")),
            "contact_mode": convert.contact_mode(state, m.get("contact_mode")),
            "robot_markers": convert.markers(state, stamp, geo, m.get("robot_markers"), odom),
        }
        if "/clock" in self.publishers:
            out["/clock"] = convert.clock(stamp, m.get("/clock"))
        positions = robot_model.joint_positions(self.model, state)
        out["joint_states"] = self._joint_states(state, positions, stamp, m.get("joint_states"))
        out["/tf"] = self._tree(state, positions, stamp, m.get("/tf"))
        return out

    def _joint_states(self, state: State, positions, stamp: int, out: JointState | None
                      ) -> JointState:
        """sensor_msgs/JointState of the URDF's joints: position [rad, m]; effort = the legs'
        axial forces on the springs [N] (compression positive, pushing along the extension),
        0 on the frictionless hinges and the rotors; with the unbalanced exciter's rotors also
        every joint's velocity [rad/s, m/s] (the rotors' speeds)."""
        if out is None:
            names = self.model.joint_names
            if not self.rotor_states:
                names = names[:len(robot_model.JOINT_NAMES)]
            n = len(names)
            rotors = n > len(robot_model.JOINT_NAMES)
            out = JointState(name=list(names), position=[0.0] * n,
                             velocity=[0.0] * n if rotors else [], effort=[0.0] * n)
        convert.to_stamp(stamp, out.header.stamp)
        position, velocity = out.position, out.velocity
        for i, q in enumerate(positions[:len(position)]):
            position[i] = q
        if velocity:
            for i, v in enumerate(robot_model.joint_velocities(self.model, state)):
                velocity[i] = v
        out.effort[1], out.effort[4] = state.leg_forces
        return out

    def _tree(self, state: State, positions, stamp: int, out: TFMessage | None) -> TFMessage:
        """/tf: odom -> body (the odometry's pose), then every joint's parent -> child link."""
        frames = self.frames
        if out is None:
            out = TFMessage(transforms=[convert.transform(state, stamp, self.geometry)])
            for parent, child, _, _ in robot_model.transforms(self.model, positions):
                t = TransformStamped()
                t.header.frame_id, t.child_frame_id = frames.link(parent), frames.link(child)
                out.transforms.append(t)
        convert.transform(state, stamp, self.geometry, out.transforms[0], frames.odom, frames.base)
        for t, (_, _, (x, y, z), (qx, qy, qz, qw)) in zip(
                out.transforms[1:], robot_model.transforms(self.model, positions)):
            convert.to_stamp(stamp, t.header.stamp)
            tr, rot = t.transform.translation, t.transform.rotation
            tr.x, tr.y, tr.z = x, y, z
            rot.x, rot.y, rot.z, rot.w = qx, qy, qz, qw
        return out

    def _new_encoders(self) -> dict:
        """One CDR encoder per topic; empty (publish message objects) without the definitions."""
        try:
            cdr = CdrEncoders()
            return {topic: cdr.encoder(type(msg), rclpy=True)
                    for topic, msg in self.messages.items()}
        except RecordingError as exc:
            self.node.get_logger().warning(f"publishing message objects (no CDR encoder: {exc})")
            return {}

    def publish(self, state: State, stamp_ns: int) -> None:
        """Publish (and record) every topic for ``state`` at sim time ``stamp_ns``; hand the
        CDR bytes to ``tap`` (the live view) when set."""
        out = self._fill(state, stamp_ns, self.messages)
        pubs = self.publishers
        encoded = None
        if self.recorder is not None:
            try:
                encoded = {topic: self.recorder.encode(topic, msg) for topic, msg in out.items()}
                self.recorder.write_encoded(stamp_ns, encoded)
            except RecordingError as exc:
                self._stop_recording(exc)
        if encoded is None and self.encoders:
            encoders = self.encoders
            encoded = {topic: encoders[topic](msg) for topic, msg in out.items()}
        if encoded is None:  # no CDR encoders: rclpy converts the message objects
            for topic, msg in out.items():
                pubs[topic].publish(msg)
            return
        for topic, data in encoded.items():
            pubs[topic].publish(data)
        if self.tap is not None:
            self.tap(stamp_ns, encoded)

    def publish_clock(self, stamp_ns: int) -> None:
        """/clock alone (if published) at ``stamp_ns``: the frozen time of a paused sim. Not
        recorded: the bag already has that instant."""
        if "/clock" in self.publishers:
            self.publishers["/clock"].publish(convert.clock(stamp_ns, self.messages["/clock"]))

    def record(self, topic: str, msg, stamp_ns: int) -> None:
        """Record one more message (a received command, diagnostics) when recording."""
        if self.recorder is not None:
            try:
                self.recorder.record(topic, msg, stamp_ns)
            except RecordingError as exc:
                self._stop_recording(exc)

    def _stop_recording(self, exc: Exception) -> None:
        self.node.get_logger().error(f"recording stopped: {exc}")
        recorder, self.recorder = self.recorder, None
        try:
            recorder.close()
        except RecordingError:
            pass
        self._stopped = RecordingState("stopped", self.record_path,
                                       sum(recorder.written().values()),
                                       recorder.bytes_written(), " ".join(str(exc).split()))

    def recording_state(self) -> RecordingState:
        """What the sim's diagnostics report about its recording (RecordingState)."""
        if self._stopped is not None:
            return self._stopped
        recorder = self.recorder
        if recorder is None:
            return RecordingState()
        if recorder.error is not None:   # the writer thread failed: the next record() says so
            return RecordingState("stopped", self.record_path, sum(recorder.written().values()),
                                  recorder.bytes_written(),
                                  f"recording to {recorder.path} failed: {recorder.error}")
        return RecordingState("recording", self.record_path, sum(recorder.written().values()),
                              recorder.bytes_written())

    def discard_recording(self) -> None:
        """Remove the bag this run started (a refused start leaves nothing behind)."""
        if self.recorder is not None:
            recorder, self.recorder = self.recorder, None
            recorder.discard()

    def close(self) -> None:
        """Finish the recording, if any (safe to call twice)."""
        if self.recorder is not None:
            recorder, self.recorder = self.recorder, None
            try:
                recorder.close()
            except RecordingError as exc:
                self.node.get_logger().error(f"recording could not be finished: {exc}")
