"""Twins of the coil actuator: :class:`~spherectl.motor.torque_blocks.TorqueModelKernel` and
:class:`~spherectl.motor.torque_blocks.AllocatorKernel`.

Per row, with the kernels' operations in the same order:

* ``K(q)`` (:func:`torque_matrix_row`, the math of
  ``spherectl.motor.torque_model._k_from_rotation``): pole positions
  ``r_i(q) = R(q) r_i``, ``c = r_i x s_j``, ``sin(phi) = |c|``,
  ``phi = atan2(|c|, r_i . s_j)``, the default :class:`~spherectl.motor.TorqueProfile`
  ``f = k_t sin(pi phi / phi_max)`` on ``[0, phi_max]``, and
  ``K[:, j] = sum_i sigma_i f c / |c|`` with aligned pairs
  (``|c| <= ALIGNED_TOL``) contributing zero. Pairs beyond the coil's reach
  (``r_i . s_j < cos(phi_max) - REACH_MARGIN``, most pairs of the default
  layout) are skipped before the square root and the trigonometry: their
  contribution is exactly zero, so ``K`` keeps every bit. Geometry (poles,
  polarity, coils) is static; ``k_t``, ``phi_max`` are parameters.
* torque model: ``tau = E_s(q)^T K(q) i``.
* allocator: ``T = E_s(q)^-T tau_cmd`` (closed form of the 3 x 3 solve), then the
  minimum-norm currents ``K^T (K K^T)^-1 T``: from the 3 x 3 normal equations
  (an L D L^T factorisation and one refinement step, no allocation) when
  ``K K^T`` is well conditioned (:data:`GRAM_COND_MAX`; then the SVD would keep
  all three singular values), else from the SVD of ``K`` with the kernel's
  rank rule (singular values ``<= rcond * s_max`` dropped). The kernel always
  takes the SVD; the two agree to ``~ eps cond(K)`` (about 1e-14 relative on
  the default layout). For ``"scale"`` the
  direction-preserving rescale to ``max |i_j| = i_max`` (``i_max`` is per
  scenario: it may be stacked over a batch).

Failures are reported as the engine's non-finite output (code 4): near
``beta = +-90 deg`` (``|cos beta| < SINGULAR_COS``, where the NumPy kernel
raises :class:`~spherectl.SingularOrientationError`), or for a non-finite
``K``, every current is NaN. A user-supplied torque profile (any callable other
than ``TorqueProfile``) and the ``"bounded"`` allocation (an iterative solver)
are refused by ``supported``; such loops run on NumPy.
"""
from __future__ import annotations

import numba
import numpy as np

from spherectl.motor.kinematics import SINGULAR_COS
from spherectl.motor.torque_model import ALIGNED_TOL, TorqueProfile
from spherectl.sim.compiled.registry import Param, Twin

__all__ = ["rotation_row", "torque_matrix_row", "torque_model_output", "allocator_output", "TWIN_METHODS"]

#: Allocation methods with a compiled twin ("bounded" runs on NumPy).
TWIN_METHODS = ("min_norm", "scale")

#: :func:`torque_matrix_row` skips a pair whose ``r_i(q) . s_j`` is below ``cos(phi_max) - REACH_MARGIN``.
#: ``r_i(q)``, ``s_j`` are unit vectors to a few ulps, so such a pair has ``phi > phi_max`` by far more
#: than the rounding of ``atan2`` and its profile value is exactly 0: skipping it changes no bit of ``K``
#: (a zero contribution is an exact no-op). Pairs within the margin take the full path. A non-finite
#: ``q`` gives a NaN dot product, which is not skipped (``K`` stays NaN, as in the kernel).
REACH_MARGIN = 1e-9

#: The allocator twin solves the 3 x 3 normal equations ``K K^T lam = T`` (``u = K^T lam``) when
#: ``tr(K K^T)^3 <= GRAM_COND_MAX det(K K^T)`` (then ``cond_2(K) <= 50``; the default layout has
#: ``cond_2(K)`` 2-16 over its orientations, ``tr^3 / det`` below 2000), and takes the SVD otherwise.
#: Both give the minimum-norm currents (to ~1e-15 relative, see :func:`_gram_min_norm`).
GRAM_COND_MAX = 1e4


