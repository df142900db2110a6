"""The MuJoCo cross-check: the generated model, its settings, and agreement (short version).

``mujoco`` is a dev extra: every test that needs it is skipped cleanly where it is missing.
The full comparison is ``python -m vibro_ros.crosscheck`` (docs/validation.md); here the quick
version (three scenarios, 4 s windows) must pass the same acceptance rules.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vibro_ros.model
from vibro_ros.crosscheck.mjcf import DEFAULT_SETTINGS, mujoco_available

needs_mujoco = pytest.mark.skipif(not mujoco_available(), reason="mujoco (a dev extra) is not installed")


def test_model_package_does_not_need_mujoco():
    """Importing the model (and the cross-check with its MuJoCo module) never imports mujoco;
    without it the module says so instead of failing at import."""
    code = ("import sys\n"
            "import vibro_ros.model, vibro_ros.model.stepper, vibro_ros.crosscheck\n"
            "import vibro_ros.crosscheck.mjcf as mm, vibro_ros.crosscheck.mujoco_model\n"
            "assert 'mujoco' not in sys.modules, 'mujoco imported eagerly'\n"
            "sys.modules['mujoco'] = None  # as if not installed\n"
            "assert not mm.mujoco_available()\n"
            "try:\n"
            "    mm.build_mjcf  # generating text needs no mujoco\n"
            "    mm.import_mujoco()\n"
            "except ImportError as exc:\n"
            "    assert 'requirements-dev' in str(exc)\n"
            "else:\n"
            "    raise AssertionError('expected ImportError')\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_model_package_holds_no_engine():
    """vibro_ros.model stays pure numpy/scipy: the MuJoCo twin lives in vibro_ros.crosscheck."""
    model_dir = Path(vibro_ros.model.__file__).parent
    assert not (model_dir / "mujoco_model.py").exists()
    assert not [f.name for f in model_dir.glob("*.py") if "import mujoco" in f.read_text()]


def test_module_and_console_script_start():
    """``python -m vibro_ros.crosscheck`` and ``vibro-crosscheck`` reach the argument parser."""
    run = subprocess.run([sys.executable, "-m", "vibro_ros.crosscheck", "--help"],
                         capture_output=True, text=True, check=True)
    assert run.stdout.startswith("usage: vibro-crosscheck") and "--quick" in run.stdout
    script = Path(sys.executable).parent / "vibro-crosscheck"
    if script.exists():
        assert subprocess.run([str(script), "--help"], capture_output=True).returncode == 0


def test_mjcf_is_generated_without_mujoco(default_params):
    from vibro_ros.crosscheck.mjcf import build_mjcf
    xml = build_mjcf(default_params, n_robots=2)
    assert xml.count("<spatial") == 4 and 'name="body1"' in xml
    assert "preload" not in xml   # both legs have stiffness: spring lengths carry the preloads


def _body_force(robots):
    """Generalized force of legs, preload actuators and gravity on each body joint [N]."""
    d = robots.data
    total = d.qfrc_passive + d.qfrc_actuator
    m1 = robots.params[0].m1
    return total[robots.v_bx], total[robots.v_bz] - m1 * robots.params[0].g


@needs_mujoco
@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.004, -0.003), (-0.01, 0.006)])
@pytest.mark.parametrize("scenario", ["default", "paper"])
def test_leg_forces_match_the_model(offset, scenario, default_params, paper_params):
    """At any body offset and velocity, MuJoCo's tendon springs, dampers and preload actuator
    push the body exactly as vibro_ros's legs do (geometry, preloads, compression sign)."""
    mujoco = pytest.importorskip("mujoco")
    from vibro_ros.crosscheck.mujoco_model import build_model
    import numpy as np
    from vibro_ros.model import layout
    from vibro_ros.model.geometry import rest_geometry
    from vibro_ros.model.lanes import lane_parameters
    from vibro_ros.model.physics import F_FH, F_FV, forces_at
    params = default_params if scenario == "default" else paper_params.replace(allow_unstable=True)
    robots = build_model(params, settle=False)
    d = robots.data
    u, y = offset
    vx, vy = 0.05, -0.03
    d.qpos[robots.q_bx], d.qpos[robots.q_bz] = u, y
    d.qvel[robots.v_bx], d.qvel[robots.v_bz] = vx, vy
    mujoco.mj_forward(robots.model, d)
    fx, fz = _body_force(robots)
    massive = params.replace(foot_mass=0.3)
    s = np.zeros(layout.NS)
    s[0], s[1], s[2], s[3] = u, y, vx, vy
    f = forces_at(0.0, s, np.zeros(layout.NM, dtype=np.int64), lane_parameters(massive, 1e-3),
                  np.zeros(layout.NA), 0.0, 0.0)
    weight = params.m1 * params.g
    assert fx[0] == pytest.approx(f[F_FH], abs=1e-9 * weight)
    assert fz[0] == pytest.approx(f[F_FV] - weight, abs=1e-9 * weight)
    if scenario == "paper":   # k1 = 0: the preload comes from the constant-force actuator
        j = mujoco.mj_name2id(robots.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "preload1_0")
        assert d.actuator_force[j] == pytest.approx(rest_geometry(massive).p1)


