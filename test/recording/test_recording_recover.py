"""Damaged and unfinished bags: detected by play, repaired by recover, which keeps whole bags
exactly as they are; live bags are protected."""

from __future__ import annotations

import os
import shutil
import signal
import struct
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
import yaml
from bagcheck import read_mcap_ros2, read_rosbags
from test_recording_recorder import run

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.lock import LOCK_FILE, lock_state
from vibro_ros.recording.metadata import read_metadata
from vibro_ros.recording.reader import BagReader
from vibro_ros.recording.recorder import Recorder
from vibro_ros.recording.recover import check, recover
from vibro_ros.recording.recover import main as recover_main
from vibro_ros.recording.writer import BagOptions, BagWriter


def chunked_bag(tmp_path, steps=200):
    with Recorder(tmp_path / "bag", BagOptions(chunk_size=3000), background=False) as recorder:
        run(recorder, steps)
    with BagReader(tmp_path / "bag") as bag:
        summary = bag._readers[0].get_summary()
    return tmp_path / "bag" / "bag_0.mcap", summary


def log_times(bag):
    with BagReader(bag) as reader:
        return [m.log_time for m in reader.messages()]


def test_a_corrupt_chunk_is_found_skipped_and_reported(tmp_path, capsys):
    path, summary = chunked_bag(tmp_path)
    every = log_times(tmp_path / "bag")
    chunk = summary.chunk_indexes[2]
    data = bytearray(path.read_bytes())
    data[chunk.chunk_start_offset + chunk.chunk_length - 40] ^= 0xFF  # inside compressed data
    path.write_bytes(bytes(data))
    assert not check(path).whole  # the summary alone looks fine: the old check called it whole
    assert recover_main([str(tmp_path / "bag")]) == 0
    out = capsys.readouterr().out
    kept = log_times(tmp_path / "bag")  # plays now: every other chunk is there
    lost = Counter(every) - Counter(kept)
    assert "corrupt" in out and f"; {sum(lost.values())} messages lost" in out
    assert 0 < sum(lost.values()) < 30 and len(kept) == read_metadata(tmp_path / "bag").message_count
    assert all(chunk.message_start_time <= t <= chunk.message_end_time for t in lost)
    assert check(path).whole and len(read_rosbags(tmp_path / "bag")) == len(kept)


def test_a_corrupt_message_index_is_found_and_rebuilt(tmp_path):
    path, summary = chunked_bag(tmp_path)
    every = log_times(tmp_path / "bag")
    chunk = summary.chunk_indexes[1]
    index_at = min(chunk.message_index_offsets.values())
    entry = index_at + 1 + 8 + 2 + 4 + 8  # opcode, length, channel, entries length, 1st log time
    data = bytearray(path.read_bytes())
    (offset,) = struct.unpack_from("<Q", data, entry)
    struct.pack_into("<Q", data, entry, offset + 5)
    path.write_bytes(bytes(data))
    damaged = check(path)
    assert not damaged.whole and "message index does not match" in damaged.error
    (report,) = recover(tmp_path / "bag").files
    assert report.rewritten and report.lost == 0
    assert log_times(tmp_path / "bag") == every and check(path).whole


def test_recovering_a_whole_bag_changes_nothing(tmp_path, capsys):
    bag = tmp_path / "bag"
    with Recorder(bag, BagOptions(custom_data={"scenario": "default.yaml"}, compression="lz4"), background=False) as recorder:
        run(recorder, 20)
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    assert recover_main([str(bag)]) == 0
    assert "whole, nothing changed" in capsys.readouterr().out
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before
    custom = read_metadata(bag).custom_data
    assert custom["scenario"] == "default.yaml" and custom["mcap_chunk_compression"] == "lz4"
    # a newer rosbag2's metadata.yaml is never rewritten
    text = (bag / "metadata.yaml").read_text().replace("version: 9", "version: 10")
    (bag / "metadata.yaml").write_text(text)
    assert recover_main([str(bag)]) == 2
    assert "version 10 is newer" in capsys.readouterr().err
    assert (bag / "metadata.yaml").read_text() == text


