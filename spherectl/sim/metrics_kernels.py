"""numba kernels of the streaming metrics (:mod:`spherectl.sim.metrics_stream`), per row.

One row's metric state is a flat float64 vector (layout :func:`row_layout`),
so the compiled loop step (:mod:`spherectl.sim.compiled.codegen`) updates it
inside its row loop, sample by sample, with :func:`sample`, and adds the
row's high-frequency DFT terms of a time block with :func:`dft` from a tile of
weights shared by every row (:func:`tile`). The same functions serve
:meth:`StreamingMetrics.update_block` outside the compiled step. The
arithmetic is :meth:`StreamingMetrics.update`'s, element by element, in the
same order (bit for bit).

Imported only when numba is installed.
"""
from __future__ import annotations

import numba
import numpy as np

__all__ = ["FIELDS", "SCALARS", "row_width", "sample", "dft", "dft_rows", "tile", "gather", "block"]

from .metrics_layout import ROW_FIELDS as FIELDS, ROW_SCALARS as SCALARS  # noqa: E402

# the offsets written out in sample() (field i at i * C, scalar i at NFIELD * C + i)
assert FIELDS[7:12] == ("p_ae", "p_e2", "p_te", "p_tau2", "p_tau") and SCALARS[3:] == ("has_prev", "has_shift")
NFIELD, NSCALAR = len(FIELDS), len(SCALARS)


def row_width(C):
    """Length of one row's state vector for ``C`` channels."""
    return NFIELD * C + NSCALAR


_jit = numba.njit(cache=True, nogil=True)


@_jit
def sample(s, e, tau, C, t, k, origin, hf, d):
    """Add sample ``k`` (``e``, ``tau``: ``C`` values) to the row state ``s``; ``d[:C]`` gets the HF signal."""
    base = NFIELD * C
    hp = s[base + 3] != 0.0
    h = 0.5 * (t[k] - t[k - 1]) if hp else 0.0
    dto = t[k] - origin
    ne2 = 0.0
    for c in range(C):
        ne2 += e[c] * e[c]
    first = hf and s[base + 4] == 0.0
    for c in range(C):
        ec = e[c]
        tc = tau[c]
        ae = abs(ec)
        e2 = ec * ec
        tau2 = tc * tc
        te = ae * dto
        if hp:
            s[c] += (s[7 * C + c] + ae) * h
            s[C + c] += (s[8 * C + c] + e2) * h
            s[2 * C + c] += (s[9 * C + c] + te) * h
            s[3 * C + c] += (s[10 * C + c] + tau2) * h
            s[4 * C + c] += abs(tc - s[11 * C + c])
        m = s[5 * C + c]
        s[5 * C + c] = ae if (ae != ae or ae > m) else m
        at = abs(tc)
        m = s[6 * C + c]
        s[6 * C + c] = at if (at != at or at > m) else m
        s[7 * C + c] = ae
        s[8 * C + c] = e2
        s[9 * C + c] = te
        s[10 * C + c] = tau2
        s[11 * C + c] = tc
        if hf:
            if first:
                s[12 * C + c] = tc
            dd = tc - s[12 * C + c]
            s[13 * C + c] += dd
            s[14 * C + c] += dd * dd
            d[c] = dd
    if hp:
        s[base] += (s[base + 1] + ne2) * h
    s[base + 1] = ne2
    sq = np.sqrt(ne2)
    m = s[base + 2]
    s[base + 2] = sq if (sq != sq or sq > m) else m
    s[base + 3] = 1.0
    if hf:
        s[base + 4] = 1.0


@_jit
def dft(X, W, D, j0, j1):
    """``X[c, m] += W[j, m] D[j, c]`` for ``j = j0 .. j1 - 1`` in that order (one row; ``X``: ``(C, 2M)``).

    Four samples per pass over ``X`` (``((X + a0) + a1) + a2) + a3``: the sequential order, bit for bit,
    with a quarter of the loads and stores of ``X``); vectorised over ``m``.
    """
    C = X.shape[0]
    M2 = X.shape[1]
    j = j0
    while j + 4 <= j1:
        for c in range(C):
            d0 = D[j, c]
            d1 = D[j + 1, c]
            d2 = D[j + 2, c]
            d3 = D[j + 3, c]
            for m in range(M2):
                X[c, m] = (((X[c, m] + W[j, m] * d0) + W[j + 1, m] * d1) + W[j + 2, m] * d2) + W[j + 3, m] * d3
        j += 4
    while j < j1:
        for c in range(C):
            dc = D[j, c]
            for m in range(M2):
                X[c, m] += W[j, m] * dc
        j += 1


@_jit
def tile(cos_tab, sin_tab, b0, M, n, kk0, nb, W):
    """Weights ``W[j] = cos, sin(2 pi (b0 + m) (kk0 + j) / n)``, ``m < M``, from tables of ``cos, sin(2 pi i / n)``.

    The phase index ``(b0 + m) (kk0 + j) mod n`` is exact integer arithmetic (as
    :meth:`StreamingMetrics._flush` reduces it) and advances by ``kk0 + j`` per bin.
    """
    for j in range(nb):
        kk = (kk0 + j) % n
        idx = (b0 * kk) % n
        for m in range(M):
            W[j, m] = cos_tab[idx]
            W[j, M + m] = sin_tab[idx]
            idx += kk
            if idx >= n:
                idx -= n


@_jit
def block(E, TAU, t, k0, origin, hf, S, X, W):
    """Samples ``k0`` to ``k0 + nb - 1`` of every row: ``E``, ``TAU`` ``(R, nb, C)`` (any strides), state ``S``
    ``(R, width)``, DFT accumulators ``X`` ``(R, C, 2M)`` with the block's weights ``W`` ``(nb, 2M)``."""
    R, nb, C = E.shape
    for r in range(R):
        D = np.empty((nb, C))
        s = S[r]
        for j in range(nb):
            sample(s, E[r, j], TAU[r, j], C, t, k0 + j, origin, hf, D[j])
        if hf:
            dft(X[r], W, D, 0, nb)


@_jit
def dft_rows(X, W, D):
    """:func:`dft` of every row: ``X`` ``(R, C, 2M)``, ``W`` ``(nb, 2M)``, ``D`` ``(nb, R, C)``."""
    for r in range(X.shape[0]):
        dft(X[r], W, D[:, r], 0, D.shape[0])


@_jit
def gather(X, cos_tab, sin_tab, b0, kk, d):
    """One sample's DFT terms, weights read from the tables (the values of :func:`tile`, same order):
    ``X[c, m] += cos(2 pi (b0 + m) kk / n) d[c]``, ``X[c, M + m] += sin(...) d[c]``."""
    C = X.shape[0]
    M = X.shape[1] // 2
    n = cos_tab.shape[0]
    kk = kk % n
    idx = (b0 * kk) % n
    for m in range(M):
        cw = cos_tab[idx]
        sw = sin_tab[idx]
        for c in range(C):
            X[c, m] += cw * d[c]
            X[c, M + m] += sw * d[c]
        idx += kk
        if idx >= n:
            idx -= n
