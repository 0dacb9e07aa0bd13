"""Orientation-varying torque model of a permanent-magnet (PM) spherical actuator.

The rotor carries ``P`` permanent-magnet poles at unit positions ``r_i``
(rotor frame) with alternating polarity ``sigma_i = +-1``; the stator carries
``C`` air-core coils at unit positions ``s_j`` (stator frame). With the rotor
at orientation ``q`` a pole sits at ``r_i(q) = R(q) r_i`` and its separation
angle from coil ``j`` is ``phi_ij = angle(r_i(q), s_j)``. The torque on the
rotor is linear in the coil currents ``u`` (A)::

    T_stator = K(q) u,
    K[:, j] = sum_i sigma_i f(phi_ij) n_ij,    n_ij = (r_i(q) x s_j) / |r_i(q) x s_j|,

where ``f`` is the torque profile of one pole-coil pair (N m per A). The
direction ``n_ij`` turns the pole towards the coil (``n_ij x r_i`` points
from ``r_i`` towards ``s_j``): a positive ``sigma_i f u_j`` *attracts* pole
``i`` to coil ``j``.

**Sign convention and virtual work.** The model is conservative in ``q`` for
fixed currents: with ``F' = f``, the magnetic potential
``V(q) = sum_ij sigma_i u_j F(phi_ij(q))`` gives the generalised torque
``tau = E_s(q)^T K(q) u = -dV/dq`` (tested by finite differences).

**Aligned pairs.** ``n_ij`` is undefined where ``r_i(q)`` is parallel to
``s_j`` (``phi = 0`` or ``pi``). By symmetry an aligned pair produces no
torque, so such a pair (``|r_i(q) x s_j| <= 1e-12``) contributes zero,
whatever ``f`` returns there. The default profile vanishes at ``phi = 0``
anyway, so ``K(q)`` is continuous; a user profile with ``f(0) != 0`` gives a
``K`` that jumps at alignment.

The default layout and profile (:meth:`ActuatorLayout.default`,
:class:`TorqueProfile`) are *assumptions* chosen to resemble published PM
spherical actuators (8 rotor poles on the equator, 24 coils in two rings);
no verified data of a particular machine were available.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

import numpy as np

from .._validation import as_float_array, check_finite_scalar, check_positive
from .kinematics import E_stator, rotation_matrix

__all__ = [
    "TorqueProfile",
    "ActuatorLayout",
    "torque_matrix",
    "stator_torque",
    "generalized_torque",
    "ALIGNED_TOL",
]

#: Pairs with ``|r_i(q) x s_j|`` (= ``sin(phi_ij)``) at or below this contribute no torque.
ALIGNED_TOL = 1e-12


@dataclasses.dataclass(frozen=True)
class TorqueProfile:
    """Sine-bump torque profile of one pole-coil pair (the default; an assumption).

    ``f(phi) = k_t * sin(pi * phi / phi_max)`` for ``0 <= phi <= phi_max``
    and ``0`` beyond: zero torque when pole and coil are aligned, a peak
    ``k_t`` at ``phi = phi_max / 2`` and no interaction beyond the coil's
    reach ``phi_max``. This mimics the single-peaked, finite-range
    torque-versus-separation curves measured on PM spherical actuators; it is
    continuous, so ``K(q)`` is continuous in ``q``.

    Parameters
    ----------
    k_t : float, default 0.05
        Peak torque per ampere of one pole-coil pair, N m/A.
    phi_max : float, default 40 deg (0.698 rad)
        Reach of a coil, rad, ``0 < phi_max <= pi``.

    Examples
    --------
    >>> import numpy as np
    >>> f = TorqueProfile(k_t=0.05, phi_max=np.radians(40))
    >>> float(f(np.radians(20)))
    0.05
    >>> float(f(0.0)), float(f(np.radians(50)))
    (0.0, 0.0)
    """

    k_t: float = 0.05
    phi_max: float = math.radians(40.0)

    def __post_init__(self):
        object.__setattr__(self, "k_t", check_positive(self.k_t, "k_t"))
        pm = check_positive(self.phi_max, "phi_max")
        if pm > math.pi:
            raise ValueError(f"phi_max must be in (0, pi] rad, got {pm}")
        object.__setattr__(self, "phi_max", pm)

    def __call__(self, phi):
        """Torque per ampere ``f(phi)`` (N m/A), elementwise."""
        phi = as_float_array(phi, "phi", allow_nonfinite=True)
        inside = (phi >= 0.0) & (phi <= self.phi_max)
        return np.where(inside, self.k_t * np.sin(np.pi * np.clip(phi, 0.0, self.phi_max) / self.phi_max), 0.0)

    def potential(self, phi):
        """Antiderivative ``F`` with ``F' = f`` and ``F = 0`` beyond ``phi_max`` (N m/A).

        ``F(phi) = -(k_t phi_max / pi) (1 + cos(pi phi / phi_max))`` for
        ``phi <= phi_max``. The magnetic potential of the actuator is
        ``V = sum_ij sigma_i u_j F(phi_ij)``.
        """
        phi = np.asarray(phi, dtype=float)
        c = np.cos(np.pi * np.clip(phi, 0.0, self.phi_max) / self.phi_max)
        return np.where(phi <= self.phi_max, -(self.k_t * self.phi_max / np.pi) * (1.0 + c), 0.0)


def _unit_rows(value, name):
    arr = as_float_array(value, name)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (n, 3) with n >= 1 (one unit vector per row), got shape {arr.shape}")
    norms = np.linalg.norm(arr, axis=1)
    if np.any(norms < 1e-9):
        bad = int(np.flatnonzero(norms < 1e-9)[0])
        raise ValueError(f"{name}[{bad}] is a zero vector; positions must be non-zero directions")
    out = arr / norms[:, None]
    out.setflags(write=False)
    return out


def _ring(n, latitude, offset=0.0):
    az = offset + 2.0 * np.pi * np.arange(n) / n
    cl, sl = math.cos(latitude), math.sin(latitude)
    return np.stack([cl * np.cos(az), cl * np.sin(az), np.full(n, sl)], -1)


@dataclasses.dataclass(frozen=True, eq=False)
class ActuatorLayout:
    """Geometry of a PM spherical actuator: rotor poles, polarities, stator coils, profile.

    Parameters
    ----------
    rotor_poles : array_like, shape (P, 3)
        Pole positions in the rotor frame (normalised to unit vectors).
    polarity : array_like, shape (P,)
        ``sigma_i``, each ``+1`` or ``-1``.
    coils : array_like, shape (C, 3)
        Coil positions in the stator frame (normalised to unit vectors).
    profile : callable, default :class:`TorqueProfile`
        ``f(phi)`` in N m/A, vectorised over an array of angles (rad) and
        returning an array of the same shape. Any callable is accepted; it
        should vanish at ``phi = 0`` and ``pi`` (see the module notes).

    Raises
    ------
    ValueError, TypeError
        Naming the offending argument (shape, zero vector, polarity not
        ``+-1``, profile not callable or not returning finite values of the
        right shape).

    Examples
    --------
    >>> lay = ActuatorLayout.default()
    >>> lay.n_poles, lay.n_coils
    (8, 24)
    >>> ActuatorLayout(rotor_poles=[[1, 0, 0]], polarity=[2], coils=[[0, 0, 1]])
    Traceback (most recent call last):
    ...
    ValueError: polarity must contain only +1 or -1, got [2.0]
    """

    rotor_poles: np.ndarray
    polarity: np.ndarray
    coils: np.ndarray
    profile: Callable[[Any], Any] = dataclasses.field(default_factory=TorqueProfile)

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        poles = _unit_rows(self.rotor_poles, "rotor_poles")
        set_("rotor_poles", poles)
        pol = as_float_array(self.polarity, "polarity")
        if pol.shape != (poles.shape[0],):
            raise ValueError(
                f"polarity must have shape ({poles.shape[0]},) (one sign per rotor pole), got shape {pol.shape}"
            )
        if not np.all(np.abs(pol) == 1.0):
            raise ValueError(f"polarity must contain only +1 or -1, got {pol.tolist()}")
        pol = pol.copy()
        pol.setflags(write=False)
        set_("polarity", pol)
        set_("coils", _unit_rows(self.coils, "coils"))
        if not callable(self.profile):
            raise TypeError(f"profile must be a callable f(phi) -> torque per ampere, got {type(self.profile).__name__}")
        probe = np.linspace(0.0, np.pi, 7).reshape(7, 1)
        try:
            val = np.asarray(self.profile(probe), dtype=float)
        except Exception as exc:  # noqa: BLE001 - report any failure of the user's callable
            raise TypeError(f"profile must accept an ndarray of angles and return an ndarray: {exc!r}") from None
        if val.shape != probe.shape:
            raise ValueError(f"profile must return an array shaped like its input: got {val.shape} for {probe.shape}")
        if not np.all(np.isfinite(val)):
            raise ValueError("profile must return finite values on [0, pi]")

    @property
    def n_poles(self):
        """Number of rotor poles ``P``."""
        return self.rotor_poles.shape[0]

    @property
    def n_coils(self):
        """Number of stator coils ``C`` (the width of ``K(q)`` and of the current vector)."""
        return self.coils.shape[0]

    @classmethod
    def default(cls, *, k_t=0.05, phi_max=math.radians(40.0), coil_latitude=math.radians(22.5)):
        """The default actuator (an assumption, computed from this geometry).

        * Rotor: 8 poles equally spaced on the rotor equator (the plane
          normal to the shaft, body z), pole ``i`` at azimuth ``i * 45 deg``,
          polarity ``sigma_i = (-1)^i``.
        * Stator: 24 coils in two rings of 12 at latitudes
          ``+coil_latitude`` (coils 0-11) and ``-coil_latitude`` (coils
          12-23) about the stator equator, coil ``j`` of a ring at azimuth
          ``j * 30 deg``; the lower ring is staggered by 15 deg.
        * Profile: :class:`TorqueProfile` ``(k_t, phi_max)``.

        Parameters
        ----------
        k_t : float, default 0.05
            Peak pair torque per ampere (N m/A).
        phi_max : float, default 40 deg
            Coil reach (rad).
        coil_latitude : float, default 22.5 deg
            Latitude of the two coil rings (rad).

        Examples
        --------
        >>> import numpy as np
        >>> lay = ActuatorLayout.default()
        >>> np.round(np.degrees(np.arcsin(lay.coils[[0, 12], 2])), 1).tolist()
        [22.5, -22.5]
        """
        coil_latitude = check_finite_scalar(coil_latitude, "coil_latitude")
        poles = _ring(8, 0.0)
        polarity = np.array([(-1.0) ** i for i in range(8)])
        coils = np.concatenate([_ring(12, coil_latitude), _ring(12, -coil_latitude, offset=np.pi / 12)])
        return cls(poles, polarity, coils, TorqueProfile(k_t=k_t, phi_max=phi_max))

    def torque_matrix(self, q):
        """``K(q)``; see :func:`torque_matrix`."""
        return torque_matrix(q, layout=self)

    def __repr__(self):
        return f"ActuatorLayout(n_poles={self.n_poles}, n_coils={self.n_coils}, profile={self.profile!r})"


def _layout(layout):
    if layout is None:
        return _DEFAULT_LAYOUT
    if not isinstance(layout, ActuatorLayout):
        raise TypeError(f"layout must be an ActuatorLayout, got {type(layout).__name__}")
    return layout


def _k_from_rotation(layout, R):
    """``K`` for rotation matrices ``R`` of shape (..., 3, 3): the kernel."""
    r = np.einsum("...ab,pb->...pa", R, layout.rotor_poles)           # (..., P, 3)
    s = layout.coils                                                   # (C, 3)
    rx, ry, rz = (r[..., :, k, None] for k in range(3))                # (..., P, 1)
    sx, sy, sz = s[:, 0], s[:, 1], s[:, 2]                             # (C,)
    cx, cy, cz = ry * sz - rz * sy, rz * sx - rx * sz, rx * sy - ry * sx  # r_i x s_j, (..., P, C)
    sn = np.sqrt(cx * cx + cy * cy + cz * cz)                          # sin(phi)
    phi = np.arctan2(sn, rx * sx + ry * sy + rz * sz)                  # robust for all phi
    f = np.asarray(layout.profile(phi), dtype=float)
    ok = sn > ALIGNED_TOL
    w = np.where(ok, layout.polarity[:, None] * f / np.where(ok, sn, 1.0), 0.0)
    return np.stack([(w * cx).sum(-2), (w * cy).sum(-2), (w * cz).sum(-2)], -2)


def torque_matrix(q: np.typing.ArrayLike, layout: ActuatorLayout | None = None) -> np.ndarray:
    """Torque matrix ``K(q)`` (stator frame): ``T_stator = K(q) u``, shape ``(..., 3, C)``.

    Column ``j`` is ``sum_i sigma_i f(phi_ij) (r_i(q) x s_j) / |r_i(q) x s_j|``
    with ``r_i(q) = R(q) r_i``; aligned pairs contribute zero (module notes).

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Orientations (rad).
    layout : ActuatorLayout, optional
        Default :meth:`ActuatorLayout.default`.

    Returns
    -------
    ndarray, shape (..., 3, n_coils)
        N m per A.

    Examples
    --------
    >>> import numpy as np
    >>> K = torque_matrix(np.zeros((5, 3)))
    >>> K.shape
    (5, 3, 24)
    >>> int(np.linalg.matrix_rank(K[0]))
    3
    """
    lay = _layout(layout)
    q = as_float_array(q, "q", shape_tail=(3,))
    return _k_from_rotation(lay, rotation_matrix(q))


def stator_torque(q, currents, layout=None):
    """Physical torque on the rotor in the stator frame, ``T = K(q) u`` (N m), shape ``(..., 3)``.

    Examples
    --------
    >>> import numpy as np
    >>> T = stator_torque([0.1, 0.0, 0.0], np.ones(24))
    >>> T.shape
    (3,)
    """
    lay = _layout(layout)
    u = as_float_array(currents, "currents", shape_tail=(lay.n_coils,))
    return np.einsum("...ac,...c->...a", torque_matrix(q, lay), u)


def generalized_torque(q, currents, layout=None):
    """Generalised Euler torque ``tau = E_s(q)^T K(q) u`` (N m), shape ``(..., 3)``.

    Equals ``-dV/dq`` for the magnetic potential ``V`` of the module notes.

    Examples
    --------
    >>> import numpy as np
    >>> from spherectl.motor.kinematics import generalized_from_stator_torque
    >>> q, u = np.array([0.2, -0.1, 0.3]), np.linspace(-1, 1, 24)
    >>> bool(np.allclose(generalized_torque(q, u), generalized_from_stator_torque(q, stator_torque(q, u))))
    True
    """
    lay = _layout(layout)
    q = as_float_array(q, "q", shape_tail=(3,))
    T = stator_torque(q, currents, lay)
    return np.einsum("...ji,...j->...i", E_stator(q), T)


_DEFAULT_LAYOUT = ActuatorLayout.default()
