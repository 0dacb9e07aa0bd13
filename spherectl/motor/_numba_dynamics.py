"""numba kernels of the rotor dynamics, one row (one scenario) at a time: the one compiled copy.

The NumPy kernels of :mod:`spherectl.motor.dynamics` (``_bias``, ``_inertia``,
``_forward``, ``_inverse``) are the reference; the functions here compute the
same quantities for one row with scalar arithmetic, with the same operations
in the same order (no ``fastmath``), so results agree bit for bit up to the
rounding of ``sin``/``cos``. Every compiled path uses them: the plant's
sampled step (:func:`zoh_rows`, called by :func:`spherectl.motor._numba_plant.rk4_zoh`),
the plant twin and the inverse-dynamics / computed-torque twin of
:mod:`spherectl.sim.compiled`.

All are module-level ``numba.njit(cache=True)`` functions, so a second process
loads their machine code from disk, and the generated compiled step can import
them by ``module.name``. This module imports numba: import it only where numba
is wanted (``_numba_plant`` does so lazily). Without numba the functions are
plain Python (slow, same results).

numba's on-disk cache of a function is keyed by its own file only: the cached
twins that call these functions (``spherectl/motor/_twin_plant.py``,
``spherectl/controllers/_twin_model.py``) do not see an edit of this file. After editing it, delete the
numba cache of spherectl (``find spherectl -name '*.nbi' -delete``).

Examples
--------
>>> import numpy as np
>>> from spherectl.motor import dynamics
>>> from spherectl.motor.params import MotorParams, coefficients
>>> p = MotorParams(Ia=2e-3, Ip=1.5e-3, friction=[1e-4, 2e-4, 3e-4], mass=0.2, com_offset=0.01)
>>> Ia, Ip, fr, mgl = coefficients(p)
>>> q, qd = np.array([0.1, 0.2, 0.3]), np.array([1.0, -2.0, 0.5])
>>> b = bias(q[0], np.sin(q[1]), np.cos(q[1]), qd[0], qd[1], qd[2], Ia, Ip, fr[0], fr[1], fr[2], mgl)
>>> bool(np.array_equal(b, dynamics.bias_torque(q, qd, p)))
True
"""
from __future__ import annotations

import numpy as np

try:  # pragma: no cover - exercised when numba is installed
    import numba as _nb

    _njit = _nb.njit(cache=True)
    _njit_inline = _nb.njit(cache=True, inline="always")
except Exception:  # pragma: no cover
    _nb = None

    def _njit(f):
        return f

    _njit_inline = _njit

__all__ = ["bias", "inertia", "forward", "inverse", "zoh_row", "zoh_rows"]


@_njit_inline
def bias(q0, sb, cb, v0, v1, v2, Ia, Ip, f0, f1, f2, mgl):
    """``N(q, qdot)`` of one row: Coriolis/centrifugal + gravity + friction (``dynamics._bias``).

    ``q0`` is alpha, ``sb, cb`` are ``sin(beta), cos(beta)``, ``v`` is ``qdot``,
    ``f`` the friction; returns ``(N0, N1, N2)``. Gravity and friction terms are
    added only when nonzero, as in the NumPy kernel.
    """
    sbcb = sb * cb
    b0 = 2.0 * (Ip - Ia) * sbcb * v0 * v1 + Ip * cb * v1 * v2
    b1 = (Ia - Ip) * sbcb * v0 * v0 - Ip * cb * v0 * v2
    b2 = Ip * cb * v0 * v1
    if mgl != 0.0:
        sa = np.sin(q0)
        ca = np.cos(q0)
        b0 -= mgl * sa * cb
        b1 -= mgl * ca * sb
    if f0 != 0.0 or f1 != 0.0 or f2 != 0.0:
        b0 += f0 * v0
        b1 += f1 * v1
        b2 += f2 * v2
    return b0, b1, b2


@_njit_inline
def inertia(sb, cb, Ia, Ip):
    """The entries ``(H00, H02)`` of ``H(q)`` that depend on beta (``dynamics._inertia``).

    ``H = [[H00, 0, H02], [0, Ia, 0], [H02, 0, Ip]]``.
    """
    return Ia * cb ** 2 + Ip * sb ** 2, Ip * sb


@_njit_inline
def forward(q0, q1, v0, v1, v2, tau0, tau1, tau2, Ia, Ip, f0, f1, f2, mgl):
    """``qddot = H^-1 (tau - N)`` of one row, closed form (``dynamics._forward``).

    Returns ``(qdd0, qdd1, qdd2, |cos beta|)``; the caller flags ``|cos beta|``
    below its tolerance (``H`` is singular at ``cos beta = 0``).
    """
    sb = np.sin(q1)
    cb = np.cos(q1)
    b0, b1, b2 = bias(q0, sb, cb, v0, v1, v2, Ia, Ip, f0, f1, f2, mgl)
    r0 = tau0 - b0
    r1 = tau1 - b1
    r2 = tau2 - b2
    add = (r0 - sb * r2) / (Ia * cb * cb)
    return add, r1 / Ia, r2 / Ip - sb * add, abs(cb)


