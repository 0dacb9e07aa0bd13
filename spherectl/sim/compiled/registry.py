"""Registry of numba *twins* of block kernels, keyed by kernel type.

A twin is the compiled (numba) counterpart of a :class:`spherectl.blocks.Kernel`
subclass: the same math, written for one scenario (one row) at a time with
scalar arithmetic on 1-D arrays, so that :func:`~spherectl.sim.compiled.compile_loop`
can fuse a whole loop into one compiled step. Twins are registered here, from
inside :mod:`spherectl.sim.compiled`, so block modules need not know about numba.

Registering a twin for a new kernel (block authors)
---------------------------------------------------
Write module-level ``numba.njit(cache=True)`` functions (they must be importable
by ``module.name``: the generated step imports them) with the signatures::

    output(t, x, u, y, p0, p1, ...)       # write the block outputs into y (1-D)
    update(t, x, u, xn, p0, p1, ...)      # write the next state into xn; return a bool "bad"
    check(x, qdot_max, cos_margin)        # optional health check of x: 0 fine, else a code 1..3

``x``, ``u``, ``y``, ``xn`` are 1-D float64 arrays of the block's states,
inputs, outputs and next states; ``p0, p1, ...`` the parameters returned by
``params(kernel, n)``, in order. A parameter is a :class:`Param`: batched
ones are stacked over the ``n`` scenarios (leading axis ``n``) and the twin
receives row ``r`` (a float for a ``(n,)`` stack, a 1-D array for ``(n, 3)``);
static ones (tables, matrices) are passed whole. Then::

    from spherectl.sim.compiled import Twin, Param, register_twin

    register_twin(MyKernel, Twin(
        functions=lambda k: (my_output, my_update),     # update None for stateless kernels
        params=lambda k, n: [Param(k.gain, tail=(3,))],
    ))

and hold the twin equal to ``MyKernel.output``/``update`` by a test (random
inputs, several parameter sets, batched parameters). A loop with a kernel that
has no twin is not compilable (:class:`NotCompilable`) and runs on NumPy.
Lookup follows the kernel's MRO, so a subclass inherits its base's twin unless
it registers its own (register ``None`` to opt a subclass out).
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Optional

import numpy as np

__all__ = ["Twin", "Param", "NotCompilable", "register_twin", "twin_for", "registered_kernels", "evaluate_twin",
           "law_twin", "law_source"]


class NotCompilable(TypeError):
    """The loop cannot run compiled: a block kernel has no numba twin, numba is missing or disabled.

    ``reason`` says why (also the message).
    """

    def __init__(self, reason, *, missing_twin=False):
        super().__init__(reason)
        self.reason = str(reason)
        #: True when a kernel has no twin at all (the loop then warns as it falls back to NumPy).
        self.missing_twin = bool(missing_twin)


@dataclasses.dataclass(frozen=True)
class Param:
    """One argument of a twin's functions (after ``t, x, u, y``).

    Attributes
    ----------
    value : array_like
        The value. ``"batched"`` parameters are either one scenario's value
        (shape ``tail``) or stacked over scenarios (shape ``(n,) + tail``).
    tail : tuple
        Shape of one scenario's value (batched parameters).
    dtype : numpy dtype
        float64 by default (noise seeds are uint64, counts int64).
    row : {"item", "slice"}
        Batched parameters: pass row ``r`` as ``P[r]`` (a scalar or a 1-D
        array) or as the one-row slice ``P[r:r+1]``.
    kind : {"batched", "static", "scratch"}
        Per-scenario value; a table passed whole; or a work buffer of shape
        ``tail`` allocated once per row (use :meth:`static` / :meth:`scratch`).
    """

    value: Any = None
    tail: tuple = ()
    dtype: Any = np.float64
    row: str = "item"
    kind: str = "batched"

    @classmethod
    def static(cls, value, dtype=np.float64):
        """A table passed whole to every row (not stacked over scenarios)."""
        return cls(value, np.shape(value), dtype, "item", "static")

    @classmethod
    def scratch(cls, shape, dtype=np.float64):
        """A per-row work buffer of the given shape."""
        return cls(None, tuple(shape), dtype, "item", "scratch")

    def array(self, n, what):
        """The value as a C-contiguous array: ``(n,) + tail`` (batched) or as given (static)."""
        a = np.asarray(self.value, dtype=self.dtype)
        if self.kind == "static":
            return np.ascontiguousarray(a)
        tail = tuple(self.tail)
        if a.shape == tail or (a.ndim == len(tail) + 1 and a.shape[1:] == tail and a.shape[0] in (1, n)):
            return np.ascontiguousarray(np.broadcast_to(a, (n,) + tail))
        raise ValueError(f"{what}: parameter of shape {a.shape} is neither {tail} nor stacked over "
                         f"the {n} scenarios, {(n,) + tail}")


@dataclasses.dataclass(frozen=True)
class Twin:
    """The numba twin of a kernel type.

    Attributes
    ----------
    functions : callable
        ``functions(kernel) -> (output, update)``: the njit functions for this
        kernel (``update`` is None for stateless kernels). May depend on
        structural fields (e.g. the switching law picks its function).
    params : callable
        ``params(kernel, n) -> list of Param`` in the order the functions take them.
    check : njit function, optional
        Health check of the block's states (the plant: diverged rate, singularity).
    supported : callable, optional
        ``supported(kernel) -> None or str``: a reason the kernel cannot be compiled.
    """

    functions: Callable
    params: Callable
    check: Optional[Callable] = None
    supported: Optional[Callable] = None


_REGISTRY: dict = {}


def register_twin(kernel_type, twin):
    """Register ``twin`` (a :class:`Twin`, or None to opt out) for ``kernel_type``; returns the twin."""
    if not isinstance(kernel_type, type):
        raise TypeError(f"kernel_type must be a class, got {type(kernel_type).__name__}")
    if twin is not None and not isinstance(twin, Twin):
        raise TypeError(f"twin must be a Twin or None, got {type(twin).__name__}")
    _REGISTRY[kernel_type] = twin
    return twin


def _load_ref(ref, owner):
    """The :class:`Twin` named by a lazy ``"module:name"`` reference (a kernel's ``twin`` attribute)."""
    import importlib

    if isinstance(ref, Twin):
        return ref
    if not isinstance(ref, str) or ref.count(":") != 1:
        raise TypeError(f"{owner.__name__}.twin must be a 'module:name' string or a Twin, got {ref!r}")
    mod, name = ref.split(":")
    try:
        tw = getattr(importlib.import_module(mod), name)
    except (ImportError, AttributeError) as exc:
        raise NotCompilable(f"{owner.__name__}: its twin {ref!r} cannot be loaded ({exc})") from None
    if not isinstance(tw, Twin):
        raise TypeError(f"{owner.__name__}.twin {ref!r} is a {type(tw).__name__}, not a Twin")
    return tw


def _hand_twin(kernel):
    """The registered or declared (``twin = "module:name"``) twin of ``kernel``'s type, or None."""
    for cls in type(kernel).__mro__:
        if cls in _REGISTRY:
            return _REGISTRY[cls] or False
        ref = vars(cls).get("twin")
        if ref is False:  # NumPy only by design (e.g. a user's Python callable): not compilable, no warning
            raise NotCompilable(f"kernel {cls.__name__} runs on NumPy only (it calls Python code)")
        if ref is not None:
            return _load_ref(ref, cls)
    return None


def twin_for(kernel):
    """The :class:`Twin` of ``kernel``: hand-written (registered or declared beside the kernel) or generated.

    A kernel whose ``output``/``update`` come from its declared laws (see
    :meth:`spherectl.blocks.Kernel.is_law_kernel`) gets a twin generated from
    its ports and laws (:func:`law_twin`); otherwise the twin named by the
    kernel type's ``twin`` attribute (``"module:name"``, loaded on first use)
    or registered by :func:`register_twin`, searching the type's MRO.

    Raises
    ------
    NotCompilable
        If there is no twin or the twin refuses this kernel.
    """
    tw = _hand_twin(kernel)
    if tw is None and kernel.is_law_kernel():
        tw = law_twin(kernel)
    if not tw:
        raise NotCompilable(f"kernel {type(kernel).__name__} has no numba twin (neither elementwise laws nor a "
                            "hand-written twin; see spherectl.sim.compiled.registry)", missing_twin=True)
    why = tw.supported(kernel) if tw.supported is not None else None
    if why:
        raise NotCompilable(f"{type(kernel).__name__}: {why}")
    return tw


_LAW_TWINS: dict = {}
_LAW_MODULES: dict = {}


def _law_module(src):
    """Import (writing it to the cache directory first) the generated twin module of ``src``."""
    import hashlib
    import importlib.util
    import os
    import sys

    from .codegen import _IMPORT_LOCK, cache_dir

    h = hashlib.sha1(src.encode()).hexdigest()[:20]
    name = f"spherectl_law_{h}"
    with _IMPORT_LOCK:
        mod = _LAW_MODULES.get(name) or sys.modules.get(name)
        if mod is not None:
            return mod
        path = os.path.join(cache_dir(), name + ".py")
        if not os.path.exists(path):
            tmp = f"{path}.{os.getpid()}.tmp"
            with open(tmp, "w") as f:
                f.write(src)
            os.replace(tmp, path)
        sp = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(sp)
        sys.modules[name] = mod
        sp.loader.exec_module(mod)
        _LAW_MODULES[name] = mod
    return mod


def _sampled_only(kernel):
    if kernel.ports()[1] and not getattr(kernel, "dt", 0.0):
        return "continuous-time state (dt = 0): the compiled step is sampled only"
    return None


def law_source(kernel):
    """``(source, params, axis)``: the generated twin module's text and its parameter arguments.

    Examples
    --------
    >>> from spherectl.controllers import super_twisting
    >>> src, params, axis = law_source(super_twisting(2.0, 5.0, dt=1e-3).kernel)
    >>> params, sorted(axis)
    (['k1', 'k2', 'Kv', 'sigma', 'dt'], ['Kv', 'k1', 'k2', 'sigma'])
    """
    from ..._law import numba_source, parse_law

    ins, sts, outs = kernel.ports()
    out_law = parse_law(kernel.law_function("output"))
    upd_law = parse_law(kernel.law_function("update")) if sts else None
    used = set(out_law.args) | set(upd_law.args if upd_law else ())
    decl = type(kernel).declared
    names = [f for f, sp in decl.items() if not sp.structural] + list(kernel.derived)
    params = [p for p in names if p in used]
    axis = {f for f, sp in decl.items() if sp.axis} | {d for d, a in kernel.derived.items() if a}
    src = numba_source([(p.name, p.size) for p in ins], [(p.name, p.size) for p in sts],
                       [(p.name, p.size) for p in outs], params, axis & set(params), out_law, upd_law)
    return src, params, axis


def law_twin(kernel):
    """The :class:`Twin` generated from ``kernel``'s ports and elementwise laws (cached per structure)."""
    cls = type(kernel)
    key = (cls,) + tuple(getattr(kernel, f) for f, sp in cls.declared.items() if sp.structural)
    tw = _LAW_TWINS.get(key)
    if tw is not None:
        return tw
    try:
        src, params, axis = law_source(kernel)
    except OSError as exc:  # inspect.getsource: a law typed where its text is not kept (python -c, exec)
        raise NotCompilable(f"{cls.__name__}: the source of its law is not available ({exc}); define the kernel "
                            "in a module or a notebook cell", missing_twin=True) from None
    mod = _law_module(src)
    stateful = bool(kernel.ports()[1])

    def values(k, n):
        extra = k.derive()
        return [Param(extra[p] if p in extra else getattr(k, p), tail=(3,) if p in axis else ()) for p in params]

    tw = _LAW_TWINS[key] = Twin(functions=lambda k: (mod.output, mod.update if stateful else None), params=values,
                                supported=_sampled_only)
    return tw


def registered_kernels():
    """Kernel types (imported so far) with a numba twin: declared laws, a ``twin`` reference or a registration.

    Examples
    --------
    >>> import spherectl
    >>> from spherectl.controllers.super_twisting import SuperTwistingKernel
    >>> from spherectl.motor.plant import MotorKernel
    >>> {SuperTwistingKernel, MotorKernel} <= set(registered_kernels())
    True
    """
    from ...blocks import Kernel

    out, todo = [], list(Kernel.__subclasses__())
    while todo:
        cls = todo.pop(0)
        todo.extend(cls.__subclasses__())
        if cls in out or cls.__module__.startswith("spherectl_law_"):
            continue
        reg = next((_REGISTRY[c] for c in cls.__mro__ if c in _REGISTRY), None)
        has_law = "law_output" in dir(cls) or "law_function" in vars(cls)
        if reg or getattr(cls, "twin", None) or (has_law and cls.output is Kernel.output):
            out.append(cls)
    return out


def evaluate_twin(kernel, t, x, u, ny):
    """Evaluate ``kernel``'s twin row by row from Python (for tests of a twin against its kernel).

    Parameters
    ----------
    kernel : Kernel
        Possibly batched over ``N`` scenarios.
    t : float
    x, u : ndarray (N, nstates), (N, ninputs)
    ny : int
        Number of outputs.

    Returns
    -------
    (y, x_next, bad) : ndarray (N, ny), ndarray (N, nstates) or None, bool ndarray (N,)

    Examples
    --------
    >>> import numpy as np
    >>> from spherectl.controllers import sliding_surface
    >>> k = sliding_surface([1.0, 2.0, 3.0]).kernel
    >>> y, _, _ = evaluate_twin(k, 0.0, np.zeros((1, 0)), np.array([[1.0, 1, 1, 0.5, 0, 0]]), 3)
    >>> y.tolist()
    [[1.5, 2.0, 3.0]]
    """
    tw = twin_for(kernel)
    out_fn, upd_fn = tw.functions(kernel)
    x = np.ascontiguousarray(x, float)
    u = np.ascontiguousarray(u, float)
    N = x.shape[0]
    params = list(tw.params(kernel, N))
    arrays = [None if p.kind == "scratch" else p.array(N, type(kernel).__name__) for p in params]
    y = np.empty((N, ny))
    xn = np.empty_like(x) if upd_fn is not None and x.shape[1] else None
    bad = np.zeros(N, bool)
    for r in range(N):
        args = []
        for p, a in zip(params, arrays):
            if p.kind == "scratch":
                args.append(np.zeros(p.tail, p.dtype))
            elif p.kind == "static":
                args.append(a)
            else:
                args.append(a[r:r + 1] if p.row == "slice" else a[r])
        yr = np.zeros(ny)
        out_fn(float(t), x[r], u[r], yr, *args)
        y[r] = yr
        if xn is not None:
            xr = np.zeros(x.shape[1])
            bad[r] = upd_fn(float(t), x[r], u[r], xr, *args)
            xn[r] = xr
    return y, xn, bad
