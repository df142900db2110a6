"""The walkthrough of docs/fitting.md, run for real (``python -m tools.fit.walkthrough``).

"My robot" is the MuJoCo twin (:mod:`vibro_ros.crosscheck`: another engine, soft contacts,
one friction coefficient) of a prototype whose legs and friction differ from
config/default.yaml; its run (20 s, a forward push commanded at 10 Hz in the middle) is
written as a bag with the sim's topics and measurement noise on the odometry. Then:

1. ``vibro-fit`` fits k1, k2, c2, mu_s, mu_k to that bag from config/default.yaml;
2. the fitted scenario and the default one run in the model under the same commands and are
   compared with the robot (average speed, velocity error);
3. the noise-free twin log is fitted too: its residual is the engines' remaining misfit.

``--write`` writes the ``fit_walkthrough`` section of docs/fitting.md and its figures
(docs/img/fit_walkthrough.png, docs/img/fit_sim_vs_robot.png). Needs ``mujoco`` (a dev extra)
and the ROS Python packages (the bag is written with the project's recorder).
"""

from __future__ import annotations

import argparse
import math
import io
import json
import shutil
import sys
import tempfile
import time
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import replace
from pathlib import Path

import numpy as np

from vibro_ros.fit.log import Commands
from vibro_ros.fit.objective import simulate
from vibro_ros.model import Params
from vibro_ros.model.geometry import rest_geometry

ROOT = Path(__file__).resolve().parents[2]
PROTOTYPE = dict(k1=1.2e4, k2=2.6e4, c2=60.0, mu_k=0.45)   # MuJoCo's one friction coefficient: mu_k
FREE = "k1,k2,c2,mu_s,mu_k"
DURATION = 20.0
PUSH = (6.0, 9.0, 20.0)   # forward push [N] commanded at 10 Hz from 6 s to 9 s


def push_commands() -> Commands:
    t0, t1, fx = PUSH
    t = np.arange(t0, t1, 0.1)
    return Commands(t, np.full(len(t), fx), np.zeros(len(t)), timeout=0.5)


class _Held:
    """The commands as a ``force(t)`` for the MuJoCo run (held per 1 ms period, as the sim)."""

    def __init__(self, commands: Commands, duration: float) -> None:
        self.f = commands.forces(1e-3, int(round(duration * 1e3)) + 10)

    def force(self, t: float) -> tuple[float, float]:
        k = min(int(round(t * 1e3)), len(self.f) - 1)
        return float(self.f[k, 0]), float(self.f[k, 1])


def robot_log(noise: bool, seed: int = 3):
    """The prototype's run in the MuJoCo twin, as the sim's odometry would log it."""
    from vibro_ros.crosscheck.mujoco_run import run_mujoco
    from vibro_ros.fit.log import MotionLog
    from vibro_ros.fit.synth import noisy, Noise
    p = Params().replace(**PROTOTYPE)
    cmds = push_commands()
    run = run_mujoco(p, DURATION + 0.002, sample=1e-3, command=_Held(cmds, DURATION + 0.01))
    vx, vy = np.gradient(run.x, run.t), np.gradient(run.y, run.t)
    idx = np.arange(10, int(round(DURATION * 1e3)) + 1, 10)
    log = MotionLog(run.t[idx], run.x[idx], run.y[idx], vx[idx], vy[idx], cmds,
                    source="the prototype (MuJoCo twin)",
                    notes=("velocities: central differences of MuJoCo's 1 ms positions",))
    return noisy(log, Noise(), seed) if noise else log


RESTARTS = (3.0, 3.05, 3.1, 5.0)   # [s] restart instants of restart_errors()