@numba.njit(cache=True)
def rotation_row(q0, q1, q2, R):
    """``R = Rx(q0) Ry(q1) Rz(q2)`` written into the (3, 3) array ``R``.

    Examples
    --------
    >>> import numpy as np
    >>> from spherectl.motor.kinematics import rotation_matrix
    >>> R = np.empty((3, 3))
    >>> rotation_row(0.1, -0.2, 0.3, R)
    >>> bool(np.allclose(R, rotation_matrix([0.1, -0.2, 0.3]), rtol=0, atol=1e-15))
    True
    """
    sa, ca = np.sin(q0), np.cos(q0)
    sb, cb = np.sin(q1), np.cos(q1)
    sg, cg = np.sin(q2), np.cos(q2)
    sasb, casb = sa * sb, ca * sb
    R[0, 0] = cb * cg
    R[0, 1] = -(cb * sg)
    R[0, 2] = sb
    R[1, 0] = sasb * cg + ca * sg
    R[1, 1] = -(sasb * sg) + ca * cg
    R[1, 2] = -(sa * cb)
    R[2, 0] = -(casb * cg) + sa * sg
    R[2, 1] = casb * sg + sa * cg
    R[2, 2] = ca * cb


@numba.njit(cache=True)
def torque_matrix_row(q0, q1, q2, poles, pol, coils, k_t, phi_max, R, K):
    """``K(q)`` (3, C) of the default profile into ``K`` (``R``: a (3, 3) work buffer).

    Examples
    --------
    >>> import numpy as np
    >>> from spherectl.motor.torque_model import ActuatorLayout, torque_matrix
    >>> lay, q = ActuatorLayout.default(), np.array([0.2, -0.1, 0.4])
    >>> K = np.empty((3, lay.n_coils))
    >>> torque_matrix_row(q[0], q[1], q[2], lay.rotor_poles, lay.polarity, lay.coils, lay.profile.k_t,
    ...                   lay.profile.phi_max, np.empty((3, 3)), K)
    >>> bool(np.allclose(K, torque_matrix(q, lay), rtol=1e-13, atol=1e-16))
    True
    """
    rotation_row(q0, q1, q2, R)
    P, C = poles.shape[0], coils.shape[0]
    reach = np.cos(phi_max) - REACH_MARGIN
    for j in range(C):
        K[0, j] = 0.0
        K[1, j] = 0.0
        K[2, j] = 0.0
    for p in range(P):
        rx = R[0, 0] * poles[p, 0] + R[0, 1] * poles[p, 1] + R[0, 2] * poles[p, 2]
        ry = R[1, 0] * poles[p, 0] + R[1, 1] * poles[p, 1] + R[1, 2] * poles[p, 2]
        rz = R[2, 0] * poles[p, 0] + R[2, 1] * poles[p, 1] + R[2, 2] * poles[p, 2]
        for j in range(C):
            sx, sy, sz = coils[j, 0], coils[j, 1], coils[j, 2]
            d = rx * sx + ry * sy + rz * sz
            if d < reach:
                continue  # beyond the coil's reach (f = 0 exactly): skipped before any sqrt or trig
            cx = ry * sz - rz * sy
            cy = rz * sx - rx * sz
            cz = rx * sy - ry * sx
            sn = np.sqrt(cx * cx + cy * cy + cz * cz)
            if not sn > ALIGNED_TOL:
                continue  # aligned pair: no torque (and NaN-free, as the kernel's where)
            phi = np.arctan2(sn, d)
            if phi >= 0.0 and phi <= phi_max:
                f = k_t * np.sin(np.pi * phi / phi_max)
            else:
                f = 0.0
            w = pol[p] * f / sn
            K[0, j] += w * cx
            K[1, j] += w * cy
            K[2, j] += w * cz


