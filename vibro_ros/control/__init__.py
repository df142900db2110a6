"""Speed control on top of the model (no ROS): the speed map, the planner and the feedback
loop that the ROS speed controller (vibro_ros.ros.speed_controller) drives the sim with
(docs/speed_control.md).

Modules: ``gait`` (one excitation setting), ``speed_map`` (:class:`SpeedMap`,
:class:`ControlRanges`), ``planner`` (:class:`Planner`, :class:`Plan`), ``estimator``
(:class:`SpeedEstimator`), ``loop`` (:class:`SpeedLoop`), ``twin`` (the rotor loop's twin at
a step down: friction and incline fitted to the run), ``schedule`` (a target program in
closed loop on the Stepper, :func:`judge`).
"""

from vibro_ros.control.gait import Gait
from vibro_ros.control.loop import LoopState, SpeedEstimator, SpeedLoop
from vibro_ros.control.planner import Family, Plan, Planner, families
from vibro_ros.control.schedule import (PROGRAM_SPEEDS, ScheduleRun, StepVerdict, judge, program,
                                        run_schedule, target_at)
from vibro_ros.control.speed_map import ControlRanges, SpeedMap

__all__ = ["Gait", "LoopState", "SpeedEstimator", "SpeedLoop", "Family", "Plan", "Planner",
           "families", "PROGRAM_SPEEDS", "ScheduleRun", "StepVerdict", "judge", "program",
           "run_schedule", "target_at", "ControlRanges", "SpeedMap"]