@needs_mujoco
@pytest.mark.parametrize("depth, rate", [(0.004, 0.0), (0.004, 0.5), (0.004, -0.5), (0.0004, -0.5),
                                         (-0.004, 0.0), (-0.0001, 2.0)])
def test_end_stops_push_like_the_model(default_params, depth, rate):
    """Leg 1 (vertical) pushed ``depth`` [m] past its short stop, shortening at ``rate``
    [m/s]: the stop actuators give k*depth + c*rate, never pulling (0 where that is < 0 or
    the leg is inside its range, even while it rushes towards the stop); the long stop stays
    silent."""
    mujoco = pytest.importorskip("mujoco")
    from vibro_ros.crosscheck.mujoco_model import build_model
    from vibro_ros.model.motion_check import leg_stop_lengths
    p = default_params.replace(body_clearance=0.01)
    robots = build_model(p, settle=False)
    m, d = robots.model, robots.data
    (lo, _), _ = leg_stop_lengths(p)
    h = lo / p.stop_min_ratio            # leg 1 is vertical: its rest length is the hinge height
    d.qpos[robots.q_bz] = lo - depth - h  # body down: leg 1 = lo - depth
    d.qvel[robots.v_bz] = -rate
    robots._gates.was[:] = True   # engaged already: the law that follows the impact
    robots.gate()
    mujoco.mj_forward(m, d)
    leg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "leg1_0")
    assert d.ten_length[leg] == pytest.approx(lo - depth, abs=1e-12)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"stop_{side}_leg1_0")
           for side in ("short", "long")]
    expected = max(0.0, p.stop_stiffness * depth + p.stop_damping * rate) if depth > 0 else 0.0
    assert d.actuator_force[ids[0]] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert d.actuator_force[ids[1]] == 0.0


def test_body_bottom_sits_body_clearance_above_the_floor(default_params):
    """The MJCF's bottom box (shown, touching nothing): its underside is body_clearance above
    the plane at rest, where the floor actuator starts to push."""
    import re
    from vibro_ros.crosscheck.mjcf import BOTTOM_HALF, DEFAULT_SETTINGS, build_mjcf
    from vibro_ros.model.geometry import rest_geometry
    xml = build_mjcf(default_params)
    z_body = DEFAULT_SETTINGS.foot_radius + rest_geometry(default_params).h
    offset = float(re.search(r'name="bottom0".*?pos="0 0 ([-0-9.e]+)"', xml, re.S).group(1))
    assert z_body + offset - BOTTOM_HALF == pytest.approx(default_params.body_clearance, abs=1e-12)
    assert re.search(r'name="bottom0"[^>]*contype="0" conaffinity="0"', xml)


@needs_mujoco
@pytest.mark.parametrize("depth, rate", [(0.002, 0.0), (0.002, 0.3), (0.002, -0.3), (0.0001, -0.5),
                                         (-0.0001, 1.0)])
def test_floor_pushes_and_holds_like_the_model(default_params, depth, rate):
    """The body ``depth`` [m] below the floor, sinking at ``rate`` [m/s]: the floor actuator
    gives ground_stiffness*depth + ground_damping*rate, never pulling and nothing above the
    floor; the friction bound on the body's horizontal joint is mu times that force."""
    mujoco = pytest.importorskip("mujoco")
    from vibro_ros.crosscheck.mujoco_model import build_model
    p = default_params
    robots = build_model(p, settle=False)
    m, d = robots.model, robots.data
    d.qpos[robots.q_bz] = -p.body_clearance - depth
    d.qvel[robots.v_bz] = -rate
    robots._gates.was[:] = True   # engaged already: the law that follows the impact
    robots.gate()
    mujoco.mj_forward(m, d)
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "floor0")
    expected = max(0.0, p.ground_stiffness * depth + p.ground_damping * rate) if depth > 0 else 0.0
    assert d.actuator_force[floor] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert m.dof_frictionloss[robots.v_bx[0]] == pytest.approx(p.mu_k * expected, rel=1e-9, abs=1e-9)


