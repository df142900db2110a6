"""The compiled physics kernel: it reproduces the pure-Python Stepper it replaced bit for bit,
runs the same code with the compiler off, and every batch lane is the single stepper's lane,
events included."""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vibro_ros.model import layout as L
from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.exciter import Excitation, Unbalanced
from vibro_ros.model.ground import FrictionZone, Ground
from vibro_ros.model.params import Params
from vibro_ros.model.state import EnergyLedger, State
from vibro_ros.model.stepper import Stepper, state_from_row

DATA = Path(__file__).parent / "data"
sys.path.insert(0, str(DATA))
from make_regression import DURATION, EVERY, scenarios  # noqa: E402

REGRESSION = np.load(DATA / "regression.npz")
COLUMNS = [str(c) for c in REGRESSION["columns"]]


@pytest.mark.parametrize("name", list(scenarios()))
def test_kernel_reproduces_the_python_stepper_bit_for_bit(name):
    """Today's kernel against the trajectories the pure-Python Stepper recorded (commit in the
    data). The old model had no floor under the body: the clearance is set just under the
    hinge height so that the body never reaches it (no other change)."""
    p = scenarios()[name]
    p = p.replace(body_clearance=0.99 * p.l_db0 * math.sin(p.phi10))
    st = Stepper(p)
    chunk = st.advance(int(round(DURATION / st.period)))
    assert chunk.outcome.ok, chunk.outcome
    ref = REGRESSION[name]
    for j, column in enumerate(COLUMNS):
        if column == "energy_residual":
            continue
        got = np.concatenate([[np.nan], chunk[column]])[::EVERY][1:]
        np.testing.assert_array_equal(got, ref[1:, j], err_msg=f"{name}: {column}")


def test_interpreted_kernel_runs_the_same_code(tmp_path):
    """With NUMBA_DISABLE_JIT=1 the kernel's source runs as plain Python and gives the compiled
    results bit for bit: the default device with feet flying, the floor hit and a held force;
    the exciter's closed form, the incline and a zone edge (the feet cross it at 1 mm within
    the 300 periods)."""
    script = tmp_path / "run.py"
    script.write_text(
        "import sys, numpy as np\n"
        "from vibro_ros.model.exciter import Excitation, Unbalanced\n"
        "from vibro_ros.model.ground import FrictionZone, Ground\n"
        "from vibro_ros.model.params import Params\n"
        "from vibro_ros.model.stepper import Stepper\n"
        "st = Stepper(Params().with_excitation(y_amplitude=700.0, x_omega=20.0, y_omega=20.0))\n"
        "st.advance(150)\n"
        "np.save(sys.argv[1], st.advance(100, (-300.0, -200.0)).data)\n"
        "p = Params(ground=Ground(incline=0.05, zones=(FrictionZone(0.001, 0.5, 0.3, 0.25),)),\n"
        "           excitation=Excitation(model='unbalanced', unbalanced=Unbalanced(speed=40.0)))\n"
        "np.save(sys.argv[2], Stepper(p).advance(300).data)\n")
    plain = tmp_path / "flying.npy", tmp_path / "zones.npy"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, str(script), *map(str, plain)], env=env, check=True,
                   timeout=300)
    st = Stepper(Params().with_excitation(y_amplitude=700.0, x_omega=20.0, y_omega=20.0))
    st.advance(150)
    np.testing.assert_array_equal(np.load(plain[0]), st.advance(100, (-300.0, -200.0)).data)
    p = Params(ground=Ground(incline=0.05, zones=(FrictionZone(0.001, 0.5, 0.3, 0.25),)),
               excitation=Excitation(model="unbalanced", unbalanced=Unbalanced(speed=40.0)))
    compiled = Stepper(p).advance(300).data
    assert compiled[-1, L.R["feet_x"]] > 0.001   # the edge was crossed
    np.testing.assert_array_equal(np.load(plain[1]), compiled)


def test_step_and_advance_are_the_same_call():
    p = Params().with_excitation(y_amplitude=400.0, y_phase=math.pi)
    a, b = Stepper(p), Stepper(p)
    states = [a.step((30.0, -20.0)) for _ in range(400)]
    chunk = b.advance(400, (30.0, -20.0))
    assert [s.x for s in states] == chunk["x"].tolist()
    assert [int(s.mode) for s in states] == chunk["mode"].astype(int).tolist()
    assert a.state == b.state


