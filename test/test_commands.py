"""The headless commands: run (JSON summary, CSV history, errors) and validate (the report)."""

from __future__ import annotations

import csv
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tools import validate as validate_doc
from vibro_ros import validate
from vibro_ros.config import load_scenario
from vibro_ros.model.simulate import COLUMNS, simulate, summarize

ROOT = Path(__file__).resolve().parents[1]


def run(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "vibro_ros.run", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def test_run_prints_the_documented_json(tmp_path):
    out = run("config/default.yaml", "--duration", "1.0", "--json", "--output", tmp_path / "h.csv")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    for key in ("duration", "average_speed", "max_abs_y", "max_vx", "max_abs_vy", "mode_share",
                "energy_residual"):
        assert key in summary
    assert summary["duration"] == pytest.approx(1.0)
    assert set(summary["mode_share"]) == {"STICK", "SLIP_FORWARD", "SLIP_BACKWARD", "FLIGHT"}
    assert sum(summary["mode_share"].values()) == pytest.approx(1.0)
    assert summary["average_speed"] > 0.0
    with open(tmp_path / "h.csv") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == COLUMNS and len(rows) == 1 + 1001
    # energy_residual is relative, energy_residual_joules in joules (docs/model.md), in the
    # JSON as in the CSV's last row.
    joules = float(rows[-1][COLUMNS.index("energy_residual_joules")])
    assert joules == pytest.approx(summary["energy_residual_joules"], rel=1e-9, abs=1e-15)
    assert 0.0 <= summary["energy_residual"] < 1e-5 and "energy_residual" not in rows[0]
    x_end = float(rows[-1][COLUMNS.index("x")])
    assert x_end == pytest.approx(summary["average_speed"] * 1.0, rel=1e-9)


def test_run_refuses_bad_input_with_a_clear_message(tmp_path):
    paper = run("config/paper.yaml", "--duration", "1")
    assert paper.returncode == 2 and "no stable rest state" in paper.stderr
    assert "Traceback" not in paper.stderr
    missing = run(tmp_path / "nope.yaml")
    assert missing.returncode == 2 and "nope.yaml" in missing.stderr
    duration = run("config/default.yaml", "--duration", "-1")
    assert duration.returncode == 2 and "--duration" in duration.stderr
    unwritable = run("config/default.yaml", "--duration", "0.1", "--output", tmp_path / "no" / "h.csv")
    assert unwritable.returncode == 2 and "h.csv" in unwritable.stderr


def test_validate_writes_the_report_and_keeps_foreign_sections(tmp_path):
    target = tmp_path / "validation.md"
    target.write_text("old\n<!-- crosscheck:begin -->\nMUJOCO TABLE\n<!-- crosscheck:end -->\n"
                      "<!-- robustness:begin -->\nCAMPAIGN TABLE\n<!-- robustness:end -->\n")
    assert validate_doc.main(["--quiet", "--output", str(target)]) == 0
    text = target.read_text()
    assert "MUJOCO TABLE" in text and "CAMPAIGN TABLE" in text and "Not generated yet" not in text
    # The paper's figure beside the one the massless scenario gives over the same window.
    params = load_scenario(ROOT / "config" / "massless.yaml").params
    speed = summarize(simulate(params, validate.WINDOW)).average_speed
    paper = dict((name, value) for name, value, _, _ in validate.PAPER_FIGURES)["average speed"]
    assert f"| average speed | {paper:g} m/s | {speed:.4g} m/s | {speed / paper:.2f} |" in text
    assert "VERDICT: REJECTED" in text and "VERDICT: OK" in text
    assert not re.search(r"\bnan\b", text, flags=re.I)
    # The plots are written beside the report, where its links point.
    for link in re.findall(r"\]\((img/[^)]+\.png)\)", text):
        assert (tmp_path / link).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", link
    assert len(re.findall(r"\]\((img/[^)]+\.png)\)", text)) == 2


def doc_block(path: Path, after: str, lang: str) -> str:
    """The first ```lang code block after the text ``after`` in a doc."""
    text = path.read_text()
    rest = text[text.index(after):]
    return rest.split(f"```{lang}\n", 1)[1].split("```", 1)[0]


@pytest.mark.vibro_sim(params={"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0})
def test_the_minimal_driver_of_ros_interface_md_walks_the_robot(vibro_sim):
    """docs/ros_interface.md's driver, as written, with the sim's generator off."""
    code = doc_block(ROOT / "docs" / "ros_interface.md", "A minimal driver", "python")
    space: dict = {}
    exec(compile(code, "ros_interface.md", "exec"), space)
    vibro_sim.add_node(space["Push"](**vibro_sim.node_options()))
    vibro_sim.advance(4.0)
    assert vibro_sim.never_failed and vibro_sim.distance > 0.2


def readme_commands() -> list[str]:
    """The README's headless-tool commands (one per line of its block)."""
    block = doc_block(ROOT / "README.md", "## Headless tools", "bash")
    return [line.split("  #")[0].strip() for line in block.splitlines()
            if line.startswith(".venv/bin/")]


# The README's quick commands (seconds each) and the exit status they are documented with.
QUICK = {"vibro-analyze config/default.yaml": 0, "vibro-analyze config/paper.yaml": 1,
         "vibro-run config/default.yaml": 0, "vibro-speed-map config/default.yaml": 0}


@pytest.mark.parametrize("command", [c for c in readme_commands()
                                     if any(c.startswith(f".venv/bin/{q}") for q in QUICK)])
def test_the_readmes_quick_commands_work_as_written(tmp_path, command):
    """Run in a scratch folder (the commands write run.csv, map.csv) that sees config/."""
    (tmp_path / "config").symlink_to(ROOT / "config")
    (tmp_path / ".venv").mkdir()
    (tmp_path / ".venv" / "bin").symlink_to(Path(sys.executable).parent)
    done = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    want = next(code for q, code in QUICK.items() if command.startswith(f".venv/bin/{q}"))
    assert done.returncode == want, f"{command}\n{done.stdout}\n{done.stderr}"
    assert "Traceback" not in done.stderr
    assert set(readme_commands()) >= {c for c in readme_commands() if "vibro-run" in c}


def test_make_sim_takes_the_programs_and_the_ros_arguments_apart(ros_env):
    """README: `make sim ARGS="--duration 2" ROS_ARGS="-p real_time_factor:=0.0"`."""
    if not shutil.which("make"):
        pytest.skip("no make")
    done = subprocess.run(["make", "--no-print-directory", "sim", "ARGS=--duration 0.2",
                           "ROS_ARGS=-p real_time_factor:=0.0 -p status_period:=0.0"],
                          cwd=ROOT, env=ros_env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "real-time factor 0" in done.stdout + done.stderr
    assert "stopped at sim time 0.200 s" in done.stdout + done.stderr
