"""Figures of simulated responses: tracking per axis, errors, torques, the shaft-tip path on the sphere."""
from __future__ import annotations

import numpy as np

from ..analysis.metrics import signal
from ..motor.kinematics import shaft_direction
from .decimate import DEFAULT_MAX_POINTS, minmax_decimate
from .saving import save_figure  # noqa: F401  (its former home; kept importable from here)

__all__ = ["plot_tracking", "plot_shaft_path", "scenario_title", "chattering_window",
           "AXIS_NAMES", "CONTROLLER_NAMES"]

AXIS_NAMES = ("alpha", "beta", "gamma")

#: Long names of the controller presets, for figure titles (unknown names are shown as they are).
CONTROLLER_NAMES = {
    "proposed": "proposed controller (modified SMC + parallel fuzzy compensator)",
    "proposed-adaptive": "proposed controller, adaptive switching gain",
    "smc": "sliding-mode control, sign switching",
    "smc-bl": "sliding-mode control, boundary layer",
    "pid": "PID",
    "ctc": "computed torque",
}


def _figure(nrows, ncols, figsize):
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def scenario_title(scenario):
    """A figure title saying what a :class:`~spherectl.experiments.Case` shows.

    Examples
    --------
    >>> from spherectl.experiments import Case
    >>> scenario_title(Case("fig2", "smc", uncertainty=0.3, noise_fraction=0.4))
    'sliding-mode control, sign switching: plant inertia +30 %, noise 40 % of the input power, 20 deg circle'
    """
    name = CONTROLLER_NAMES.get(scenario.controller, scenario.controller)
    plant = "nominal plant" if not scenario.uncertainty else f"plant inertia {scenario.uncertainty:+.0%}".replace(
        "%", " %")
    parts = [plant]
    if scenario.noise_fraction:
        parts.append(f"noise {scenario.noise_fraction:.0%} of the input power".replace("%", " %"))
    parts.append(f"{scenario.radius_deg:g} deg circle")
    return f"{name}: " + ", ".join(parts)


def chattering_window(t, tau, *, min_reversals=0.3, width=0.02):
    """A short time window ``(t0, t1)`` to zoom into when ``tau`` chatters, else None.

    The torque *chatters* when, on some axis, more than ``min_reversals`` of
    its sample-to-sample changes reverse direction (a smooth signal reverses
    only at its extrema). The window, ``width`` seconds long, is centred in
    the second half of the run.

    Examples
    --------
    >>> t = np.linspace(0, 1, 1001)
    >>> chattering_window(t, np.sin(2 * np.pi * t)[:, None]) is None
    True
    >>> w = chattering_window(t, (-1.0) ** np.arange(t.size)[:, None])      # +-1 every sample
    >>> [round(v, 3) for v in w]
    [0.74, 0.76]
    """
    t = np.asarray(t, float)
    tau = np.asarray(tau, float).reshape(len(t), -1)
    if len(t) < 4:
        return None
    d = np.diff(tau, axis=0)
    rev = (d[1:] * d[:-1] < 0).mean(axis=0)
    if not np.any(rev > min_reversals):
        return None
    width = min(width, (t[-1] - t[0]) / 4)
    mid = t[0] + 0.75 * (t[-1] - t[0])
    return (mid - width / 2, mid + width / 2)


