"""Torque capability of the PM spherical actuator over its workspace.

With per-coil limits ``|u_j| <= i_max`` the reachable stator-frame torques at
an orientation form the zonotope ``Z(q) = {K(q) u : |u|_inf <= i_max}``,
centrally symmetric about 0, with generators ``i_max k_j`` (the columns of
``K``). Its support function in a unit direction ``n`` is
``h(n) = i_max * sum_j |n . k_j|`` (= ``i_max ||K^T n||_1``).

**Capability radius** = the largest torque magnitude available in *every*
direction = the radius of the largest ball centred at 0 inside ``Z``. Since
``Z = {x : |n . x| <= h(n) for every facet normal n}``, the radius is
``min over facet normals n of h(n)``. In 3-D every facet of a zonotope is
spanned by (at least) two non-parallel generators, so every facet normal is
``(k_a x k_b) / |k_a x k_b|`` for some pair ``a < b``; conversely
``h(n) >= radius`` for *any* unit ``n``, so minimising ``h`` over *all*
pairwise cross products (not only the true facets) still gives the exact
radius. Pairs with ``|k_a x k_b| <= 1e-12 |K|_F^2`` (parallel or zero
columns) are skipped. If ``K`` has rank < 3 the zonotope is flat and the
radius is 0. Cost: ``C (C - 1) / 2`` normals times ``C`` columns per
orientation.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from .torque_model import ActuatorLayout

import dataclasses
import math

import numpy as np

from .._validation import as_float_array, check_positive
from .allocation import DEFAULT_I_MAX, RCOND, _svd_parts
from .kinematics import euler_from_pointing
from .torque_model import _layout, torque_matrix

__all__ = ["zonotope_inradius", "capability_radius", "torque_capability", "CapabilityMap"]

_CHUNK = 256


def zonotope_inradius(K, i_max=DEFAULT_I_MAX):
    """Radius of the largest origin-centred ball in ``{K u : |u|_inf <= i_max}``, shape ``K.shape[:-2]``.

    Exact for ``K`` of shape ``(..., 3, n)``; see the module notes.

    Examples
    --------
    >>> import numpy as np
    >>> float(zonotope_inradius(np.eye(3), 2.0))  # the cube [-2, 2]^3
    2.0
    >>> float(zonotope_inradius(np.array([[1.0, 0], [0, 1], [0, 0]]), 1.0))  # flat: rank 2
    0.0
    """
    K = as_float_array(K, "K")
    if K.ndim < 2 or K.shape[-2] != 3:
        raise ValueError(f"K must have shape (..., 3, n), got shape {K.shape}")
    i_max = check_positive(i_max, "i_max")
    batch, n = K.shape[:-2], K.shape[-1]
    Kf = K.reshape(-1, 3, n)
    out = np.zeros(Kf.shape[0])
    if n < 2:
        return out.reshape(batch)
    ia, ib = np.triu_indices(n, 1)
    for lo in range(0, Kf.shape[0], _CHUNK):
        k = Kf[lo:lo + _CHUNK]
        cols = np.swapaxes(k, -1, -2)                                   # (b, n, 3)
        N = np.cross(cols[:, ia], cols[:, ib])                          # (b, pairs, 3)
        nn = np.linalg.norm(N, axis=-1)
        scale = np.sum(k * k, axis=(-2, -1))[:, None]
        ok = nn > 1e-12 * scale
        Nu = N / np.where(ok, nn, 1.0)[..., None]
        h = np.abs(np.einsum("bma,bac->bmc", Nu, k)).sum(-1)
        h = np.where(ok, h, np.inf).min(-1)
        rank_ok = _svd_parts(k, RCOND)[3] == 3
        out[lo:lo + _CHUNK] = np.where(rank_ok & np.isfinite(h), i_max * h, 0.0)
    return out.reshape(batch)


def capability_radius(q: np.typing.ArrayLike, layout: ActuatorLayout | None = None, i_max: float = DEFAULT_I_MAX) -> np.ndarray:
    """Torque capability (N m) at orientation(s) ``q``: ``zonotope_inradius(K(q), i_max)``.

    Every stator-frame torque with ``|T| <=`` this value can be produced with
    ``|u_j| <= i_max``; some torque slightly larger cannot.

    Examples
    --------
    >>> r = capability_radius([0.0, 0.0, 0.0], i_max=2.0)
    >>> bool(r > 0)
    True
    """
    return zonotope_inradius(torque_matrix(q, _layout(layout)), i_max)


@dataclasses.dataclass(frozen=True)
class CapabilityMap:
    """Torque capability and condition number of ``K`` over a grid of orientations.

    The grid is shaft direction (``tilt`` from the stator z axis, ``azimuth``
    about it) times ``spin`` (the Euler angle ``gamma``); orientations are
    ``q = euler_from_pointing(shaft, spin)``.

    Attributes
    ----------
    tilt : ndarray, shape (nt,)
        Polar angle of the shaft from stator +z, rad.
    azimuth : ndarray, shape (na,)
        Azimuth of the shaft about stator z from +x, rad.
    spin : ndarray, shape (ns,)
        Spin angles gamma, rad.
    q : ndarray, shape (nt, na, ns, 3)
        The orientations.
    radius : ndarray, shape (nt, na, ns)
        Capability radius (N m), see :func:`capability_radius`.
    condition : ndarray, shape (nt, na, ns)
        Condition number of ``K(q)`` (``inf`` where singular).
    i_max : float
        Current limit used (A).
    """

    tilt: np.ndarray
    azimuth: np.ndarray
    spin: np.ndarray
    q: np.ndarray
    radius: np.ndarray
    condition: np.ndarray
    i_max: float

    @property
    def radius_worst(self):
        """Capability guaranteed for every spin: min over ``spin``, shape (nt, na)."""
        return self.radius.min(-1)

    @property
    def condition_worst(self):
        """Largest condition number over ``spin``, shape (nt, na)."""
        return self.condition.max(-1)

    @property
    def shaft(self):
        """Shaft unit vectors (stator frame), shape (nt, na, 3)."""
        t, a = np.meshgrid(self.tilt, self.azimuth, indexing="ij")
        return np.stack([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)], -1)

    def workspace(self, threshold):
        """Boolean mask (nt, na): shaft directions whose worst-spin capability is ``>= threshold`` (N m)."""
        return self.radius_worst >= check_positive(threshold, "threshold")

    def max_tilt(self, threshold):
        """Largest tilt (rad) up to which every azimuth has ``radius_worst >= threshold`` (``nan``-free: 0 if none)."""
        ok = np.all(self.workspace(threshold), axis=1)
        bad = np.flatnonzero(~ok)
        last = ok.size if bad.size == 0 else bad[0]
        return float(self.tilt[last - 1]) if last > 0 else 0.0


def torque_capability(layout: ActuatorLayout | None = None, *, i_max: float = DEFAULT_I_MAX,
                      tilt_max: float = math.radians(60.0), n_tilt: int = 13, n_azimuth: int = 36,
                      spins: int = 9) -> CapabilityMap:
    """Capability radius and condition number of ``K(q)`` over the workspace.

    Parameters
    ----------
    layout : ActuatorLayout, optional
        Default :meth:`ActuatorLayout.default`.
    i_max : float
        Per-coil current limit (A).
    tilt_max : float
        Largest shaft tilt from the stator z axis (rad), ``0 <= tilt_max < pi/2``
        (the Euler parametrisation is singular at 90 deg tilt towards stator x).
    n_tilt, n_azimuth : int
        Grid sizes: tilts ``linspace(0, tilt_max, n_tilt)``, azimuths
        ``n_azimuth`` evenly spaced in ``[0, 2 pi)``.
    spins : int or array_like
        Spin angles (rad), or their number evenly spaced in ``[0, 2 pi)``.
        The default 9 (40 deg apart) hits 9 distinct phases of the default
        rotor's 45 deg pole pitch.

    Returns
    -------
    CapabilityMap

    Examples
    --------
    >>> import numpy as np
    >>> cap = torque_capability(n_tilt=3, n_azimuth=4, spins=2)
    >>> cap.radius.shape, bool(np.all(cap.radius > 0))
    ((3, 4, 2), True)
    """
    lay = _layout(layout)
    i_max = check_positive(i_max, "i_max")
    tilt_max = float(as_float_array(tilt_max, "tilt_max"))
    if not 0.0 <= tilt_max < math.pi / 2 - 1e-6:
        raise ValueError(f"tilt_max must be in [0, pi/2) rad, got {tilt_max}")
    for name, v in (("n_tilt", n_tilt), ("n_azimuth", n_azimuth)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if v > 10**6:
            raise ValueError(f"{name} = {v} grid points is more than this map can hold (at most 10**6 per axis)")
    if isinstance(spins, (int, np.integer)) and not isinstance(spins, bool):
        if spins < 1 or spins > 10**6:
            raise ValueError(f"spins must be a positive integer (at most 10**6) or an array of angles, got {spins!r}")
        spin = 2 * np.pi * np.arange(spins) / spins
    else:
        spin = as_float_array(spins, "spins")
        if spin.ndim != 1 or spin.size < 1:
            raise ValueError(f"spins must be a positive integer or a 1-D array of angles, got shape {spin.shape}")
    tilt = np.linspace(0.0, tilt_max, n_tilt)
    az = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    t, a = np.meshgrid(tilt, az, indexing="ij")
    shaft = np.stack([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)], -1)
    shape = (n_tilt, n_azimuth, spin.size)
    q = euler_from_pointing(np.broadcast_to(shaft[:, :, None, :], shape + (3,)), np.broadcast_to(spin, shape))
    K = torque_matrix(q, lay)
    return CapabilityMap(tilt=tilt, azimuth=az, spin=spin, q=q, radius=zonotope_inradius(K, i_max),
                         condition=_svd_parts(K, RCOND)[-1], i_max=i_max)
