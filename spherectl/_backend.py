"""The one backend switch of spherectl: which compiled paths run.

``"auto"`` (default): numba when importable, else NumPy; ``"numpy"``: always
the NumPy reference paths; ``"numba"``: require numba (``ImportError``
otherwise). Set it with :func:`set_backend`, the :func:`backend` context
manager, or the environment variable ``SPHERECTL_BACKEND`` (read at import).
Every compiled path (plant step, fuzzy inference, streaming metrics, the
compiled loop step) asks :func:`use_numba` at call time, so one switch moves
them all. numba is an optional dependency (``pip install spherectl[fast]``).

Examples
--------
>>> import spherectl as sc
>>> with sc.sim.backend("numpy"):
...     sc.sim.get_backend()
'numpy'
"""
from __future__ import annotations

from typing import Any

import contextlib
import os

__all__ = ["BACKENDS", "set_backend", "get_backend", "backend", "numba_available", "use_numba"]

BACKENDS = ("auto", "numpy", "numba")

_state: dict[str, Any] = {"backend": "auto", "numba": None, "kernel": None}


def _check(name):
    if name not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {name!r}")
    return name


def numba_available():
    """Whether numba can be imported (checked once)."""
    if _state["numba"] is None:
        try:
            import numba  # noqa: F401
        except Exception:  # pragma: no cover - depends on the environment
            _state["numba"] = False
        else:
            _state["numba"] = True
    return _state["numba"]


def set_backend(name: str) -> str:
    """Select the backend of every compiled path: ``"auto"``, ``"numpy"`` or ``"numba"``; returns the previous one."""
    _check(name)
    if name == "numba" and not numba_available():
        raise ImportError("backend 'numba' needs numba: pip install spherectl[fast] (or pip install numba)")
    old = _state["backend"]
    _state["backend"] = name
    return old


def get_backend():
    """The selected backend name (``"auto"``, ``"numpy"`` or ``"numba"``)."""
    return _state["backend"]


@contextlib.contextmanager
def backend(name):
    """Context manager selecting a backend temporarily: ``with backend("numpy"): ...``."""
    old = set_backend(name)
    try:
        yield
    finally:
        _state["backend"] = old


def use_numba():
    """True when compiled (numba) kernels should run, under the selected backend."""
    b = _state["backend"]
    return b == "numba" or (b == "auto" and numba_available())


_env = os.environ.get("SPHERECTL_BACKEND", "").strip().lower()
if _env:
    _state["backend"] = _check(_env)
