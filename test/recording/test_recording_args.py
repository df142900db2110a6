"""record and play refuse hostile numbers in one line with exit 2, before any bag or ROS
context exists; their --help shows defaults only where there are some."""

from __future__ import annotations

import pytest

from vibro_ros.recording import play, record_node


@pytest.mark.parametrize("args, message", [
    (["--split-duration", "nan"], "--split-duration must be a finite number >= 0 and <= 1e+09, got nan"),
    (["--flush-interval", "nan"], "--flush-interval must be a finite number"),
    (["--flush-interval", "inf"], "--flush-interval must be a finite number"),
    (["--poll", "-1"], "--poll must be a finite number > 0"),
    (["--chunk-size", "0"], "--chunk-size must be a finite number >= 1"),
    # these wrote 170 files a second and then hung after SIGINT
    (["--split-size", "1"], "--split-size must be 0 (one file) or at least 1048576 bytes"),
    (["--split-duration", "1e-9"], "--split-duration must be 0 (one file) or at least 1 s"),
])
def test_record_refuses_bad_numbers(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exit_:
        record_node.parse_args(["-o", str(tmp_path / "bag"), *args])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "bag").exists()


@pytest.mark.parametrize("args, message", [
    (["--wait-for-subscribers", "nan"], "--wait-for-subscribers must be a finite number"),
    (["--start-offset", "nan"], "--start-offset must be a finite number"),
    (["--start-offset", "inf"], "--start-offset must be a finite number"),
    (["--clock", "1e7"], "--clock must be a finite number >= 0 and <= 1000"),
    (["--rate", "0"], "--rate must be a finite number > 0"),
])
def test_play_refuses_bad_numbers(capsys, args, message):
    with pytest.raises(SystemExit) as exit_:
        play.parse_args(["bags/default_10s", *args])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_record_help_shows_no_none_defaults(capsys):
    with pytest.raises(SystemExit):
        record_node.parse_args(["--help"])
    out = capsys.readouterr().out
    assert "(default: None)" not in out and "(default: the sim's topics)" in out
    assert "(default: 1.0)" in out  # --flush-interval
