"""The suspension model: numpy/scipy and one numba-compiled kernel, no ROS (docs/model.md).

params (the parameter record), geometry (rest geometry, preloads), physics / events / kernel
(the one compiled kernel: forces, switching functions, transitions, RK4 with event location,
periods and lanes; layout names its array slots, lanes turns Params into them and defines
Outcome), stepper (one lane: the real-time fixed-period driver), batch (many lanes in
parallel), reference (solve_ivp reference solver), analysis (statics, modes, verdict).
"""

from vibro_ros.model.batch import BatchResult, BatchStepper
from vibro_ros.model.lanes import Outcome
from vibro_ros.model.params import AxisExcitation, Excitation, Params
from vibro_ros.model.state import BodyContact, EnergyLedger, Mode, State, StopState
from vibro_ros.model.stepper import Chunk, Stepper

__all__ = ["AxisExcitation", "Excitation", "Params", "EnergyLedger", "Mode", "State", "Stepper",
           "BatchStepper", "BatchResult", "Chunk", "Outcome", "BodyContact", "StopState"]
