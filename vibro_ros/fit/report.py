"""The fit's report: the record (:class:`FitReport`), its terminal text, its JSON and its figure."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vibro_ros.model import Params
from vibro_ros.model.params import params_to_flat

from vibro_ros.fit.log import UNITS


@dataclass(frozen=True)
class HeldOut:
    """The held-out part predicted by the fitted model.

    Attributes
    ----------
    t_split : float
        Start of the held-out part [s].
    samples : int
    measured_speed, predicted_speed : float
        Average speed over the part [m/s]: travel from the last fitted sample to the end / time.
    speed_error : float
        (predicted - measured) / |measured| [-].
    rms : dict of str to float
        RMS error per channel over the part [m, m/s].
    error : str
        Why there is no prediction ('' when there is).
    """

    t_split: float
    samples: int
    measured_speed: float
    predicted_speed: float
    speed_error: float
    rms: dict
    error: str = ""


@dataclass(frozen=True)
class FitReport:
    """Everything a fit found (SI units)."""

    source: str
    notes: tuple
    free: list
    estimates: list
    correlation: np.ndarray
    cost: float
    rms: dict
    sigma: dict
    samples: int
    inflation: float
    rho: float
    singular: list
    converged: bool
    message: str
    starts: list
    held_out: HeldOut
    params: Params
    base: Params
    runs: int
    wall: float
    period: float
    extra: dict = field(default_factory=dict)

    @property
    def unidentifiable(self) -> list:
        """Names of the parameters the log cannot identify."""
        return [e.name for e in self.estimates if not e.identifiable]

    def to_dict(self) -> dict:
        """The report as plain data (for ``--json``; NaN stays NaN until json_text makes it null)."""
        h = self.held_out
        return {
            "source": self.source, "notes": list(self.notes), "converged": self.converged,
            "message": self.message,
            "parameters": {e.name: {"value": e.value, "ci95": [e.low, e.high],
                                    "ci95_simultaneous": [e.joint_low, e.joint_high], "start": e.start,
                                    "identifiable": e.identifiable, "reason": e.reason}
                           for e in self.estimates},
            "unidentifiable": self.unidentifiable,
            "correlation": {"names": list(self.free), "matrix": self.correlation.tolist()},
            "residual": {"cost": self.cost, "samples": self.samples, "rms": self.rms,
                         "lag1_autocorrelation": self.rho, "variance_inflation": self.inflation,
                         "singular_values": self.singular},
            "held_out": {"from": h.t_split, "samples": h.samples, "measured_speed": h.measured_speed,
                         "predicted_speed": h.predicted_speed, "speed_error": h.speed_error,
                         "rms": h.rms, "error": h.error},
            "starts": self.starts, "runs": self.runs, "wall_s": self.wall, "period": self.period,
            "params": params_to_flat(self.params), **self.extra,
        }

    def text(self) -> str:
        """The terminal report."""
        lines = [f"fit of {self.source}: {'converged' if self.converged else 'NOT CONVERGED'} ({self.message})"]
        lines += [f"  note: {n}" for n in self.notes]
        lines.append(f"{'parameter':<18} {'fitted':>12} {'95 % interval':>27} {'scenario':>12}")
        for e in self.estimates:
            if e.identifiable:
                lines.append(f"{e.name:<18} {e.value:>12.6g} [{e.low:>12.6g}, {e.high:>12.6g}] {e.start:>12.6g}")
            else:
                lines.append(f"{e.name:<18} {'--':>12} {'not identifiable':>27} {e.start:>12.6g}"
                             f"  kept at the scenario's value: {e.reason}")
        ok = [j for j, e in enumerate(self.estimates) if e.identifiable]
        if len(ok) > 1:
            lines.append("simultaneous 95 % intervals (all at once): " + "; ".join(
                f"{self.estimates[j].name} [{self.estimates[j].joint_low:.6g}, {self.estimates[j].joint_high:.6g}]"
                for j in ok))
        if len(ok) > 1:
            lines.append("correlation: " + "  ".join(
                f"{self.free[a]}/{self.free[b]} {self.correlation[a, b]:+.2f}"
                for i, a in enumerate(ok) for b in ok[i + 1:]))
        lines.append("residual RMS (fitted part, " + f"{self.samples} samples): " + ", ".join(
            f"{c} {v:.3g} {UNITS[c]}" for c, v in self.rms.items())
            + f"; lag-1 autocorrelation {self.rho:.2f}, intervals from the correlation-robust "
            f"covariance (variance x{self.inflation:.2f} the white-noise one)")
        h = self.held_out
        if h.error:
            lines.append(f"held-out part from {h.t_split:.3g} s: no prediction ({h.error})")
        else:
            lines.append(f"held-out part from {h.t_split:.3g} s ({h.samples} samples): average speed "
                         f"measured {h.measured_speed:.5g} m/s, predicted {h.predicted_speed:.5g} m/s "
                         f"({100 * h.speed_error:+.2f} %); RMS " + ", ".join(
                             f"{c} {v:.3g} {UNITS[c]}" for c, v in h.rms.items()))
        lines.append(f"{self.runs} model runs in {self.wall:.1f} s wall")
        return "\n".join(lines)


LABELS = {"x": "odom x [m]", "y": "odom height y [m]", "vx": "odom vx [m/s]", "vy": "odom vy [m/s]",
          "pose_x": "tracked x [m]", "pose_y": "tracked height [m]", "imu_ax": "IMU ax [m/s^2]",
          "imu_ay": "IMU ay [m/s^2]"}


def plot(report: FitReport, log, motion, path: str) -> None:
    """PNG of the measured and the fitted motion (every channel of the log), the held-out part
    shaded; the travel over the whole log, the other channels over the last second of the fit
    and the held-out part."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from vibro_ros.fit.log import BIAS_FREE
    channels = log.channels()
    fig, axes = plt.subplots(len(channels), 1, figsize=(10, 2.2 * len(channels) + 0.6), sharex=False,
                             squeeze=False)
    split = report.held_out.t_split
    for ax, (c, s) in zip(axes[:, 0], channels.items()):
        sel = slice(None) if c in ("x", "pose_x") else s.t >= max(0.0, split - 1.0)
        model = motion.channel(c)
        if c in BIAS_FREE:   # compared up to the sensor's bias: shown with the mean offset taken out
            ok = np.isfinite(model)
            model = model + np.mean(s.v[ok] - model[ok])
        ax.plot(s.t[sel], s.v[sel], ".", ms=2, color="0.3", label="measured")
        ax.plot(s.t[sel], model[sel], "-", lw=1, color="C3", label="fitted model")
        ax.axvspan(split, s.t[-1], color="C0", alpha=0.08, lw=0)
        ax.set_ylabel(LABELS[c], fontsize=8)
    axes[0, 0].legend(loc="upper left")
    axes[0, 0].set_title("measured vs fitted motion (shaded: the held-out part)", fontsize=9)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
