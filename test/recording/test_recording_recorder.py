"""The in-process Recorder (what the sim node calls), and recovery of damaged bags."""

from __future__ import annotations

import random
import shutil
import time
import types

import pytest
from bagcheck import fill, plain, read_mcap_ros2, read_rosbags
from geometry_msgs.msg import WrenchStamped
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import UInt8

from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.recording.metadata import read_metadata
from vibro_ros.recording.reader import BagReader
from vibro_ros.recording.scan import Salvage
from vibro_ros.recording import recorder as recorder_module
from vibro_ros.recording.recorder import Recorder
from vibro_ros.recording.sim_recorder import open_sim_recorder
from vibro_ros.recording.recover import main as recover_main
from vibro_ros.recording.recover import recover
from vibro_ros.recording.writer import BagOptions


def odometry(i: int) -> Odometry:
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 1_000_000, 1_000_000_000)
    msg.pose.pose.position.x = i * 1e-3
    msg.pose.pose.orientation.w = 1.0
    return msg


def run(recorder: Recorder, steps: int) -> None:
    """What the sim does: reuse message objects, record each publish instant."""
    odom, mode, clock = Odometry(), UInt8(), Clock()
    for i in range(steps):
        stamp = i * 1_000_000
        fresh = odometry(i)
        odom.header, odom.child_frame_id, odom.pose = fresh.header, fresh.child_frame_id, fresh.pose
        mode.data = i % 4
        clock.clock.sec, clock.clock.nanosec = divmod(stamp, 1_000_000_000)
        recorder.record("odom", odom, stamp)
        recorder.record("contact_mode", mode, stamp)
        recorder.record("/clock", clock, stamp)


@pytest.mark.parametrize("background", [True, False])
def test_recorder_records_everything_with_tf_from_odom(tmp_path, background):
    with Recorder(tmp_path / "bag", background=background, namespace="/robot1") as recorder:
        run(recorder, 300)
    assert recorder.received() == recorder.written() == {
        "/robot1/odom": 300, "/tf": 300, "/robot1/contact_mode": 300, "/clock": 300}
    records = read_mcap_ros2(tmp_path / "bag")
    assert records == sorted(records, key=lambda r: r["log_time"])
    odoms = [r for r in records if r["topic"] == "/robot1/odom"]
    tfs = [r for r in records if r["topic"] == "/tf"]
    assert [r["value"] for r in odoms] == [plain(odometry(i)) for i in range(300)]
    assert [r["log_time"] for r in odoms] == [r["publish_time"] for r in odoms] == \
        [i * 1_000_000 for i in range(300)]
    t = tfs[123]["value"]["transforms"][0]
    assert t["header"] == odoms[123]["value"]["header"] and t["child_frame_id"] == "base_link"
    assert t["transform"]["translation"] == odoms[123]["value"]["pose"]["pose"]["position"]
    assert len(read_rosbags(tmp_path / "bag")) == 1200
    assert tfs[0]["type"] == "tf2_msgs/msg/TFMessage"


def test_recording_tf_itself_stops_deriving_it(tmp_path):
    from vibro_ros.messages.cdr import CdrEncoders
    with Recorder(tmp_path / "bag") as recorder:
        recorder.record_raw("/tf", CdrEncoders().encode(types.SimpleNamespace(transforms=[]),
                                                        "tf2_msgs/msg/TFMessage"),
                            5, type_name="tf2_msgs/msg/TFMessage")
        recorder.record("odom", odometry(1), 10)
    assert recorder.written() == {"/tf": 1, "/odom": 1}
    with Recorder(tmp_path / "bag2", derive_tf=False) as recorder:
        recorder.record("odom", odometry(1), 10)
    assert recorder.written() == {"/odom": 1}


def test_flush_puts_everything_in_the_file_before_close(tmp_path):
    recorder = Recorder(tmp_path / "bag", flush_interval=0).open()
    run(recorder, 50)
    recorder.flush()
    salvage = Salvage(tmp_path / "bag" / "bag_0.mcap")
    assert sum(1 for _ in salvage.messages()) == 200
    recorder.close()
    recorder.close()


class PacedClock:
    """The recorder's clock in the test below: advances only when the producer says so."""

    def __init__(self) -> None:
        self.now = 0.0

    def monotonic(self) -> float:
        return self.now

    sleep = staticmethod(time.sleep)


