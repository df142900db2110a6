"""``python -m vibro_ros.explore``: the exploration report.

Runs the speed maps of docs/exploration.md with the batch stepper (vibro_ros.sweep), draws
docs/img/explore_*.png and writes docs/exploration.md; every number in the document comes
from these runs. ``--quick`` runs coarse grids (a smoke test; it writes to ``--out``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.model.analysis import analyze
from vibro_ros.sweep import Progress, parse_axis, plot, sweep

ROOT = Path(__file__).resolve().parents[1]
REVERSE = -1e-3      # [m/s] mean speed below this counts as walking backward
STILL = 1e-3         # [m/s] |mean speed| below this counts as standing still


def _grid(spec: str, quick: bool):
    """An axis, coarsened 4x in quick mode."""
    if quick and spec.count(":") >= 2:
        name, rhs = spec.split("=")
        a, b, n, *log = rhs.split(":")
        spec = f"{name}={a}:{b}:{max(3, int(n) // 4)}" + "".join(":" + x for x in log)
    return parse_axis(spec)


def _fmt(v: float, unit: str = "", digits: int = 3) -> str:
    return f"{v:.{digits}g}{(' ' + unit) if unit else ''}"


def run_maps(base, quick: bool, progress: bool):
    """The sweeps of the report: name -> SweepResult."""
    long, short = (3.0, 1.0) if quick else (6.0, 2.0), (2.5, 1.0) if quick else (4.0, 1.5)
    specs = {
        "resonance": (["omega=4:120:117"], long),
        "phase": (["omega=4:60:29", "phase_shift=-pi:pi:37"], short),
        "force": (["force_angle=0:pi:37", "force=20:400:20"], short),
        "k1": (["k1=2e3:6e4:21:log", "omega=10:70:31"], short),
    }
    out = {}
    for name, (axes, (duration, transient)) in specs.items():
        axes = [_grid(a, quick) for a in axes]
        bar = Progress(f"explore {name}", enabled=progress)
        out[name] = sweep(base, axes, duration, transient, progress=bar)
    return out


CATEGORIES = ("no stable rest state (load-time check)", "the suspension bottomed out",
              "massless feet land with the legs pulling them up (no consistent contact)",
              "massless feet cannot lift off cleanly (they would hang below the ground)",
              "indeterminate slip of massless feet (Painleve)", "chattering (too many switches "
              "in one period)", "invalid parameter combination", "other")


def category(status: str) -> str:
    """The kind of reason a lane stopped (for counting)."""
    for key, cat in (("no stable rest state", 0), ("bottomed out", 1), ("pulling the feet up", 2),
                     ("would hang", 3), ("Painleve", 4), ("chattering", 5),
                     ("invalid parameters", 6)):
        if key in status:
            return CATEGORIES[cat]
    return CATEGORIES[-1]


def massless_stops(counts: dict[str, int]) -> int:
    """How many of the counted stops are limits of the massless-feet idealization."""
    return sum(n for k, n in counts.items() if k in CATEGORIES[2:6])


def reasons(result) -> dict[str, int]:
    """Invalid lanes of a sweep counted by kind."""
    out: dict[str, int] = {}
    for st, ok in zip(result["status"], result["valid"]):
        if not ok:
            out[category(st)] = out.get(category(st), 0) + 1
    return out


def run_optimum(base, quick: bool, progress: bool):
    """The fastest excitation under the paper's force budget, feet on the ground."""
    from vibro_ros.optimize import Bound, optimize
    budget = math.hypot(base.excitation.x.amplitude, base.excitation.y.amplitude)
    bounds = [Bound("omega", 15.0, 60.0), Bound("phase_shift", -math.pi, math.pi),
              Bound("force", 20.0, 300.0), Bound("force_angle", 0.0, math.pi / 2)]
    duration, transient = (2.5, 1.0) if quick else (4.0, 1.5)
    log = (lambda line: print(f"explore optimum: {line}", file=sys.stderr)) if progress else None
    opt = optimize(base, bounds, duration=duration, transient=transient, budget=budget * 1.0001,
                   no_detach=True, popsize=3 if quick else 8, maxiter=2 if quick else 15,
                   seed=0, log=log)
    return {"opt": opt, "bounds": bounds, "budget": budget, "duration": duration,
            "transient": transient, "popsize": 3 if quick else 8, "maxiter": 2 if quick else 15}


