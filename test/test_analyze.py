"""vibro-analyze: the verdict's scope and the large-motion check on the command line."""

from __future__ import annotations

import json
import subprocess
import sys

import yaml


def _analyze(*args):
    return subprocess.run([sys.executable, "-m", "vibro_ros.analyze", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_default_scenario_passes_both_checks(config_dir):
    run = _analyze(config_dir / "default.yaml")
    assert run.returncode == 0, run.stderr
    assert "VERDICT: OK" in run.stdout and "small motions" in run.stdout
    assert "LARGE MOTION: OK" in run.stdout


def test_steep_leg_is_flagged_by_the_large_motion_check(config_dir, tmp_path):
    doc = yaml.safe_load((config_dir / "default.yaml").read_text())
    (section,) = doc.values()
    section["ros__parameters"]["phi10"] = 1.0471975511965976   # pi/3
    path = tmp_path / "steep.yaml"
    path.write_text(yaml.safe_dump(doc))
    run = _analyze(path)
    assert run.returncode == 1
    assert "VERDICT: OK" in run.stdout and "LARGE MOTION: OK" not in run.stdout
    assert "LARGE MOTION:" in run.stdout
    out = json.loads(_analyze(path, "--json").stdout)
    assert out["ok"] is True and out["verdict_scope"] == "small motions"
    assert out["large_motion"]["ok"] is False and 1.0 < out["large_motion"]["time"] < 2.0
    skipped = _analyze(path, "--motion-check", "0")
    assert skipped.returncode == 0 and "LARGE MOTION" not in skipped.stdout


def test_bad_duration_is_one_line_and_exit_2(config_dir):
    run = _analyze(config_dir / "default.yaml", "--motion-check", "-1")
    assert run.returncode == 2 and "--motion-check" in run.stderr