@pytest.mark.parametrize("flush_interval", [0.2, 0.0])
def test_nothing_stays_out_of_the_file_longer_than_the_flush_interval(tmp_path, monkeypatch,
                                                                      flush_interval):
    """A producer 1 ms of (paced) wall time apart, a writer slower than that. What SIGKILL
    loses is every message not yet in a finished chunk; here each message's time at risk
    is measured from the writer's own calls (when it was written, when a chunk ended after
    it): with the bound it stays within recorder_module.WAIT_AGE of flush_interval, as
    backlog() reports. Without a bound (0) it grows: the check bites."""
    clock = PacedClock()
    monkeypatch.setattr(recorder_module, "time", clock)
    recorder = Recorder(tmp_path / "bag", flush_interval=flush_interval).open()
    writer = recorder._writer
    write_many, flush = writer.write_many, writer.flush
    written, safe_at = [0], []          # messages in the writer; (time, written) per chunk end

    def slow(items):
        items = list(items)
        time.sleep(0.0005)  # real time: the writer is slower than the producer
        write_many(items)
        written[0] += len(items)

    def flushed():
        flush()
        safe_at.append((clock.now, written[0]))
    monkeypatch.setattr(writer, "write_many", slow)
    monkeypatch.setattr(writer, "flush", flushed)
    backlog = []
    for i in range(600):
        clock.now = i * 0.001
        recorder.record("contact_mode", UInt8(data=i % 4), i * 1_000_000)
        backlog.append(recorder.backlog())
    clock.now = 0.6
    recorder.close()
    assert recorder.written() == {"/contact_mode": 600}
    at_risk = [next(t for t, n in safe_at + [(0.6, 600)] if n > i) - i * 0.001
               for i in range(600)]
    if flush_interval:
        bound = recorder_module.WAIT_AGE * flush_interval + 0.001  # one producer step of margin
        assert max(at_risk) <= bound and max(backlog) <= bound
    else:
        assert max(at_risk) > 0.2 and max(backlog) > 0.2



def test_back_pressure_waits_on_the_writer_not_in_sleeps(tmp_path, monkeypatch):
    """A writer slower than the caller and a short queue: the caller waits for the writer
    thread's signal (no sleep loop in the caller's thread), and nothing is lost."""
    recorder = Recorder(tmp_path / "bag", max_pending=8, flush_interval=0.0).open()
    writer = recorder._writer
    write_many = writer.write_many

    def slow(items):
        items = list(items)
        time.sleep(0.002)   # (the writer thread's, not the caller's)
        write_many(items)

    caller = recorder_module.threading.get_ident()
    real_sleep = time.sleep

    def no_sleep_in_the_caller(seconds):
        assert recorder_module.threading.get_ident() != caller, "the caller slept"
        real_sleep(seconds)
    monkeypatch.setattr(writer, "write_many", slow)
    monkeypatch.setattr(recorder_module.time, "sleep", no_sleep_in_the_caller)
    waits = []
    condition_wait = recorder._progress.wait
    monkeypatch.setattr(recorder._progress, "wait",
                        lambda timeout=None: (waits.append(timeout), condition_wait(timeout))[1])
    for i in range(200):
        recorder.record("contact_mode", UInt8(data=i % 4), i * 1_000_000)
    recorder.close()
    assert recorder.written() == {"/contact_mode": 200}
    assert waits, "the queue limit never made the caller wait"


def test_close_is_explicit(tmp_path, monkeypatch):
    """Nothing is left to atexit: the owner closes (or a with block does)."""
    import atexit

    def registered(*args, **kwargs):
        raise AssertionError("the recorder registered with atexit")
    monkeypatch.setattr(atexit, "register", registered)
    with Recorder(tmp_path / "bag") as recorder:
        recorder.record("odom", odometry(0), 0)
    assert recorder.written() == {"/odom": 1, "/tf": 1}
    assert read_metadata(tmp_path / "bag").message_count == 2

