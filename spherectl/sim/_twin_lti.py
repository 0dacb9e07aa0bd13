"""Twin of the fused path's view of ``control.StateSpace`` blocks (:class:`spherectl.sim.fused._LTIKernel`).

Sampled loops only: ``x[k+1] = A x + B u``, ``y = C x + D u`` (matrices passed whole).
"""
from __future__ import annotations

import numba

from spherectl.sim.compiled.registry import Param, Twin

__all__ = ["lti_output", "lti_update"]


@numba.njit(cache=True)
def _affine(M, a, N, b, out):
    """``out = M a + N b`` (each product summed in index order, then added)."""
    for i in range(M.shape[0]):
        acc = 0.0
        for j in range(M.shape[1]):
            acc += M[i, j] * a[j]
        acc2 = 0.0
        for j in range(N.shape[1]):
            acc2 += N[i, j] * b[j]
        out[i] = acc + acc2


@numba.njit(cache=True)
def lti_output(t, x, u, y, A, B, C, D):
    _affine(C, x, D, u, y)


@numba.njit(cache=True)
def lti_update(t, x, u, xn, A, B, C, D):
    _affine(A, x, B, u, xn)
    return False


TWIN_LTI = Twin(
    functions=lambda k: (lti_output, lti_update if k.nstates else None),
    params=lambda k, n: [Param.static(k.A), Param.static(k.B), Param.static(k.C), Param.static(k.D)])