def restart_errors(params: Params = Params()) -> list[tuple[float, float, float]]:
    """Why the fit does not restart windows from the measured state: the default scenario run
    10 s from rest, and at each RESTARTS instant a second run started from the body's true
    position offset and velocity with the feet at rest under it (what odometry or a tracked
    pose and an IMU can tell), the generator's phase carried on. Returns (t0 [s], largest
    |vx| difference 2-4 s after the restart [m/s], the gait's vx amplitude [m/s])."""
    from vibro_ros.model import Stepper
    ref = Stepper(params).advance(10000)
    out = []
    for t0 in RESTARTS:
        i = int(round(t0 * 1e3)) - 1
        ex = params.excitation
        wrap = lambda a: math.remainder(a, 2 * math.pi)   # noqa: E731 (the phase range is bounded)
        q = params.with_excitation(x_phase=wrap(ex.x.phase + ex.x.omega * t0),
                                   y_phase=wrap(ex.y.phase + ex.y.omega * t0))
        st = Stepper(q)
        st.reset(x=0.0, y=float(ref["y"][i]), vx=float(ref["vx"][i]), vy=float(ref["vy"][i]))
        c = st.advance(4000)
        err = np.abs(c["vx"][2000:] - ref["vx"][i + 2001:i + 4001])
        out.append((t0, float(err.max()), float(0.5 * np.ptp(ref["vx"][i + 2001:i + 4001]))))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.fit.walkthrough", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--write", action="store_true", help="update docs/fitting.md and its figures")
    args = parser.parse_args(argv)
    from vibro_ros.fit.bagwrite import write_bag
    from vibro_ros.fit.cli import main as vibro_fit
    start = time.monotonic()
    base = Params()
    h = rest_geometry(base).h
    config = ROOT / "config" / "default.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        log = robot_log(noise=True)
        write_bag(log, tmp / "prototype", rest_height=h)
        out = tmp / "fitted.yaml"
        command = ["vibro-fit", "runs/prototype", "--config", "config/default.yaml", "--fit", FREE,
                   "--output", "fitted.yaml"]
        text = io.StringIO()
        t0 = time.monotonic()
        with redirect_stdout(text), redirect_stderr(io.StringIO()):
            code = vibro_fit([str(tmp / "prototype"), "--config", str(config), "--fit", FREE,
                              "--output", str(out), "--quiet"])
        fit_wall = time.monotonic() - t0
        printed = text.getvalue().replace(str(tmp / "prototype"), "runs/prototype")
        report = json.loads((tmp / "fitted.json").read_text())
        from vibro_ros.config import load_scenario
        fitted = load_scenario(out).params if out.exists() else None
        if args.write:
            shutil.copy(tmp / "fitted.png", ROOT / "docs" / "img" / "fit_walkthrough.png")
    # The sim with the default and with the fitted scenario, against the robot (no noise).
    clean = robot_log(noise=False)
    runs = {"default scenario": simulate(base, clean, 1e-3)}
    if fitted is not None:
        runs["fitted scenario"] = simulate(fitted, clean, 1e-3)
    rows = []
    for name, m in runs.items():
        speed = m.x[-1] / clean.t[-1]
        rms_v = float(np.sqrt(np.mean((m.vx - clean.vx) ** 2)))
        rows.append((name, speed, speed / (clean.x[-1] / clean.t[-1]) - 1, rms_v, float(m.x[-1] - clean.x[-1])))
    # The engines' remaining misfit: the noise-free twin log fitted.
    from vibro_ros.fit.names import parse_free
    from vibro_ros.fit.pipeline import FitOptions, fit
    exact = fit(replace(clean, source="the prototype (MuJoCo twin), no noise"), base, parse_free(FREE, base),
                FitOptions())
    figure = ROOT / "docs" / "img" / "fit_sim_vs_robot.png"
    if args.write:
        _plot(clean, runs, figure)
    lines = _section(command, code, printed, report, rows, exact, clean, fit_wall,
                     time.monotonic() - start)
    lines += ["", "**Restarts** (why the fit runs from rest, docs above): the default scenario "
              "restarted from the body's true offset and velocity with the feet at rest under it, "
              "the largest |vx| difference from the uninterrupted run 2 to 4 s after the restart: "
              + "; ".join(f"at {t0:g} s: {e:.3f} m/s (vx amplitude {a:.3f} m/s)"
                          for t0, e, a in restart_errors()) + "."]
    body = "\n".join(lines)
    print(body)
    if args.write:
        from tools.reporting import write_section
        write_section(ROOT / "docs" / "fitting.md", "fit_walkthrough", body,
                      title="# Fitting the model to a recorded run")
    return 0


