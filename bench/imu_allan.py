"""Allan deviation of the simulated IMU at rest: does it reproduce its configured noise?

Writes docs/img/allan.png and the ``allan`` section of docs/model.md (``--no-write``: print
only). Run::

    python bench/imu_allan.py                 # 24 h of sim time (a few minutes)
    python bench/imu_allan.py --hours 2 --no-write

The robot of config/default.yaml, with its generator off, is stepped by the compiled model at
its physics rate for ``--hours`` of sim time; the IMU (config/default.yaml's, seed
``--seed``) samples it as the sim node does (the same code and noise streams, so the same
bits). The record is then read as a lab reads a real IMU left on a table: overlapping Allan
deviation per axis, then the IEEE Std 952 terms fitted (white noise density N, bias
instability B from the flicker floor 0.664 B, bias random walk K), over the averaging times
where the floor is flat (up to a third of the longest bias correlation time). Passes when the
fitted N and B are within 10 % of the configured ones on every axis.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from vibro_ros.config import load_scenario  # noqa: E402
from vibro_ros.model.geometry import gravity_components  # noqa: E402
from vibro_ros.model.params import Excitation  # noqa: E402
from vibro_ros.model.stepper import Stepper  # noqa: E402
from tools.reporting import machine_info, write_section  # noqa: E402
from vibro_ros.sensors.allan import allan_deviation, fit_noise  # noqa: E402
from vibro_ros.sensors.devices import Imu  # noqa: E402
from vibro_ros.sensors.noise import FLOOR, allan_variance_model  # noqa: E402

TOLERANCE = 0.10          # relative, on N and B
CHUNK = 60.0              # [s] of sim time stepped at a time
FULL = 1200.0             # [s] kept at the full rate (short averaging times)
BIN = 0.1                 # [s] means kept over the whole run (long averaging times)
SWITCH = 10.0             # [s] averaging time from which the binned record is used


def record(hours: float, seed: int):
    """(dt, full-rate accel and gyro (n, 3) each, binned means, sensor params, true g)."""
    scenario = load_scenario(REPO / "config" / "default.yaml")
    params = scenario.params.replace(excitation=Excitation())     # at rest
    imu_params = scenario.sensors.imu
    rate = scenario.settings.physics_rate
    every = round(rate / imu_params.rate)
    if abs(every - rate / imu_params.rate) > 1e-9:
        raise SystemExit(f"imu_allan: the IMU rate {imu_params.rate:g} Hz does not divide the "
                         f"physics rate {rate:g} Hz")
    stepper = Stepper(params, period=1.0 / rate)
    imu = Imu(imu_params, seed, gravity_components(params))
    per_bin = round(BIN * imu_params.rate)
    full, binned = [], []
    steps = round(CHUNK * rate)
    for _ in range(math.ceil(hours * 3600.0 / CHUNK)):
        chunk = stepper.advance(steps)
        force, gyro = imu.sample_many(chunk["ax"][every - 1::every], chunk["ay"][every - 1::every])
        both = np.hstack([force, gyro])
        if len(full) * CHUNK < FULL:
            full.append(both)
        binned.append(both.reshape(-1, per_bin, 6).mean(axis=1))
    return 1.0 / imu_params.rate, np.vstack(full), np.vstack(binned), imu_params


def analyse(dt, full, binned, imu_params):
    """Per sensor (accel, gyro): tau, adev (m, 3), the fits per axis."""
    out = {}
    for k, (name, noise) in enumerate((("accel", imu_params.accel), ("gyro", imu_params.gyro))):
        cols = slice(3 * k, 3 * k + 3)
        t1, a1 = allan_deviation(full[:, cols], dt, np.geomspace(dt, SWITCH, 40))
        t2, a2 = allan_deviation(binned[:, cols], BIN, np.geomspace(SWITCH, 0.1 * len(binned) * BIN, 30))
        keep = t1 < SWITCH
        tau, adev = np.concatenate([t1[keep], t2]), np.vstack([a1[keep], a2])
        inside = (tau >= 2 * dt) & (tau <= noise.bias_correlation[1] / 3.0)
        fits = [fit_noise(tau[inside], adev[inside, axis]) for axis in range(3)]
        out[name] = (noise, tau, adev, fits)
    return out


def plot(results, path: Path, hours: float) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, (name, (noise, tau, adev, _)) in zip(axes, results.items()):
        for axis, colour in zip(range(3), ("tab:red", "tab:green", "tab:blue")):
            ax.loglog(tau, adev[:, axis], ".", color=colour, ms=4, label=f"{'xyz'[axis]} (simulated)")
        model = np.sqrt(allan_variance_model(noise, tau))
        ax.loglog(tau, model, "k-", lw=1.2, label="configured noise model")
        ax.loglog(tau, noise.noise_density / np.sqrt(tau), "k:", lw=0.8, label="N / sqrt(tau)")
        ax.axhline(FLOOR * noise.bias_instability, color="k", ls="--", lw=0.8,
                   label="0.664 B (bias instability floor)")
        ax.axvspan(*noise.bias_correlation, color="0.9", zorder=0)
        unit = "m/s^2" if name == "accel" else "rad/s"
        ax.set_title(f"{'accelerometer' if name == 'accel' else 'gyroscope'}, at rest, "
                     f"{hours:g} h of sim time")
        ax.set_xlabel("averaging time tau [s]")
        ax.set_ylabel(f"Allan deviation [{unit}]")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def table(results) -> tuple[str, bool]:
    rows = ["| sensor, axis | N configured | N fitted | error | B configured | B fitted | error "
            "| K configured | K fitted |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    ok = True
    for name, (noise, _, _, fits) in results.items():
        for axis, fit in enumerate(fits):
            en = fit.noise_density / noise.noise_density - 1.0
            eb = fit.bias_instability / noise.bias_instability - 1.0
            ok &= abs(en) <= TOLERANCE and abs(eb) <= TOLERANCE
            rows.append(f"| {name} {'xyz'[axis]} | {noise.noise_density:.4g} | "
                        f"{fit.noise_density:.4g} | {100 * en:+.1f} % | "
                        f"{noise.bias_instability:.4g} | {fit.bias_instability:.4g} | "
                        f"{100 * eb:+.1f} % | {noise.bias_random_walk:.3g} | "
                        f"{fit.bias_random_walk:.3g} |")
    return "\n".join(rows), ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=24.0, help="sim time at rest [h]")
    parser.add_argument("--seed", type=int, default=0, help="sensors.seed")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    if not args.hours * 3600.0 >= 20 * SWITCH:
        print(f"imu_allan: --hours must give at least {20 * SWITCH:g} s", file=sys.stderr)
        return 2
    start = time.perf_counter()
    dt, full, binned, imu_params = record(args.hours, args.seed)
    results = analyse(dt, full, binned, imu_params)
    text, ok = table(results)
    wall = time.perf_counter() - start
    body = (f"## The IMU at rest: Allan deviation (bench/imu_allan.py)\n\n"
            f"Machine: {machine_info()}.\n\n"
            f"The default robot with its generator off, {args.hours:g} h of sim time at "
            f"{1.0 / dt:g} Hz (the IMU of config/default.yaml, seed {args.seed}), "
            f"{wall:.0f} s of wall time. Fitted over tau from {2 * dt:g} s to a third of the "
            "longest bias correlation time (N, B, K in the units of the sensor: m/s^2 or "
            "rad/s per sqrt(Hz); B m/s^2 or rad/s; K per s per sqrt(Hz)). Target: N and B "
            f"within {100 * TOLERANCE:g} %: **{'met' if ok else 'not met'}**.\n\n"
            f"{text}\n\n![Allan deviation of the simulated IMU](img/allan.png)\n\n"
            "K (the bias random walk) dominates only beyond the record's longest averaging "
            "times at these settings, so its fit is shown, not checked.\n")
    print(body)
    if not args.no_write:
        plot(results, REPO / "docs" / "img" / "allan.png", args.hours)
        write_section(REPO / "docs" / "model.md", "allan", body, title="# Model")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