@needs_mujoco
def test_floor_stops_a_sliding_body_like_coulomb(default_params):
    """A body pressed into the floor sliding (legs and stops cut in the compiled model) loses
    its sliding speed by at most mu_k times the normal impulse, as Coulomb friction on a
    spring-damper floor does (solve_ivp of that law), and bounces off at the same speed."""
    mujoco = pytest.importorskip("mujoco")
    from scipy.integrate import solve_ivp
    from vibro_ros.crosscheck.mujoco_model import build_model
    p = default_params
    k, c, mu, m1, g = p.ground_stiffness, p.ground_damping, p.mu_k, p.m1, p.g
    for vx0 in (0.3, 1.5):   # stopped by the impact / still sliding after it
        robots = build_model(p, DEFAULT_SETTINGS.replace(mu=mu, timestep=2.5e-5), settle=False)
        m, d = robots.model, robots.data
        m.tendon_stiffness[:] = 0.0
        m.tendon_damping[:] = 0.0
        floor = robots._gates.ids[4][0]
        m.actuator_gainprm[[i for i in range(m.nu) if i != floor], :] = 0.0   # stops off
        d.qpos[robots.q_bz] = -p.body_clearance - 1e-9   # just in contact
        d.qvel[robots.v_bx], d.qvel[robots.v_bz] = vx0, -0.85
        robots._gates.was[:] = True   # the compliant law alone (no landing impact)
        mujoco.mj_forward(m, d)
        robots.step(int(round(0.015 / m.opt.timestep)), excite=False)

        def law(_, s):
            depth, rate = -s[1], -s[3]
            n = max(0.0, k * depth + c * rate) if depth > 0 else 0.0
            t = -mu * n * np.sign(s[2]) if s[2] > 0 else 0.0
            return [s[2], s[3], t / m1, n / m1 - g]
        ref = solve_ivp(law, (0.0, 0.015), [0.0, -1e-9, vx0, -0.85], max_step=1e-5, rtol=1e-9,
                        atol=1e-12).y[:, -1]
        # First order in the MuJoCo step (stops and floor switch at step starts): at 25 us the
        # speeds are 3.8e-3 and 1.7e-3 m/s off, half that at 12.5 us.
        assert d.qvel[robots.v_bx[0]] == pytest.approx(ref[2], abs=6e-3)
        assert d.qvel[robots.v_bz[0]] == pytest.approx(ref[3], abs=3e-3)


@needs_mujoco
def test_settled_rest_state_is_static(default_params):
    from vibro_ros.crosscheck.mujoco_model import build_model
    robots = build_model(default_params)
    assert robots.t == 0.0
    pen = robots.penetration()[0]
    assert 0.0 < pen < 1e-4   # soft contact: micrometres
    assert robots.normal_forces()[0] == pytest.approx(
        (default_params.m1 + DEFAULT_SETTINGS.foot_mass(default_params)) * default_params.g, rel=1e-6)
    robots.step(2000, excite=False)   # 0.4 s without excitation: nothing moves
    assert abs(robots.x()[0]) < 1e-9 and abs(robots.y()[0]) < 1e-9
    assert robots.modes()[0] == 0


@needs_mujoco
def test_stick_creep_is_negligible(default_params):
    """MuJoCo's soft friction creeps under a sub-threshold push; with the chosen settings far
    slower than anything the comparison measures."""
    from vibro_ros.crosscheck.probes import block_creep, mechanism_creep
    assert 0.0 <= block_creep(fraction=0.5) < 1e-6
    creep = mechanism_creep(default_params, duration=2.0)
    assert abs(creep) < 1e-4   # m/s; the robot walks at ~0.2 m/s