def plot_tracking(resp, *, title=None, torque_zoom="auto", figsize=(12, 7.5), max_points=DEFAULT_MAX_POINTS):
    """Desired vs actual angle, tracking error and applied torque per axis (3 x 3 grid).

    Parameters
    ----------
    resp : control.TimeResponseData
        From :func:`spherectl.simulate` on a loop with ``qd``, ``q``, ``e`` and ``tau`` outputs.
    title : str, optional
        Figure title (say what is shown: controller, plant, disturbance).
    torque_zoom : "auto", (t0, t1) or None
        A zoomed inset of the torque over ``t0 <= t <= t1``, so that a chattering
        torque shows its switching instead of a solid band. ``"auto"``: an
        inset of 20 ms when the torque chatters (see :func:`chattering_window`).
    figsize : tuple
    max_points : int or None
        Each line of a main panel is drawn through at most this many samples,
        chosen by :func:`~spherectl.plotting.minmax_decimate` (every bin's
        minimum and maximum, the first and last sample: the same peaks, limits
        and look, drawn faster); ``None`` draws every sample. The zoom inset
        always shows every sample of its window.

    Returns
    -------
    matplotlib.figure.Figure
        Never shown (no ``plt.show``); in Jupyter it displays as a cell's value.

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("smc", dt=dt))
    >>> fig = plot_tracking(sc.simulate(loop, 0.2), title="sign SMC")
    >>> fig.axes[2].get_ylabel(), len(fig.axes[2].child_axes)   # torque panel with its zoom inset
    ('torque tau_alpha (mN m)', 1)
    """
    t = resp.time
    qd, q = np.degrees(signal(resp, "qd")), np.degrees(signal(resp, "q"))
    e, tau = np.degrees(signal(resp, "e")), signal(resp, "tau")
    if isinstance(torque_zoom, str):
        if torque_zoom != "auto":
            raise ValueError(f"torque_zoom must be 'auto', a (t0, t1) pair or None, got {torque_zoom!r}")
        torque_zoom = chattering_window(t, tau)
    elif torque_zoom is not None:
        t0, t1 = (float(v) for v in torque_zoom)
        if not t0 < t1:
            raise ValueError(f"torque_zoom must be (t0, t1) with t0 < t1, got {torque_zoom!r}")
        torque_zoom = (t0, t1)
    fig, ax = _figure(3, 3, figsize)

    def thin(y):
        return minmax_decimate(t, y, max_points)

    for j, name in enumerate(AXIS_NAMES):
        ax[j, 0].plot(*thin(qd[:, j]), "k--", lw=1.2, label="desired")
        ax[j, 0].plot(*thin(q[:, j]), "C0", lw=1.0, label="actual")
        ax[j, 0].set_ylabel(f"angle {name} (deg)")
        ax[j, 1].plot(*thin(e[:, j]), "C3", lw=0.8)
        ax[j, 1].set_ylabel(f"error e_{name} (deg)")
        ax[j, 2].plot(*thin(tau[:, j] * 1e3), "C2", lw=0.6)
        ax[j, 2].set_ylabel(f"torque tau_{name} (mN m)")
        for k in range(3):
            ax[j, k].grid(alpha=0.3)
        if torque_zoom is not None:
            w = (t >= torque_zoom[0]) & (t <= torque_zoom[1])
            if w.sum() >= 2:
                ins = ax[j, 2].inset_axes([0.58, 0.58, 0.4, 0.38])
                ins.plot(t[w], tau[w, j] * 1e3, "C2", lw=0.8, marker=".", ms=2)
                ins.tick_params(labelsize=6)
                ins.set_title(f"zoom {1e3 * (torque_zoom[1] - torque_zoom[0]):.0f} ms", fontsize=7, pad=2)
                ax[j, 2].axvspan(*torque_zoom, color="0.5", alpha=0.25, lw=0)
    ax[0, 0].legend(loc="upper right", fontsize=8)
    ax[0, 0].set_title("desired vs actual orientation")
    ax[0, 1].set_title("tracking error e = q_d - q")
    ax[0, 2].set_title("applied torque (Euler coordinates)")
    for k in range(3):
        ax[2, k].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    return fig