def test_recover_after_damage_keeps_the_bags_custom_data(tmp_path):
    bag = tmp_path / "bag"
    with Recorder(bag, BagOptions(chunk_size=3000, custom_data={"scenario": "s.yaml"}), background=False) as rec:
        run(rec, 100)
    path = bag / "bag_0.mcap"
    path.write_bytes(path.read_bytes()[:-200])  # summary gone
    (bag / "metadata.yaml").unlink()  # and metadata.yaml: custom_data comes from the rosbag2 record
    recover(bag)
    custom = read_metadata(bag).custom_data
    assert custom["scenario"] == "s.yaml" and custom["recovered_by"].startswith("vibro_ros")


def test_an_empty_file_is_named_and_recover_makes_it_valid(tmp_path):
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "bag_0.mcap").write_bytes(b"")
    with pytest.raises(RecordingError, match="empty MCAP file.*recover.*valid file"):
        BagReader(bag)
    (report,) = recover(bag).files
    assert report.messages == 0
    with BagReader(bag) as reader:
        assert reader.message_count == 0


def test_a_garbled_metadata_yaml_is_named_in_one_line(tmp_path):
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  version: [9\n")
    with pytest.raises(RecordingError) as err:
        BagReader(bag)
    assert "Mark object" not in str(err.value) and "line 3" in str(err.value)
    assert "\n" not in str(err.value)


def test_a_live_bag_is_protected_and_an_unfinished_one_detected(tmp_path):
    bag, copy = tmp_path / "bag", tmp_path / "copy"
    recorder = Recorder(bag, BagOptions(split_duration=50_000_000), background=False).open()
    run(recorder, 120)  # 0.12 s: two files finished, the third open
    recorder.flush()
    assert lock_state(bag)[0] == "live"
    with pytest.raises(RecordingError, match="being recorded now"):
        BagWriter(bag, BagOptions(overwrite=True)).open()
    with pytest.raises(RecordingError, match="being recorded now"):
        BagReader(bag)
    with pytest.raises(RecordingError, match="being recorded now"):
        recover(bag)
    shutil.copytree(bag, copy)  # what a SIGKILL leaves: an unlocked lock file
    recorder.close()
    assert not (bag / LOCK_FILE).exists() and log_times(bag)
    with pytest.raises(RecordingError, match="unfinished.*recover"):
        BagReader(copy)
    recover(copy)
    assert not (copy / LOCK_FILE).exists()
    assert read_metadata(copy).message_count == len(log_times(copy)) == 4 * 120


SPLIT_RECORDER = """
import sys, time
from test_recording_recorder import run
from vibro_ros.recording.recorder import Recorder
from vibro_ros.recording.writer import BagOptions
recorder = Recorder(sys.argv[1], BagOptions(split_duration=50_000_000), flush_interval=0.05).open()
run(recorder, 130)
recorder.flush()
print("ready", flush=True)
time.sleep(60)
"""


def test_a_split_recording_killed_with_sigkill_is_not_taken_for_complete(tmp_path):
    script = tmp_path / "split_recorder.py"
    script.write_text(SPLIT_RECORDER)
    bag = tmp_path / "bag"
    proc = subprocess.Popen([sys.executable, str(script), str(bag)], stdout=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONPATH": str(Path(__file__).parent)})
    try:
        assert proc.stdout.readline().strip() == "ready"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    listed = [f.path for f in read_metadata(bag).files]
    assert listed == ["bag_0.mcap", "bag_1.mcap"]  # the finished files only
    with pytest.raises(RecordingError, match="unfinished.*recover"):
        BagReader(bag)
    recover(bag)
    assert [f.path for f in read_metadata(bag).files] == ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap"]
    assert len(read_mcap_ros2(bag)) == len(log_times(bag)) == 4 * 130


def test_a_refused_start_leaves_no_bag_behind(tmp_path):
    with pytest.raises(RecordingError, match="not enough free space"):
        BagWriter(tmp_path / "bag", BagOptions(min_free_bytes=1 << 62)).open()
    assert not (tmp_path / "bag").exists()
    with BagWriter(tmp_path / "bag") as writer:  # the retry is not "bag already exists"
        writer.add_topic("/x", "std_msgs/msg/UInt8")
    assert yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())