@needs_mujoco
def test_robots_in_one_model_are_independent(default_params):
    from vibro_ros.crosscheck.mujoco_model import build_model
    from vibro_ros.crosscheck.probes import throughput
    other = default_params.replace(k1=2e4)
    both = build_model([default_params, other])
    single = [build_model(p) for p in (default_params, other)]
    for r in [both] + single:
        r.step(2500)
    x_single = np.array([r.x()[0] for r in single])
    assert np.allclose(both.x(), x_single, atol=1e-6)
    assert both.x()[0] != pytest.approx(both.x()[1], abs=1e-3)
    stats = throughput(default_params, n_robots=4, sim_time=0.05)
    assert stats["robots"] == 4 and stats["robot_steps_per_s"] > 0


@pytest.fixture(scope="module")
def quick_results(massless_params):
    """The cross-check of the paper's massless model (config/massless.yaml) with its twin."""
    if not mujoco_available():
        pytest.skip("mujoco (a dev extra) is not installed")
    from vibro_ros.crosscheck import compute
    return compute(massless_params, quick=True)


@needs_mujoco
def test_quick_crosscheck_agrees(quick_results):
    from vibro_ros.crosscheck.verdicts import ENGINE_TOLERANCE, SPEED_TOLERANCE, verdicts
    vs = verdicts(quick_results)
    assert [v.name for v in vs] == ["default", "omega25", "k1_2e4", "rotor30"]
    for res, v in zip(quick_results.scenarios, vs):
        assert not v.failures, (v.name, v.failures)
        assert v.tight, v.name
        assert v.distance <= SPEED_TOLERANCE, v.name
        # Same physics choices in both engines: speeds and amplitudes agree closely.
        assert abs(v.engine_k) < ENGINE_TOLERANCE and abs(v.engine_s) < ENGINE_TOLERANCE
        assert abs(v.amplitude_k) < 0.03
        # The split is exact and the modes agree.
        total = res.runs["mj_k"].speed / res.runs["model"].speed - 1.0
        assert sum(v.speed_terms) == pytest.approx(total, abs=1e-12)
        a_total = res.runs["mj_k"].amplitude / res.runs["model"].amplitude - 1.0
        assert sum(v.amp_terms) == pytest.approx(a_total, abs=1e-12)
        for a, b in zip(res.runs["twin_k"].share, res.runs["mj_k"].share):
            assert a == pytest.approx(b, abs=0.03)
        assert res.runs["model"].share[3] == 0.0 and res.runs["mj_k"].share[3] < 0.005
    # The mechanism's creep is negligible against the speeds.
    slowest = min(abs(r.runs["model"].speed) for r in quick_results.scenarios)
    assert abs(quick_results.mechanism_creep) < 1e-3 * slowest


@needs_mujoco
def test_section_is_generated_between_markers(quick_results, tmp_path):
    """The script writes only its own section and keeps the rest of validation.md."""
    from tools.crosscheck.__main__ import SECTION
    from tools.crosscheck.report import format_section, plot
    from tools.reporting import write_section
    doc = tmp_path / "validation.md"
    doc.write_text("# Validation\n\nlead's text\n\n<!-- crosscheck:begin -->\nold\n<!-- crosscheck:end -->\n\ntail\n")
    name = plot(quick_results, tmp_path / "img" / "crosscheck_default.png")
    write_section(doc, SECTION, format_section(quick_results, f"img/{name}"))
    text = doc.read_text()
    assert text.startswith("# Validation\n\nlead's text") and text.rstrip().endswith("tail")
    assert "old" not in text and text.count("<!-- crosscheck:begin -->") == 1
    assert "| default |" in text and "MuJoCo settings:" in text and "stick creep" in text
    assert (tmp_path / "img" / "crosscheck_default.png").stat().st_size > 10_000


@needs_mujoco
def test_command_line_runs(tmp_path, capsys):
    """vibro-crosscheck prints; tools.crosscheck writes the section where told."""
    from tools.crosscheck.__main__ import main as write_doc
    from vibro_ros.crosscheck import main
    assert main(["--quick", "--scenario", "default", "--jobs", "1"]) == 0
    captured = capsys.readouterr()
    assert "default" in captured.out and "wall time" in captured.out
    assert "crosscheck: 1/" in captured.err and "runs done" in captured.err   # progress lines
    doc = tmp_path / "v.md"
    assert write_doc(["--quick", "--scenario", "default", "--jobs", "1", "--quiet",
                      "-o", str(doc)]) == 0
    assert "<!-- crosscheck:begin -->" in doc.read_text()
    with pytest.raises(SystemExit) as exc:
        main(["--scenario", "nonsense"])
    assert exc.value.code == 2 and "unknown scenario" in capsys.readouterr().err