def findings(base, maps) -> dict:
    """Every figure the report quotes, from the maps and the modal analysis."""
    f: dict = {}
    modes = analyze(base).modes
    f["w1"], f["w2"] = modes[0].omega, modes[1].omega
    f["f1"], f["f2"] = modes[0].frequency_hz, modes[1].frequency_hz
    f["dir1"], f["dir2"] = modes[0].angle_deg, modes[1].angle_deg
    f["zeta1"], f["zeta2"] = modes[0].damping_ratio, modes[1].damping_ratio
    w0 = base.excitation.x.omega
    f["w0"] = w0
    r = maps["resonance"]
    w = np.array(r.axes[0].values)
    ok = r["valid"].astype(bool)
    v = np.where(ok, r["mean_speed"], np.nan)
    i = int(np.nanargmax(v))
    f["res_best_w"], f["res_best_v"] = w[i], v[i]
    f["res_best_ratio"] = w[i] / f["w2"]
    f["res_v_w0"] = float(np.interp(w0, w, np.nan_to_num(v)))
    half = w[np.nan_to_num(v) >= 0.5 * v[i]]
    f["res_half_lo"], f["res_half_hi"] = half.min(), half.max()
    fast = w[(np.nan_to_num(v) > STILL)]
    f["res_move_hi"] = fast.max() if fast.size else math.nan
    above = ok & (w > f["res_move_hi"])
    f["res_stick_above"] = float(r["share_stick"][above].min()) if above.any() else math.nan
    amp = np.where(ok, r["y_amplitude"], np.nan)
    j = int(np.nanargmax(amp))
    f["res_amp_w"], f["res_amp"] = w[j], amp[j]
    det = ok & r["detached"].astype(bool)
    f["res_det_w"] = w[det].tolist()
    f["res_det_amp"] = float(np.nanmax(amp[det])) if det.any() else math.nan
    low = ok & (w < 1.5 * f["w1"])
    m = int(np.nanargmax(np.where(low, v, np.nan))) if low.any() else None
    f["res_low_peak"] = (float(w[m]), float(v[m])) if m is not None else None
    f["res_invalid"] = int((~ok).sum())
    f["res_reverse_w"] = w[ok & (v < REVERSE)].tolist()
    f["res_min_v"] = float(np.nanmin(v))
    f["res_slip_share_best"] = float(r["share_slip_forward"][i])
    # Phase map.
    p = maps["phase"]
    pw, ph = np.array(p.axes[0].values), np.array(p.axes[1].values)
    pv = np.where(p.grid("valid"), p.grid("mean_speed").astype(float), np.nan)
    a, b = np.unravel_index(np.nanargmax(pv), pv.shape)
    f["ph_best_w"], f["ph_best_phi"], f["ph_best_v"] = pw[a], ph[b], pv[a, b]
    row = int(np.argmin(abs(pw - w0)))
    f["ph_w0"] = pw[row]
    k0 = int(np.nanargmax(pv[row]))
    f["ph_w0_best_phi"], f["ph_w0_best_v"] = ph[k0], pv[row, k0]
    zero, anti = int(np.argmin(abs(ph))), int(np.argmin(abs(abs(ph) - math.pi)))
    f["ph_w0_zero_v"], f["ph_w0_anti_v"] = pv[row, zero], pv[row, anti]
    best_phi = ph[np.nanargmax(np.nan_to_num(pv, nan=-1), axis=1)]
    f["ph_best_phi_range"] = (float(best_phi.min()), float(best_phi.max()))
    f["ph_reverse"] = int(np.nansum(pv < REVERSE))
    f["ph_min_v"] = float(np.nanmin(pv))
    mn = np.unravel_index(np.nanargmin(pv), pv.shape)
    f["ph_min_at"] = (pw[mn[0]], ph[mn[1]])
    rv = p.grid("valid") & (pv < REVERSE)
    f["ph_reverse_w"] = sorted(set(pw[rv.any(axis=1)].tolist()))
    f["ph_reverse_phi"] = sorted(set(np.round(ph[rv.any(axis=0)], 2).tolist()))
    f["ph_reverse_hop"] = int((rv & p.grid("detached").astype(bool)).sum())
    f["ph_reverse_absmin"] = float(np.abs(ph[rv.any(axis=0)]).min()) if rv.any() else math.nan
    badw = pw[(~p.grid("valid")).any(axis=1)]
    f["ph_invalid_w"] = (float(badw.min()), float(badw.max())) if badw.size else None
    f["ph_lanes"] = pv.size
    f["ph_detached"] = int((p.grid("valid") & p.grid("detached")).sum())
    f["ph_invalid"] = int((~p.grid("valid")).sum())
    # Force magnitude x direction at the base frequency.
    q = maps["force"]
    qa, qf = np.array(q.axes[0].values), np.array(q.axes[1].values)
    qv = np.where(q.grid("valid"), q.grid("mean_speed").astype(float), np.nan)
    qd = q.grid("valid") & q.grid("detached").astype(bool)
    hop = [qf[qd[k]].min() if qd[k].any() else math.nan for k in range(len(qa))]
    f["fo_hop_min"] = float(np.nanmin(hop)) if np.isfinite(hop).any() else math.nan
    f["fo_hop_min_angle"] = float(np.degrees(qa[int(np.nanargmin(hop))])) if np.isfinite(hop).any() else math.nan
    f["fo_hop_vertical"] = float(hop[int(np.argmin(abs(qa - math.pi / 2)))])
    f["fo_weight"] = base.m1 * base.g
    rev = q.grid("valid") & (qv < REVERSE)
    f["fo_reverse"] = int(rev.sum())
    f["fo_reverse_angles"] = (float(np.degrees(qa[rev.any(axis=1)].min())),
                              float(np.degrees(qa[rev.any(axis=1)].max()))) if rev.any() else None
    f["fo_min_v"] = float(np.nanmin(qv))
    mi = np.unravel_index(np.nanargmin(qv), qv.shape)
    f["fo_min_at"] = (float(np.degrees(qa[mi[0]])), qf[mi[1]])
    ma = np.unravel_index(np.nanargmax(qv), qv.shape)
    f["fo_max_v"], f["fo_max_at"] = float(qv[ma]), (float(np.degrees(qa[ma[0]])), qf[ma[1]])
    f["fo_max_detached"] = bool(qd[ma])
    nd = np.where(qd, np.nan, qv)
    mb = np.unravel_index(np.nanargmax(nd), nd.shape)
    f["fo_max_nd_v"], f["fo_max_nd_at"] = float(nd[mb]), (float(np.degrees(qa[mb[0]])), qf[mb[1]])
    f["fo_invalid"] = int((~q.grid("valid")).sum())
    qbad = ~q.grid("valid")
    f["fo_invalid_min_force"] = float(np.broadcast_to(qf, qbad.shape)[qbad].min()) if qbad.any() else math.nan
    f["fo_lanes"] = qv.size
    f["fo_invalid_reasons"] = reasons(q)
    f["ph_invalid_reasons"] = reasons(p)
    # k1 x omega: does the speed peak follow the natural frequency?
    kk = maps["k1"]
    k1s, kw = np.array(kk.axes[0].values), np.array(kk.axes[1].values)
    kv = np.where(kk.grid("valid"), kk.grid("mean_speed").astype(float), np.nan)
    best_w = kw[np.nanargmax(np.nan_to_num(kv, nan=-1), axis=1)]
    w2 = np.array([analyze(base.replace(k1=float(k))).modes[1].omega for k in k1s])
    f["k1_ratio"] = (float((best_w / w2).min()), float((best_w / w2).max()))
    f["k1_w2_range"] = (float(w2.min()), float(w2.max()))
    f["k1_best_w_range"] = (float(best_w.min()), float(best_w.max()))
    f["k1_corr"] = float(np.corrcoef(best_w, w2)[0, 1])
    krv = kk.grid("valid") & (kv < REVERSE)
    f["k1_reverse"] = int(krv.sum())
    if krv.any():
        km = np.unravel_index(np.nanargmin(kv), kv.shape)
        f["k1_min"] = (k1s[km[0]], kw[km[1]], float(kv[km]))
        f["k1_reverse_k1"] = float(k1s[krv.any(axis=1)].min())
        f["k1_reverse_w"] = (float(kw[krv.any(axis=0)].min()), float(kw[krv.any(axis=0)].max()))
    f["k1_ratio_median"] = float(np.median(best_w / w2))
    kb = np.unravel_index(np.nanargmax(kv), kv.shape)
    f["k1_best"] = (k1s[kb[0]], kw[kb[1]], float(kv[kb]))
    f["k1_invalid"] = int((~kk.grid("valid")).sum())
    f["k1_invalid_reasons"] = reasons(kk)
    unstable = [k for k, st in zip(kk["k1"], kk["status"]) if category(st) == CATEGORIES[0]]
    stable = [k for k, st in zip(kk["k1"], kk["status"]) if category(st) != CATEGORIES[0]]
    f["k1_unstable_below"] = (max(unstable) if unstable else math.nan,
                              min(stable) if stable else math.nan)
    f["k1_w2_curve"] = (k1s, w2)
    return f


