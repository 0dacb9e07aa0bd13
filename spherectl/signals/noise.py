"""Counter-based (stateless) Gaussian random numbers.

:func:`standard_normal` returns standard normal values that are a pure
function of ``(seed, k, channel)``: there is no generator state to advance.
A noise block therefore gives the same value at the same sample index
whatever order the solver visits times in, whether a scenario is simulated
alone or inside a batch of any size, and however a long run is chunked:
runs are reproducible bit for bit.

Construction (all arithmetic in ``numpy.uint64`` with intended wrap-around)::

    key = mix(seed + G)                    # splitmix64 output for the seed
    ctr = mix(key + k * G)                 # one well-mixed word per sample index
    w_j = mix(ctr + (j + 1) * H)           # j = 0, 1, ... independent words
    u_j = ((w_j >> 11) + 0.5) / 2**53      # uniform on the open interval (0, 1)

where ``mix`` is the splitmix64 finaliser (Steele, Lea & Flood 2014; the
variant of Stafford's "Mix13"), ``G = 0x9E3779B97F4A7C15`` (the golden-ratio
Weyl increment) and ``H = 0xD1B54A32D192ED03``. Channels ``2p`` and ``2p + 1``
are the Box-Muller pair ``r cos(2 pi u_{2p+1})``, ``r sin(2 pi u_{2p+1})``
with ``r = sqrt(-2 log u_{2p})``, so channel ``c`` does not depend on how many
channels are requested. Every ``mix`` is a bijection of the 64-bit words,
and ``k -> key + k G`` is one too (``G`` is odd), so distinct sample indices
never share a counter word within a seed.

This is a simulation-quality generator (statistically sound for Monte-Carlo
disturbance studies, tested for moments, whiteness and normality); it is not
cryptographic.
"""
from __future__ import annotations

import numpy as np

__all__ = ["standard_normal", "as_seed"]

_G = np.uint64(0x9E3779B97F4A7C15)
_H = np.uint64(0xD1B54A32D192ED03)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TWO_M53 = 2.0 ** -53


def _mix(z):
    """splitmix64 finaliser on a uint64 *array* (arrays wrap silently; scalars would warn)."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def as_seed(seed, name="seed"):
    """Validate a seed: non-negative integer(s) below ``2**64``, returned as a uint64 array.

    Raises
    ------
    TypeError
        For floats, booleans, strings or other non-integers.
    ValueError
        For negative seeds.
    """
    if isinstance(seed, (bool, np.bool_, str, bytes)) or seed is None:
        raise TypeError(f"{name} must be a non-negative integer or an integer array, got {type(seed).__name__}")
    try:
        arr = np.asarray(seed)
    except (TypeError, ValueError, OverflowError) as exc:  # pragma: no cover - defensive
        raise TypeError(f"{name} must be a non-negative integer or an integer array: {exc}") from None
    if arr.dtype.kind not in "iu":
        raise TypeError(
            f"{name} must be a non-negative integer (below 2**64) or an integer array, got dtype {arr.dtype}"
        )
    if arr.dtype.kind == "i" and np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0, got {arr.ravel()[arr.ravel() < 0][0]}")
    return arr.astype(np.uint64)


def _as_index(k):
    if isinstance(k, (bool, np.bool_, str, bytes)) or k is None:
        raise TypeError(f"k must be an integer or an integer array, got {type(k).__name__}")
    arr = np.asarray(k)
    if arr.dtype.kind not in "iu":
        raise TypeError(f"k must be an integer or an integer array (sample indices), got dtype {arr.dtype}")
    # negative indices (times before 0) wrap to distinct uint64 words: intended
    return arr.astype(np.int64).astype(np.uint64) if arr.dtype.kind == "i" else arr.astype(np.uint64)


def _normal_u64(seed_u, k_u, n):
    """Core generator on validated uint64 arrays; returns shape ``broadcast(seed, k) + (n,)``."""
    shape = np.broadcast_shapes(seed_u.shape, k_u.shape)
    s = np.atleast_1d(np.broadcast_to(seed_u, shape)).ravel()
    kk = np.atleast_1d(np.broadcast_to(k_u, shape)).ravel()
    m = (n + 1) // 2
    ctr = _mix(_mix(s + _G) + kk * _G)                         # (P,)
    j = np.arange(1, 2 * m + 1, dtype=np.uint64) * _H         # (2m,)
    w = _mix(ctr[:, None] + j[None, :])                        # (P, 2m)
    u = ((w >> _S11).astype(np.float64) + 0.5) * _TWO_M53      # in (0, 1)
    r = np.sqrt(-2.0 * np.log(u[:, 0::2]))
    phi = 2.0 * np.pi * u[:, 1::2]
    z = np.stack([r * np.cos(phi), r * np.sin(phi)], -1).reshape(len(s), 2 * m)[:, :n]
    return z.reshape(shape + (n,))


def standard_normal(seed, k, n=3):
    """Standard normal values that depend only on ``(seed, k, channel)``.

    Parameters
    ----------
    seed : int or array_like of int
        Non-negative seed(s) below ``2**64``; an array (e.g. shape ``(N,)``,
        one seed per scenario) broadcasts against ``k``.
    k : int or array_like of int
        Sample index (indices); negative indices are allowed.
    n : int
        Number of channels (default 3, one per axis).

    Returns
    -------
    ndarray, shape ``np.broadcast_shapes(shape(seed), shape(k)) + (n,)``
        Independent N(0, 1) values. Entry ``[..., c]`` is the same number
        for the same ``(seed, k, c)`` whatever the other entries of the
        arrays are and whatever ``n >= c + 1`` is.

    Examples
    --------
    >>> import numpy as np
    >>> z = standard_normal(7, np.arange(4))
    >>> z.shape
    (4, 3)
    >>> bool(np.array_equal(z[2], standard_normal(7, 2)))
    True
    >>> zb = standard_normal(np.array([7, 8])[:, None], np.arange(4))
    >>> zb.shape, bool(np.array_equal(zb[0], z))
    ((2, 4, 3), True)
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer (number of channels), got {n!r}")
    return _normal_u64(as_seed(seed), _as_index(k), int(n))
