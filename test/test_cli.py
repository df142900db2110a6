"""The tools' shared checks (vibro_ros/cli.py): strict JSON, up-front writability, seconds."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vibro_ros.cli import check_writable, json_text, positive_seconds
from vibro_ros.exceptions import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_every_program_on_the_path_has_the_vibro_prefix():
    """pip puts the console scripts on the venv's PATH: none may take a generic name (`play`
    would shadow SoX's); the ROS names are for `ros2 run` (test/ros/test_package_build.py)."""
    from importlib.metadata import distribution
    names = {ep.name for ep in distribution("vibro_ros").entry_points
             if ep.group == "console_scripts"}
    assert {"vibro-sim", "vibro-drive", "vibro-fleet", "vibro-speed-controller", "vibro-record",
            "vibro-play", "vibro-recover", "vibro-run"} <= names
    assert all(name.startswith("vibro-") for name in names), sorted(names)
    bin_dir = Path(sys.executable).parent
    assert all((bin_dir / name).is_file() for name in names)
    assert not any((bin_dir / n).exists() for n in ("sim", "drive", "play", "speed_controller"))


def strict(text: str):
    def refuse(token):
        raise ValueError(f"{token} is not JSON")
    return json.loads(text, parse_constant=refuse)


def test_json_text_has_no_nan():
    value = {"a": math.nan, "b": [np.float64(1.5), -math.inf], "c": np.array([1.0, np.nan]),
             "d": {"e": np.int64(3)}, "f": "nan"}
    assert strict(json_text(value)) == {"a": None, "b": [1.5, None], "c": [1.0, None],
                                        "d": {"e": 3}, "f": "nan"}


def test_analyze_json_of_a_refused_scenario_is_strict():
    """config/paper.yaml has a mode without a frequency: null, not the invalid token NaN."""
    out = subprocess.run([sys.executable, "-m", "vibro_ros.analyze", "config/paper.yaml", "--json"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 1, out.stderr
    data = strict(out.stdout)
    assert data["ok"] is False and data["modes"][0]["frequency_hz"] is None


def test_check_writable_touches_nothing(tmp_path):
    existing = tmp_path / "keep.csv"
    existing.write_text("old")
    check_writable(existing, "--csv")
    check_writable(tmp_path / "new.csv", "--csv")
    assert existing.read_text() == "old" and not (tmp_path / "new.csv").exists()
    with pytest.raises(ConfigError, match="--csv .* is a directory"):
        check_writable(tmp_path, "--csv")
    with pytest.raises(ConfigError, match="the directory .*missing.* does not exist"):
        check_writable(tmp_path / "missing" / "x.csv", "--csv")


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, True])
def test_positive_seconds_refuses(value):
    with pytest.raises(ConfigError, match="--period must be a finite number of seconds > 0"):
        positive_seconds(value, "--period")


# Every tool's main and the arguments it needs besides an option under test (a config where
# it takes one positionally and has no default).
TOOLS = {
    "vibro-analyze": ("vibro_ros.analyze", ["config/default.yaml"]),
    "vibro-run": ("vibro_ros.run", ["config/default.yaml"]),
    "vibro-validate": ("vibro_ros.validate", []),
    "vibro-sweep": ("vibro_ros.sweep.cli", ["config/default.yaml", "-p", "omega=30"]),
    "vibro-optimize": ("vibro_ros.optimize", ["config/default.yaml", "-b", "omega=20:40"]),
    "vibro-explore": ("vibro_ros.explore.cli", []),
    "vibro-speed-map": ("vibro_ros.control.cli", ["config/default.yaml"]),
    "vibro-crosscheck": ("vibro_ros.crosscheck.cli", []),
    "vibro-robustness": ("vibro_ros.robustness.cli", []),
    # the repository's doc writers (tools/, not installed) follow the same contract
    "python -m tools.validate": ("tools.validate", []),
    "python -m tools.explore": ("tools.explore.__main__", []),
    "python -m tools.crosscheck": ("tools.crosscheck.__main__", []),
    "python -m tools.robustness": ("tools.robustness.__main__", []),
    "python -m tools.control": ("tools.control.report", []),
}
DOC_WRITERS = {name for name in TOOLS if name.startswith("python -m tools.")}
# every tool but these can write a file
WRITERS = set(TOOLS) - {"vibro-analyze", "vibro-crosscheck", "vibro-robustness"}
# The tools whose config is positional but optional: they take another file in its place.
CONFIG_FIRST = {"vibro-analyze", "vibro-run", "vibro-sweep", "vibro-optimize", "vibro-explore",
                "vibro-speed-map", "vibro-crosscheck", "vibro-robustness",
                "python -m tools.explore", "python -m tools.crosscheck",
                "python -m tools.robustness", "python -m tools.control"}