# Lanes at a long period (50 ms, sub-stepped inside): several switches in one period, in the
# feet, the stops and the floor contact.
MANY = {
    "floor": Params().with_excitation(y_amplitude=700.0, x_omega=20.0, y_omega=20.0),
    "stops": Params().with_excitation(x_amplitude=400.0, y_amplitude=500.0, x_omega=15.0,
                                      y_omega=15.0),
    "hopping": Params().with_excitation(y_amplitude=400.0, y_phase=math.pi),
    "default": Params(),
    # The unbalanced rotors on an incline with a zone edge the feet cross (its switching
    # functions in the event path too).
    "device": Params(ground=Ground(incline=0.05, zones=(FrictionZone(0.004, 0.5, 0.3, 0.25),)),
                     excitation=Excitation(model="unbalanced", unbalanced=Unbalanced(speed=30.0))),
}


def test_batch_lanes_with_many_switches_per_period_are_the_single_stepper():
    """Every lane goes through the one event code (kernel.step_period): the batch equals the
    single stepper bit for bit and switch for switch. Fails if the cases stop exercising
    the event path (several switches within one period)."""
    period, n = 0.05, 60
    b = BatchStepper(list(MANY.values()), period)
    b.step(n)
    most, floor = 0, 0.0
    for j, (name, p) in enumerate(MANY.items()):
        st = Stepper(p, period)
        chunk = st.advance(n)
        assert chunk.outcome.ok and b.valid[j], (name, chunk.outcome, b.status[j])
        np.testing.assert_array_equal(b.s[j], st.s, err_msg=name)
        assert b.events[j] == chunk["events"].sum(), name
        most = max(most, int(chunk["events"].max()))
        floor = max(floor, chunk["body_contact"].max())
    assert most >= 5, f"no lane switches more than {most} times in one period any more"
    assert floor > 0   # the floor's contact took part


def test_a_state_from_a_row_is_the_dataclass_state():
    """step()'s State is built without the dataclass __init__ (for speed): it must have
    exactly the dataclass's fields and equal the State the constructor makes from them."""
    st = Stepper(MANY["floor"])
    chunk = st.advance(300)
    assert chunk["events"].max() > 0 and len(set(chunk["mode"])) > 1
    for row in chunk.data[::7]:
        fast = state_from_row(row)
        assert set(vars(fast)) == {f.name for f in dataclasses.fields(State)}
        assert set(vars(fast.energy)) == {f.name for f in dataclasses.fields(EnergyLedger)}
        slow = State(**{f.name: getattr(fast, f.name) for f in dataclasses.fields(State)})
        assert fast == slow and hash(fast) == hash(slow) and repr(fast) == repr(slow)
    assert st.state == state_from_row(chunk.data[-1])


def test_a_held_force_is_the_same_as_one_force_per_period():
    """advance() holds a constant force in one-element arrays; an (n, 2) array of the same
    force gives the same bits."""
    p = Params().with_excitation(y_amplitude=400.0, y_phase=math.pi)
    a, b = Stepper(p), Stepper(p)
    held = a.advance(250, (40.0, -30.0)).data
    each = b.advance(250, np.tile([40.0, -30.0], (250, 1))).data
    np.testing.assert_array_equal(held, each)


def test_copies_of_steppers_step_on_their_own_rows():
    """A lane's named arrays are views of its two rows: a deepcopy or a pickle must give a
    stepper whose views are of its own rows (the same bits as the original, independent)."""
    p = MANY["hopping"]
    st = Stepper(p)
    st.advance(100)
    twin = copy.deepcopy(st)
    again = pickle.loads(pickle.dumps(st))
    a = st.advance(200, (10.0, 0.0)).data
    for other in (twin, again):
        np.testing.assert_array_equal(other.advance(200, (10.0, 0.0)).data, a)
        np.testing.assert_array_equal(other.s, st.s)
        assert other.state == st.state and other.s.base is not st.s.base
    b = BatchStepper([p, MANY["floor"]])
    b.step(100)
    b2 = copy.deepcopy(b)
    b.step(200)
    b2.step(200)
    np.testing.assert_array_equal(b2.s, b.s)
    b2.set_external_force(50.0, 0.0)
    assert b.P[0, L.FX] == 0.0 and b2.P[0, L.FX] == 50.0