@_njit_inline
def inverse(q0, q1, v0, v1, v2, a0, a1, a2, Ia, Ip, f0, f1, f2, mgl):
    """``tau = H(q) qddot + N(q, qdot)`` of one row (``dynamics._inverse``, the matrix product in its order)."""
    sb = np.sin(q1)
    cb = np.cos(q1)
    H00, H02 = inertia(sb, cb, Ia, Ip)
    b0, b1, b2 = bias(q0, sb, cb, v0, v1, v2, Ia, Ip, f0, f1, f2, mgl)
    return ((H00 * a0 + 0.0 * a1 + H02 * a2) + b0,
            (0.0 * a0 + Ia * a1 + 0.0 * a2) + b1,
            (H02 * a0 + 0.0 * a1 + Ip * a2) + b2)


@_njit_inline
def _stage(y0, y1, y3, y4, y5, c, d0, d1, d3, d4, d5, t0, t1, t2, Ia, Ip, f0, f1, f2, mgl):
    """An RK4 stage at ``z = y + c d`` (``d``: the previous stage's derivative; gamma does not enter):
    returns the stage's derivative ``(zdot_q, qddot(z))`` and ``|cos beta|`` there."""
    z3 = y3 + c * d3
    z4 = y4 + c * d4
    z5 = y5 + c * d5
    a0, a1, a2, acb = forward(y0 + c * d0, y1 + c * d1, z3, z4, z5, t0, t1, t2, Ia, Ip, f0, f1, f2, mgl)
    return z3, z4, z5, a0, a1, a2, acb


@_njit_inline
def _rk4_sum(y, h6, k1, k2, k3, k4):
    return y + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@_njit_inline
def zoh_row(y0, y1, y2, y3, y4, y5, t0, t1, t2, Ia, Ip, f0, f1, f2, mgl, h, nsub, tol):
    """One zero-order-hold step of one row: ``nsub`` classical RK4 steps of length ``h``, torque held.

    Same stages and sums as ``MotorKernel.update`` (``dt > 0``). Returns the six
    next states and ``bad``: ``|cos beta| < tol`` at some RK4 stage.
    """
    hh = 0.5 * h
    h6 = h / 6.0
    flag = False
    for _ in range(nsub):
        k13, k14, k15, cb1 = forward(y0, y1, y3, y4, y5, t0, t1, t2, Ia, Ip, f0, f1, f2, mgl)
        k20, k21, k22, k23, k24, k25, cb2 = _stage(y0, y1, y3, y4, y5, hh, y3, y4, k13, k14, k15,
                                                   t0, t1, t2, Ia, Ip, f0, f1, f2, mgl)
        k30, k31, k32, k33, k34, k35, cb3 = _stage(y0, y1, y3, y4, y5, hh, k20, k21, k23, k24, k25,
                                                   t0, t1, t2, Ia, Ip, f0, f1, f2, mgl)
        k40, k41, k42, k43, k44, k45, cb4 = _stage(y0, y1, y3, y4, y5, h, k30, k31, k33, k34, k35,
                                                   t0, t1, t2, Ia, Ip, f0, f1, f2, mgl)
        flag |= cb1 < tol or cb2 < tol or cb3 < tol or cb4 < tol
        y0, y1, y2, y3, y4, y5 = (_rk4_sum(y0, h6, y3, k20, k30, k40), _rk4_sum(y1, h6, y4, k21, k31, k41),
                                  _rk4_sum(y2, h6, y5, k22, k32, k42), _rk4_sum(y3, h6, k13, k23, k33, k43),
                                  _rk4_sum(y4, h6, k14, k24, k34, k44), _rk4_sum(y5, h6, k15, k25, k35, k45))
    return y0, y1, y2, y3, y4, y5, flag


@_njit
def zoh_rows(x, tau, Ia, Ip, fr, mgl, h, nsub, tol, out, bad):
    """:func:`zoh_row` over the rows of ``x (m, 6)``, ``tau (m, 3)`` and the coefficient rows, into ``out``, ``bad``."""
    for i in range(x.shape[0]):
        y0, y1, y2, y3, y4, y5, flag = zoh_row(x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4], x[i, 5],
                                               tau[i, 0], tau[i, 1], tau[i, 2], Ia[i], Ip[i],
                                               fr[i, 0], fr[i, 1], fr[i, 2], mgl[i], h, nsub, tol)
        out[i, 0], out[i, 1], out[i, 2] = y0, y1, y2
        out[i, 3], out[i, 4], out[i, 5] = y3, y4, y5
        bad[i] = flag
