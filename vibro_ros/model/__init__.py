"""The suspension model: numpy/scipy and one numba-compiled kernel, no ROS (docs/model.md).

params (the parameter record), geometry (rest geometry, preloads), physics / events / kernel
(the one compiled kernel: forces, switching functions, transitions, RK4 with event location,
periods and lanes; layout names its array slots, lanes turns Params into them and defines
Outcome), stepper (one lane: the real-time fixed-period driver), batch (many lanes in
parallel), reference (solve_ivp reference solver), analysis (statics, modes, verdict),
simulate (headless runs and their summary), motion_check (the large-motion check).

The public API is exported here::

    from vibro_ros.model import Params, Stepper, BatchStepper, simulate, solve_reference, analyze
"""

from typing import TYPE_CHECKING

from vibro_ros.model.analysis import Analysis, WellPosedness, analyze, check_well_posed
from vibro_ros.model.batch import BatchResult, BatchStepper
from vibro_ros.model.lanes import Outcome
from vibro_ros.model.motion_check import MotionCheck, large_motion_check
from vibro_ros.model.params import EXCITATION_NAMES, AxisExcitation, Excitation, Params
from vibro_ros.model.simulate import RunSummary, Trajectory, simulate, summarize
from vibro_ros.model.state import BodyContact, EnergyLedger, Mode, State, StopState
from vibro_ros.model.stepper import Chunk, Stepper

if TYPE_CHECKING:
    from vibro_ros.model.reference import ReferenceResult, SwitchEvent, solve_reference

# The reference solver needs scipy.integrate (~1 s to import): loaded on first use, so that
# the node and the tools that never solve a reference start without it.
_LAZY = {"solve_reference", "ReferenceResult", "SwitchEvent"}


def __getattr__(name: str):
    if name in _LAZY:
        from vibro_ros.model import reference
        return getattr(reference, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["AxisExcitation", "Excitation", "Params", "EXCITATION_NAMES", "EnergyLedger", "Mode",
           "State", "Stepper", "BatchStepper", "BatchResult", "Chunk", "Outcome", "BodyContact",
           "StopState", "simulate", "summarize", "Trajectory", "RunSummary", "solve_reference",
           "ReferenceResult", "SwitchEvent", "analyze", "Analysis", "check_well_posed",
           "WellPosedness", "large_motion_check", "MotionCheck"]