@numba.njit(cache=True)
def torque_from_currents(q0, q1, q2, cur, poles, pol, coils, k_t, phi_max, R, K, y):
    """``tau = E_s(q)^T K(q) cur`` into ``y[0:3]`` (``K`` is scratch; shared with the coil drive's twin)."""
    C = coils.shape[0]
    torque_matrix_row(q0, q1, q2, poles, pol, coils, k_t, phi_max, R, K)
    T0 = 0.0
    T1 = 0.0
    T2 = 0.0
    for j in range(C):
        T0 += K[0, j] * cur[j]
        T1 += K[1, j] * cur[j]
        T2 += K[2, j] * cur[j]
    sa, ca = np.sin(q0), np.cos(q0)
    sb, cb = np.sin(q1), np.cos(q1)
    y[0] = T0
    y[1] = ca * T1 + sa * T2
    y[2] = sb * T0 + (-sa * cb) * T1 + (ca * cb) * T2


@numba.njit(cache=True)
def torque_model_output(t, x, u, y, poles, pol, coils, k_t, phi_max, R, K):
    """``tau = E_s(q)^T K(q) i`` of one row (``u = (i[0..C-1], q)``)."""
    C = coils.shape[0]
    torque_from_currents(u[C], u[C + 1], u[C + 2], u[0:C], poles, pol, coils, k_t, phi_max, R, K, y)


@numba.njit(cache=True)
def _ldl_solve(d0, d1, d2, l10, l20, l21, r0, r1, r2):
    """``G^-1 r`` from ``G = L D L^T`` (3 x 3, unit lower ``L``)."""
    z1 = r1 - l10 * r0
    z2 = r2 - l20 * r0 - l21 * z1
    x2 = z2 / d2
    x1 = z1 / d1 - l21 * x2
    x0 = r0 / d0 - l10 * x1 - l20 * x2
    return x0, x1, x2


@numba.njit(cache=True)
def _gram_min_norm(K, T0, T1, T2, rcond, y):
    """Minimum-norm ``y = K^T (K K^T)^-1 T`` from the 3 x 3 Gram matrix; False (``y`` untouched) unless
    ``G = K K^T`` is well conditioned.

    ``G = L D L^T`` (pivots ``d0, d1, d2``, no square root). For a symmetric positive definite 3 x 3
    matrix ``cond_2(G) <= tr(G)^3 / (4 det G)``, so the test ``tr^3 <= GRAM_COND_MAX det`` bounds
    ``cond_2(K)^2 = cond_2(G)`` by ``GRAM_COND_MAX / 4``, and ``tr^3 rcond^2 < det`` keeps every
    singular value of ``K`` above ``rcond * s_max`` (the SVD would drop none; then both give the same
    currents). Passing the test makes every pivot at least ``tr / GRAM_COND_MAX``, far above the
    rounding of the factorisation (``~ eps tr``), so the test is decided on accurate numbers; a
    rank-deficient ``K`` (a pivot of rounding size), fewer than 3 coils, an underflow or an overflow
    fail it. One step of iterative refinement on the torque residual brings the error from
    ``~ eps cond(K)^2`` down to ``~ eps cond(K)``.
    """
    C = K.shape[1]
    g00 = g01 = g02 = g11 = g12 = g22 = 0.0
    for j in range(C):
        k0, k1, k2 = K[0, j], K[1, j], K[2, j]
        g00 += k0 * k0
        g01 += k0 * k1
        g02 += k0 * k2
        g11 += k1 * k1
        g12 += k1 * k2
        g22 += k2 * k2
    d0 = g00
    if not d0 > 0.0:
        return False
    l10 = g01 / d0
    l20 = g02 / d0
    d1 = g11 - l10 * g01
    if not d1 > 0.0:
        return False
    l21 = (g12 - l20 * g01) / d1
    d2 = g22 - l20 * g02 - l21 * l21 * d1
    if not d2 > 0.0:
        return False
    det = d0 * d1 * d2
    tr = g00 + g11 + g22
    tr3 = tr * tr * tr
    if not (tr3 <= GRAM_COND_MAX * det and tr3 * rcond * rcond < det):
        return False
    m0, m1, m2 = _ldl_solve(d0, d1, d2, l10, l20, l21, T0, T1, T2)
    for j in range(C):
        y[j] = K[0, j] * m0 + K[1, j] * m1 + K[2, j] * m2
    r0, r1, r2 = T0, T1, T2  # refinement: y += K^T G^-1 (T - K y)
    for j in range(C):
        r0 -= K[0, j] * y[j]
        r1 -= K[1, j] * y[j]
        r2 -= K[2, j] * y[j]
    m0, m1, m2 = _ldl_solve(d0, d1, d2, l10, l20, l21, r0, r1, r2)
    for j in range(C):
        y[j] += K[0, j] * m0 + K[1, j] * m1 + K[2, j] * m2
    return True


