"""Figures of sweeps and comparisons."""
from __future__ import annotations

import numpy as np

from ..analysis.metrics import signal

__all__ = ["plot_lambda_sweep", "plot_comparison", "plot_actuator_limits"]


def _figure(ncols, figsize):
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(1, ncols, squeeze=False)[0]


def plot_lambda_sweep(results, *, band_deg=0.5):
    """Error norm over time for each lambda (log scale) and the time into the band vs lambda."""
    fig, (a, b) = _figure(2, (11, 4))
    lams, tc = [], []
    for r in results:
        lam = r.scenario.gains["lam"]
        if r.response is not None:
            en = np.degrees(np.max(np.abs(signal(r.response, "e")), axis=1))
            a.semilogy(r.response.time, np.maximum(en, 1e-8), lw=0.9, label=f"lambda={lam:g}")
        lams.append(lam)
        tc.append(r.metrics.get("t_conv", np.inf))
    a.axhline(band_deg, color="k", ls=":", lw=0.8)
    a.set_xlabel("time (s)")
    a.set_ylabel("max_j |e_j| (deg)")
    a.legend(fontsize=7)
    a.grid(alpha=0.3)
    tc = np.array(tc, float)
    fin = np.isfinite(tc)
    b.semilogx(np.array(lams)[fin], tc[fin], "o-")
    for lam in np.array(lams)[~fin]:
        b.axvline(lam, color="C3", ls="--", lw=0.8)
    b.set_xlabel("lambda (1/s)")
    b.set_ylabel(f"time to |e| < {band_deg} deg (s)")
    b.set_title("dashed: unstable or never in band")
    b.grid(alpha=0.3)
    return fig


def plot_comparison(rows, metric="rms_e_deg", *, log=True, title=None):
    """Grouped bars of one metric: controllers x conditions (rows from the comparison table)."""
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    fig, (ax,) = _figure(1, (10, 4))
    w = 0.8 / len(conds)
    for k, c in enumerate(conds):
        vals = [next(r[metric] for r in rows if r["controller"] == ct and r["condition"] == c) for ct in ctrls]
        ax.bar(np.arange(len(ctrls)) + k * w, vals, w, label=c)
    ax.set_xticks(np.arange(len(ctrls)) + 0.4 - w / 2, ctrls)
    if log:
        ax.set_yscale("log")
    ax.set_ylabel(metric)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    if title:
        ax.set_title(title)
    return fig


def plot_actuator_limits(results):
    """RMS tracking error vs coil current limit for each controller (actuator in the loop)."""
    fig, (ax,) = _figure(1, (6, 4))
    by = {}
    for r in results:
        by.setdefault(r.scenario.controller, []).append((r.scenario.i_max, r.metrics["rms_e_deg"]))
    for c, pts in by.items():
        pts.sort()
        x, y = np.array(pts).T
        ax.loglog(x, np.where(np.isfinite(y), y, np.nan), "o-", label=c)
    ax.set_xlabel("coil current limit i_max (A)")
    ax.set_ylabel("RMS tracking error (deg)")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    return fig
