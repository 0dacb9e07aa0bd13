"""Figures of the actuator's torque capability over the workspace."""
from __future__ import annotations

import numpy as np

from .._validation import check_positive

__all__ = ["plot_capability"]


def plot_capability(cap, *, quantity="radius", threshold=None, ax=None, cmap="viridis"):
    """Polar heat map of a :class:`~spherectl.motor.capability.CapabilityMap`.

    The shaft direction is drawn in polar coordinates: angle = azimuth of the
    shaft about stator z, radius = tilt from stator z (deg). Colour is the
    worst case over the sampled spins: the capability radius (N m) or the
    condition number of ``K``. The workspace boundary, where the worst-case
    capability drops below ``threshold``, is drawn as a red contour.

    Parameters
    ----------
    cap : CapabilityMap
        From :func:`~spherectl.motor.capability.torque_capability`.
    quantity : {"radius", "condition"}
        Colour by the capability radius or by the condition number.
    threshold : float or None
        Capability (N m) defining the workspace boundary. Default: half the
        capability of the upright orientation (tilt 0). The contour is
        omitted if the capability never crosses it on the grid.
    ax : matplotlib Axes with ``projection="polar"``, optional
        Draw into it; by default a new figure is made.
    cmap : str

    Returns
    -------
    matplotlib.figure.Figure
        The figure is never shown (no ``plt.show``).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from spherectl.motor.capability import torque_capability
    >>> fig = plot_capability(torque_capability(n_tilt=4, n_azimuth=8, spins=2))
    >>> len(fig.axes) >= 1
    True
    """
    from matplotlib.figure import Figure

    from ..motor.capability import CapabilityMap

    if not isinstance(cap, CapabilityMap):
        raise TypeError(f"cap must be a CapabilityMap (from torque_capability), got {type(cap).__name__}")
    if quantity not in ("radius", "condition"):
        raise ValueError(f"quantity must be 'radius' or 'condition', got {quantity!r}")
    rad = cap.radius_worst
    default_threshold = threshold is None
    if threshold is None:
        threshold = 0.5 * float(np.max(rad[0]))
    else:
        threshold = check_positive(threshold, "threshold")
    if ax is None:
        fig = Figure(figsize=(6, 5), layout="constrained")  # not registered with pyplot, like every spherectl figure
        ax = fig.add_subplot(projection="polar")
    else:
        if getattr(ax, "name", None) != "polar":
            raise ValueError("ax must be a polar Axes (projection='polar')")
        fig = ax.figure
    val = rad if quantity == "radius" else np.minimum(cap.condition_worst, 1e6)
    # close the azimuth circle so the map and the contour wrap around
    az = np.append(cap.azimuth, 2 * np.pi)
    tilt = np.degrees(cap.tilt)
    A, Tt = np.meshgrid(az, tilt)
    V = np.concatenate([val, val[:, :1]], axis=1)
    R = np.concatenate([rad, rad[:, :1]], axis=1)
    if tilt.size > 1 and az.size > 2:
        mesh = ax.pcolormesh(A, Tt, V, shading="gouraud", cmap=cmap)
        # A smooth colour field: in vector output an image at the saving dpi (a Gouraud mesh written
        # as SVG gradients is slow to write and render, and shows seams in many viewers); the
        # contour, axes and text stay vectors; raster output is unchanged.
        mesh.set_rasterized(True)
    else:
        mesh = ax.scatter(A.ravel(), Tt.ravel(), c=V.ravel(), cmap=cmap)
    label = f"capability radius (N m), i_max = {cap.i_max:g} A" if quantity == "radius" else "condition number of K"
    fig.colorbar(mesh, ax=ax, label=label, pad=0.1)
    if tilt.size > 1 and az.size > 2 and R.min() < threshold < R.max():
        ax.contour(A, Tt, R, levels=[threshold], colors="red", linewidths=1.5)
    what = "torque capability radius" if quantity == "radius" else "condition number of K"
    contour = (f"\nred contour: workspace boundary, capability = {threshold:.3g} N m"
               + (" (half the upright value)" if default_threshold else ""))
    ax.set_title(f"{what} over shaft directions, worst of {cap.spin.size} spin angle(s)" + contour, fontsize=9,
                 pad=16)
    ax.set_rlabel_position(135)
    rmax = max(tilt.max(), 1e-9)
    ax.set_ylim(0, rmax)
    ax.set_xlabel("angle: azimuth of the shaft about stator z (deg)\nradius: tilt from stator z (deg)", fontsize=8)
    return fig
