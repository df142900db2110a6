"""Fitting the model's parameters to a recorded run (``vibro-fit``; docs/fitting.md).

Modules: ``log`` (:class:`MotionLog`, the measured run and its commands), ``bag`` (a rosbag2
bag -> MotionLog), ``names`` (fittable parameters, bounds, coordinates), ``objective`` (the
model run under the log's commands, lanes on threads, the weighted residual), ``solve``
(multi-start least squares), ``stats`` (intervals, correlation, identifiability),
``pipeline`` (:func:`fit`: one log end to end), ``report`` (:class:`FitReport`, text, JSON,
figure), ``synth`` (synthetic logs from the model or the MuJoCo twin), ``bagwrite`` (a
MotionLog as a bag, for tests and the docs), ``cli`` (:func:`main`).

Typical use::

    from vibro_ros.fit import fit, parse_free, read_log
    log = read_log("runs/run1", rest_height=0.1414)
    report = fit(log, params, parse_free("k1,k2,c2,mu_s,mu_k", params))
"""

from vibro_ros.fit.bag import read_log
from vibro_ros.fit.log import Commands, MotionLog
from vibro_ros.fit.names import FITTABLE, READ_ONLY, parse_free
from vibro_ros.fit.pipeline import FitOptions, fit
from vibro_ros.fit.report import FitReport

__all__ = ["Commands", "FITTABLE", "FitOptions", "FitReport", "MotionLog", "READ_ONLY", "fit",
           "parse_free", "read_log"]
