"""Parameter files: the shipped scenarios load, and every bad value is refused by name."""

from __future__ import annotations

import math

import pytest
import yaml

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import FORCE_LIMIT_WEIGHTS, Params, force_limit



def write(tmp_path, parameters, name="s.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"vibro_sim": {"ros__parameters": parameters}}))
    return path


def test_default_scenario_is_the_paper_set_with_stiff_leg_1(default_params, paper_params):
    assert default_params.k1 == 1.0e4 and paper_params.k1 == 0.0
    for p in (default_params, paper_params):
        assert (p.m1, p.k2, p.c1, p.c2, p.mu_k, p.mu_s, p.l_db0) == (30.0, 3e4, 0.0, 50.0, 0.5, 0.6, 0.2)
        assert p.phi10 == pytest.approx(math.pi / 4) and p.phi20 == pytest.approx(math.pi / 2)
        assert (p.excitation.x.amplitude, p.excitation.x.omega) == (100.0, 30.0)
        assert (p.excitation.y.amplitude, p.excitation.y.omega) == (100.0, 30.0)


@pytest.mark.parametrize("name, value, words", [
    ("m1", -1.0, ["'m1'", "-1.0", "range"]),
    ("m1", 0.0, ["'m1'", "range"]),
    ("k2", -5.0, ["'k2'", "-5.0"]),
    ("c1", -0.1, ["'c1'"]),
    ("foot_mass", -1.0, ["'foot_mass'"]),
    ("mu_s", float("nan"), ["'mu_s'", "finite"]),
    ("g", float("inf"), ["'g'", "finite"]),
    ("phi10", 0.0, ["'phi10'", "range"]),
    ("phi20", 3.5, ["'phi20'", "3.5"]),
    ("mu_k", 0.7, ["'mu_k'", "exceeds", "'mu_s'"]),
    ("k1", "stiff", ["'k1'", "number", "'stiff'"]),
    ("k1", True, ["'k1'", "number"]),
    ("allow_unstable", "yes", ["allow_unstable"]),
    ("stop_min_ratio", 1.0, ["'stop_min_ratio'", "range"]),
    ("stop_max_ratio", 0.9, ["'stop_max_ratio'", "range"]),
    ("stop_stiffness", -1.0, ["'stop_stiffness'"]),
    ("ground_stiffness", 0.0, ["'ground_stiffness'", "range"]),
    ("body_clearance", 0.2, ["'body_clearance'", "hinge height"]),
])
def test_bad_value_is_refused_naming_it(tmp_path, name, value, words):
    with pytest.raises(ConfigError) as info:
        load_scenario(write(tmp_path, {name: value}))
    for word in words:
        assert word in str(info.value)


def test_bad_excitation_entry_names_the_axis(tmp_path):
    with pytest.raises(ConfigError, match=r"excitation\.y\.omega"):
        load_scenario(write(tmp_path, {"excitation": {"y": {"omega": -3.0}}}))
    with pytest.raises(ConfigError, match=r"excitation\.x\.amplitude.*finite"):
        load_scenario(write(tmp_path, {"excitation": {"x": {"amplitude": float("nan")}}}))


def test_parallel_legs_are_refused():
    with pytest.raises(ConfigError, match="parallel"):
        Params(phi10=math.pi / 3, phi20=2 * math.pi / 3)


def test_massless_feet_without_horizontal_damping_are_refused():
    with pytest.raises(ConfigError, match="foot_mass"):
        Params(c1=0.0, c2=0.0, foot_mass=0.0)
    assert Params(c1=0.0, c2=0.0, foot_mass=0.5).foot_mass == 0.5


def test_unknown_keys_and_wrong_shapes_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="unknown parameter.*'k3'"):
        load_scenario(write(tmp_path, {"k3": 1.0}))
    with pytest.raises(ConfigError, match="unknown parameter.*excitation.z.omega"):
        load_scenario(write(tmp_path, {"excitation": {"z": {"omega": 1.0}}}))
    bad = tmp_path / "list.yaml"
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_scenario(bad)
    nosection = tmp_path / "nosec.yaml"
    nosection.write_text("vibro_sim: {m1: 3}\nother: {}\n")
    with pytest.raises(ConfigError, match="ros__parameters"):
        load_scenario(nosection)
    broken = tmp_path / "broken.yaml"
    broken.write_text("vibro_sim: {ros__parameters: [1, 2\n")
    with pytest.raises(ConfigError, match="YAML"):
        load_scenario(broken)
    with pytest.raises(ConfigError, match="cannot read"):
        load_scenario(tmp_path / "missing.yaml")


def test_bad_node_setting_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="'physics_rate'"):
        load_scenario(write(tmp_path, {"physics_rate": 0.0}))
    with pytest.raises(ConfigError, match="'publish_rate'.*exceeds"):
        load_scenario(write(tmp_path, {"physics_rate": 100.0, "publish_rate": 200.0}))


def test_nothing_half_loads(tmp_path):
    """One bad value anywhere refuses the whole file: no partly-applied parameter set."""
    path = write(tmp_path, {"m1": 10.0, "k2": 5e4, "c2": -1.0})
    with pytest.raises(ConfigError, match="'c2'"):
        load_scenario(path)


def test_frozen_and_replace_revalidates(default_params):
    with pytest.raises(AttributeError):
        default_params.m1 = 3.0
    assert default_params.replace(m1=10.0).m1 == 10.0
    with pytest.raises(ConfigError, match="'m1'"):
        default_params.replace(m1=-1.0)
    assert default_params.with_excitation(x_omega=25.0).excitation.x.omega == 25.0
    with pytest.raises(ConfigError, match="unknown excitation entry"):
        default_params.with_excitation(z_omega=1.0)


def test_excitation_names_one_axis_and_both_axes(default_params):
    """x_omega sets one axis, omega both: the names vibro-sweep and vibro-optimize take too."""
    both = default_params.with_excitation(omega=20.0, y_phase=0.5)
    assert (both.excitation.x.omega, both.excitation.y.omega, both.excitation.y.phase) == (20.0, 20.0, 0.5)
    assert both == default_params.with_excitation(x_omega=20.0, y_omega=20.0, y_phase=0.5)


@pytest.mark.parametrize("axis, field", [("x", "offset"), ("y", "offset"), ("y", "amplitude")])
def test_forces_beyond_what_the_model_integrates_are_refused(axis, field):
    base = Params()
    limit = force_limit(base)
    assert limit == pytest.approx(FORCE_LIMIT_WEIGHTS * base.m1 * base.g)
    base.with_excitation(**{f"{axis}_{field}": limit / 2})  # within the bound: accepted
    with pytest.raises(ConfigError, match=rf"excitation.{axis}: .* exceeds .*body's weight"):
        base.with_excitation(**{f"{axis}_{field}": 1e200})
