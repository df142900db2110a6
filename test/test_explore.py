"""vibro-explore: the report's findings are computed from its maps, and it writes where told."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from vibro_ros.config import load_scenario
from tools.explore.figures import figures
from tools.explore.findings import Findings
from tools.explore.text import report
from vibro_ros.explore.maps import run_maps, run_optimum, specs
from vibro_ros.model.analysis import analyze

CONFIG = Path(__file__).resolve().parents[1] / "config" / "default.yaml"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The report on coarse grids (what ``vibro-explore --quick`` does), into a temp folder."""
    base = load_scenario(CONFIG).params
    maps = run_maps(base, quick=True, progress=False)
    optimum = run_optimum(base, quick=True, progress=False)
    f = Findings.of(base, maps)
    out = tmp_path_factory.mktemp("explore")
    figs = figures(base, maps, f, out / "img")
    meta = {"lanes": 1, "wall": 1.0, "machine": "test", "optimum": optimum, "config": "default"}
    return base, f, out, report(base, maps, f, figs, specs(True), meta)


def test_the_report_quotes_the_analysis_and_links_its_figures(quick):
    base, f, out, text = quick
    assert text.startswith("# Exploration")
    assert f"ω2 = {analyze(base).modes[1].omega:.2f} rad/s" in text
    links = re.findall(r"\]\((img/explore_\w+\.png)\)", text)
    assert len(links) == 4
    for link in links:
        assert (out / link).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_each_finding_is_stated_only_where_the_data_has_it(quick):
    """The sentences that state a finding follow the findings, not a fixed text."""
    base, f, _, text = quick
    k = f.stiffness
    assert ("the optimum follows ω2" in text) == k.follows_w2
    assert ("the optimum does not follow ω2 closely" in text) == (not k.follows_w2)
    assert ("The feet never leave the ground along this line." in text) == (not f.resonance.detached_w)
    assert ("Nowhere along this line does the robot walk backward" in text) == (not f.resonance.reverse_w)
    assert ("No lane walks backward in this map." in text) == (f.phase.reverse == 0)
    assert ("No lane of any map walks backward." in text) == (
        not f.resonance.reverse_w and not f.phase.reverse and not f.force.reverse and not k.reverse)
    where = "below" if f.modes.w0 < f.resonance.best_w else "above"
    assert f"The base {f.modes.w0:g} rad/s is {where} the peak frequency" in text
    feet = "massless feet" if base.foot_mass == 0 else f"feet of {base.foot_mass:g} kg"
    assert f"k1 = {base.k1:g} N/m, k2 = {base.k2:g} N/m, {feet}" in text


def test_following_w2_means_a_close_correlation_and_a_narrow_ratio(quick):
    """The finding's own rule, on clear cases either side (not a copy of its thresholds)."""
    import dataclasses
    k = quick[1].stiffness
    assert dataclasses.replace(k, corr=0.99, ratio=(0.70, 0.72)).follows_w2
    assert not dataclasses.replace(k, corr=0.30, ratio=(0.70, 0.72)).follows_w2
    assert not dataclasses.replace(k, corr=0.99, ratio=(0.30, 0.80)).follows_w2


def test_vibro_explore_prints_each_maps_fastest_lane(quick, tmp_path):
    """The installed tool's summary: the fastest lane is the fastest valid lane of its map."""
    from vibro_ros.explore.cli import summary
    base = quick[0]
    maps = run_maps(base, quick=True, progress=False)
    s = summary(maps, run_optimum(base, quick=True, progress=False))
    for name, r in maps.items():
        speeds = [v for v, ok in zip(r["mean_speed"], r["valid"]) if ok]
        assert s[name]["fastest"]["mean_speed"] == max(speeds) and s[name]["lanes"] == len(r["lane"])
    out = subprocess.run([str(Path(sys.executable).parent / "vibro-explore"), "--help"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "--output" in out.stdout and "--quick" in out.stdout