def figures(base, maps, f, img: Path) -> dict[str, str]:
    """The report's PNGs; name -> path relative to docs/."""
    img.mkdir(parents=True, exist_ok=True)
    out = {}
    w0 = f["w0"]

    def hline(y, label):
        def draw(ax):
            ax.axhline(y, color="k", ls=":", lw=0.9)
            ax.text(ax.get_xlim()[0], y, f" {label}", va="bottom", fontsize=8)
        return draw

    def both(*draws):
        return lambda ax: [d(ax) for d in draws]

    path = img / "explore_resonance.png"
    plot(maps["resonance"], str(path), marks={"ω1": f["w1"], "ω2": f["w2"], "paper": w0},
         title="Speed, vertical amplitude and flight vs excitation frequency (paper amplitudes "
               "100 N / 100 N, in phase); dashed: natural frequencies ω1, ω2 and the paper's 30 rad/s")
    out["resonance"] = path
    path = img / "explore_phase.png"
    plot(maps["phase"], str(path), overlay=hline(f["w2"], "ω2"),
         title="Phase shift of F1y against F1x vs frequency (100 N / 100 N); black line: mean "
               "speed 0, white dashed: detachment boundary, dotted: ω2")
    out["phase"] = path

    def weight(ax):
        ax.axvline(f["fo_weight"], color="k", ls=":", lw=0.9)
        ax.text(f["fo_weight"], ax.get_ylim()[1], " m1·g", va="top", fontsize=8)
    path = img / "explore_force.png"
    plot(maps["force"], str(path), overlay=both(weight, hline(math.pi / 4, "paper (45°)")),
         title=f"Force amplitude and direction of (F1x, F1y) (in phase, {w0:g} rad/s); "
               "angle 0 = horizontal, π/2 = vertical, > π/2 = F1x against F1y")
    out["force"] = path
    k1s, w2 = f["k1_w2_curve"]

    def curve(ax):
        ax.plot(w2, k1s, "k--", lw=1.2)
        ax.set_yscale("log")
        ax.text(w2[-1], k1s[-1], " ω2(k1)", fontsize=8, va="top")
    path = img / "explore_k1.png"
    plot(maps["k1"], str(path), overlay=curve,
         title="Leg-1 stiffness k1 vs frequency (100 N / 100 N); dashed: the natural frequency ω2(k1)")
    out["k1"] = path
    return {k: str(Path(v).relative_to(img.parent)) for k, v in out.items()}


