"""The loop step's generic parts, compiled once (numba, cached): what every generated step does the same way.

The generated step (:mod:`.codegen`) calls these instead of spelling the loops out: its own text is then
only what its structure decides (the blocks' calls and their wiring), which is what numba types and lowers
anew for each loop structure. The arithmetic is unchanged (copies, checks and records, in the same
order). The streaming-metric sample stays spelled out in the step: a call that takes its eight arrays
costs a reference-count pair per array and step (measured: +95 ns per row-step, +70 % on smc-bl).
"""
from __future__ import annotations

import numba
import numpy as np

__all__ = ["empty1", "zeros1", "empty2", "zeros2", "zeros3", "load_row", "store_row", "copy", "nonfinite", "record", "record_state", "fail_fill"]

_jit = numba.njit(cache=True, nogil=True)


# Array creation: numba compiles its own implementation of np.empty / np.zeros for each signature once per
# process (it is not cached on disk); made here, in cached kernels, a first structure does not pay for it.

@_jit
def empty1(n):
    """``np.empty(n)`` (float64)."""
    return np.empty(n)


@_jit
def zeros1(n):
    """``np.zeros(n)`` (float64)."""
    return np.zeros(n)


@_jit
def empty2(n0, n1):
    """``np.empty((n0, n1))`` (float64)."""
    return np.empty((n0, n1))


@_jit
def zeros2(n0, n1):
    """``np.zeros((n0, n1))`` (float64)."""
    return np.zeros((n0, n1))


@_jit
def zeros3(n0, n1, n2):
    """``np.zeros((n0, n1, n2))`` (float64)."""
    return np.zeros((n0, n1, n2))


@_jit
def load_row(x, r, xr):
    """``xr[:] = x[r]``."""
    for i in range(xr.shape[0]):
        xr[i] = x[r, i]


@_jit
def store_row(x, r, xr):
    """``x[r] = xr``."""
    for i in range(xr.shape[0]):
        x[r, i] = xr[i]


@_jit
def copy(dst, src):
    """``dst[:] = src``."""
    for i in range(dst.shape[0]):
        dst[i] = src[i]


@_jit
def nonfinite(v):
    """Whether any element of ``v`` is NaN or infinite."""
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            return True
    return False


@_jit
def record(Yrec, r, j, Y, cols):
    """``Yrec[r, j] = Y[cols]``."""
    for q in range(cols.shape[0]):
        Yrec[r, j, q] = Y[cols[q]]


@_jit
def record_state(Xrec, r, j, xr):
    """``Xrec[r, j] = xr``."""
    for i in range(xr.shape[0]):
        Xrec[r, j, i] = xr[i]


@_jit
def fail_fill(Yrec, Xrec, r, kf, rx):
    """NaN in the records of row ``r`` from step ``kf`` of the block on (a failed row)."""
    for jj in range(kf, Yrec.shape[1]):
        for q in range(Yrec.shape[2]):
            Yrec[r, jj, q] = np.nan
        if rx:
            for i in range(Xrec.shape[2]):
                Xrec[r, jj, i] = np.nan
