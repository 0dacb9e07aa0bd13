"""Rotor dynamics in Euler coordinates, vectorised over leading batch axes.

Paper form (``DESIGN.md``, paper eq. (1) as corrected in ERRATA)::

    H(q) qdd + B(q) [ad bd, ad gd, bd gd] + C(q) [ad^2, bd^2, gd^2] + G(q) + D qdot = tau

with ``T = 1/2 Ia (ad^2 cb^2 + bd^2) + 1/2 Ip (ad sb + gd)^2``,
``G = dV/dq`` for ``V = mgl cos(alpha) cos(beta)`` (zero by default) and
``D = diag(friction)``. ``tau`` is the generalised torque in Euler coordinates.

Each public function accepts ``params`` as a :class:`~spherectl.MotorParams`
or a :class:`~spherectl.motor.params.ParamBatch` (arrays broadcasting
against the batch shape of ``q``). The private ``_``-kernels skip argument
checks and are what blocks and simulators call in their hot loops.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from .params import MotorParams

import numpy as np

from .._validation import as_float_array, check_nonnegative, finite_output
from .kinematics import SINGULAR_COS, body_rates, check_regular, rotation_matrix
from .params import coefficients

__all__ = [
    "inertia_matrix",
    "paper_coriolis_matrix",
    "paper_centrifugal_matrix",
    "coriolis_matrix",
    "gravity_torque",
    "bias_torque",
    "forward_dynamics",
    "inverse_dynamics",
    "kinetic_energy",
    "potential_energy",
    "angular_momentum",
]


def _q(q):
    return as_float_array(q, "q", shape_tail=(3,))


def _qv(q, qdot):
    """Checked ``(q, qdot)``; ``qdot`` is required (``None`` is refused, never read as "split q")."""
    if qdot is None:
        raise TypeError("qdot is required (an array of shape (..., 3)); got None")
    return _q(q), as_float_array(qdot, "qdot", shape_tail=(3,))


def _mat(rows):
    return np.stack([np.stack(r, -1) for r in rows], -2)


# ---------------------------------------------------------------- hot kernels (no checks)

def _bias(q, qd, c, sb=None, cb=None):
    """Everything except ``H qdd``: Coriolis/centrifugal + gravity + friction, shape (..., 3)."""
    Ia, Ip, fr, mgl = c
    if sb is None:
        sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    ad, bd, gd = qd[..., 0], qd[..., 1], qd[..., 2]
    sbcb = sb * cb
    out = np.empty(np.broadcast_shapes(q.shape, qd.shape, np.shape(Ia) + (1,)))
    out[..., 0] = 2.0 * (Ip - Ia) * sbcb * ad * bd + Ip * cb * bd * gd
    out[..., 1] = (Ia - Ip) * sbcb * ad * ad - Ip * cb * ad * gd
    out[..., 2] = Ip * cb * ad * bd
    if np.any(mgl):
        sa, ca = np.sin(q[..., 0]), np.cos(q[..., 0])
        out[..., 0] -= mgl * sa * cb
        out[..., 1] -= mgl * ca * sb
    if np.any(fr):
        out += fr * qd
    return out


def _forward(q, qd, tau, c, tol=SINGULAR_COS):
    """Closed-form ``H^-1 (tau - bias)``; ``det H = Ia^2 Ip cos(beta)^2``."""
    Ia, Ip = c[0], c[1]
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    if np.min(np.abs(cb)) < tol:
        check_regular(q, tol=tol, what="forward dynamics (H(q) is singular)")
    r = tau - _bias(q, qd, c, sb, cb)
    out = np.empty(r.shape)
    add = (r[..., 0] - sb * r[..., 2]) / (Ia * cb * cb)
    out[..., 0] = add
    out[..., 1] = r[..., 1] / Ia
    out[..., 2] = r[..., 2] / Ip - sb * add
    return out


def _inverse(q, qd, qdd, c):
    """``H(q) qdd + N(q, qdot)`` without argument checks."""
    return np.einsum("...ij,...j->...i", _inertia(q, c), qdd) + _bias(q, qd, c)


def _inertia(q, c):
    Ia, Ip = c[0], c[1]
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    z = np.zeros_like(sb * Ia)
    Ia_ = z + Ia
    Ip_ = z + Ip
    return _mat([[Ia * cb**2 + Ip * sb**2, z, Ip * sb], [z, Ia_, z], [Ip * sb, z, Ip_]])


# ---------------------------------------------------------------- public API

@finite_output
def inertia_matrix(q: np.typing.ArrayLike, params: MotorParams) -> np.ndarray:
    """Inertia matrix ``H(q)`` (symmetric, positive definite off the singularity), ``(..., 3, 3)``.

    ``H = [[Ia cb^2 + Ip sb^2, 0, Ip sb], [0, Ia, 0], [Ip sb, 0, Ip]]``.

    Examples
    --------
    >>> from spherectl import MotorParams
    >>> H = inertia_matrix([0.0, 0.0, 0.0], MotorParams(Ia=2.0, Ip=1.0))
    >>> H.diagonal().tolist()
    [2.0, 2.0, 1.0]
    """
    return _inertia(_q(q), coefficients(params))


@finite_output
def paper_coriolis_matrix(q, params):
    """The paper's ``B(q)`` multiplying ``[ad bd, ad gd, bd gd]``, ``(..., 3, 3)``.

    ``B = [[2(Ip-Ia) sb cb, 0, Ip cb], [0, -Ip cb, 0], [Ip cb, 0, 0]]``.
    """
    q = _q(q)
    Ia, Ip = coefficients(params)[:2]
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    z = np.zeros_like(sb * Ia)
    return _mat([[2 * (Ip - Ia) * sb * cb, z, Ip * cb], [z, -Ip * cb, z], [Ip * cb, z, z]])


@finite_output
def paper_centrifugal_matrix(q, params):
    """The paper's ``C(q)`` multiplying ``[ad^2, bd^2, gd^2]``, ``(..., 3, 3)``.

    ``C = [[0, 0, 0], [(Ia-Ip) sb cb, 0, 0], [0, 0, 0]]``.
    """
    q = _q(q)
    Ia, Ip = coefficients(params)[:2]
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    z = np.zeros_like(sb * Ia)
    return _mat([[z, z, z], [(Ia - Ip) * sb * cb, z, z], [z, z, z]])


@finite_output
def coriolis_matrix(q, qdot, params):
    """Christoffel-symbol Coriolis matrix ``C_mat(q, qdot)`` with ``C_mat qdot`` = velocity terms.

    ``C_kj = sum_i 1/2 (dH_kj/dq_i + dH_ki/dq_j - dH_ij/dq_k) qdot_i``. Since
    ``H`` depends on ``beta`` only, with ``H' = dH/dbeta`` and ``v = H' qdot``:
    ``C_mat = 1/2 (bd H' + v e_beta^T - e_beta v^T)``, so ``Hdot - 2 C_mat``
    is skew-symmetric (the property used by the paper's Lyapunov proofs).
    """
    q, qd = _qv(q, qdot)
    Ia, Ip = coefficients(params)[:2]
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    z = np.zeros_like(sb * Ia)
    Hp = _mat([[2 * (Ip - Ia) * sb * cb, z, Ip * cb], [z, z, z], [Ip * cb, z, z]])
    v = np.einsum("...ij,...j->...i", Hp, qd)
    e = np.zeros(v.shape)
    e[..., 1] = 1.0
    outer = v[..., :, None] * e[..., None, :]
    return 0.5 * (qd[..., 1, None, None] * Hp + outer - np.swapaxes(outer, -1, -2))


@finite_output
def gravity_torque(q, params):
    """Generalised gravity torque ``G = dV/dq`` with ``V = mgl cos(alpha) cos(beta)``."""
    q = _q(q)
    mgl = coefficients(params)[3]
    sa, ca = np.sin(q[..., 0]), np.cos(q[..., 0])
    sb, cb = np.sin(q[..., 1]), np.cos(q[..., 1])
    z = np.zeros_like(sa * mgl)
    return np.stack([-mgl * sa * cb, -mgl * ca * sb, z], -1)


@finite_output
def bias_torque(q, qdot, params):
    """``N(q, qdot) = B [..] + C [..] + G + D qdot``: all of ``tau`` except ``H qdd``."""
    q, qd = _qv(q, qdot)
    return _bias(q, qd, coefficients(params))


@finite_output
def forward_dynamics(q: np.typing.ArrayLike, qdot: np.typing.ArrayLike, tau: np.typing.ArrayLike, params: MotorParams, *, tol: float = SINGULAR_COS) -> np.ndarray:
    """Angular accelerations ``qdd = H^-1 (tau - N)`` (closed-form inverse of ``H``).

    Raises
    ------
    SingularOrientationError
        If ``|cos(beta)| < tol`` anywhere (``H`` loses rank at ``beta = +-pi/2``).

    Examples
    --------
    >>> from spherectl import MotorParams
    >>> p = MotorParams(Ia=2.0, Ip=1.0)
    >>> forward_dynamics([0, 0, 0], [0, 0, 0], [2.0, 4.0, 1.0], p).tolist()
    [1.0, 2.0, 1.0]
    """
    q, qd = _qv(q, qdot)
    tau = as_float_array(tau, "tau", shape_tail=(3,))
    tol = check_nonnegative(tol, "tol")
    return _forward(q, qd, tau, coefficients(params), tol=tol)


@finite_output
def inverse_dynamics(q: np.typing.ArrayLike, qdot: np.typing.ArrayLike, qddot: np.typing.ArrayLike, params: MotorParams) -> np.ndarray:
    """Generalised torque ``tau = H qdd + N`` that produces ``qddot``."""
    q, qd = _qv(q, qdot)
    qdd = as_float_array(qddot, "qddot", shape_tail=(3,))
    return _inverse(q, qd, qdd, coefficients(params))


@finite_output
def kinetic_energy(q: np.typing.ArrayLike, qdot: np.typing.ArrayLike, params: MotorParams) -> np.ndarray | float:
    """Kinetic energy ``T = 1/2 w_b^T I w_b = 1/2 Ia (ad^2 cb^2 + bd^2) + 1/2 Ip (ad sb + gd)^2``."""
    q, qd = _qv(q, qdot)
    Ia, Ip = coefficients(params)[:2]
    w = body_rates(q, qd)
    return 0.5 * (Ia * (w[..., 0] ** 2 + w[..., 1] ** 2) + Ip * w[..., 2] ** 2)


@finite_output
def potential_energy(q, params):
    """Gravity potential ``V = mgl cos(alpha) cos(beta)`` (zero for a centred rotor)."""
    q = _q(q)
    mgl = coefficients(params)[3]
    return mgl * np.cos(q[..., 0]) * np.cos(q[..., 1])


@finite_output
def angular_momentum(q: np.typing.ArrayLike, qdot: np.typing.ArrayLike, params: MotorParams) -> np.ndarray:
    """Angular momentum about the centre in the stator frame, ``L_s = R(q) diag(Ia, Ia, Ip) w_b``."""
    q, qd = _qv(q, qdot)
    Ia, Ip = coefficients(params)[:2]
    w = body_rates(q, qd)
    Ia_ = np.asarray(Ia)[..., None]
    Lb = w * np.concatenate([np.broadcast_to(Ia_, w.shape[:-1] + (2,)), np.broadcast_to(np.asarray(Ip)[..., None], w.shape[:-1] + (1,))], -1)
    return np.einsum("...ij,...j->...i", rotation_matrix(q), Lb)
