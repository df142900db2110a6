"""BatchStepper against the single Stepper, lane by lane (the same algorithm, vectorized)."""

import math

import numpy as np
import pytest

from vibro_ros.exceptions import SimulationError, WellPosednessError
from vibro_ros.model.batch import BatchResult, BatchStepper, window_steps
from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

BASE = Params()
MASSLESS = Params(foot_mass=0.0)      # the paper's model: the one that can still refuse
# name -> (params, the modes the lane must visit in the first 3 s)
CASES = {
    "default": (BASE, {Mode.STICK, Mode.SLIP_FORWARD}),
    "slips_backward": (BASE.with_excitation(x_offset=-100.0, x_amplitude=60.0, y_amplitude=60.0,
                                            x_omega=10.0, y_omega=10.0, y_phase=math.pi / 2),
                       {Mode.SLIP_BACKWARD}),
    "flies": (BASE.with_excitation(y_amplitude=250.0, y_phase=math.pi), {Mode.FLIGHT}),
    "massive_flies": (BASE.replace(foot_mass=1.0).with_excitation(y_amplitude=300.0),
                      {Mode.FLIGHT, Mode.SLIP_BACKWARD}),
    "massive_backward": (BASE.replace(foot_mass=1.0).with_excitation(
        x_offset=-100.0, x_amplitude=60.0, x_omega=10.0, y_omega=10.0), {Mode.SLIP_BACKWARD}),
    "two_frequencies": (BASE.with_excitation(y_omega=45.0, y_amplitude=150.0), {Mode.SLIP_FORWARD}),
    "damped_legs": (BASE.replace(c1=10.0, c2=80.0, mu_s=0.5, mu_k=0.4), {Mode.SLIP_FORWARD}),
}
STEPS = 3000            # 3 s at the default 1 ms period
TOL = 1e-9              # [m], [m/s]: the required agreement (observed: bit-for-bit)


def _single(params, steps):
    st = Stepper(params)
    modes, states = set(), []
    for _ in range(steps):
        s = st.step()
        modes.add(s.mode)
        states.append(s)
    return st, modes, states


@pytest.fixture(scope="module")
def batch():
    b = BatchStepper([p for p, _ in CASES.values()])
    b.step(STEPS)
    return b


@pytest.mark.parametrize("j,name", list(enumerate(CASES)))
def test_lane_matches_single_stepper(batch, j, name):
    params, visits = CASES[name]
    st, modes, _ = _single(params, STEPS)
    assert batch.valid[j], batch.status[j]
    assert visits <= modes, f"{name}: the case no longer visits {visits - modes}"
    s = st.state
    got = batch.output()
    for key, ref in (("x", s.x), ("y", s.y), ("vx", s.vx), ("vy", s.vy), ("feet_x", s.feet_x),
                     ("feet_z", s.feet_z), ("feet_vx", s.feet_vx)):
        assert abs(got[key][j] - ref) <= TOL, f"{name}: {key} {got[key][j]!r} vs {ref!r}"
    assert batch.mode[j] == int(s.mode)
    assert abs(got["normal_force"][j] - s.normal_force) <= 1e-6
    e = s.energy
    assert got["relative_residual"][j] == pytest.approx(e.relative_residual(), rel=1e-6, abs=1e-12)


def test_run_figures_match_single_stepper():
    """run()'s record against the same figures computed from single-stepper states."""
    params = [CASES["default"][0], CASES["flies"][0], CASES["slips_backward"][0]]
    duration, transient = 2.0, 0.5
    res = BatchStepper(params).run(duration, transient)
    assert isinstance(res, BatchResult) and len(res) == 3 and res.valid.all()
    n, n_tr = 2000, 500
    for j, p in enumerate(params):
        _, _, states = _single(p, n)
        win = states[n_tr:]
        w = int(window_steps([p.excitation.x.omega], [p.excitation.y.omega],
                             [p.excitation.x.amplitude], [p.excitation.y.amplitude], n - n_tr, 1e-3)[0])
        speed = (states[n_tr + w - 1].feet_x - states[n_tr - 1].feet_x) / (w * 1e-3)
        assert res.mean_speed[j] == pytest.approx(speed, abs=1e-9)
        ys = np.array([s.y for s in win])
        assert res.y_amplitude[j] == pytest.approx(0.5 * (ys.max() - ys.min()), abs=1e-12)
        assert res.y_max_abs[j] == pytest.approx(np.abs(ys).max(), abs=1e-12)
        assert res.vx_max[j] == pytest.approx(max(s.vx for s in win), abs=1e-12)
        assert res.vy_max_abs[j] == pytest.approx(max(abs(s.vy) for s in win), abs=1e-12)
        share = np.bincount([int(s.mode) for s in win], minlength=4) / len(win)
        np.testing.assert_allclose(res.mode_share[j], share, atol=1e-12)
        assert res.detached[j] == (share[Mode.FLIGHT] > 0)
        assert res.energy_residual[j] == pytest.approx(states[-1].energy.relative_residual(),
                                                       rel=1e-6, abs=1e-12)
    # The default robot walks forward in contact; the flying one detaches.
    assert res.mean_speed[0] > 0.1 and not res.detached[0]
    assert res.detached[1] and res.liftoffs[1] >= 1
    assert res.row(0)["status"] == "ok" and set(res.row(0)) == set(BatchResult.COLUMNS)


def test_lanes_are_independent():
    """A lane gives the same bits alone and among others (chunking cannot change results)."""
    params = [p for p, _ in CASES.values()]
    together = BatchStepper(params)
    together.step(800)
    for j in (1, 3):
        alone = BatchStepper([params[j]])
        alone.step(800)
        np.testing.assert_array_equal(alone.s[0], together.s[j])


