"""The suspension model: pure numpy/scipy, no ROS (see docs/model.md).

params (the parameter record), geometry (rest geometry, preloads), dynamics (equations of
each contact mode, switching functions, transitions), stepper (the real-time fixed-period
driver), reference (solve_ivp reference solver), analysis (statics, modes, verdict).
"""

from vibro_ros.model.params import AxisExcitation, Excitation, Params
from vibro_ros.model.state import EnergyLedger, Mode, State
from vibro_ros.model.stepper import Stepper

__all__ = ["AxisExcitation", "Excitation", "Params", "EnergyLedger", "Mode", "State", "Stepper"]
