"""BagWriter: rosbag2-layout bags that mcap_ros2 and rosbags both read; splits, errors."""

from __future__ import annotations

import errno
import io
import os
import random

import pytest
import yaml
from bagcheck import fill, plain, read_mcap_ros2, read_rosbags
from rosbag2check import Rosbag2Rejects, decode_bag_metadata, rosbag2_file_metadata, rosbag2_records
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt8
from visualization_msgs.msg import MarkerArray

from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.messages.cdr import CdrEncoders
from vibro_ros.recording import fastmcap
from vibro_ros.recording.fastmcap import FastWriter
from vibro_ros.recording.metadata import read_metadata
from vibro_ros.recording.qos import QosProfile, load_profiles
from vibro_ros.messages.schema import MessageDefinitions, UnknownTypeError
from vibro_ros.recording.writer import BagOptions, BagWriter, TopicNotAddedError

ENCODE = CdrEncoders().encode
TOPICS = {"/odom": Odometry, "/friction_state": JointState, "/contact_mode": UInt8,
          "/robot_markers": MarkerArray, "/clock": Clock}


def sample(count: int, seed: int = 1):
    """(topic, message, log_time, publish_time) in log-time order, 1 ms apart."""
    rng = random.Random(seed)
    topics = list(TOPICS)
    out = []
    for i in range(count):
        topic = topics[i % len(topics)]
        out.append((topic, fill(TOPICS[topic](), rng), 1_000_000_000 + i * 1_000_000, 5_000 + i))
    return out


def write_bag(path, messages, **options):
    with BagWriter(path, BagOptions(**options)) as bag:
        for topic, cls in TOPICS.items():
            bag.add_topic(topic, cls, QosProfile(depth=7) if topic == "/odom" else None)
        for topic, msg, log_time, publish_time in messages:
            bag.write(topic, ENCODE(msg), log_time, publish_time)
    return bag


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_every_message_decodes_with_both_readers(tmp_path, compression):
    messages = sample(60)
    write_bag(tmp_path / "bag", messages, compression=compression, chunk_size=2000)
    by_mcap, by_rosbags = read_mcap_ros2(tmp_path / "bag"), read_rosbags(tmp_path / "bag")
    expected = [(t, plain(m), lt) for t, m, lt, _ in messages]
    assert [(r["topic"], r["value"], r["log_time"]) for r in by_mcap] == expected
    assert [(r["topic"], r["value"], r["log_time"]) for r in by_rosbags] == expected
    assert [r["publish_time"] for r in by_mcap] == [pt for *_, pt in messages]
    assert [r["data"] for r in by_mcap] == [ENCODE(m) for _, m, _, _ in messages]
    schemas = MessageDefinitions()
    for record in by_mcap:
        assert record["schema"].name == record["type"]
        assert record["schema"].data.decode() == schemas.schema_text(record["type"])
        assert record["channel"].metadata["topic_type_hash"] == schemas.type_hash(record["type"])
    assert load_profiles(by_mcap[0]["channel"].metadata["offered_qos_profiles"]) == [QosProfile(depth=7)]