def test_invalid_lanes_are_reported_not_raised():
    paper = BASE.replace(k1=0.0)                        # no stable rest state
    stops = MASSLESS.with_excitation(x_offset=-150.0)   # massless feet cannot go on
    with pytest.raises(WellPosednessError, match="lane 1"):
        BatchStepper([BASE, paper])
    res = BatchStepper([BASE, paper, stops], allow_invalid=True).run(2.0, 0.5)
    assert res.valid.tolist() == [True, False, False]
    assert "no stable rest state" in res.status[1]
    assert res.status[2].startswith("at t = ") and ("chattering" in res.status[2]
                                                 or "Painleve" in res.status[2])
    assert math.isnan(res.mean_speed[1]) and math.isnan(res.mean_speed[2])
    assert res.mean_speed[0] > 0.1


STOP_KINDS = ("Painleve", "bottomed out", "pulling the feet up", "chattering", "would hang")


@pytest.mark.parametrize("params", [
    MASSLESS.with_excitation(x_offset=-150.0),
    MASSLESS.with_excitation(x_offset=-150.0, x_amplitude=50.0, y_amplitude=50.0),
], ids=["painleve", "painleve_small_excitation"])
def test_lane_stops_where_the_single_stepper_raises(params):
    """Runs the single stepper cannot continue stop the lane in the same period, with the same
    kind of reason, frozen at the state the stepper keeps (the period's start)."""
    st = Stepper(params)
    for k in range(3000):
        try:
            st.step(record=False)
        except SimulationError as exc:
            message = str(exc)
            break
    else:
        pytest.fail("the case no longer stops the single stepper")
    b = BatchStepper([BASE, params])
    b.step(k + 1)
    assert b.valid.tolist() == [True, False]
    assert b.outcomes[1] == st.outcome and b.status[1] == message
    assert k * 1e-3 <= st.outcome.time < (k + 1) * 1e-3
    kind = [w for w in STOP_KINDS if w in message]
    assert kind, message
    np.testing.assert_array_equal(b.s[1, :6], st.s[:6])


def test_window_is_whole_excitation_periods():
    w = window_steps([30.0, 30.0, 30.0, 0.0], [30.0, 45.0, 30.0, 0.0], [100.0, 100.0, 0.0, 0.0],
                     [100.0, 100.0, 0.0, 0.0], 2000, 1e-3)
    period_steps = 2 * math.pi / 30.0 / 1e-3
    assert w[0] == round(9 * period_steps)     # 9 whole periods fit in 2 s
    assert w[1] == 2000                        # two frequencies: the whole window
    assert w[2] == 2000 and w[3] == 2000       # no excitation at all


def test_bad_arguments():
    with pytest.raises(ValueError, match="period"):
        BatchStepper([BASE], period=0.0)
    with pytest.raises(ValueError, match="at least one"):
        BatchStepper([])
    with pytest.raises(TypeError, match=r"params\[0\]"):
        BatchStepper([{"m1": 30.0}])
    b = BatchStepper([BASE])
    with pytest.raises(ValueError, match="transient"):
        b.run(1.0, 1.0)
    with pytest.raises(ValueError, match="duration"):
        b.run(-1.0)


def test_external_force_matches_single_stepper():
    b = BatchStepper([BASE, BASE])
    b.set_external_force(np.array([40.0, -40.0]), 10.0)
    b.step(1000)
    for j, fx in enumerate((40.0, -40.0)):
        st = Stepper(BASE)
        for _ in range(1000):
            st.step((fx, 10.0), record=False)
        assert abs(st.s[0] - b.s[j, 0]) <= TOL and abs(st.s[2] - b.s[j, 2]) <= TOL


def test_random_parameter_sets_match_lane_by_lane():
    """Random lanes (massless and massive feet, any phase, strong forces): each lane ends like
    the single stepper, or stops at the same period with the same kind of error."""
    rng = np.random.default_rng(7)
    params = []
    for _ in range(14):
        mu_s = float(rng.uniform(0.3, 0.9))
        params.append(BASE.replace(
            k1=float(rng.uniform(5e3, 4e4)), c2=float(rng.uniform(30, 120)), mu_s=mu_s,
            mu_k=float(mu_s * rng.uniform(0.6, 1.0)),
            foot_mass=float(rng.choice([0.0, 0.0, 0.5, 2.0]))).with_excitation(
            x_amplitude=float(rng.uniform(-200, 200)), y_amplitude=float(rng.uniform(0, 320)),
            x_omega=(w := float(rng.uniform(10, 60))), y_omega=w,
            y_phase=float(rng.uniform(-math.pi, math.pi)), x_offset=float(rng.uniform(-60, 60))))
    steps = 1500
    b = BatchStepper(params, allow_invalid=True)
    b.step(steps)
    stopped = 0
    for j, p in enumerate(params):
        try:
            st = Stepper(p)
        except WellPosednessError:
            assert not b.valid[j]
            continue
        for k in range(steps):
            try:
                st.step(record=False)
            except SimulationError as exc:
                stopped += 1
                assert not b.valid[j], f"lane {j}: the stepper stopped ({exc}), the batch did not"
                assert b.outcomes[j] == st.outcome
                break
        else:
            assert b.valid[j], f"lane {j}: {b.status[j]}"
        np.testing.assert_array_equal(b.s[j, :6], st.s[:6], err_msg=f"lane {j}")
    assert stopped < len(params) - 3          # most lanes run on (the total physics)