def test_recorder_errors_are_clear(tmp_path):
    recorder = Recorder(tmp_path / "bag")
    with pytest.raises(RecordingError, match="new, not open"):
        recorder.record("odom", odometry(0), 0)
    recorder.open()
    recorder.record("odom", odometry(0), 0)
    with pytest.raises(RecordingError, match="'/odom' records nav_msgs/msg/Odometry, got .*UInt8"):
        recorder.record("odom", UInt8(), 1)
    with pytest.raises(RecordingError, match="has no type"):
        recorder.record_raw("/raw", b"\x00\x01\x00\x00\x01", 2)
    with pytest.raises(ConfigError, match="invalid topic name '~/x'"):
        recorder.record("~/x", UInt8(), 3)
    recorder.close()
    with pytest.raises(RecordingError, match="closed"):
        recorder.record("odom", odometry(1), 4)
    with pytest.raises(RecordingError, match="bag already exists"):
        Recorder(tmp_path / "bag").open()
    with pytest.raises(ConfigError, match="namespace must be absolute"):
        Recorder(tmp_path / "x", namespace="robot")


def test_a_writer_thread_failure_reaches_the_caller(tmp_path, monkeypatch):
    recorder = Recorder(tmp_path / "bag").open()
    recorder.record("odom", odometry(0), 0)
    recorder.flush()

    def broken(items):
        raise RecordingError("disk on fire")
    monkeypatch.setattr(recorder._writer, "write_many", broken)
    recorder.record("odom", odometry(1), 1)
    with pytest.raises(RecordingError, match="disk on fire"):
        recorder.flush()
    with pytest.raises(RecordingError, match="disk on fire"):
        recorder.record("odom", odometry(2), 2)
    with pytest.raises(RecordingError, match="disk on fire"):
        recorder.close()


def test_sim_recorder_takes_namespace_and_qos_from_the_node(tmp_path):
    best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    node = types.SimpleNamespace(
        publishers=[types.SimpleNamespace(topic_name="/robot1/odom", qos_profile=QoSProfile(depth=10)),
                    types.SimpleNamespace(topic_name="/clock", qos_profile=best_effort)],
        get_namespace=lambda: "/robot1", get_fully_qualified_name=lambda: "/robot1/vibro_sim")
    recorder = open_sim_recorder(tmp_path / "bag", node)
    wrench = WrenchStamped()
    wrench.wrench.force.x = 2.5
    recorder.write_messages(7, {"odom": odometry(7), "/clock": Clock(), "wrench": wrench})
    recorder.close()
    with BagReader(tmp_path / "bag") as bag:
        assert set(bag.topics) == {"/robot1/odom", "/clock", "/robot1/wrench", "/tf"}
        assert bag.topics["/clock"].offered_qos_profiles[0].reliability == "best_effort"
        assert bag.topics["/robot1/odom"].offered_qos_profiles[0].depth == 10
    assert read_metadata(tmp_path / "bag").custom_data["recorded_by"] == "/robot1/vibro_sim"


def truncate(path, size):
    with open(path, "r+b") as stream:
        stream.truncate(size)


