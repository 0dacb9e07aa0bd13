"""Argument handling shared by :class:`MamdaniFIS`, :class:`SugenoFIS` and :class:`LookupFIS`.

Semantics (documented on the classes): inputs are given positionally in
variable order or by keyword (variable name), as scalars or arrays that
broadcast together; NaN/inf raise ValueError; values outside a variable's
universe are clipped to it unless ``strict`` (then ValueError).
"""
from __future__ import annotations

import math

import numpy as np

_NUM = (float, int)


def _check_scalar(name, v, lo, hi, strict):
    if v != v or v in (math.inf, -math.inf):
        raise ValueError(f"input {name!r} is not finite (NaN or inf): {v!r}")
    if v < lo or v > hi:
        if strict:
            raise ValueError(f"input {name!r}={v!r} outside its universe [{lo}, {hi}] (strict=True)")
        return lo if v < lo else hi
    return float(v)


def scalar_args(args, names, ranges, strict):
    """Fast path: all-python-float/int positional inputs -> clipped floats, or None."""
    if len(args) != len(names):
        return None
    out = []
    for a, n, (lo, hi) in zip(args, names, ranges):
        t = type(a)
        if t is not float and t is not int:
            return None
        out.append(_check_scalar(n, a, lo, hi, strict))
    return out


def gather(args, kwargs, names):
    n = len(names)
    if len(args) > n:
        raise TypeError(f"expected at most {n} positional inputs ({', '.join(names)}), got {len(args)}")
    vals = list(args) + [None] * (n - len(args))
    for k, v in kwargs.items():
        if k not in names:
            raise TypeError(f"unknown input {k!r} (inputs: {', '.join(names)})")
        i = names.index(k)
        if i < len(args):
            raise TypeError(f"input {k!r} given both positionally and by keyword")
        vals[i] = v
    missing = [nm for nm, v in zip(names, vals) if v is None]
    if missing:
        raise TypeError(f"missing input(s): {', '.join(missing)}")
    return vals


def prepare(args, kwargs, names, ranges, strict):
    """Return ``(X, shape)``: clipped inputs as a C-contiguous ``(N, n)`` array."""
    n = len(names)
    if not kwargs and len(args) == n:
        fast = _fast_arrays(args, ranges, strict, names)
        if fast is not None:
            return fast
    vals = gather(args, kwargs, names)
    arrs = []
    for nm, v in zip(names, vals):
        a = np.asarray(v)
        if a.dtype.kind not in "iuf":
            raise TypeError(f"input {nm!r} must be real numbers, got {type(v).__name__} of dtype {a.dtype}")
        arrs.append(a)
    try:
        b = np.broadcast_arrays(*arrs)
    except ValueError:
        raise ValueError(f"inputs do not broadcast: shapes {[a.shape for a in arrs]}") from None
    shape = b[0].shape
    X = np.empty((int(np.prod(shape, dtype=np.int64)), len(names)))
    for i, a in enumerate(b):
        X[:, i] = a.reshape(-1)
    if not np.isfinite(X).all():
        bad = [nm for i, nm in enumerate(names) if not np.isfinite(X[:, i]).all()]
        raise ValueError(f"input(s) {', '.join(map(repr, bad))} contain NaN or inf")
    lo = np.array([r[0] for r in ranges])
    hi = np.array([r[1] for r in ranges])
    if strict:
        outside = (X < lo) | (X > hi)
        if outside.any():
            i = int(np.flatnonzero(outside.any(axis=0))[0])
            raise ValueError(
                f"input {names[i]!r} has values outside its universe [{lo[i]}, {hi[i]}] (strict=True)"
            )
    else:
        np.clip(X, lo, hi, out=X)
    return X, shape


def _fast_arrays(args, ranges, strict, names):
    """Common case: float64 ndarrays of one shape (e.g. 3 axes per control call)."""
    a0 = args[0]
    if type(a0) is not np.ndarray or a0.dtype != np.float64:
        return None
    shape = a0.shape
    for a in args[1:]:
        if type(a) is not np.ndarray or a.dtype != np.float64 or a.shape != shape:
            return None
    X = np.empty((a0.size, len(args)))
    for i, a in enumerate(args):
        X[:, i] = a.reshape(-1)
    lo = np.array([r[0] for r in ranges])
    hi = np.array([r[1] for r in ranges])
    Y = np.clip(X, lo, hi)
    if not np.array_equal(Y, X):  # something clipped, or NaN present
        if not np.isfinite(X).all():
            return None  # slow path raises the detailed error
        if strict:
            return None
    return Y, shape
