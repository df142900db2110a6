"""PNG maps of a sweep: line plots over one axis, heat maps over two."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Callable

import numpy as np

from vibro_ros.sweep.runner import SweepResult

def plot(result: SweepResult, path: str, *, marks: dict[str, float] | None = None,
         title: str | None = None, overlay: Callable | None = None) -> str | None:
    """PNG of mean speed, vertical amplitude and flight share over one or two swept axes
    (line plots / heat maps); invalid lanes grey. ``marks``: vertical lines (label -> x);
    ``overlay(ax)``: drawn on every panel. Returns the path, or None for more than two axes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = result.axes
    if len(axes) > 2:
        return None
    valid = result.grid("valid").astype(bool)
    panels = (("mean_speed", "mean speed [m/s]", "RdBu_r"),
              ("y_amplitude", "vertical amplitude [mm]", "viridis"),
              ("share_flight", "share of time in flight [-]", "magma"))
    if len(axes) == 1:
        fig, subs = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        x = np.array(axes[0].values)
        for ax, (col, label, _) in zip(subs, panels):
            y = result.grid(col).astype(float) * (1e3 if col == "y_amplitude" else 1.0)
            ax.plot(x, np.where(valid, y, np.nan), "o-", ms=3)
            det = valid & result.grid("detached").astype(bool)
            if col != "share_flight" and det.any():
                ax.plot(x[det], y[det], "o", color="tab:red", ms=4, label="detaches")
                ax.legend(loc="best", fontsize=8)
            if (~valid).any():
                ax.plot(x[~valid], np.zeros((~valid).sum()), "x", color="grey", label="invalid")
            for name, xv in (marks or {}).items():
                ax.axvline(xv, color="k", ls="--", lw=0.8)
                ax.text(xv, ax.get_ylim()[1], f"{name} ", va="top", ha="right", fontsize=8,
                        rotation=90)
            if col == "mean_speed":
                ax.axhline(0.0, color="k", lw=0.5)
            if overlay:
                overlay(ax)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        subs[-1].set_xlabel(axes[0].label)
    else:
        fig, subs = plt.subplots(1, 3, figsize=(16, 4.6))
        xa, ya = np.array(axes[1].values), np.array(axes[0].values)
        for ax, (col, label, cmap) in zip(subs, panels):
            z = result.grid(col).astype(float) * (1e3 if col == "y_amplitude" else 1.0)
            z = np.ma.masked_where(~valid, z)
            kw = {}
            if col == "mean_speed":
                lim = float(np.nanmax(np.abs(z.filled(np.nan)))) if z.count() else 1.0
                kw = dict(vmin=-lim, vmax=lim)
            ax.set_facecolor("0.8")
            mesh = ax.pcolormesh(xa, ya, z, shading="nearest", cmap=cmap, **kw)
            fig.colorbar(mesh, ax=ax, label=label)
            if col == "mean_speed" and z.count() and np.nanmin(z.filled(np.nan)) < 0 < np.nanmax(z.filled(np.nan)):
                ax.contour(xa, ya, z.filled(0.0), levels=[0.0], colors="k", linewidths=1.0)
            det = result.grid("detached").astype(float)
            if 0 < np.nansum(det[valid]) < valid.sum():
                ax.contour(xa, ya, np.where(valid, det, 0.0), levels=[0.5], colors="w",
                           linewidths=1.0, linestyles="--")
            for name, xv in (marks or {}).items():
                ax.axvline(xv, color="k", ls="--", lw=0.8)
            if overlay:
                overlay(ax)
            ax.set_xlabel(axes[1].label)
            ax.set_ylabel(axes[0].label)
    import textwrap
    text = (title or f"vibro_ros sweep ({result.duration:g} s, after {result.transient:g} s)") \
        + ("; grey: invalid lanes" if (~valid).any() else "")
    fig.suptitle(textwrap.fill(text, 90 if len(axes) == 1 else 180), fontsize=10)
    fig.tight_layout()
    # Rendered in memory, then written: matplotlib can drop the error of a failing write
    # (a full disk), and the caller must hear of it.
    png = io.BytesIO()
    fig.savefig(png, format=Path(path).suffix.lstrip(".") or "png", dpi=110)
    plt.close(fig)
    with open(path, "wb") as fh:
        fh.write(png.getvalue())
    return path