def test_mcap_file_has_chunks_indexes_summary_and_rosbag2_metadata(tmp_path):
    write_bag(tmp_path / "bag", sample(200), chunk_size=4000)
    with open(tmp_path / "bag" / "bag_0.mcap", "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary.statistics.message_count == 200
        assert len(summary.chunk_indexes) > 3
        assert all(c.compression == "zstd" and c.message_index_offsets for c in summary.chunk_indexes)
        assert {s.name for s in summary.schemas.values()} == {
            "nav_msgs/msg/Odometry", "sensor_msgs/msg/JointState", "std_msgs/msg/UInt8",
            "visualization_msgs/msg/MarkerArray", "rosgraph_msgs/msg/Clock"}
        times = [m.log_time for _, _, m in reader.iter_messages(log_time_order=False)]
        assert times == sorted(times)


def test_rosbag2_record_is_what_rosbag2_parses_at_open_and_close(tmp_path):
    """rosbag2 Jazzy parses serialized_metadata directly as a BagMetadata: each file has the
    record after opening (empty so far) and before closing (the bag so far, this file whole)."""
    messages = sample(300)
    write_bag(tmp_path / "bag", messages, split_duration=100_000_000)  # three files
    info = read_metadata(tmp_path / "bag")
    for index, file in enumerate(info.files):
        path = tmp_path / "bag" / file.path
        first, last = rosbag2_records(path)
        opened = decode_bag_metadata(first["serialized_metadata"])
        assert opened["files"][-1] == {"path": file.path, "starting_time": 0, "duration": 0,
                                       "message_count": 0}
        meta = rosbag2_file_metadata(path)
        assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
        assert meta["ROS_DISTRO"] == meta["ros_distro"] == "jazzy"
        assert meta["relative_file_paths"] == [f.path for f in info.files[:index + 1]]
        assert meta["files"][-1] == {"path": file.path, "starting_time": file.starting_time,
                                     "duration": file.duration, "message_count": 100}
        assert meta["message_count"] == 100 * (index + 1)
        assert meta["custom_data"]["mcap_chunk_compression"] == "zstd"
        odom = next(t for t in meta["topics"] if t["topic_metadata"]["name"] == "/odom")
        assert odom["topic_metadata"]["offered_qos_profiles"][0]["depth"] == 7
    # the last file's record is the whole bag, as metadata.yaml says
    assert decode_bag_metadata(yaml.safe_dump(yaml.safe_load(
        (tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"])) == \
        {k: v for k, v in meta.items() if k != "ROS_DISTRO"}


def test_the_wrapped_metadata_document_is_what_rosbag2_rejects(tmp_path):
    """The check above would have caught the old record: the metadata.yaml document as is."""
    write_bag(tmp_path / "bag", sample(10))
    with pytest.raises(Rosbag2Rejects, match='first invalid key: "version"'):
        decode_bag_metadata((tmp_path / "bag" / "metadata.yaml").read_text())


def test_metadata_yaml_has_the_version_9_fields(tmp_path):
    messages = sample(25)
    write_bag(tmp_path / "bag", messages)
    raw = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert list(raw) == ["version", "storage_identifier", "duration", "starting_time", "message_count",
                         "topics_with_message_count", "compression_format", "compression_mode",
                         "relative_file_paths", "files", "custom_data", "ros_distro"]
    assert raw["version"] == 9 and raw["storage_identifier"] == "mcap" and raw["ros_distro"] == "jazzy"
    assert raw["message_count"] == 25 and raw["relative_file_paths"] == ["bag_0.mcap"]
    assert raw["starting_time"] == {"nanoseconds_since_epoch": messages[0][2]}
    assert raw["duration"] == {"nanoseconds": messages[-1][2] - messages[0][2]}
    assert raw["compression_format"] == raw["compression_mode"] == ""
    assert raw["custom_data"]["mcap_chunk_compression"] == "zstd"
    topics = {t["topic_metadata"]["name"]: t for t in raw["topics_with_message_count"]}
    assert topics["/odom"]["message_count"] == 5
    odom = topics["/odom"]["topic_metadata"]
    assert odom["type"] == "nav_msgs/msg/Odometry" and odom["serialization_format"] == "cdr"
    assert odom["type_description_hash"].startswith("RIHS01_")
    assert odom["offered_qos_profiles"][0]["depth"] == 7
    assert odom["offered_qos_profiles"][0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    info = read_metadata(tmp_path / "bag")
    assert info.message_count == 25 and info.files[0].message_count == 25


def _mcap_bytes(cls, instants, way: str, compression) -> bytes:
    out = io.BytesIO()
    writer = cls(out, chunk_size=3000, compression=compression)
    writer.start(profile="ros2", library="test")
    schema = writer.register_schema("std_msgs/msg/UInt8", "ros2msg", b"uint8 data\n")
    channels = [writer.register_channel(f"/t{i}", "cdr", schema) for i in range(3)]
    for log_time, publish_time, items in instants:
        if way == "batch":
            writer.add_messages(log_time, publish_time, [(channels[c], d) for c, d in items])
        else:
            for c, data in items:
                writer.add_message(channels[c], log_time, data, publish_time)
    writer.finish()
    assert way in ("stock", "fallback") or writer.fast  # FastWriter found mcap's private state
    assert way != "fallback" or not writer.fast
    return out.getvalue()


def _instants():
    rng = random.Random(3)
    instants = []
    for i in range(400):
        items = [(rng.randrange(3), bytes([i % 256]) * rng.randrange(60)) for _ in range(rng.randint(1, 8))]
        instants.append(((i * 7919) % 1000, i, items))
    return instants


@pytest.mark.skipif(bool(fastmcap.FALLBACK), reason=f"stock writer: {fastmcap.FALLBACK}")
@pytest.mark.parametrize("compression", [CompressionType.NONE, CompressionType.ZSTD])
def test_fast_writer_writes_what_the_stock_writer_writes(monkeypatch, compression):
    """Byte for byte, for add_message and add_messages (publish instants of 1..8 messages,
    chunks ending inside a batch), with the stock method failing: the fast path ran."""
    instants = _instants()
    stock = _mcap_bytes(Writer, instants, "stock", compression)

    def no_stock(*args, **kwargs):
        raise AssertionError("FastWriter fell back to the stock add_message")
    monkeypatch.setattr(Writer, "add_message", no_stock)
    assert _mcap_bytes(FastWriter, instants, "single", compression) == stock
    assert _mcap_bytes(FastWriter, instants, "batch", compression) == stock
    assert len(make_reader(io.BytesIO(stock)).get_summary().chunk_indexes) > 10  # many boundaries


@pytest.mark.parametrize("compression", [CompressionType.NONE, CompressionType.ZSTD])
def test_an_untested_mcap_gets_the_stock_writer_and_the_same_bytes(monkeypatch, compression):
    """The guard of mcap's private state: another version (or VIBRO_ROS_STOCK_MCAP=1) writes
    through the stock add_message, single and batched, byte for byte the same file."""
    monkeypatch.delenv(fastmcap.STOCK_ENV, raising=False)
    assert "mcap 1.7.0 is not a tested version" in fastmcap._fallback_reason("1.7.0")
    assert fastmcap._fallback_reason("%d.%d.2" % fastmcap.TESTED_MCAP[-1]) == ""
    monkeypatch.setenv(fastmcap.STOCK_ENV, "1")
    assert fastmcap._fallback_reason("1.6.0") == f"{fastmcap.STOCK_ENV}=1"
    instants = _instants()
    stock = _mcap_bytes(Writer, instants, "stock", compression)
    monkeypatch.setattr(fastmcap, "FALLBACK", "mcap 9.0.0 is not a tested version (1.6)")
    assert _mcap_bytes(FastWriter, instants, "fallback", compression) == stock
    calls = []
    real = Writer.add_message
    monkeypatch.setattr(Writer, "add_message", lambda self, *a, **k: (calls.append(a), real(self, *a, **k)))
    assert _mcap_bytes(FastWriter, instants, "fallback", compression) == stock
    assert len(calls) == sum(len(items) for _, _, items in instants)   # every message: stock


def test_split_by_size_and_duration(tmp_path):
    messages = sample(300)
    write_bag(tmp_path / "size", messages, split_size=20_000, chunk_size=4000)
    info = read_metadata(tmp_path / "size")
    assert len(info.files) >= 3 and info.message_count == 300
    assert [r["log_time"] for r in read_rosbags(tmp_path / "size")] == [m[2] for m in messages]
    assert sum(1 for _ in read_mcap_ros2(tmp_path / "size")) == 300
    write_bag(tmp_path / "time", messages, split_duration=100_000_000)  # 0.1 s of log time
    info = read_metadata(tmp_path / "time")
    assert [f.message_count for f in info.files] == [100, 100, 100]
    assert [f.path for f in info.files] == ["time_0.mcap", "time_1.mcap", "time_2.mcap"]
    assert info.files[1].starting_time == messages[100][2]


def test_lifecycle_close_twice_and_write_after_close(tmp_path):
    bag = BagWriter(tmp_path / "bag")
    with pytest.raises(RecordingError, match="new, not open"):
        bag.add_topic("/x", UInt8)
    bag.open()
    bag.add_topic("/x", UInt8)
    bag.add_topic("/x", UInt8)  # the same again is fine
    with pytest.raises(RecordingError, match="was added as std_msgs/msg/UInt8"):
        bag.add_topic("/x", Odometry)
    bag.write("/x", ENCODE(UInt8(data=1)), 10)
    with pytest.raises(TopicNotAddedError, match="'/y' was not added"):
        bag.write("/y", b"", 11)
    with pytest.raises(TopicNotAddedError, match="'/y' was not added"):
        bag.write_many([("/x", ENCODE(UInt8(data=2)), 11, 11), ("/y", b"", 11, 11)])
    bag.write("/x", ENCODE(UInt8(data=3)), 12)      # the caller's mistake left the bag good
    first = bag.close()
    assert bag.close() == first and first.message_count == 3
    with pytest.raises(RecordingError, match="closed"):
        bag.write("/x", ENCODE(UInt8(data=1)), 12)
    with pytest.raises(RecordingError, match="already opened"):
        bag.open()


def test_bad_paths_are_refused_at_open(tmp_path):
    with pytest.raises(RecordingError, match="output folder does not exist: .*missing"):
        BagWriter(tmp_path / "missing" / "bag").open()
    write_bag(tmp_path / "bag", sample(3))
    with pytest.raises(RecordingError, match="bag already exists: .*bag.*overwrite"):
        BagWriter(tmp_path / "bag").open()
    write_bag(tmp_path / "bag", sample(4), overwrite=True)
    assert read_metadata(tmp_path / "bag").message_count == 4
    (tmp_path / "bag" / "notes.txt").write_text("mine")
    with pytest.raises(RecordingError, match="not part of a bag.*notes.txt"):
        BagWriter(tmp_path / "bag", BagOptions(overwrite=True)).open()
    (tmp_path / "file").write_text("")
    with pytest.raises(RecordingError, match="not a bag directory"):
        BagWriter(tmp_path / "file", BagOptions(overwrite=True)).open()
    with pytest.raises(RecordingError, match="not enough free space.*bytes free"):
        BagWriter(tmp_path / "full", BagOptions(min_free_bytes=2**62)).open()
    # bad option values are ConfigErrors (a ValueError), not RecordingErrors (an OSError)
    with pytest.raises(ConfigError, match="compression must be one of"):
        BagWriter(tmp_path / "c", BagOptions(compression="gzip"))
    with pytest.raises(ConfigError, match="split_size"):
        BagWriter(tmp_path / "c", BagOptions(split_size=-1))


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_folder_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    with pytest.raises(RecordingError, match="cannot create bag directory .*locked"):
        BagWriter(locked / "bag").open()


def test_unknown_type_and_relative_topic_are_refused(tmp_path):
    with BagWriter(tmp_path / "bag") as bag:
        with pytest.raises(UnknownTypeError, match="nosuch_msgs/msg/Thing"):
            bag.add_topic("/x", "nosuch_msgs/msg/Thing")
        with pytest.raises(RecordingError, match="absolute.*'odom'"):
            bag.add_topic("odom", Odometry)


def test_a_failing_disk_raises_and_keeps_complete_chunks(tmp_path, monkeypatch):
    bag = BagWriter(tmp_path / "bag", BagOptions(chunk_size=2000)).open()
    bag.add_topic("/odom", Odometry)
    messages = sample(200)
    odoms = [m for m in messages if m[0] == "/odom"]
    for _, msg, log_time, _ in odoms[:20]:
        bag.write("/odom", ENCODE(msg), log_time)
    bag.flush()
    written = bag.counts()["/odom"]

    def full(data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(bag._sink._file, "write", full)
    with pytest.raises(RecordingError, match="No space left on device.*recover"):
        for _, msg, log_time, _ in odoms[20:]:
            bag.write("/odom", ENCODE(msg), log_time)
    with pytest.raises(RecordingError, match="failed"):
        bag.write("/odom", ENCODE(odoms[0][1]), 0)
    bag.close()  # nothing more to do, no second error
    from vibro_ros.recording.recover import recover
    monkeypatch.undo()
    recover(tmp_path / "bag")
    assert read_metadata(tmp_path / "bag").message_count == written == 20