@numba.njit(cache=True)
def _svd_min_norm(K, T0, T1, T2, rcond, y):
    """Minimum-norm least-squares ``y = V S^+ U^T T`` from the SVD of ``K`` (the kernel's rank rule:
    singular values ``<= rcond * s_max`` dropped)."""
    C = K.shape[1]
    U, s, Vt = np.linalg.svd(K, full_matrices=False)
    tol = rcond * s[0]
    for j in range(C):
        y[j] = 0.0
    for k in range(s.shape[0]):  # min(3, C) singular values
        if s[k] > tol and s[k] > 0:
            ck = (1.0 / s[k]) * (U[0, k] * T0 + U[1, k] * T1 + U[2, k] * T2)
            for j in range(C):
                y[j] += Vt[k, j] * ck


@numba.njit(cache=True)
def allocator_output(t, x, u, y, poles, pol, coils, k_t, phi_max, rcond, i_max, R, K):
    """Coil currents of one row (``u = (tau_cmd, q)``); ``i_max = inf`` for ``"min_norm"``.

    All NaN near ``beta = +-90 deg`` (``|cos beta| < SINGULAR_COS``) or for a non-finite ``K``.
    """
    C = coils.shape[0]
    q0, q1, q2 = u[3], u[4], u[5]
    sa, ca = np.sin(q0), np.cos(q0)
    sb, cb = np.sin(q1), np.cos(q1)
    if not abs(cb) >= SINGULAR_COS:  # the NumPy kernel raises SingularOrientationError here
        for j in range(C):
            y[j] = np.nan
        return
    # T = E_s^-T tau: T0 = tau0; [ca sa; -sa ca] (T1, T2) = (tau1, (tau2 - sb tau0) / cb)
    w = (u[2] - sb * u[0]) / cb
    T0 = u[0]
    T1 = ca * u[1] - sa * w
    T2 = sa * u[1] + ca * w
    torque_matrix_row(q0, q1, q2, poles, pol, coils, k_t, phi_max, R, K)
    for j in range(C):
        if not (np.isfinite(K[0, j]) and np.isfinite(K[1, j]) and np.isfinite(K[2, j])):
            for i in range(C):
                y[i] = np.nan
            return
    if not _gram_min_norm(K, T0, T1, T2, rcond, y):
        _svd_min_norm(K, T0, T1, T2, rcond, y)
    peak = 0.0
    for j in range(C):
        a = abs(y[j])
        if a > peak or a != a:
            peak = a
    if peak > i_max:
        sc = i_max / peak
        for j in range(C):
            y[j] = y[j] * sc


def _profile_reason(layout):
    prof = layout.profile
    if type(prof) is TorqueProfile:
        return None
    return (f"the torque profile is a user callable ({type(prof).__name__}); the compiled step supports the "
            "default TorqueProfile only, so this loop runs on NumPy")


def _geometry(k):
    lay = k.layout
    return [Param.static(lay.rotor_poles), Param.static(lay.polarity), Param.static(lay.coils),
            Param(float(lay.profile.k_t)), Param(float(lay.profile.phi_max))]


def _work(k):
    return [Param.scratch((3, 3)), Param.scratch((3, k.layout.n_coils))]


def _allocator_supported(k):
    if k.method not in TWIN_METHODS:
        return (f"allocation method {k.method!r} (an iterative bounded solver) has no compiled twin (only "
                f"{TWIN_METHODS}); this loop runs on NumPy")
    return _profile_reason(k.layout)


def _allocator_params(k, n):
    i_max = k.i_max if k.method == "scale" else np.inf
    return _geometry(k) + [Param(float(k.rcond)), Param(i_max)] + _work(k)


TWIN_TORQUE_MODEL = Twin(
    functions=lambda k: (torque_model_output, None),
    params=lambda k, n: _geometry(k) + _work(k),
    supported=lambda k: _profile_reason(k.layout))
TWIN_ALLOCATOR = Twin(
    functions=lambda k: (allocator_output, None),
    params=_allocator_params,
    supported=_allocator_supported)