def test_window_is_whole_periods(default_params):
    from vibro_ros.crosscheck.scenarios import window_for
    w = window_for(default_params, 4.0, 20.0)
    period = 2 * math.pi / 30.0
    assert w.t0 >= 4.0 and (w.t1 - w.t0) <= 20.0
    assert (w.t0 / period) == pytest.approx(round(w.t0 / period))
    assert ((w.t1 - w.t0) / period) == pytest.approx(round((w.t1 - w.t0) / period))


def test_regimes_provoke_what_they_name(default_params):
    """The regime scenarios: names, what they change, and the jump program's timing."""
    from vibro_ros.crosscheck.scenarios import PulseTrain, regimes
    rs = {sc.name: sc for sc in regimes(default_params)}
    assert list(rs) == ["hop", "landing", "jumps", "stops", "floor"]
    assert rs["jumps"].command == rs["landing"].command
    assert rs["jumps"].params.excitation.x.amplitude == rs["jumps"].params.excitation.y.amplitude == 0.0
    weight = (default_params.m1 + default_params.foot_mass) * default_params.g
    assert rs["hop"].params.excitation.y.amplitude > weight      # lifts the feet off
    jump = rs["landing"].command
    assert isinstance(jump, PulseTrain) and jump.fy > weight
    assert jump.force(0.05) == (jump.fx, jump.fy) and jump.force(0.1) == (0.0, 0.0)
    assert jump.force(1.0) == (jump.fx, jump.fy) and jump.force(1.5) == (0.0, 0.0)
    assert rs["stops"].params.stop_max_ratio - rs["stops"].params.stop_min_ratio < 0.2
    assert rs["floor"].params.body_clearance < default_params.body_clearance


@needs_mujoco
@pytest.mark.parametrize("case", range(6))
def test_twin_impacts_equal_the_model(default_params, case):
    """The twin's plastic impacts (a leg reaching a stop, feet in flight or on the ground,
    at rest or sliding; the body landing on the floor) give the model's velocity jumps."""
    from vibro_ros.crosscheck.impacts import landing, stop_impulse
    from vibro_ros.model import events, impacts, layout, physics
    from vibro_ros.model.lanes import lane_parameters
    p = default_params.replace(mu_s=default_params.mu_k)
    P = lane_parameters(p, 1e-3)
    rng = np.random.default_rng(case)
    s = np.zeros(layout.NS)
    s[2], s[3], s[6], s[7] = rng.normal(0.0, 0.8, 4)
    M = np.zeros(layout.NM, dtype=np.int64)
    M[layout.FEET] = (layout.FLIGHT, layout.STICK, layout.SLIP_FORWARD)[case % 3]
    if M[layout.FEET] != layout.FLIGHT:
        s[7] = 0.0
        s[6] = 0.0 if M[layout.FEET] == layout.STICK else abs(s[6])
    ex, ey = math.cos(0.3 + case), math.sin(0.3 + case)
    rate = ex * (s[2] - s[6]) + ey * (s[3] - s[7])
    A = np.zeros(layout.NA)
    physics.start_ground(s, M, P, A)   # the friction under the feet and the body
    j, vxf, leaves = impacts.stop_impulse(s, M, P, A, ex, ey, rate)
    tj, tvxf, tleaves = stop_impulse(s[6], ex, ey, rate, p.m1, p.foot_mass, p.mu_k,
                                     M[layout.FEET] != layout.FLIGHT)
    assert (tj, tvxf, tleaves) == pytest.approx((j, vxf, leaves), rel=1e-12, abs=1e-12)
    body = s.copy()
    events._body_landing(body, M, P, A)
    assert landing(s[2], s[3], p.mu_k) == pytest.approx((body[2], body[3]) if s[3] < 0 else (s[2], s[3]))


