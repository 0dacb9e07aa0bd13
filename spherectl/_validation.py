"""Argument checking shared by every public entry point.

Each helper raises a ``TypeError`` or ``ValueError`` whose message names the
argument and says what is allowed, so errors surface at the user's edge and
not as NaN deep inside a kernel.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from typing import Any

import functools
import numbers

import numpy as np

__all__ = [
    "as_float_array",
    "as_vec3",
    "check_positive",
    "check_nonnegative",
    "check_finite_scalar",
    "check_dt",
    "check_count",
    "check_limit",
    "check_name",
    "finite_output",
    "SingularOrientationError",
    "SimulationError",
    "check_field",
    "as_field",
    "FIELD_RULES",
]


class SingularOrientationError(ValueError):
    """Raised when an orientation is too close to the Euler singularity.

    The X-Y-Z Euler representation used throughout spherectl is singular at
    ``beta = +-pi/2``, where the first and third rotation axes align
    (gimbal lock).  Kernels that would divide by
    ``cos(beta)`` raise this error instead of returning ``inf``/``NaN``.
    """


def _has_bool_or_complex(value):
    """True if a nested list/tuple/object array holds a bool or complex entry (numpy would cast it to float)."""
    if isinstance(value, (bool, np.bool_, complex, np.complexfloating)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "bc" or (value.dtype.kind == "O" and any(map(_has_bool_or_complex, value.ravel())))
    if isinstance(value, (list, tuple)):
        return any(map(_has_bool_or_complex, value))
    return False


def as_float_array(value: Any, name: str, *, shape_tail: tuple[int, ...] | None = None,
                   allow_nonfinite: bool = False) -> np.ndarray:
    """Return ``value`` as a float ndarray, checking type, trailing shape and finiteness.

    Parameters
    ----------
    value : array_like
        The user's value.
    name : str
        Argument name used in error messages.
    shape_tail : tuple of int, optional
        Required trailing shape, e.g. ``(3,)`` for ``(..., 3)`` arrays.
    allow_nonfinite : bool
        Accept NaN/inf (default False).
    """
    if isinstance(value, (str, bytes, bool, np.bool_)) or value is None:
        raise TypeError(f"{name} must be a real number or array of real numbers, got {type(value).__name__}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise TypeError(f"{name} must be a real number or array of real numbers: {exc}") from None
    if raw.dtype.kind in "bcUSVMm":
        what = {"b": "booleans", "c": "complex numbers (the imaginary part would be lost)"}.get(
            raw.dtype.kind, f"dtype {raw.dtype}")
        raise TypeError(f"{name} must be a real number or array of real numbers, got {what}")
    try:
        with np.errstate(over="raise", invalid="raise"):
            arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError, OverflowError, FloatingPointError) as exc:
        raise TypeError(f"{name} must be a real number or array of real numbers: {exc}") from None
    if (raw.dtype.kind == "O" or isinstance(value, (list, tuple))) and _has_bool_or_complex(value):
        raise TypeError(f"{name} must be a real number or array of real numbers, got booleans or complex "
                        "numbers among the entries")
    if shape_tail is not None:
        k = len(shape_tail)
        if arr.ndim < k or tuple(arr.shape[arr.ndim - k:]) != tuple(shape_tail):
            raise ValueError(
                f"{name} must have shape (..., {', '.join(map(str, shape_tail))}), got shape {arr.shape}"
            )
    if not allow_nonfinite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return arr


def as_vec3(value: Any, name: str, *, positive: bool = False, nonnegative: bool = False) -> np.ndarray:
    """Broadcast a scalar or length-3 value to a float array of shape ``(3,)``.

    Per-axis gains are stored this way so they broadcast against ``(..., 3)``
    signals and batch stacks alike.
    """
    arr = as_float_array(value, name)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    elif arr.shape != (3,):
        raise ValueError(f"{name} must be a scalar or have 3 entries (one per axis), got shape {arr.shape}")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 on every axis, got {arr.tolist()}")
    if nonnegative and np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0 on every axis, got {arr.tolist()}")
    return arr.copy()


def check_finite_scalar(value: Any, name: str) -> float:
    """Return ``value`` as a Python float, refusing non-numbers and NaN/inf."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    try:
        v = float(value)
    except OverflowError:  # a Python int beyond the float range
        raise ValueError(f"{name} must be finite, got {value!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def check_positive(value: Any, name: str) -> float:
    """Return ``value`` as a float, requiring ``value > 0``."""
    v = check_finite_scalar(value, name)
    if v <= 0:
        raise ValueError(f"{name} must be > 0, got {v}")
    return v


def check_nonnegative(value: Any, name: str) -> float:
    """Return ``value`` as a float, requiring ``value >= 0``."""
    v = check_finite_scalar(value, name)
    if v < 0:
        raise ValueError(f"{name} must be >= 0, got {v}")
    return v


def check_dt(dt: Any, name: str = "dt") -> float:
    """Return a sample time as a float: ``0`` (continuous time) or a positive finite number of seconds.

    The one ``dt`` check of every block constructor (:func:`spherectl.blocks.make_block`,
    :func:`spherectl.spherical_motor`, references, disturbances, actuators).

    Raises
    ------
    TypeError
        For a non-number (``"0.001"``, ``None``) or a bool (python-control reads
        ``dt=True`` as "discrete, unspecified period", which no spherectl kernel can step).
    ValueError
        For a negative, NaN or infinite value.

    Examples
    --------
    >>> check_dt(1e-3)
    0.001
    >>> check_dt(True)
    Traceback (most recent call last):
    ...
    TypeError: dt must be 0 (continuous) or a positive sample time in seconds, got True
    """
    if isinstance(dt, (bool, np.bool_)) or not isinstance(dt, (numbers.Real, np.integer, np.floating)):
        raise TypeError(f"{name} must be 0 (continuous) or a positive sample time in seconds, got {dt!r}")
    try:
        v = float(dt)
    except OverflowError:
        v = float("inf")
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be 0 (continuous) or a positive finite sample time in seconds, got {dt!r}")
    return v


def check_count(value, name, *, minimum=1):
    """Return ``value`` as a Python int ``>= minimum``, refusing bools, fractions and strings.

    Examples
    --------
    >>> check_count(3, "n")
    3
    >>> check_count(0, "n")
    Traceback (most recent call last):
    ...
    ValueError: n must be an integer >= 1, got 0
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)
        else:
            raise TypeError(f"{name} must be an integer >= {minimum}, got {value!r}")
    value = int(value)
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    return value


def check_limit(value, name):
    """A per-axis limit of shape ``(3,)``: each entry ``> 0``; ``inf`` means "no limit on that axis".

    NaN and ``-inf`` are refused (they are not "no limit"): a scalar applies to
    every axis, ``[0.01, inf, 0.01]`` limits axes 0 and 2 only.

    Examples
    --------
    >>> check_limit([0.01, float("inf"), 0.02], "u_max").tolist()
    [0.01, inf, 0.02]
    """
    arr = as_float_array(value, name, allow_nonfinite=True)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    elif arr.shape != (3,):
        raise ValueError(f"{name} must be a scalar or have 3 entries (one per axis), got shape {arr.shape}")
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 on every axis (inf: no limit on that axis), got {arr.tolist()}")
    return arr.copy()


def finite_output(func):
    """Decorate a public numeric function: compute quietly, refuse a non-finite result.

    Finite but extreme arguments (``qdot = 1e200``, ``Ia = 1e-300``) can
    overflow float64 inside a kernel; the wrapped function then raises a
    ``ValueError`` naming itself instead of returning ``inf``/``NaN`` (or
    emitting numpy's ``RuntimeWarning``).
    """
    @functools.wraps(func)
    def checked(*args, **kwargs):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            out = func(*args, **kwargs)
        if not np.all(np.isfinite(out)):
            raise ValueError(f"{func.__name__}: the result overflows float64 (inf/NaN) for these arguments; "
                             "their magnitudes are too large (or divisors such as inertias too small) for it")
        return out

    return checked


def check_name(name, what="name"):
    """Return a block or signal name: a non-empty ``str`` without ``.`` (python-control's ``block.signal`` separator).

    Examples
    --------
    >>> check_name("motor")
    'motor'
    >>> check_name(3.0)
    Traceback (most recent call last):
    ...
    TypeError: name must be a non-empty string, got 3.0
    """
    if not isinstance(name, str) or not name:
        raise TypeError(f"{what} must be a non-empty string, got {name!r}")
    if "." in name:
        raise ValueError(f"{what} must not contain '.' (python-control addresses signals as 'block.signal'), "
                         f"got {name!r}")
    return name
class SimulationError(RuntimeError):
    """A simulation met a numerical failure (divergence, a non-finite signal, the Euler singularity).

    Raised where the failure arises, by :func:`spherectl.simulate` (unless
    ``on_fail="return"``) and by sampled blocks fed non-finite inputs. The
    message names the time, the block and the signal; the same facts are kept
    as attributes.

    Attributes
    ----------
    t : float or None
        Simulation time of the failure (s).
    block : str or None
        Name of the block at fault.
    signal : str or None
        Label of the state or signal at fault.
    reason : str
        Short reason (``"non-finite state"``, ``"qdot limit"``, ``"singular"``, ...).
    """

    def __init__(self, message, *, t=None, block=None, signal=None, reason=""):
        super().__init__(message)
        self.t, self.block, self.signal, self.reason = t, block, signal, reason


#: Field rules understood by :func:`check_field` (and kernels' ``constraints`` tables).
FIELD_RULES = ("finite", "positive", "nonnegative", "positive_inf", "dt")


def check_field(value, name, rule):
    """Check an array-valued parameter (possibly stacked over a batch) against ``rule``.

    ``rule`` is one of :data:`FIELD_RULES`: ``"finite"`` (no NaN/inf),
    ``"positive"`` (finite and > 0), ``"nonnegative"`` (finite and >= 0),
    ``"positive_inf"`` (> 0, ``+inf`` allowed: a limit that may be absent). Returns the value as a
    float array; raises a ``ValueError`` naming ``name``.

    Examples
    --------
    >>> check_field([1.0, 2.0], "lam", "positive").tolist()
    [1.0, 2.0]
    >>> check_field([1.0, -2.0], "switching.K", "nonnegative")
    Traceback (most recent call last):
    ...
    ValueError: switching.K must be >= 0 (finite), got -2.0
    """
    if rule not in FIELD_RULES:
        raise ValueError(f"unknown field rule {rule!r}; allowed {FIELD_RULES}")
    arr = as_float_array(value, name, allow_nonfinite=True)
    bad = ~np.isfinite(arr)
    if rule == "positive":
        bad |= ~(arr > 0)
        what = "> 0 (finite)"
    elif rule == "nonnegative":
        bad |= ~(arr >= 0)
        what = ">= 0 (finite)"
    elif rule == "positive_inf":
        bad = ~(arr > 0)
        what = "> 0 (inf for no limit)"
    elif rule == "dt":
        bad |= ~(arr >= 0)
        what = "0 (continuous) or a positive finite sample time in seconds"
    else:
        what = "finite"
    if np.any(bad):
        first = arr[bad].flat[0]
        raise ValueError(f"{name} must be {what}, got {first!r}")
    return arr


def check_flag(value, name):
    """Return a yes/no argument as a ``bool``; only ``True``/``False`` (or NumPy bools) are accepted.

    A string such as ``"no"`` is truthy in Python, so taking ``bool(value)``
    would silently turn it into ``True``.

    Examples
    --------
    >>> check_flag(False, "keep")
    False
    >>> check_flag("no", "disturbance")
    Traceback (most recent call last):
    ...
    TypeError: disturbance must be True or False, got 'no'
    """
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def as_field(value, name, rule=None, *, axis=False):
    """A declared kernel field's value, coerced and checked (see :func:`spherectl.blocks.param`).

    ``axis``: per-axis, a scalar becomes shape ``(3,)`` and a stack keeps its
    ``(..., 3)`` shape; otherwise a 0-d value becomes a Python ``float`` and a
    stack over a batch stays an array. ``rule`` (one of :data:`FIELD_RULES`)
    is checked on every entry; with no rule a non-axis value is returned unchanged.

    Examples
    --------
    >>> as_field(2.0, "k", "positive", axis=True).tolist()
    [2.0, 2.0, 2.0]
    >>> as_field([[1.0, 2.0, 3.0], [1.0, 1.0, 1.0]], "k", "positive", axis=True).shape
    (2, 3)
    >>> as_field(-1e-3, "dt", "dt")
    Traceback (most recent call last):
    ...
    ValueError: dt must be 0 (continuous) or a positive finite sample time in seconds, got -0.001
    """
    if not axis and rule is None:
        return value
    if rule == "dt" and np.ndim(value) == 0 and isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be 0 (continuous) or a positive sample time in seconds, got {value!r}")
    arr = check_field(value, name, rule) if rule is not None else as_float_array(value, name, allow_nonfinite=True)
    if axis:
        if arr.ndim == 0:
            return np.full(3, float(arr))
        if arr.shape[-1] != 3:
            raise ValueError(f"{name} must be a scalar or have 3 entries (one per axis), got shape {arr.shape}")
        return np.array(arr, dtype=float)
    return float(arr) if arr.ndim == 0 else np.array(arr, dtype=float)


def check_health_limits(qdot_max, cos_margin):
    """Validated ``(qdot_max, cos_margin)`` of a plant's health check: ``qdot_max > 0`` (``inf``: no limit),
    ``0 <= cos_margin < 1``.

    Examples
    --------
    >>> check_health_limits(1e3, 0.01)
    (1000.0, 0.01)
    >>> check_health_limits(1e3, 1.0)
    Traceback (most recent call last):
    ...
    ValueError: cos_margin must be in [0, 1), got 1.0
    """
    for v, name in ((qdot_max, "qdot_max"), (cos_margin, "cos_margin")):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise TypeError(f"{name} must be a real number, got {type(v).__name__}")
    qdot_max, cos_margin = float(qdot_max), float(cos_margin)
    if not qdot_max > 0:
        raise ValueError(f"qdot_max must be > 0 rad/s (inf for no limit), got {qdot_max}")
    if not 0 <= cos_margin < 1:
        raise ValueError(f"cos_margin must be in [0, 1), got {cos_margin}")
    return qdot_max, cos_margin
