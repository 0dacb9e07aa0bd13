"""Kinematics of the X-Y-Z Euler parametrisation, vectorised over leading axes.

Conventions (``DESIGN.md``): ``q = (alpha, beta, gamma)``, intrinsic X-Y-Z,
``R(q) = Rx(alpha) @ Ry(beta) @ Rz(gamma)`` maps rotor-frame vectors to the
stator frame; the shaft is the rotor's body z axis; ``gamma`` is spin about
it. The parametrisation is singular at ``beta = +-pi/2``.

Every function takes arrays with any leading batch shape, ``q.shape == (..., 3)``.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import SingularOrientationError, as_float_array, check_nonnegative, finite_output

__all__ = [
    "rotation_matrix",
    "euler_from_matrix",
    "E_body",
    "E_stator",
    "body_rates",
    "stator_rates",
    "generalized_from_stator_torque",
    "generalized_from_body_torque",
    "stator_from_generalized_torque",
    "shaft_direction",
    "euler_from_pointing",
    "dh_table",
    "dh_forward",
    "check_regular",
    "SINGULAR_COS",
]

#: Orientations with ``|cos(beta)|`` below this are treated as singular.
SINGULAR_COS = 1e-6


def _q(q: Any, name: str = "q") -> np.ndarray:
    return as_float_array(q, name, shape_tail=(3,))


def check_regular(q, *, tol=SINGULAR_COS, what="this operation"):
    """Raise :class:`SingularOrientationError` if any ``|cos(beta)| < tol``.

    Returns ``cos(beta)`` so callers need not compute it again.
    """
    cb = np.cos(q[..., 1])
    if np.any(np.abs(cb) < tol):
        bad = np.asarray(q[..., 1])[np.abs(cb) < tol].ravel()[0]
        raise SingularOrientationError(
            f"{what} is singular at beta = +-90 deg (X-Y-Z Euler gimbal lock): got beta = "
            f"{np.degrees(bad):.6f} deg, |cos(beta)| < {tol:g}. Keep the workspace away from "
            "beta = +-90 deg or re-orient the reference frame."
        )
    return cb


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _ry(b):
    c, s = np.cos(b), np.sin(b)
    o, z = np.ones_like(b), np.zeros_like(b)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rz(g):
    c, s = np.cos(g), np.sin(g)
    o, z = np.ones_like(g), np.zeros_like(g)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def rotation_matrix(q: np.typing.ArrayLike) -> np.ndarray:
    """Rotation matrix ``R(q) = Rx(alpha) Ry(beta) Rz(gamma)``, shape ``(..., 3, 3)``.

    Examples
    --------
    >>> import numpy as np
    >>> R = rotation_matrix([0.1, 0.2, 0.3])
    >>> bool(np.allclose(R @ R.T, np.eye(3)))
    True
    """
    q = _q(q)
    return _rx(q[..., 0]) @ _ry(q[..., 1]) @ _rz(q[..., 2])


def euler_from_matrix(R: np.typing.ArrayLike, *, tol: float = SINGULAR_COS) -> np.ndarray:
    """Inverse of :func:`rotation_matrix`: Euler angles with ``beta`` in ``[-pi/2, pi/2]``.

    ``R[0, 2] = sin(beta)``, ``R[1, 2] = -sin(alpha) cos(beta)``,
    ``R[2, 2] = cos(alpha) cos(beta)``, ``R[0, 1] = -cos(beta) sin(gamma)``,
    ``R[0, 0] = cos(beta) cos(gamma)``.

    Raises
    ------
    SingularOrientationError
        When ``cos(beta) < tol``: alpha and gamma are then not separable.
    ValueError
        If ``R`` is not (close to) a rotation matrix.

    Examples
    --------
    >>> import numpy as np
    >>> q = np.array([0.3, -0.4, 1.2])
    >>> bool(np.allclose(euler_from_matrix(rotation_matrix(q)), q))
    True
    """
    R = as_float_array(R, "R", shape_tail=(3, 3))
    tol = check_nonnegative(tol, "tol")
    eye = np.broadcast_to(np.eye(3), R.shape)
    if not np.allclose(R @ np.swapaxes(R, -1, -2), eye, atol=1e-8) or np.any(np.linalg.det(R) < 0):
        raise ValueError("R must be a proper rotation matrix (orthonormal, det = +1)")
    sb = np.clip(R[..., 0, 2], -1.0, 1.0)
    cb = np.hypot(R[..., 0, 0], R[..., 0, 1])
    if np.any(cb < tol):
        raise SingularOrientationError(
            f"euler_from_matrix: orientation within |cos(beta)| < {tol:g} of beta = +-90 deg; "
            "alpha and gamma are not separable there (gimbal lock)"
        )
    alpha = np.arctan2(-R[..., 1, 2], R[..., 2, 2])
    beta = np.arctan2(sb, cb)
    gamma = np.arctan2(-R[..., 0, 1], R[..., 0, 0])
    return np.stack([alpha, beta, gamma], -1)


def E_body(q):
    """Map ``qdot -> w_b`` (rotor-frame angular velocity): ``w_b = E_b(q) qdot``.

    ``E_b = [[cb cg, sg, 0], [-cb sg, cg, 0], [sb, 0, 1]]``.
    """
    q = _q(q)
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    sg, cg = np.sin(q[..., 2]), np.cos(q[..., 2])
    z, o = np.zeros_like(sb), np.ones_like(sb)
    return np.stack([np.stack([cb * cg, sg, z], -1), np.stack([-cb * sg, cg, z], -1), np.stack([sb, z, o], -1)], -2)


def E_stator(q):
    """Map ``qdot -> w_s`` (stator-frame angular velocity): ``w_s = E_s(q) qdot = R w_b``.

    ``E_s = [[1, 0, sb], [0, ca, -sa cb], [0, sa, ca cb]]``.
    """
    q = _q(q)
    sa, ca = np.sin(q[..., 0]), np.cos(q[..., 0])
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    z, o = np.zeros_like(sa), np.ones_like(sa)
    return np.stack([np.stack([o, z, sb], -1), np.stack([z, ca, -sa * cb], -1), np.stack([z, sa, ca * cb], -1)], -2)


def _matvec(M, v):
    return np.einsum("...ij,...j->...i", M, v)


def _matTvec(M, v):
    return np.einsum("...ji,...j->...i", M, v)


@finite_output
def body_rates(q, qdot):
    """Rotor-frame angular velocity ``w_b = E_b(q) qdot``."""
    return _matvec(E_body(q), as_float_array(qdot, "qdot", shape_tail=(3,)))


@finite_output
def stator_rates(q, qdot):
    """Stator-frame angular velocity ``w_s = E_s(q) qdot``."""
    return _matvec(E_stator(q), as_float_array(qdot, "qdot", shape_tail=(3,)))


@finite_output
def generalized_from_stator_torque(q: np.typing.ArrayLike, T_stator: np.typing.ArrayLike) -> np.ndarray:
    """Generalised Euler torque from a physical torque in the stator frame: ``tau = E_s^T T_s``.

    Virtual work: ``T_s . w_s = T_s . E_s qdot = (E_s^T T_s) . qdot``.
    """
    return _matTvec(E_stator(q), as_float_array(T_stator, "T_stator", shape_tail=(3,)))


@finite_output
def generalized_from_body_torque(q: np.typing.ArrayLike, T_rotor: np.typing.ArrayLike) -> np.ndarray:
    """Generalised Euler torque from a physical torque in the rotor frame: ``tau = E_b^T T_b``."""
    return _matTvec(E_body(q), as_float_array(T_rotor, "T_rotor", shape_tail=(3,)))


@finite_output
def stator_from_generalized_torque(q: np.typing.ArrayLike, tau: np.typing.ArrayLike, *, tol: float = SINGULAR_COS) -> np.ndarray:
    """Physical stator-frame torque producing generalised torque ``tau``: ``T_s = E_s^-T tau``.

    Raises :class:`SingularOrientationError` near ``beta = +-pi/2``
    (``det E_s = cos(beta)``).
    """
    q = _q(q)
    check_regular(q, tol=check_nonnegative(tol, "tol"), what="stator_from_generalized_torque")
    Es = E_stator(q)
    tau = as_float_array(tau, "tau", shape_tail=(3,))
    return np.linalg.solve(np.swapaxes(Es, -1, -2), tau[..., None])[..., 0]


def shaft_direction(q: np.typing.ArrayLike) -> np.ndarray:
    """Unit vector of the shaft (rotor body z) in the stator frame: ``R(q) e_z``.

    ``= (sb, -sa cb, ca cb)``; independent of the spin ``gamma``.
    """
    q = _q(q)
    sa, ca = np.sin(q[..., 0]), np.cos(q[..., 0])
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    return np.stack([sb, -sa * cb, ca * cb], -1)


def euler_from_pointing(direction: np.typing.ArrayLike, spin: float | np.typing.ArrayLike = 0.0, *, tol: float = SINGULAR_COS) -> np.ndarray:
    """Euler angles whose shaft points along ``direction``, with spin angle ``gamma = spin``.

    Inverts :func:`shaft_direction`: ``beta = asin(d_x)``,
    ``alpha = atan2(-d_y, d_z)``; ``direction`` need not be normalised.

    Raises
    ------
    SingularOrientationError
        If the direction is within ``tol`` of the stator x axis (``beta = +-90 deg``).
    ValueError
        For a zero direction vector.

    Examples
    --------
    >>> import numpy as np
    >>> q = euler_from_pointing([0.0, 0.0, 1.0])
    >>> q.tolist()
    [0.0, 0.0, 0.0]
    """
    d = as_float_array(direction, "direction", shape_tail=(3,))
    tol = check_nonnegative(tol, "tol")
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    if np.any(n == 0):
        raise ValueError("direction must be a non-zero vector")
    d = d / n
    cb = np.hypot(d[..., 1], d[..., 2])
    if np.any(cb < tol):
        raise SingularOrientationError(
            f"euler_from_pointing: direction within |cos(beta)| < {tol:g} of the stator x axis "
            "(beta = +-90 deg) is singular in X-Y-Z Euler angles"
        )
    alpha = np.arctan2(-d[..., 1], d[..., 2])
    beta = np.arctan2(d[..., 0], cb)
    spin = as_float_array(spin, "spin")
    try:
        gamma = np.broadcast_to(spin, alpha.shape)
    except ValueError:
        raise ValueError(f"spin must be a scalar or broadcast to the {alpha.shape} directions, "
                         f"got shape {spin.shape}") from None
    return np.stack([alpha, beta, gamma], -1) + 0.0


# --- Denavit-Hartenberg form of the paper's eqs. (4)-(8) ---------------------------------

def dh_table(q):
    """Standard D-H table ``(theta_i, d_i, a_i, alpha_i)`` whose chain equals ``R(q)``.

    With the paper's per-link rotation ``U(theta_i) V(alpha_i)`` (eq. 4: a
    rotation ``theta_i`` about the link's z, then a twist ``alpha_i`` about the
    new x) and all ``a_i = d_i = 0`` (every axis through the rotor centre),
    the three Euler rotations become three revolute joints on the fixed axes
    stator x -> intermediate y -> shaft z. A base frame ``F_0`` whose z is
    the stator x axis is reached with the constant rotation ``R_base``
    (see :func:`dh_forward`). The joint variables are offset:

    ======  ====================  =====  =====  ===========
    link    theta_i               d_i    a_i    alpha_i
    ======  ====================  =====  =====  ===========
    1       alpha + pi/2          0      0      +pi/2
    2       beta  + pi/2          0      0      +pi/2
    3       gamma                 0      0      0
    ======  ====================  =====  =====  ===========

    Returns
    -------
    ndarray, shape (..., 3, 4)
    """
    q = _q(q)
    z = np.zeros_like(q[..., 0])
    h = np.full_like(z, np.pi / 2)
    rows = [
        np.stack([q[..., 0] + np.pi / 2, z, z, h], -1),
        np.stack([q[..., 1] + np.pi / 2, z, z, h], -1),
        np.stack([q[..., 2], z, z, z], -1),
    ]
    return np.stack(rows, -2)


def _dh_link(theta, alpha):
    """``U(theta) V(alpha)`` of the paper's eqs. (5)-(6)."""
    return _rz(theta) @ _rx(alpha)


#: Constant frame change from the stator to the D-H base frame (z_0 = stator x).
R_BASE = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def dh_forward(q):
    """Homogeneous transform of the paper's eq. (8) from the D-H table, shape ``(..., 4, 4)``.

    ``T = [[R_BASE (U1 V1)(U2 V2)(U3 V3), 0], [0, 1]]``; its rotation
    block equals :func:`rotation_matrix` (tested): the last D-H frame is the
    rotor body frame itself.
    """
    tab = dh_table(q)
    R = np.broadcast_to(R_BASE, tab.shape[:-2] + (3, 3))
    for i in range(3):
        R = R @ _dh_link(tab[..., i, 0], tab[..., i, 3])
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., 3, 3] = 1.0
    return T