def _deg(rad: float) -> str:
    return f"{math.degrees(rad):.0f}°"


def _counts(d: dict[str, int]) -> str:
    return "; ".join(f"{n} × {k}" for k, n in sorted(d.items(), key=lambda kv: -kv[1])) or "none"


def optimum_section(o) -> list[str]:
    """The optimisation result as Markdown lines."""
    opt = o["opt"]
    v = opt.values
    return [
        "## Optimisation under the paper's force budget",
        "",
        f"`optimize(...)` (as `vibro-optimize --no-detach --budget {o['budget']:.2f}`): "
        "differential evolution over "
        + ", ".join(f"{b.name} ∈ [{b.low:.3g}, {b.high:.3g}]" for b in o["bounds"])
        + f", amplitude norm at most the paper's {o['budget']:.1f} N, feet never lifting off; "
        f"population {o['popsize']} per variable, at most {o['maxiter']} generations, "
        f"{o['duration']:g} s per candidate (transient {o['transient']:g} s).",
        "",
        f"- Optimum: ω = {v['omega']:.2f} rad/s ({v['omega'] / o['w2']:.2f} ω2), phase shift "
        f"{v['phase_shift']:+.2f} rad, amplitude norm {opt.amplitude_norm:.1f} N at "
        f"{math.degrees(v['force_angle']):.0f}° (F1x = {opt.params.excitation.x.amplitude:.1f} N, "
        f"F1y = {opt.params.excitation.y.amplitude:.1f} N).",
        f"- Mean speed {opt.mean_speed:.3f} m/s ({opt.confirm_speed:.3f} m/s over a run twice "
        f"as long) against {opt.base_speed:.3f} m/s for the paper's excitation: "
        f"{opt.gain:.2f}× with the same force budget; "
        f"{'it stays on the ground' if not opt.detached else 'it lifts off'}. "
        f"{opt.evaluations} candidates in {opt.generations} generations.",
    ]