def test_recover_keeps_every_complete_chunk(tmp_path):
    with Recorder(tmp_path / "bag", BagOptions(chunk_size=3000), background=False) as recorder:
        run(recorder, 200)
    whole = tmp_path / "bag" / "bag_0.mcap"
    with BagReader(tmp_path / "bag") as bag:
        reader = bag._readers[0]
        chunks = reader.get_summary().chunk_indexes
        expected = [m.log_time for _, _, m in reader.iter_messages(log_time_order=False)]
    cut = chunks[5]
    with open(whole, "rb") as stream:
        per_chunk = [sum(isinstance(r, Message) for r in breakup_chunk(c))
                     for c in StreamReader(stream, emit_chunks=True).records if isinstance(c, Chunk)]
    kept = sum(per_chunk[:5])
    for size, count in [(cut.chunk_start_offset + cut.chunk_length // 2, kept),  # inside chunk 5
                        (cut.chunk_start_offset, kept)]:                         # right after chunk 4
        shutil.copytree(tmp_path / "bag", tmp_path / "killed", dirs_exist_ok=True)
        (tmp_path / "killed" / "metadata.yaml").unlink()
        killed = tmp_path / "killed" / "bag_0.mcap"
        shutil.copy(whole, killed)
        truncate(killed, size)
        with pytest.raises(RecordingError, match="truncated MCAP file.*recover"):
            BagReader(tmp_path / "killed")
        (report,) = recover(tmp_path / "killed").files
        assert report.rewritten and report.messages == count
        info = read_metadata(tmp_path / "killed")
        assert info.message_count == count
        assert {t.name for t in info.topics} == {"/odom", "/tf", "/contact_mode", "/clock"}
        assert sorted(r["log_time"] for r in read_rosbags(tmp_path / "killed")) == expected[:count]
        assert len(read_mcap_ros2(tmp_path / "killed")) == count
        shutil.rmtree(tmp_path / "killed")


def test_recover_leaves_whole_files_and_reports(tmp_path, capsys):
    with Recorder(tmp_path / "bag", background=False) as recorder:
        run(recorder, 20)
    before = (tmp_path / "bag" / "bag_0.mcap").read_bytes()
    assert recover_main([str(tmp_path / "bag")]) == 0
    assert (tmp_path / "bag" / "bag_0.mcap").read_bytes() == before
    assert "80 messages" in capsys.readouterr().out
    assert read_metadata(tmp_path / "bag").message_count == 80
    assert recover_main([str(tmp_path / "nothing")]) == 2
    assert "not a bag directory" in capsys.readouterr().err


def test_recover_of_a_file_killed_before_its_first_chunk(tmp_path):
    recorder = Recorder(tmp_path / "bag", flush_interval=0).open()
    recorder.record("odom", odometry(0), 0)
    path = tmp_path / "bag" / "bag_0.mcap"
    copy = tmp_path / "header_only.mcap"
    shutil.copy(path, copy)  # header only: nothing was flushed yet
    recorder.close()
    shutil.copy(copy, path)
    (tmp_path / "bag" / "metadata.yaml").unlink()
    (report,) = recover(tmp_path / "bag").files
    assert report.messages == 0
    assert read_metadata(tmp_path / "bag").message_count == 0
    with BagReader(tmp_path / "bag") as bag:
        assert bag.message_count == 0


def test_play_reader_refuses_damaged_and_foreign_files(tmp_path):
    with Recorder(tmp_path / "bag", BagOptions(chunk_size=3000), background=False) as recorder:
        run(recorder, 100)
    path = tmp_path / "bag" / "bag_0.mcap"
    data = bytearray(path.read_bytes())
    with BagReader(tmp_path / "bag") as bag:
        chunk = bag._readers[0].get_summary().chunk_indexes[1]
    data[chunk.chunk_start_offset + chunk.chunk_length - 50] ^= 0xFF  # inside compressed data
    path.write_bytes(bytes(data))
    with BagReader(tmp_path / "bag") as bag, pytest.raises(RecordingError, match="corrupt MCAP file"):
        list(bag.messages())
    path.write_bytes(b"not an mcap file at all, just text" * 10)
    with pytest.raises(RecordingError, match="not an MCAP file"):
        BagReader(tmp_path / "bag")
    with pytest.raises(RecordingError, match="not a bag: .*nowhere"):
        BagReader(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(RecordingError, match="neither metadata.yaml nor .mcap"):
        BagReader(tmp_path / "empty")
    rng = random.Random(0)
    assert fill(UInt8(), rng) is not None


def test_sim_recorder_paths_give_the_same_bag(tmp_path):
    """write_messages (messages) and encode + write_encoded (bytes the node publishes raw) agree,
    and both match recording message by message."""
    node = types.SimpleNamespace(publishers=[], get_namespace=lambda: "/",
                                 get_fully_qualified_name=lambda: "/vibro_sim")
    ways = {}
    for way in ("state", "encoded", "single"):
        recorder = open_sim_recorder(tmp_path / way, node, BagOptions(chunk_size=2000))
        for i in range(120):
            messages = {"odom": odometry(i), "contact_mode": UInt8(data=i % 4), "/clock": Clock()}
            if way == "state":
                recorder.write_messages(i * 1000, messages)
            elif way == "encoded":
                recorder.write_encoded(i * 1000, {t: recorder.encode(t, m) for t, m in messages.items()})
            else:
                for topic, msg in messages.items():
                    recorder.record(topic, msg, i * 1000)
        recorder.close()
        assert recorder.received() == recorder.written() == {"/odom": 120, "/tf": 120,
                                                             "/contact_mode": 120, "/clock": 120}
        ways[way] = [(r["topic"], r["log_time"], r["data"]) for r in read_mcap_ros2(tmp_path / way)]
    assert ways["state"] == ways["encoded"] == ways["single"]
    recorder = open_sim_recorder(tmp_path / "bad", node)
    with pytest.raises(RecordingError, match="'odom' has no type"):
        recorder.write_encoded(0, {"odom": b""})
    recorder.close()