@needs_mujoco
@pytest.mark.parametrize("vx", [0.3, 2.0])
def test_feet_touch_down_plastically_like_the_model(default_params, vx):
    """Feet reaching the ground at (vx, -1.5 m/s): at the step their sphere touches the plane
    they lose their sinking speed and min(|vx|, mu*1.5) of their sliding speed, as the
    model's touchdown (stopped at 0.3 m/s, still sliding at 2 m/s); feet already down keep
    theirs."""
    from vibro_ros.crosscheck.impacts import landing
    from vibro_ros.crosscheck.mujoco_model import build_model
    p = default_params
    robots = build_model(p, settle=False)
    d = robots.data
    d.qpos[robots.q_fz] = 0.001
    robots.gate()                                  # the feet are in the air
    d.qpos[robots.q_fz] = -1e-6
    d.qvel[robots.v_fx], d.qvel[robots.v_fz] = vx, -1.5
    robots.gate()
    expected = (0.0 if vx <= p.mu_k * 1.5 else vx - p.mu_k * 1.5, 0.0)
    assert (d.qvel[robots.v_fx][0], d.qvel[robots.v_fz][0]) == pytest.approx(expected, abs=1e-12)
    assert landing(vx, -1.5, p.mu_k) == pytest.approx(expected, abs=1e-12)
    d.qvel[robots.v_fx], d.qvel[robots.v_fz] = vx, -1.5
    robots.gate()                                  # still down: no second impact
    assert (d.qvel[robots.v_fx][0], d.qvel[robots.v_fz][0]) == (vx, -1.5)


def _kinetic_only(p):
    """The model with one coefficient, as MuJoCo has (mu_s = mu_k, in the zones too)."""
    from vibro_ros.model.ground import FrictionZone, Ground
    zones = tuple(FrictionZone(z.x_min, z.x_max, z.mu_k, z.mu_k) for z in p.ground.zones)
    return p.replace(mu_s=p.mu_k, foot_mass=DEFAULT_SETTINGS.foot_mass(p),
                     ground=Ground(p.ground.incline, zones))


# (ground, tolerance on the relative difference of the 4 s travel: 3x the measured one, 0.11 %,
# 0.10 %, 0.14 %; the zone changes the travel by 3.1 %).
GROUNDS = {
    "incline 5 deg": (dict(incline=math.radians(5.0)), 0.004),
    "decline 3 deg": (dict(incline=math.radians(-3.0)), 0.004),
    "slippery zone": (dict(zones=((0.1, 0.5, 0.3, 0.3),)), 0.005),
}


@needs_mujoco
@pytest.mark.parametrize("case", GROUNDS)
def test_twin_walks_like_the_model_on_inclines_and_zones(massless_params, case):
    """The twin's tilted gravity and per-step zone friction against the model's incline and
    zone edges (events): the same travel over 4 s; the zone's effect is far larger."""
    from vibro_ros.crosscheck.mujoco_run import run_mujoco
    from vibro_ros.model.ground import FrictionZone, Ground
    from vibro_ros.model.stepper import Stepper
    changes, tolerance = GROUNDS[case]
    zones = tuple(FrictionZone(*z) for z in changes.get("zones", ()))
    p = massless_params.replace(ground=Ground(changes.get("incline", 0.0), zones))
    twin = run_mujoco(p, 4.0, DEFAULT_SETTINGS.replace(mu=p.mu_k))
    model = Stepper(_kinetic_only(p)).advance(4000)
    assert model.outcome.ok
    assert abs(twin.x[-1] / model["x"][-1] - 1.0) < tolerance
    plain = Stepper(_kinetic_only(massless_params)).advance(4000)
    if zones:
        assert abs(model["x"][-1] / plain["x"][-1] - 1.0) > 4 * tolerance


def test_twin_rotors_give_m_e_omega_squared_at_steady_speed():
    """The twin's own rotor integration: at a steady speed one rotor's force has the
    magnitude m*e*w^2 (RK4 on the motor law converges to the command)."""
    from vibro_ros.crosscheck.rotors import TwinRotors
    from vibro_ros.crosscheck.scenarios import rotors
    from vibro_ros.model.params import Params
    from vibro_ros.model.exciter import Excitation, Unbalanced
    p = Params().replace(excitation=Excitation(model="unbalanced",
                                               unbalanced=Unbalanced(rotors=1, speed=30.0)))
    twin = TwinRotors(p)
    for _ in range(20000):
        force = twin.step(2e-4)
    assert twin.speed[0] == pytest.approx(30.0, rel=1e-9)
    assert math.hypot(*force) == pytest.approx(0.0786 * 900.0, rel=1e-9)
    assert rotors(p, 25.0).excitation.unbalanced.speed == 25.0