def report(base, maps, f, figs, meta) -> str:
    """docs/exploration.md (Markdown); every number from ``f`` / ``maps``."""
    r, p, q, k = maps["resonance"], maps["phase"], maps["force"], maps["k1"]
    res_det = ("The feet leave the ground only at "
               + ", ".join(f"{w:g} rad/s ({w / f['w1']:.2f} ω1)" for w in f["res_det_w"])
               + f"; the vertical amplitude there reaches {f['res_det_amp'] * 1e3:.0f} mm."
               if f["res_det_w"] else "The feet never leave the ground along this line.")
    low = f["res_low_peak"]
    res_low = (f" A second, small speed peak sits at ω = {low[0]:.3g} rad/s near ω1 "
               f"({low[1]:.3f} m/s)." if low and low[1] > STILL else "")
    res_rev = ("Nowhere along this line does the robot walk backward (the slowest mean speed is "
               f"{f['res_min_v'] * 1e3:.1f} mm/s)." if not f["res_reverse_w"] else
               f"It walks backward at {f['res_reverse_w']} rad/s.")
    rev_ph = (f"Backward walking appears in {f['ph_reverse']} of {f['ph_lanes']} lanes, all at "
              f"ω = {', '.join(f'{w:g}' for w in f['ph_reverse_w'])} rad/s (around ω1 = "
              f"{f['w1']:.2f} rad/s) with |phase shift| ≥ {f['ph_reverse_absmin']:.2f} rad "
              f"({math.degrees(f['ph_reverse_absmin']):.0f}°); {f['ph_reverse_hop']} of "
              f"them also hop. The fastest backward speed is {abs(f['ph_min_v']) * 1e3:.1f} mm/s "
              f"(ω = {f['ph_min_at'][0]:g} rad/s, shift {f['ph_min_at'][1]:+.2f} rad), "
              f"{abs(f['ph_min_v']) / f['ph_best_v']:.0%} of the best forward speed: with this "
              "leg geometry (leg 2 slanted at 45°, leg 1 upright) forward motion dominates."
              if f["ph_reverse"] else "No lane walks backward in this map.")
    fo_rev = ("No direction or amplitude in this map makes the robot walk backward." if not
              f["fo_reverse"] else f"{f['fo_reverse']} lanes walk backward (angles "
              f"{f['fo_reverse_angles'][0]:.0f}°…{f['fo_reverse_angles'][1]:.0f}°), fastest "
              f"{abs(f['fo_min_v']) * 1e3:.1f} mm/s at {f['fo_min_at'][0]:.0f}°, {f['fo_min_at'][1]:g} N.")
    lines = [
        "# Exploration: speed maps of the suspension model",
        "",
        "Generated by `python -m vibro_ros.explore` from `config/default.yaml`; every number "
        "below comes from that run. "
        f"{meta['lanes']} lanes in {meta['wall']:.0f} s wall time on {meta['machine']}.",
        "",
        "Each lane is the default scenario (the paper's parameter set with k1 = 1·10⁴ N/m, "
        "massless feet) with the swept parameters changed, run from rest by the batch stepper "
        "(the real-time stepper's algorithm, lane for lane the same numbers). **Mean speed** is "
        "the feet's travel over a whole number of excitation periods after the transient, "
        "divided by that time; **vertical amplitude** is half the peak-to-peak body height "
        "after the transient; a lane **hops** (detaches) when its feet lift off into flight "
        f"after the transient; it **reverses** when its mean speed is below {REVERSE * 1e3:g} mm/s. "
        "Grey cells are lanes the model refuses or cannot continue (counted below with the "
        "reason). The CSVs behind the maps can be regenerated with `vibro-sweep` and the "
        "parameters given in each section.",
        "",
        "## Natural frequencies (vibro_ros.model.analysis)",
        "",
        f"With the feet held, the body on its two legs has two modes: ω1 = {f['w1']:.2f} rad/s "
        f"({f['f1']:.3f} Hz) along {f['dir1']:.0f}° to the ground (damping ratio "
        f"{f['zeta1']:.4f}) and ω2 = {f['w2']:.2f} rad/s ({f['f2']:.3f} Hz) along "
        f"{f['dir2']:.0f}° (damping ratio {f['zeta2']:.4f}). The paper drives at "
        f"{f['w0']:g} rad/s, {f['w0'] / f['w2']:.2f} ω2.",
        "",
        "## Resonance: speed against excitation frequency",
        "",
        f"`-p omega=4:120:117`, {r.duration:g} s per lane, transient {r.transient:g} s, paper "
        "amplitudes (100 N on each axis, in phase).",
        "",
        f"![resonance]({figs['resonance']})",
        "",
        f"- The speed peaks at ω = {f['res_best_w']:.3g} rad/s with {f['res_best_v']:.3f} m/s, "
        f"{f['res_best_ratio']:.2f} ω2: below the upper natural frequency, not on it (the feet "
        f"then slip forward {f['res_slip_share_best']:.0%} of the time). At the paper's "
        f"{f['w0']:g} rad/s the speed is {f['res_v_w0']:.3f} m/s, "
        f"{f['res_v_w0'] / f['res_best_v']:.0%} of the peak.{res_low}",
        f"- Half the peak speed or more from {f['res_half_lo']:.3g} to {f['res_half_hi']:.3g} "
        f"rad/s; above {f['res_move_hi']:.3g} rad/s the robot no longer moves (the feet stick "
        f"at least {f['res_stick_above']:.1%} of the time there: the body's oscillation is too "
        "small for the legs to overcome static friction).",
        f"- The largest vertical amplitude, {f['res_amp'] * 1e3:.1f} mm, is at ω = "
        f"{f['res_amp_w']:.3g} rad/s, " + (f"at the lower mode ω1 (its damping ratio is only "
        f"{f['zeta1']:.4f}); that mode bounces the body but hardly moves it forward."
        if abs(f["res_amp_w"] - f["w1"]) < 0.25 * f["w1"] else
        f"between the modes (ω1 = {f['w1']:.2f}, ω2 = {f['w2']:.2f} rad/s).") + f" {res_det}",
        f"- {res_rev}",
        "",
        "## Phase shift between F1x and F1y",
        "",
        f"`-p omega=4:60:29 -p phase_shift=-pi:pi:37` (phase of F1y minus phase of F1x), "
        f"{p.duration:g} s per lane, transient {p.transient:g} s.",
        "",
        f"![phase]({figs['phase']})",
        "",
        f"- The fastest lane of the map: {f['ph_best_v']:.3f} m/s at ω = {f['ph_best_w']:.3g} "
        f"rad/s and shift {f['ph_best_phi']:+.2f} rad. At the paper's {f['ph_w0']:g} rad/s the "
        f"best shift is {f['ph_w0_best_phi']:+.2f} rad ({f['ph_w0_best_v']:.3f} m/s); in phase "
        f"it makes {f['ph_w0_zero_v']:.3f} m/s and in anti-phase (±π) "
        f"{f['ph_w0_anti_v']:.3f} m/s: pushing the body down while pushing it forward stalls it.",
        f"- {rev_ph}",
        f"- {f['ph_detached']} lanes hop; invalid lanes: {_counts(f['ph_invalid_reasons'])}"
        + (f"; all of them at ω = {f['ph_invalid_w'][0]:g}…{f['ph_invalid_w'][1]:g} rad/s, "
           "around the lightly damped lower mode ω1." if f["ph_invalid_w"] and
           f["ph_invalid_w"][1] < 1.5 * f["w1"] else "."),
        "",
        "## Force amplitude and direction: where the robot starts to hop",
        "",
        f"`-p force_angle=0:pi:37 -p force=20:400:20` at {f['w0']:g} rad/s, in phase "
        "(F1x = F cos θ, F1y = F sin θ, both sin(ωt)), "
        f"{q.duration:g} s per lane, transient {q.transient:g} s.",
        "",
        f"![force]({figs['force']})",
        "",
        f"- Hopping starts at {f['fo_hop_min']:g} N of amplitude (first at {f['fo_hop_min_angle']:.0f}°; "
        f"a purely vertical force hops from {f['fo_hop_vertical']:g} N), well below the weight "
        f"m1·g = {f['fo_weight']:.1f} N: near ω2 the suspension amplifies the force.",
        f"- The fastest lane, {f['fo_max_v']:.3f} m/s at {f['fo_max_at'][0]:.0f}° and "
        f"{f['fo_max_at'][1]:g} N, {'hops' if f['fo_max_detached'] else 'stays on the ground'}; "
        f"the fastest that never lifts off makes {f['fo_max_nd_v']:.3f} m/s at "
        f"{f['fo_max_nd_at'][0]:.0f}° and {f['fo_max_nd_at'][1]:g} N.",
        f"- {fo_rev}",
        f"- Invalid lanes ({f['fo_invalid']} of {f['fo_lanes']}, all at F ≥ "
        f"{f['fo_invalid_min_force']:g} N): "
        f"{_counts(f['fo_invalid_reasons'])}."
        + (f" {massless_stops(f['fo_invalid_reasons'])} of them are where the massless-feet "
           "idealization has no answer; hopping gaits beyond this edge need feet with mass "
           "(`foot_mass` > 0)." if massless_stops(f["fo_invalid_reasons"]) else ""),
        "",
        "## Leg stiffness k1 against frequency: the optimum follows ω2",
        "",
        f"`-p k1=2e3:6e4:21:log -p omega=10:70:31`, {k.duration:g} s per lane, transient "
        f"{k.transient:g} s.",
        "",
        f"![k1]({figs['k1']})",
        "",
        f"- Across k1 the natural frequency ω2 moves from {f['k1_w2_range'][0]:.1f} to "
        f"{f['k1_w2_range'][1]:.1f} rad/s and the fastest frequency from "
        f"{f['k1_best_w_range'][0]:g} to {f['k1_best_w_range'][1]:g} rad/s (correlation "
        f"{f['k1_corr']:.2f}); the best frequency stays between {f['k1_ratio'][0]:.2f} and "
        f"{f['k1_ratio'][1]:.2f} ω2 (median {f['k1_ratio_median']:.2f}).",
        (f"- A stiffer leg 1 also opens a backward-walking pocket at low frequency: "
         f"{f['k1_reverse']} lanes reverse, from k1 = {f['k1_reverse_k1']:.3g} N/m up and at "
         f"ω = {f['k1_reverse_w'][0]:g}…{f['k1_reverse_w'][1]:g} rad/s; the fastest backward "
         f"lane makes {abs(f['k1_min'][2]) * 1e3:.0f} mm/s (k1 = {f['k1_min'][0]:.3g} N/m, "
         f"ω = {f['k1_min'][1]:g} rad/s)." if f["k1_reverse"] else
         "- No lane of this map walks backward."),
        f"- The fastest lane: {f['k1_best'][2]:.3f} m/s at k1 = {f['k1_best'][0]:.3g} N/m and "
        f"ω = {f['k1_best'][1]:g} rad/s, {f['k1_best'][2] / f['res_best_v']:.2f}× the best of "
        "the default k1.",
        f"- k1 ≤ {f['k1_unstable_below'][0]:.0f} N/m is refused at load (no stable rest state; the "
        f"smallest accepted value on this grid is {f['k1_unstable_below'][1]:.0f} N/m). Invalid "
        f"lanes: {_counts(f['k1_invalid_reasons'])}.",
        "",
        "## What this means for a design",
        "",
        f"- Drive below the upper natural frequency, at about {f['res_best_ratio']:.1f} ω2, "
        "and keep the two force components in phase; the paper's 30 rad/s is on the fast side "
        f"of the peak ({f['res_v_w0']:.3f} vs {f['res_best_v']:.3f} m/s).",
        "- Tune ω2 with the legs' stiffness to the drive frequency one has"
        + ("; a stiffer leg 1 raises ω2 and the attainable speed." if f["k1_best"][2] >
           f["res_best_v"] else "."),
        (f"- Reversing this mechanism by the phase alone is weak (≤ "
         f"{abs(f['ph_min_v']) * 1e3:.0f} mm/s, only near ω1)" if f["ph_reverse"] else
         "- The phase alone does not reverse this mechanism on these grids")
        + (f"; a stiff leg 1 driven at low frequency reverses it faster (up to "
           f"{abs(f['k1_min'][2]) * 1e3:.0f} mm/s)." if f["k1_reverse"] else ".")
        + " The fast gaits are all forward.",
        f"- Hopping sets in at about {f['fo_hop_min']:g} N at {f['w0']:g} rad/s; beyond it the "
        "massless-feet model soon runs out of validity.",
        "",
        "",
        *optimum_section(meta["optimum"]),
        "",
        "## Making your own maps",
        "",
        "- `vibro-sweep config/default.yaml -p omega=10:60:51 -p phase_shift=-pi:pi:25 --csv "
        "map.csv` writes one CSV row per lane (the swept values, the natural frequencies, "
        "valid/status, mean speed, amplitudes, mode shares, detachment, energy residual) and "
        "`map.png`; `vibro-sweep --list` names every parameter and alias.",
        "- Large grids: start a Dask cluster (e.g. `dask scheduler --host 127.0.0.1` and "
        "`dask worker tcp://127.0.0.1:8786`) and add `--scheduler tcp://127.0.0.1:8786`; the "
        "chunks of lanes then run on the workers and the CSV is the same, bit for bit.",
        "- `vibro-optimize config/default.yaml -b omega=15:60 -b phase_shift=-pi:pi -b "
        "force=20:300 -b force_angle=0:pi/2 --budget 141.43 --no-detach` searches directly and "
        "saves the optimum as a scenario file for `vibro-run` or the sim node.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from vibro_ros.reporting import machine_info

    parser = argparse.ArgumentParser(prog="vibro-explore", description=__doc__)
    parser.add_argument("--config", default=str(ROOT / "config" / "default.yaml"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "exploration.md"),
                        help="the Markdown report (its images go to img/ beside it)")
    parser.add_argument("--quick", action="store_true", help="coarse grids (smoke test)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    base = load_scenario(args.config).params
    start = time.monotonic()
    maps = run_maps(base, args.quick, not args.quiet)
    wall = time.monotonic() - start
    optimum = run_optimum(base, args.quick, not args.quiet)
    wall = time.monotonic() - start
    f = findings(base, maps)
    optimum["w2"] = f["w2"]
    out = Path(args.out)
    figs = figures(base, maps, f, out.parent / "img")
    meta = {"lanes": sum(len(m["lane"]) for m in maps.values()) + optimum["opt"].evaluations,
            "wall": wall, "machine": machine_info(("numpy", "scipy")), "optimum": optimum}
    out.write_text(report(base, maps, f, figs, meta))
    print(f"wrote {out} and {', '.join(figs.values())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
