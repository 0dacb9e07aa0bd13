"""Figures of sweeps and comparisons."""
from __future__ import annotations

import numpy as np

from ..analysis.metrics import signal
from .decimate import DEFAULT_MAX_POINTS, minmax_decimate

__all__ = ["plot_lambda_sweep", "plot_comparison", "plot_actuator_limits", "metric_label", "METRIC_LABELS"]

#: Axis labels (quantity and unit) of the comparison table's metrics.
METRIC_LABELS = {
    "rms_e_deg": "RMS tracking error (deg)",
    "max_e_deg": "largest tracking error (deg)",
    "rms_e0_deg": "RMS error, alpha (deg)",
    "rms_e1_deg": "RMS error, beta (deg)",
    "rms_e2_deg": "RMS error, gamma (deg)",
    "chatter_tv": "torque total variation (N m/s)",
    "chatter_hf": "torque power above 20 Hz (fraction)",
    "energy": "control energy (N^2 m^2 s)",
    "max_tau": "peak torque (N m)",
}


def metric_label(metric):
    """Axis label of a metric: quantity and unit (the column name itself if unknown).

    Examples
    --------
    >>> metric_label("chatter_tv")
    'torque total variation (N m/s)'
    """
    return METRIC_LABELS.get(metric, metric)


def _figure(ncols, figsize):
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(1, ncols, squeeze=False)[0]


def plot_lambda_sweep(results, *, band_deg=0.5, title=None, max_points=DEFAULT_MAX_POINTS):
    """Error norm over time for each lambda (log scale) and the time into the band vs lambda.

    ``title`` defaults to "lambda sweep: <controller>, 5 deg initial error"-style text
    from the first result's scenario. Each error line is drawn through at most
    ``max_points`` samples (:func:`~spherectl.plotting.minmax_decimate`: the same
    peaks and limits); ``None`` draws every sample.
    """
    fig, (a, b) = _figure(2, (11, 4))
    if title is None and results:
        sc0 = results[0].case
        off = max(abs(v) for v in sc0.initial_offset_deg) if any(sc0.initial_offset_deg) else 0
        title = f"sliding-surface slope lambda: {sc0.controller}" + (f", {off:g} deg initial error" if off else "")
    if title:
        fig.suptitle(title)
    lams, tc = [], []
    for r in results:
        lam = r.case.gains["lam"]
        if r.response is not None:
            en = np.degrees(np.max(np.abs(signal(r.response, "e")), axis=1))
            a.semilogy(*minmax_decimate(r.response.time, np.maximum(en, 1e-8), max_points), lw=0.9,
                       label=f"lambda={lam:g}")
        lams.append(lam)
        tc.append(r.metrics.get("t_conv", np.inf))
    a.axhline(band_deg, color="k", ls=":", lw=0.8)
    a.set_xlabel("time (s)")
    a.set_ylabel("largest axis error max_j |e_j| (deg)")
    a.set_title(f"error over time (dotted: {band_deg:g} deg band)")
    a.legend(fontsize=7)
    a.grid(alpha=0.3)
    tc = np.array(tc, float)
    fin = np.isfinite(tc)
    b.semilogx(np.array(lams)[fin], tc[fin], "o-", label="measured")
    if lams:  # the ideal sliding motion e0 exp(-lambda t): ln(e0 / band) / lambda (ln(10)/lambda from 5 deg)
        sc0 = results[0].case
        e0 = max(abs(v) for v in sc0.initial_offset_deg) if any(sc0.initial_offset_deg) else 10 * band_deg
        grid = np.geomspace(min(lams), max(lams), 200)
        ratio = e0 / band_deg
        name = "ln(10)" if np.isclose(ratio, 10.0) else f"ln({ratio:g})"
        b.semilogx(grid, np.log(ratio) / grid, "k--", lw=1.0, label=f"ideal {name}/lambda")
        b.legend(fontsize=8)
    for lam in np.array(lams)[~fin]:
        b.axvline(lam, color="C3", ls="--", lw=0.8)
    b.set_xlabel("lambda (1/s)")
    b.set_ylabel(f"time until max_j |e_j| < {band_deg:g} deg (s)")
    b.set_title("time into the band (red dashed: unstable or never)")
    b.grid(alpha=0.3)
    return fig


def plot_comparison(rows, metric="rms_e_deg", *, log=True, title=None):
    """Grouped bars of one metric: controllers x conditions (rows from the comparison table).

    The y-label is the metric's quantity and unit (:func:`metric_label`); ``title``
    defaults to "<quantity> by controller and condition".
    """
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    fig, (ax,) = _figure(1, (10, 4))
    w = 0.8 / len(conds)
    for k, c in enumerate(conds):
        vals = [next(r[metric] for r in rows if r["controller"] == ct and r["condition"] == c) for ct in ctrls]
        ax.bar(np.arange(len(ctrls)) + k * w, vals, w, label=c)
    ax.set_xticks(np.arange(len(ctrls)) + 0.4 - w / 2, ctrls)
    ax.set_xlabel("controller")
    if log:
        ax.set_yscale("log")
    ax.set_ylabel(metric_label(metric) + (", log scale" if log else ""))
    ax.legend(fontsize=8, title="condition")
    ax.grid(alpha=0.3, axis="y")
    ax.set_title(title or f"{metric_label(metric).split(' (')[0]} by controller and condition")
    return fig


def plot_actuator_limits(results, *, title="coil current limit vs tracking (torque model and allocator in the loop)"):
    """RMS tracking error vs coil current limit for each controller (actuator in the loop)."""
    fig, (ax,) = _figure(1, (6, 4))
    by = {}
    for r in results:
        by.setdefault(r.case.controller, []).append((r.case.i_max, r.metrics["rms_e_deg"]))
    for c, pts in by.items():
        pts.sort()
        x, y = np.array(pts).T
        ax.loglog(x, np.where(np.isfinite(y), y, np.nan), "o-", label=c)
    ax.set_xlabel("coil current limit i_max (A)")
    ax.set_ylabel("RMS tracking error (deg)")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    if title:
        ax.set_title(title, fontsize=9)
    return fig
