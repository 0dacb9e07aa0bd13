"""Figures of simulated responses: tracking per axis, errors, torques, the shaft-tip path."""
from __future__ import annotations

import numpy as np

from ..analysis.metrics import signal
from ..motor.kinematics import shaft_direction

__all__ = ["plot_tracking", "plot_shaft_path", "save_figure", "AXIS_NAMES"]

AXIS_NAMES = ("alpha", "beta", "gamma")


def _figure(nrows, ncols, figsize):
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def plot_tracking(resp, *, title=None, figsize=(12, 7.5)):
    """Desired vs actual angle, tracking error and applied torque per axis (3 x 3 grid).

    Parameters
    ----------
    resp : control.TimeResponseData
        From :func:`spherectl.simulate` on a loop with ``qd``, ``q``, ``e`` and ``tau`` outputs.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = resp.time
    qd, q = np.degrees(signal(resp, "qd")), np.degrees(signal(resp, "q"))
    e, tau = np.degrees(signal(resp, "e")), signal(resp, "tau")
    fig, ax = _figure(3, 3, figsize)
    for j, name in enumerate(AXIS_NAMES):
        ax[j, 0].plot(t, qd[:, j], "k--", lw=1.2, label="desired")
        ax[j, 0].plot(t, q[:, j], "C0", lw=1.0, label="actual")
        ax[j, 0].set_ylabel(f"{name} (deg)")
        ax[j, 1].plot(t, e[:, j], "C3", lw=0.8)
        ax[j, 1].set_ylabel(f"e_{name} (deg)")
        ax[j, 2].plot(t, tau[:, j] * 1e3, "C2", lw=0.6)
        ax[j, 2].set_ylabel(f"tau_{name} (mN m)")
        for k in range(3):
            ax[j, k].grid(alpha=0.3)
    ax[0, 0].legend(loc="upper right", fontsize=8)
    ax[0, 0].set_title("desired vs actual")
    ax[0, 1].set_title("tracking error e = q_d - q")
    ax[0, 2].set_title("applied torque")
    for k in range(3):
        ax[2, k].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    return fig


def plot_shaft_path(resp, *, title=None, figsize=(6, 6)):
    """The shaft tip's desired and actual paths on the unit sphere (3-D)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot(projection="3d")
    u, v = np.mgrid[0:2 * np.pi:40j, 0:np.pi / 2:20j]
    ax.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85", lw=0.4)
    dd = shaft_direction(signal(resp, "qd"))
    da = shaft_direction(signal(resp, "q"))
    ax.plot(*dd.T, "k--", lw=1.5, label="desired")
    ax.plot(*da.T, "C0", lw=1.0, label="actual")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_box_aspect((1, 1, 0.5))
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or "shaft-tip path (stator frame)")
    return fig


def save_figure(fig, path_stem, formats=("png", "svg"), dpi=130):
    """Save ``fig`` as ``path_stem.png`` and ``path_stem.svg``; returns the paths written."""
    paths = []
    for fmt in formats:
        p = f"{path_stem}.{fmt}"
        fig.savefig(p, dpi=dpi)
        paths.append(p)
    return paths