def _section(command, code, text, report, rows, exact, clean, fit_wall, wall) -> list[str]:
    robot_speed = clean.x[-1] / clean.t[-1]
    lines = [f"Generated by `python -m tools.fit.walkthrough --write` ({wall:.0f} s wall on the "
             "shared 2-core machine).", "",
             "**1. The recording.** The prototype's 20 s run (its legs and friction: "
             + ", ".join(f"{k} = {v:g}" for k, v in PROTOTYPE.items())
             + f"; a forward push of {PUSH[2]:g} N commanded at 10 Hz from {PUSH[0]:g} s to {PUSH[1]:g} s) "
             "as a bag with the sim's topics (`/odom` at 100 Hz with measurement noise, `/wrench`). Here it "
             "comes from the MuJoCo twin, an engine that is not the model.", "",
             f"**2. The fit.** `{' '.join(command)}` ({fit_wall:.0f} s wall, exit status {code}):", "",
             "```", text.strip(), "```", "",
             "![measured vs fitted](img/fit_walkthrough.png)", "",
             "**3. The sim now behaves like it.** The model run from rest under the same commands, "
             "compared with the robot's noise-free motion over the whole 20 s (the fitted part and the "
             "held-out part):", "",
             "| scenario | average speed [m/s] | vs the robot | RMS vx error [m/s] | travel error at 20 s [m] |",
             "|---|---:|---:|---:|---:|",
             f"| the robot (MuJoCo twin) | {robot_speed:.4f} | | | |"]
    for name, speed, rel, rms_v, dx in rows:
        lines.append(f"| {name} | {speed:.4f} | {100 * rel:+.2f} % | {rms_v:.4f} | {dx:+.4f} |")
    lines += ["", "![the sim with the default and the fitted scenario against the robot](img/fit_sim_vs_robot.png)",
              "", "**The remaining misfit.** The same fit of the noise-free twin log leaves the engines' "
              "difference alone in the residual: RMS "
              + ", ".join(f"{c} {v:.3g} {u}" for (c, v), u in zip(exact.rms.items(), ("m", "m", "m/s", "m/s")))
              + f" (lag-1 autocorrelation {exact.rho:.2f}: a systematic misfit, not noise), held-out "
              f"average speed {100 * exact.held_out.speed_error:+.2f} %; fitted "
              + ", ".join(f"{e.name} = {e.value:.4g}" + ("" if e.identifiable else " (not identifiable)")
                          for e in exact.estimates)
              + f". {exact.message}."]
    return lines


def _plot(log, runs, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 6))
    a.plot(log.t, log.x, color="0.2", lw=2, label="the robot (MuJoCo twin)")
    for (name, m), style in zip(runs.items(), ("--", "-")):
        a.plot(log.t, m.x, style, lw=1, label=f"sim, {name}")
    a.axvspan(*PUSH[:2], color="C2", alpha=0.1, lw=0, label="forward push")
    a.set_ylabel("travel x [m]")
    a.legend(loc="upper left", fontsize=8)
    zoom = (log.t >= 18.0) & (log.t <= 19.0)
    b.plot(log.t[zoom], log.vx[zoom], color="0.2", lw=2, label="the robot")
    for (name, m), style in zip(runs.items(), ("--", "-")):
        b.plot(log.t[zoom], m.vx[zoom], style, lw=1, label=f"sim, {name}")
    b.set_ylabel("vx [m/s]")
    b.set_xlabel("time [s] (lower: 18-19 s, in the held-out part)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
