"""Small argument validators shared by the fuzzy subpackage (no fuzzy math here)."""
from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["real", "positive", "check_name"]

RESERVED_NAMES = frozenset({"strict", "backend"})


def real(value, what: str) -> float:
    """Return ``value`` as a finite float, TypeError/ValueError naming ``what``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{what} must be a real number, got {type(value).__name__} {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{what} must be finite, got {v!r}")
    return v


def positive(value, what: str) -> float:
    v = real(value, what)
    if v <= 0.0:
        raise ValueError(f"{what} must be > 0, got {v!r}")
    return v


def check_name(name, what: str) -> str:
    if not isinstance(name, str):
        raise TypeError(f"{what} must be a str, got {type(name).__name__}")
    if not name.isidentifier():
        raise ValueError(f"{what} must be a valid identifier, got {name!r}")
    return name


def universe(value, what: str) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise TypeError(f"{what} must be a (lo, hi) pair, got {value!r}")
    lo = real(value[0], f"{what} lo")
    hi = real(value[1], f"{what} hi")
    if not lo < hi:
        raise ValueError(f"{what} is empty: need lo < hi, got lo={lo!r}, hi={hi!r}")
    return lo, hi
