"""Small argument validators shared by the fuzzy subpackage (no fuzzy math here)."""
from __future__ import annotations

from .._validation import check_finite_scalar as real  # noqa: F401  (one scalar validator project-wide)
from .._validation import check_positive as positive  # noqa: F401

__all__ = ["real", "positive", "check_name", "universe"]

RESERVED_NAMES = frozenset({"strict", "backend"})


def check_name(name, what: str) -> str:
    if not isinstance(name, str):
        raise TypeError(f"{what} must be a str, got {type(name).__name__}")
    if not name.isidentifier():
        raise ValueError(f"{what} must be a valid identifier, got {name!r}")
    return name


def universe(value, what: str, *, allow_point: bool = False) -> tuple[float, float]:
    """A ``(lo, hi)`` pair with ``lo < hi`` (``lo <= hi`` with ``allow_point``: a Sugeno output's range)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise TypeError(f"{what} must be a (lo, hi) pair, got {value!r}")
    lo = real(value[0], f"{what} lo")
    hi = real(value[1], f"{what} hi")
    if allow_point and lo == hi:
        return lo, hi
    if not lo < hi:
        raise ValueError(f"{what} is empty: need lo < hi, got lo={lo!r}, hi={hi!r}")
    return lo, hi
