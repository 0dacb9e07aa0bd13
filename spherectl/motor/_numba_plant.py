"""Optional numba kernels of the plant's sampled (zero-order-hold RK4) step.

The NumPy implementation (:meth:`spherectl.motor.plant.MotorKernel.update`
with ``dt > 0``) is the reference. :func:`rk4_zoh` computes the same step
with a compiled loop over the batch rows (:func:`spherectl.motor._numba_dynamics.zoh_rows`,
the one compiled copy of the rotor dynamics, shared with the compiled loop's
twins), with the same arithmetic in the same order (no ``fastmath``), so
results agree with the NumPy path to rounding of ``sin``/``cos`` (tested to
1e-12; usually bit for bit).

The backend is chosen by the one switch in :mod:`spherectl._backend`; numba is
imported on first use and the kernels are module-level ``cache=True`` functions
(machine code loaded from disk by a second process), so importing spherectl
stays fast.
"""
from __future__ import annotations

import numpy as np

from .._backend import BACKENDS, backend, get_backend, numba_available, set_backend, use_numba  # noqa: F401

__all__ = ["rk4_zoh"]

_state = {"kernel": None}


def _kernel():
    """The compiled row loop :func:`spherectl.motor._numba_dynamics.zoh_rows` (numba imported on first use)."""
    if _state["kernel"] is None:
        if not numba_available():
            raise ImportError("numba is not installed: pip install spherectl[fast]")
        from ._numba_dynamics import zoh_rows

        _state["kernel"] = zoh_rows
    return _state["kernel"]


def coefficient_rows(coeffs, shape):
    """``(Ia, Ip, friction, mgl)`` broadcast to the batch ``shape`` as contiguous row arrays
    ``(m,), (m,), (m, 3), (m,)`` with ``m = prod(shape)``."""
    m = int(np.prod(shape)) if shape else 1
    Ia, Ip, fr, mgl = (np.asarray(c, float) for c in coeffs)
    def rows(a, tail):
        return np.ascontiguousarray(np.broadcast_to(a, tuple(shape) + tail)).reshape((m,) + tail)
    return rows(Ia, ()), rows(Ip, ()), rows(fr, (3,)), rows(mgl, ())


def coefficient_shape(coeffs):
    """Batch shape of the stacked coefficients (``()`` for one parameter set)."""
    Ia, Ip, fr, mgl = coeffs
    return np.broadcast_shapes(np.shape(Ia), np.shape(Ip), np.shape(fr)[:-1], np.shape(mgl))


def rk4_zoh(x, tau, coeffs, h, substeps, tol, rows=None, cshape=None):
    """One zero-order-hold step: ``substeps`` RK4 steps of length ``h`` (compiled).

    Parameters
    ----------
    x : ndarray (..., 6)
        States ``(q, qdot)``.
    tau : ndarray (..., 3)
        Applied generalised torque, held over the step.
    coeffs : tuple
        ``(Ia, Ip, friction, mgl)`` from :func:`spherectl.motor.params.coefficients`
        (scalars / ``(3,)``, or stacked ``(N,)`` / ``(N, 3)``), broadcast against the batch shape.
    h : float
        RK4 step length (``dt / substeps``).
    substeps : int
    tol : float
        Rows with ``|cos(beta)| < tol`` at any RK4 stage are flagged.
    rows : callable, optional
        ``rows(shape) -> coefficient_rows(coeffs, shape)``, e.g. cached by the caller.
    cshape : tuple, optional
        ``coefficient_shape(coeffs)`` if known.

    Returns
    -------
    (x_next, bad) : ndarray (batch..., 6), bool ndarray (batch...)
        ``bad`` marks rows that met the singularity (their ``x_next`` is meaningless).
    """
    kern = _state["kernel"] or _kernel()
    if type(x) is not np.ndarray or x.dtype != np.float64:
        x = np.asarray(x, float)
    if type(tau) is not np.ndarray or tau.dtype != np.float64:
        tau = np.asarray(tau, float)
    if cshape is None:
        cshape = coefficient_shape(coeffs)
    xs, ts = x.shape[:-1], tau.shape[:-1]
    shape = xs if (xs == ts and (cshape == () or cshape == xs)) else np.broadcast_shapes(xs, ts, cshape)
    m = 1
    for n in shape:
        m *= n
    c = rows(shape) if rows is not None else coefficient_rows(coeffs, shape)
    if xs != shape or not x.flags.c_contiguous:
        x = np.ascontiguousarray(np.broadcast_to(x, shape + (6,)))
    if ts != shape or not tau.flags.c_contiguous:
        tau = np.ascontiguousarray(np.broadcast_to(tau, shape + (3,)))
    out = np.empty((m, 6))
    bad = np.empty(m, np.bool_)
    kern(x.reshape(m, 6), tau.reshape(m, 3), c[0], c[1], c[2], c[3], h, substeps, tol, out, bad)
    return out.reshape(shape + (6,)), bad.reshape(shape)