def tool(name):
    import importlib
    module, args = TOOLS[name]
    return importlib.import_module(module).main, args


def one_line_exit_2(capsys, call) -> str:
    with pytest.raises(SystemExit) as exc:
        call()
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert err.count("\n") == 1 and "usage:" not in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("name", sorted(TOOLS))
def test_a_bad_option_is_one_line_and_exit_2(capsys, monkeypatch, name):
    monkeypatch.chdir(ROOT)
    main, args = tool(name)
    err = one_line_exit_2(capsys, lambda: main([*args, "--no-such-option"]))
    assert "--no-such-option" in err


@pytest.mark.parametrize("name", sorted(CONFIG_FIRST))
def test_a_missing_config_is_one_line_and_exit_2(capsys, monkeypatch, tmp_path, name):
    monkeypatch.chdir(ROOT)
    main, args = tool(name)
    rest = args[1:] if args and args[0].endswith(".yaml") else args
    out = ["-o", str(tmp_path / "out.txt")] if name in WRITERS else []
    err = one_line_exit_2(capsys, lambda: main([str(tmp_path / "nope.yaml"), *rest, *out]))
    assert "nope.yaml" in err


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_an_output_in_a_missing_directory_is_refused_and_nothing_is_created(capsys, monkeypatch,
                                                                            tmp_path, name):
    monkeypatch.chdir(ROOT)
    main, args = tool(name)
    target = tmp_path / "missing" / "deeper" / "out.file"
    err = one_line_exit_2(capsys, lambda: main([*args, "--quiet", "-o", str(target)]))
    assert "does not exist" in err and not (tmp_path / "missing").exists()


@pytest.mark.parametrize("name", sorted(TOOLS))
def test_every_tool_speaks_the_one_vocabulary(capsys, name):
    """--quiet everywhere, -o/--output the file written; --json, where there, is a flag; no
    tool writes the repository's docs unless --write says so (the tools that can have it)."""
    main, _ = tool(name)
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    text = capsys.readouterr().out
    assert exc.value.code == 0
    assert "--quiet" in text, text
    assert ("-o FILE, --output FILE" in text) == (name in WRITERS), text
    assert "--json FILE" not in text and "--json JSON" not in text
    for old in ("--csv", "--out ", "--doc", "--no-write", "--config"):
        assert old not in text, (name, old)
    # only the repository's doc writers write the repository's docs, and only when asked
    assert ("--write" in text) == (name in DOC_WRITERS), name


def test_the_doc_writers_leave_the_docs_alone_by_default(capsys, monkeypatch):
    """Without --write a doc writer prints; with it, it writes its section of the docs."""
    from tools.control import report
    writes = []
    monkeypatch.setattr(report, "write", lambda path, text: writes.append(path))
    monkeypatch.setattr(report, "section", lambda config, figure: "SECTION\n")
    assert report.main([]) == 0
    assert capsys.readouterr().out == "SECTION\n" and writes == []
    assert report.main(["--write", "--quiet"]) == 0 and writes == [report.DOC]


def test_a_closed_pipe_ends_a_tool_quietly():
    """`vibro-analyze --json | head -c 20`: no BrokenPipeError traceback."""
    done = subprocess.run(f'"{sys.executable}" -m vibro_ros.analyze config/default.yaml --json '
                          "--motion-check 0 | head -c 20", shell=True, cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert len(done.stdout) == 20 and done.stderr == "", done.stderr


@pytest.mark.parametrize("program", ["vibro-sim", "vibro-drive", "vibro-fleet",
                                     "vibro-speed-controller", "vibro-record", "vibro-play",
                                     "vibro-recover"])
def test_the_ros_executables_refuse_a_bad_option_in_one_line(ros_env, program):
    """The same contract for the ROS executables: one line naming the program as called."""
    bag = ["no_such_bag"] if program in ("vibro-play", "vibro-recover") else []
    done = subprocess.run([str(Path(sys.executable).parent / program), *bag, "--no-such-option"],
                          env=ros_env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "usage:" not in done.stderr, done.stderr
    assert done.stderr.startswith(f"{program}: error:") and "--no-such-option" in done.stderr
