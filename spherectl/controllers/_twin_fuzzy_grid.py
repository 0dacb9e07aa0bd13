"""The compiled step's fuzzy equivalent for a FIS on the grid fast path of :mod:`spherectl.fuzzy._numba`.

Same name, arguments and results (bit for bit) as
:func:`spherectl.controllers._twin_fuzzy.fuzzy_mamdani_output`, of which it is the variant that
:data:`~spherectl.controllers._twin_fuzzy.TWIN_FUZZY_EQUIVALENT` picks when the packed tables carry the
grid fast path (the paper's Table 1 FIS): it reads only ``P`` and the ``cand`` buffer. In numba every
array argument a function uses costs a reference-count increment and decrement per call (about 10 ns
each), even when only a branch not taken uses it; the arguments this variant leaves unused cost
nothing, about 10 of the step's 25 argument arrays. Its name is the general twin's, so the C export
(which finds a twin's C function by its name when the module has none listed) uses the same C
kernel, ``sc_fuzzy_mamdani_output``, which computes the same function.
"""
from __future__ import annotations

import numba

from spherectl.fuzzy import _numba as fuzzy_numba

__all__ = ["fuzzy_mamdani_output"]

_grid_point = fuzzy_numba.grid_point


@numba.njit(cache=True)
def fuzzy_mamdani_output(t, x, u, y, k_e, k_d, k_u, lo, hi, IN, OUT, RUL, ST, P, X,
                         mu, levs, lev, sett, cand, b0, b1, b2, b3, b4):
    for j in range(3):
        v0 = min(max(k_e[j] * u[j], lo[0]), hi[0])
        v1 = min(max(k_d[j] * u[3 + j], lo[1]), hi[1])
        y[j] = k_u[j] * _grid_point(v0, v1, P, cand)
