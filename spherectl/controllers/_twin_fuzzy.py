"""Twin of :class:`spherectl.controllers.fuzzy_equivalent.FuzzyEquivalentKernel`.

``tau_eq_j = k_u_j * fis(clip(k_e_j e_j), clip(k_d_j edot_j))``, inputs clipped to
the FIS input ranges as the FIS does. Two FIS kinds have a compiled path:

* an exact piecewise-linear :class:`~spherectl.fuzzy.MamdaniFIS`: the fuzzy
  package's own numba point kernel (:mod:`spherectl.fuzzy._numba`) is called on
  the packed tables of :class:`~spherectl.fuzzy._numba.NumbaKernel` with
  per-row work buffers (no allocation per call); when the tables carry the grid
  fast path (``grid_point``, bit-identical to the general path), the variant of
  :mod:`._twin_fuzzy_grid` that calls it on fewer arrays;
* a two-input :class:`~spherectl.fuzzy.LookupFIS`: bilinear interpolation with
  the same index arithmetic as ``LookupFIS._interp``.

Other FIS (Sugeno, non-PWL Mamdani, strict FIS that raise on out-of-range
inputs) are not compilable; the loop then runs on NumPy.
"""
from __future__ import annotations

import weakref

import numba
import numpy as np

from spherectl.fuzzy import _numba as fuzzy_numba
from spherectl.fuzzy.lookup import LookupFIS
from spherectl.sim.compiled.registry import NotCompilable, Param, Twin

__all__ = ["fuzzy_mamdani_output", "fuzzy_lookup_output", "lookup2"]

_point = fuzzy_numba._point_general


@numba.njit(cache=True)
def fuzzy_mamdani_output(t, x, u, y, k_e, k_d, k_u, lo, hi, IN, OUT, RUL, ST, P, X,
                         mu, levs, lev, sett, cand, b0, b1, b2, b3, b4):
    # the general path; tables that carry the grid fast path get _twin_fuzzy_grid's variant (_functions)
    for j in range(3):
        X[0, 0] = min(max(k_e[j] * u[j], lo[0]), hi[0])
        X[0, 1] = min(max(k_d[j] * u[3 + j], lo[1]), hi[1])
        y[j] = k_u[j] * _point(X, 0, IN, OUT, RUL, ST, P, mu, levs, lev, sett, cand, b0, b1, b2, b3, b4)


@numba.njit(cache=True, inline="always")
def _locate(x, a, uniform):
    n = a.shape[0]
    if uniform:
        v = (x - a[0]) * ((n - 1) / (a[n - 1] - a[0]))
        k = min(np.int64(v), n - 2)
        k = max(k, 0)
        return k, v - k
    k = np.searchsorted(a, x, side="right") - 1
    k = min(max(k, 0), n - 2)
    return k, (x - a[k]) / (a[k + 1] - a[k])


@numba.njit(cache=True)
def lookup2(x0, x1, a0, a1, flat, uni):
    """Bilinear interpolation of a 2-input :class:`LookupFIS` (``LookupFIS._interp``)."""
    k0, f0 = _locate(x0, a0, uni[0])
    k1, f1 = _locate(x1, a1, uni[1])
    s0 = a1.shape[0]
    base = k0 * s0 + k1
    lo_ = flat[base] + f1 * (flat[base + 1] - flat[base])
    hi_ = flat[base + s0] + f1 * (flat[base + s0 + 1] - flat[base + s0])
    return lo_ + f0 * (hi_ - lo_)


@numba.njit(cache=True)
def fuzzy_lookup_output(t, x, u, y, k_e, k_d, k_u, lo, hi, a0, a1, flat, uni):
    for j in range(3):
        v0 = min(max(k_e[j] * u[j], lo[0]), hi[0])
        v1 = min(max(k_d[j] * u[3 + j], lo[1]), hi[1])
        y[j] = k_u[j] * lookup2(v0, v1, a0, a1, flat, uni)


def _ranges(fis):
    (l0, h0), (l1, h1) = fis.input_ranges
    return np.array([l0, l1], float), np.array([h0, h1], float)


_TABLES = weakref.WeakKeyDictionary()  # FIS -> packed tables (FIS are immutable after construction, issue 13)


def _mamdani_tables(fis):
    """Packed tables of an exact-PWL Mamdani FIS, via the fuzzy package's numba kernel."""
    try:
        return _TABLES[fis]
    except (KeyError, TypeError):
        pass
    try:
        tables = fuzzy_numba.NumbaKernel(fis).tables
    except Exception as exc:  # the FIS internals changed or the system is not exact PWL
        raise NotCompilable(f"FIS {type(fis).__name__} has no packed numba tables: {exc}") from None
    try:
        _TABLES[fis] = tables
    except TypeError:  # pragma: no cover - an unhashable or non-weakrefable FIS: no caching
        pass
    return tables


def _kind(fis):
    from spherectl.fuzzy.inference import MamdaniFIS

    if getattr(fis, "strict", False):
        return None, "strict FIS (raises on out-of-range inputs; the compiled step clips)"
    try:
        if len(fis.input_ranges) != 2:
            return None, "the FIS must have two inputs"
    except (AttributeError, TypeError):
        return None, f"{type(fis).__name__} is not a spherectl FIS"
    if isinstance(fis, LookupFIS):
        return "lookup", None
    if isinstance(fis, MamdaniFIS) and getattr(fis, "exact", False) and getattr(getattr(fis, "_tin", None), "pwl", False):
        return "mamdani", None
    return None, f"{type(fis).__name__} has no compiled path (exact-PWL Mamdani or LookupFIS only)"


def _supported(k):
    return _kind(k.fis)[1]


def _functions(k):
    kind = _kind(k.fis)[0]
    if kind == "lookup":
        return fuzzy_lookup_output, None
    if fuzzy_numba.has_grid(_mamdani_tables(k.fis)[4]):  # the same function on fewer arrays (_twin_fuzzy_grid)
        from . import _twin_fuzzy_grid

        return _twin_fuzzy_grid.fuzzy_mamdani_output, None
    return fuzzy_mamdani_output, None


def _params(k, n):
    lo, hi = _ranges(k.fis)
    head = [Param(k.k_e, tail=(3,)), Param(k.k_d, tail=(3,)), Param(k.k_u, tail=(3,)), Param.static(lo),
            Param.static(hi)]
    fis = k.fis
    if _kind(fis)[0] == "lookup":
        a0, a1 = (np.asarray(a, float) for a in fis.axes)
        flat = np.ascontiguousarray(np.asarray(fis.values, float)).ravel()
        uni = np.array([bool(np.allclose(np.diff(a), a[1] - a[0], rtol=1e-12, atol=0)) for a in (a0, a1)])
        return head + [Param.static(a0), Param.static(a1), Param.static(flat), Param.static(uni, np.bool_)]
    IN, OUT, RUL, ST, P = _mamdani_tables(fis)
    Ti, nsets, C = int(P[1]), int(P[17]), int(P[18])
    bufs = [Param.scratch((1, 2)), Param.scratch((Ti,)), Param.scratch((nsets,)), Param.scratch((nsets,)),
            Param.scratch((nsets,), np.int64)] + [Param.scratch((C,)) for _ in range(6)]
    return head + [Param.static(a) for a in (IN, OUT, RUL, ST, P)] + bufs


TWIN_FUZZY_EQUIVALENT = Twin(functions=_functions, params=_params, supported=_supported)