def _sphere(ax, alpha=0.12, cap=np.pi):
    """The unit sphere, or its cap of polar angle ``cap`` (rad) around stator +z, with a 10 deg grid."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 73), np.linspace(0, cap, max(int(np.degrees(cap) / 2.5), 4) + 1),
                       indexing="ij")
    x, y, z = np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)
    ax.plot_surface(x, y, z, color="0.8", alpha=alpha, linewidth=0, shade=True)
    for tilt in np.radians(np.arange(10, np.degrees(cap) + 1e-9, 10)):       # circles of constant tilt
        w = np.linspace(0, 2 * np.pi, 121)
        ax.plot(np.sin(tilt) * np.cos(w), np.sin(tilt) * np.sin(w), np.full_like(w, np.cos(tilt)), color="0.75",
                lw=0.4)
    for az in np.radians(np.arange(0, 360, 30)):                              # meridians
        w = np.linspace(0, cap, 40)
        ax.plot(np.sin(w) * np.cos(az), np.sin(w) * np.sin(az), np.cos(w), color="0.75", lw=0.4)


def plot_shaft_path(resp, *, title=None, ax=None, figsize=(6.5, 6), elev=30, azim=-60, show_sphere=True,
                    region="cap"):
    """The shaft tip on the unit sphere in 3-D: desired (reference) and actual path.

    The shaft is the rotor's body z axis; its tip is ``shaft_direction(q)`` in
    the stator frame (x, y, z). Markers show where the actual path starts and
    ends; the grey circles on the sphere are 10 deg steps of tilt from stator z.

    Parameters
    ----------
    resp : control.TimeResponseData
        With ``qd`` and ``q`` outputs.
    title : str, optional
        Default: "shaft tip on the unit sphere, reference vs actual".
    ax : matplotlib 3-D Axes, optional
        Draw into it (``projection="3d"``); by default a new figure is made.
    figsize : tuple
    elev, azim : float
        View angles (deg).
    show_sphere : bool
        Draw the (translucent) unit sphere.
    region : {"cap", "sphere"}
        ``"cap"``: zoom on the spherical cap that holds both paths (with a
        margin); ``"sphere"``: the whole unit sphere.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("pid", dt=dt))
    >>> fig = plot_shaft_path(sc.simulate(loop, 0.1))
    >>> fig.axes[0].get_zlabel()
    'z, stator (shaft at rest)'
    """
    from matplotlib.figure import Figure

    own = ax is None
    if own:
        fig = Figure(figsize=figsize)
        ax = fig.add_axes((0.02, 0.02, 0.9, 0.84), projection="3d", computed_zorder=False)
    else:
        if getattr(ax, "name", None) != "3d":
            raise ValueError("ax must be a 3-D Axes (projection='3d')")
        fig = ax.figure
    if region not in ("cap", "sphere"):
        raise ValueError(f"region must be 'cap' or 'sphere', got {region!r}")
    dd = shaft_direction(signal(resp, "qd"))
    da = shaft_direction(signal(resp, "q"))
    tilt = float(np.nanmax(np.arccos(np.clip(np.concatenate([dd[:, 2], da[:, 2]]), -1, 1))))
    cap = np.pi if region == "sphere" else float(np.clip(1.25 * tilt + np.radians(5), np.radians(15), np.pi))
    if show_sphere:
        _sphere(ax, cap=cap)
    ax.plot(*dd.T, color="k", ls="--", lw=1.6, label="reference")
    ax.plot(*da.T, color="C0", lw=1.0, alpha=0.85, label="actual")
    # markers last and on top (computed_zorder=False), ringed so they show on the lines they sit on
    ax.scatter(*da[0], color="C2", s=60, marker="o", edgecolors="k", linewidths=0.8, depthshade=False, zorder=10,
               label="start")
    ax.scatter(*da[-1], color="C3", s=45, marker="s", edgecolors="k", linewidths=0.8, depthshade=False, zorder=10,
               label="end")
    r = 1.0 if cap >= np.pi / 2 else np.sin(cap)
    z0 = -1.0 if cap >= np.pi else (np.cos(cap) if cap < np.pi / 2 else 0.0)
    ax.plot([0, 0], [0, 0], [z0, 1.08], color="0.4", lw=0.8)
    ax.text(0, 0, 1.1, "stator z", fontsize=8, color="0.3")
    ax.set_xlabel("x, stator")
    ax.set_ylabel("y, stator")
    ax.set_zlabel("z, stator (shaft at rest)", labelpad=6)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(z0, 1.0)
    ax.set_box_aspect((2 * r, 2 * r, max(1.0 - z0, 0.5 * r)), zoom=0.85)  # room for the z label
    from matplotlib.ticker import MaxNLocator

    ax.zaxis.set_major_locator(MaxNLocator(3))
    ax.view_init(elev=elev, azim=azim)
    ax.legend(loc="upper left", fontsize=8)
    text = title or "shaft tip on the unit sphere, reference vs actual"
    if own:  # a figure title, wrapped to the figure's width (a 3-D axes title is clipped at both ends)
        import textwrap

        width = max(30, int(fig.get_figwidth() * 72 / 7.5))  # characters per line at 10 pt
        fig.suptitle("\n".join(textwrap.wrap(text, width)), fontsize=10, y=0.985, va="top")
    else:
        ax.set_title(text)
    return fig
