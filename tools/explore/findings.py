"""Every figure docs/exploration.md quotes, computed from the maps and the modal analysis: one
frozen record per map, with named fields (SI: rad/s, m/s, m, N; angles of the force map in
degrees, phase shifts in rad)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vibro_ros.explore.maps import CATEGORIES, REVERSE, STILL, category, reasons
from vibro_ros.model.analysis import analyze


@dataclass(frozen=True)
class Modes:
    """Natural modes of the base scenario (feet held) and its drive frequency w0."""

    w1: float
    w2: float
    f1: float
    f2: float
    dir1: float
    dir2: float
    zeta1: float
    zeta2: float
    w0: float

    @classmethod
    def of(cls, base) -> "Modes":
        m = analyze(base).modes
        return cls(m[0].omega, m[1].omega, m[0].frequency_hz, m[1].frequency_hz, m[0].angle_deg,
                   m[1].angle_deg, m[0].damping_ratio, m[1].damping_ratio, base.excitation.x.omega)


def _max_at(values: np.ndarray) -> tuple[int, ...]:
    return np.unravel_index(int(np.nanargmax(values)), values.shape)


def _min_at(values: np.ndarray) -> tuple[int, ...]:
    return np.unravel_index(int(np.nanargmin(values)), values.shape)


@dataclass(frozen=True)
class Resonance:
    """Speed against frequency: the peak, the band, the amplitude peak, hops, reversal."""

    best_w: float
    best_v: float
    v_w0: float
    slip_share_best: float
    half: tuple[float, float]           # band with at least half the peak speed [rad/s]
    move_hi: float                      # highest frequency that still moves [rad/s]
    stick_above: float                  # least stick share above it
    amp_w: float
    amp: float
    v_at_amp: float
    detached_w: tuple[float, ...]
    detached_amp: float
    low_peak: tuple[float, float] | None  # (w, v) of the best lane below 1.5 w1
    reverse_w: tuple[float, ...]
    min_v: float

    @classmethod
    def of(cls, r, modes: Modes) -> "Resonance":
        w = np.array(r.axes[0].values)
        ok = r["valid"].astype(bool)
        v = np.where(ok, r["mean_speed"], np.nan)
        vz = np.nan_to_num(v)
        i = int(np.nanargmax(v))
        half = w[vz >= 0.5 * v[i]]
        fast = w[vz > STILL]
        move_hi = float(fast.max()) if fast.size else math.nan
        above = ok & (w > move_hi)
        amp = np.where(ok, r["y_amplitude"], np.nan)
        j = int(np.nanargmax(amp))
        det = ok & r["detached"].astype(bool)
        low = ok & (w < 1.5 * modes.w1)
        m = int(np.nanargmax(np.where(low, v, np.nan))) if low.any() else None
        return cls(
            best_w=float(w[i]), best_v=float(v[i]), v_w0=float(np.interp(modes.w0, w, vz)),
            slip_share_best=float(r["share_slip_forward"][i]),
            half=(float(half.min()), float(half.max())), move_hi=move_hi,
            stick_above=float(r["share_stick"][above].min()) if above.any() else math.nan,
            amp_w=float(w[j]), amp=float(amp[j]), v_at_amp=float(vz[j]),
            detached_w=tuple(float(x) for x in w[det]),
            detached_amp=float(np.nanmax(amp[det])) if det.any() else math.nan,
            low_peak=(float(w[m]), float(v[m])) if m is not None else None,
            reverse_w=tuple(float(x) for x in w[ok & (v < REVERSE)]), min_v=float(np.nanmin(v)))


@dataclass(frozen=True)
class Phase:
    """Speed over frequency x phase shift of F1y against F1x."""

    best_w: float
    best_phi: float
    best_v: float
    w0: float                 # the grid frequency nearest the drive frequency
    w0_best_phi: float
    w0_best_v: float
    w0_zero_v: float          # in phase
    w0_anti_v: float          # anti-phase (+-pi)
    phi_step: float           # grid spacing of the shift [rad]
    lanes: int
    reverse: int
    reverse_w: tuple[float, ...]
    reverse_absmin: float     # smallest |shift| of a reversing lane [rad]
    reverse_hop: int
    min_v: float
    min_at: tuple[float, float]
    detached: int
    invalid_w: tuple[float, float] | None
    invalid_reasons: dict

    @classmethod
    def of(cls, p, modes: Modes) -> "Phase":
        pw, ph = np.array(p.axes[0].values), np.array(p.axes[1].values)
        valid = p.grid("valid")
        pv = np.where(valid, p.grid("mean_speed").astype(float), np.nan)
        a, b = _max_at(pv)
        row = int(np.argmin(abs(pw - modes.w0)))
        k0 = int(np.nanargmax(pv[row]))
        zero, anti = int(np.argmin(abs(ph))), int(np.argmin(abs(abs(ph) - math.pi)))
        rv = valid & (pv < REVERSE)
        mn = _min_at(pv)
        badw = pw[(~valid).any(axis=1)]
        return cls(
            best_w=float(pw[a]), best_phi=float(ph[b]), best_v=float(pv[a, b]), w0=float(pw[row]),
            w0_best_phi=float(ph[k0]), w0_best_v=float(pv[row, k0]),
            w0_zero_v=float(pv[row, zero]), w0_anti_v=float(pv[row, anti]),
            phi_step=float(np.min(np.diff(ph))) if len(ph) > 1 else math.nan, lanes=int(pv.size),
            reverse=int(rv.sum()), reverse_w=tuple(sorted(set(pw[rv.any(axis=1)].tolist()))),
            reverse_absmin=float(np.abs(ph[rv.any(axis=0)]).min()) if rv.any() else math.nan,
            reverse_hop=int((rv & p.grid("detached").astype(bool)).sum()),
            min_v=float(np.nanmin(pv)), min_at=(float(pw[mn[0]]), float(ph[mn[1]])),
            detached=int((valid & p.grid("detached")).sum()),
            invalid_w=(float(badw.min()), float(badw.max())) if badw.size else None,
            invalid_reasons=reasons(p))


@dataclass(frozen=True)
class Force:
    """Speed over force direction x amplitude at the drive frequency: where hopping starts."""

    hop_min: float                 # smallest amplitude that hops [N]
    hop_min_angle: float           # [deg]
    hop_vertical: float            # smallest vertical amplitude that hops [N]
    weight: float                  # m1*g [N]
    reverse: int
    reverse_angles: tuple[float, float] | None
    min_v: float
    min_at: tuple[float, float]    # (deg, N)
    max_v: float
    max_at: tuple[float, float]
    max_detached: bool
    max_nd_v: float                # fastest lane that never lifts off
    max_nd_at: tuple[float, float]
    lanes: int
    invalid: int
    invalid_min_force: float
    invalid_reasons: dict

    @classmethod
    def of(cls, q, base) -> "Force":
        qa, qf = np.array(q.axes[0].values), np.array(q.axes[1].values)
        valid = q.grid("valid")
        qv = np.where(valid, q.grid("mean_speed").astype(float), np.nan)
        qd = valid & q.grid("detached").astype(bool)
        hop = np.array([qf[qd[k]].min() if qd[k].any() else math.nan for k in range(len(qa))])
        any_hop = bool(np.isfinite(hop).any())
        rev = valid & (qv < REVERSE)
        mi, ma = _min_at(qv), _max_at(qv)
        nd = np.where(qd, np.nan, qv)
        mb = _max_at(nd)
        deg = np.degrees(qa)
        bad = ~valid
        return cls(
            hop_min=float(np.nanmin(hop)) if any_hop else math.nan,
            hop_min_angle=float(deg[int(np.nanargmin(hop))]) if any_hop else math.nan,
            hop_vertical=float(hop[int(np.argmin(abs(qa - math.pi / 2)))]),
            weight=base.m1 * base.g, reverse=int(rev.sum()),
            reverse_angles=(float(deg[rev.any(axis=1)].min()), float(deg[rev.any(axis=1)].max()))
            if rev.any() else None,
            min_v=float(np.nanmin(qv)), min_at=(float(deg[mi[0]]), float(qf[mi[1]])),
            max_v=float(qv[ma]), max_at=(float(deg[ma[0]]), float(qf[ma[1]])),
            max_detached=bool(qd[ma]), max_nd_v=float(nd[mb]),
            max_nd_at=(float(deg[mb[0]]), float(qf[mb[1]])), lanes=int(qv.size),
            invalid=int(bad.sum()),
            invalid_min_force=float(np.broadcast_to(qf, bad.shape)[bad].min()) if bad.any() else math.nan,
            invalid_reasons=reasons(q))


@dataclass(frozen=True)
class Stiffness:
    """Speed over leg-1 stiffness x frequency: does the best frequency follow w2(k1)?"""

    ratio: tuple[float, float]          # best frequency / w2, least and most over k1
    ratio_median: float
    w2_range: tuple[float, float]
    best_w_range: tuple[float, float]
    corr: float                         # correlation of the best frequency with w2
    reverse: int
    reverse_k1: float
    reverse_w: tuple[float, float] | None

    # "The optimum follows w2": the best frequency correlates with w2 at least this well and
    # its ratio to w2 spans at most this factor over the k1 grid.
    FOLLOWS_CORRELATION = 0.9
    FOLLOWS_SPREAD = 1.25

    @property
    def follows_w2(self) -> bool:
        """Whether the best frequency follows w2(k1) (the two thresholds above)."""
        return (self.corr >= self.FOLLOWS_CORRELATION
                and self.ratio[1] <= self.FOLLOWS_SPREAD * self.ratio[0])
    min: tuple[float, float, float] | None   # (k1, w, v) of the fastest backward lane
    best: tuple[float, float, float]         # (k1, w, v) of the fastest lane
    invalid_reasons: dict
    unstable_below: tuple[float, float]      # (largest refused k1, smallest accepted k1)
    curve: tuple[np.ndarray, np.ndarray]     # (k1 values, w2 at each)

    @classmethod
    def of(cls, kk, base) -> "Stiffness":
        k1s, kw = np.array(kk.axes[0].values), np.array(kk.axes[1].values)
        valid = kk.grid("valid")
        kv = np.where(valid, kk.grid("mean_speed").astype(float), np.nan)
        best_w = kw[np.nanargmax(np.nan_to_num(kv, nan=-1), axis=1)]
        w2 = np.array([analyze(base.replace(k1=float(k))).modes[1].omega for k in k1s])
        ratio = best_w / w2
        krv = valid & (kv < REVERSE)
        km, kb = (_min_at(kv) if krv.any() else None), _max_at(kv)
        refused = [k for k, st in zip(kk["k1"], kk["status"]) if category(st) == CATEGORIES[0]]
        accepted = [k for k, st in zip(kk["k1"], kk["status"]) if category(st) != CATEGORIES[0]]
        return cls(
            ratio=(float(ratio.min()), float(ratio.max())), ratio_median=float(np.median(ratio)),
            w2_range=(float(w2.min()), float(w2.max())),
            best_w_range=(float(best_w.min()), float(best_w.max())),
            corr=float(np.corrcoef(best_w, w2)[0, 1]), reverse=int(krv.sum()),
            reverse_k1=float(k1s[krv.any(axis=1)].min()) if krv.any() else math.nan,
            reverse_w=(float(kw[krv.any(axis=0)].min()), float(kw[krv.any(axis=0)].max()))
            if krv.any() else None,
            min=(float(k1s[km[0]]), float(kw[km[1]]), float(kv[km])) if km is not None else None,
            best=(float(k1s[kb[0]]), float(kw[kb[1]]), float(kv[kb])),
            invalid_reasons=reasons(kk),
            unstable_below=(max(refused) if refused else math.nan,
                            min(accepted) if accepted else math.nan),
            curve=(k1s, w2))


@dataclass(frozen=True)
class Findings:
    modes: Modes
    resonance: Resonance
    phase: Phase
    force: Force
    stiffness: Stiffness

    @classmethod
    def of(cls, base, maps) -> "Findings":
        modes = Modes.of(base)
        return cls(modes, Resonance.of(maps["resonance"], modes), Phase.of(maps["phase"], modes),
                   Force.of(maps["force"], base), Stiffness.of(maps["k1"], base))
