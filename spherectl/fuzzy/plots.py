"""Matplotlib views of fuzzy systems (Agg-safe; functions return the Figure, never show).

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> from spherectl.fuzzy import paper_fis, plot_surface, plot_variable
>>> fis = paper_fis()
>>> fig = plot_variable(fis.inputs[0])
>>> fig2 = plot_surface(fis, kind="heatmap", n=21)
"""
from __future__ import annotations

import numpy as np

__all__ = ["plot_variable", "plot_surface", "plot_rule_firing"]


def _fig_ax(ax, projection=None):
    from matplotlib.figure import Figure  # no pyplot: no global state, Agg-safe

    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot(1, 1, 1, projection=projection)
    return fig, ax


def plot_variable(variable, ax=None, n=601, margin=True):
    """Membership functions of a :class:`LinguisticVariable` (universe shaded).

    Returns the Figure.
    """
    fig, ax = _fig_ax(ax)
    lo, hi = variable.universe
    sups = [s for mf in variable.mfs for s in mf.support if np.isfinite(s)]
    a, b = (min([lo] + sups), max([hi] + sups)) if margin else (lo, hi)
    x = np.linspace(a, b, n)
    for lab, mf in variable.terms.items():
        ax.plot(x, mf(x), label=lab)
    ax.axvspan(lo, hi, color="0.92", zorder=-1)
    ax.set_xlabel(variable.name)
    ax.set_ylabel("membership")
    ax.set_ylim(-0.02, 1.05)
    ax.legend(ncol=min(len(variable.labels), 7), fontsize="small", loc="upper center")
    return fig


def plot_surface(fis, kind="3d", n=61, ax=None, cmap="viridis"):
    """Control surface of a 2-input system: ``kind="3d"`` or ``"heatmap"``. Returns the Figure."""
    if len(fis.input_ranges) != 2:
        raise ValueError("plot_surface needs a 2-input system")
    if kind not in ("3d", "heatmap"):
        raise ValueError(f"kind must be '3d' or 'heatmap', got {kind!r}")
    (a0, a1), (b0, b1) = fis.input_ranges
    xa, xb = np.linspace(a0, a1, n), np.linspace(b0, b1, n)
    A, B = np.meshgrid(xa, xb, indexing="ij")
    Z = fis(A, B)
    na, nb = fis.input_names
    fig, ax = _fig_ax(ax, "3d" if kind == "3d" else None)
    if kind == "3d":
        ax.plot_surface(A, B, Z, cmap=cmap, linewidth=0)
        ax.set_zlabel(getattr(fis, "output_name", None) or fis.output.name)
    else:
        im = ax.pcolormesh(xb, xa, Z, cmap=cmap, shading="auto")
        fig.colorbar(im, ax=ax)
        na, nb = nb, na
    ax.set_xlabel(na)
    ax.set_ylabel(nb)
    return fig


def plot_rule_firing(fis, *point, **kw_point):
    """Rule-firing view at one input point: firing strength per rule and the
    aggregated output set with the crisp output.  Returns the Figure."""
    from matplotlib.figure import Figure

    w = np.asarray(fis.firing_strengths(*point, **kw_point))
    if w.ndim != 1:
        raise ValueError("plot_rule_firing takes a single input point")
    fig = Figure(figsize=(9, 4))
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    fired = np.flatnonzero(w > 0)
    ax1.barh(np.arange(len(fired)), w[fired])
    ax1.set_yticks(np.arange(len(fired)), [str(fis.rules[i]) for i in fired], fontsize="x-small")
    ax1.set_xlim(0, 1)
    ax1.set_xlabel("firing strength")
    ax1.set_title(f"{len(fired)} of {len(w)} rules fire")
    y = fis(*point, **kw_point)
    if hasattr(fis, "aggregate"):
        s = fis.aggregate(*point, **kw_point)
        ax2.fill_between(s.xs, s.ys, alpha=0.4)
        ax2.plot(s.xs, s.ys)
    ax2.axvline(y, color="k", ls="--", label=f"output = {y:.4g}")
    ax2.set_xlabel(fis.output.name)
    ax2.legend()
    fig.tight_layout()
    return fig
