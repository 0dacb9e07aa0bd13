"""Content fingerprints of loops: what a stored study result was computed *for*.

A study chunk written by :func:`~spherectl.sim.studies.run_study` is reused
on a rerun only if it was computed for the same loop, so the fingerprint has
to change whenever any number that reaches the simulation changes, and stay
the same for an equal loop rebuilt in another process. :func:`loop_fingerprint`
hashes

* the wiring: every block's name, kernel (or system) type, input, output and
  state labels and sample time; the interconnection maps and the loop's ``dt``;
* every block's parameters: the kernel's dataclass fields, recursively —
  arrays by dtype, shape and bytes, :class:`~spherectl.MotorParams` and
  :class:`~spherectl.motor.params.ParamBatch` by their fields, fuzzy systems
  and lookup tables by their attributes (membership-function parameters,
  rules, methods, tables), Python callables (``references.from_callable``)
  by their byte code, constants, defaults, closure values, the plain
  values (numbers, strings, arrays) of the globals they read and the
  module-level functions they call (rebinding such a helper changes the
  fingerprint), and ``functools.partial`` objects by their function and
  bound arguments;
* for blocks that are not spherectl kernels, the state-space matrices or the
  update/output functions and ``params`` of a python-control system.

Limitations: a callable's behaviour that depends on state outside what is
listed (a global object mutated between runs, a file it reads) is not seen.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import types

import control
import numpy as np

__all__ = ["loop_fingerprint", "describe"]

_PLAIN = (type(None), bool, int, float, complex, str, bytes)
_MAX_DEPTH = 64


class _Writer:
    def __init__(self):
        self.h = hashlib.sha256()
        self.seen = {}  # id -> object, kept alive so that ids of temporaries are never reused

    def put(self, *tokens):
        for t in tokens:
            self.h.update(t if isinstance(t, bytes) else str(t).encode("utf-8", "surrogatepass"))
            self.h.update(b"\x1f")

    def obj(self, v, depth=0):
        if depth > _MAX_DEPTH:
            raise ValueError("cannot fingerprint the loop: its parameters are nested more than "
                             f"{_MAX_DEPTH} levels deep")
        if isinstance(v, _PLAIN):
            self.put(type(v).__name__, repr(v))
            return
        if isinstance(v, (np.ndarray, np.generic)):
            a = np.asarray(v)
            self.put("ndarray", a.dtype.str, a.shape)
            if a.dtype.kind == "O":
                for x in a.ravel().tolist():
                    self.obj(x, depth + 1)
            else:
                self.put(np.ascontiguousarray(a).tobytes())
            return
        if isinstance(v, type):
            self.put("class", v.__module__, v.__qualname__)
            return
        if id(v) in self.seen:  # shared or cyclic reference: its content is described already
            self.put("ref", type(v).__qualname__)
            return
        self.seen[id(v)] = v
        kind = type(v)
        self.put("obj", kind.__module__, kind.__qualname__)
        if hasattr(v, "py_func") and callable(v):  # numba dispatcher: its Python source function
            self.obj(v.py_func, depth + 1)
        elif dataclasses.is_dataclass(v):
            for f in dataclasses.fields(v):  # fields only: per-instance caches in __dict__ are skipped
                self.put(f.name)
                self.obj(getattr(v, f.name), depth + 1)
        elif isinstance(v, (tuple, list)):
            self.put(len(v))
            for x in v:
                self.obj(x, depth + 1)
        elif isinstance(v, dict):
            for k in sorted(v, key=repr):
                self.obj(k, depth + 1)
                self.obj(v[k], depth + 1)
        elif isinstance(v, (set, frozenset)):
            for x in sorted(v, key=repr):
                self.obj(x, depth + 1)
        elif isinstance(v, types.FunctionType):
            self.function(v, depth)
        elif isinstance(v, functools.partial):  # its function and bound arguments (no __dict__ state)
            self.obj(v.func, depth + 1)
            self.obj(v.args, depth + 1)
            self.obj(v.keywords, depth + 1)
        elif isinstance(v, types.MethodType):
            self.obj(v.__func__, depth + 1)
            self.obj(v.__self__, depth + 1)
        elif isinstance(v, types.CodeType):
            self.code(v, depth)
        elif isinstance(v, (types.BuiltinFunctionType, types.ModuleType, np.ufunc)):
            self.put(getattr(v, "__module__", ""), getattr(v, "__qualname__", getattr(v, "__name__", repr(v))))
        elif isinstance(v, (np.random.Generator, np.random.BitGenerator)):
            self.obj((v.bit_generator if isinstance(v, np.random.Generator) else v).state, depth + 1)
        elif hasattr(v, "__dict__") or hasattr(type(v), "__slots__"):
            own_state = getattr(type(v), "__getstate__", None)
            if own_state is not None and own_state is not getattr(object, "__getstate__", None):
                attrs = own_state(v)  # the class's own pickled state: per-instance caches left out
                attrs = dict(attrs) if isinstance(attrs, dict) else {"state": attrs}
            else:
                attrs = dict(vars(v)) if hasattr(v, "__dict__") else {}
            for cls in type(v).__mro__:
                for s in getattr(cls, "__slots__", ()):
                    if s not in attrs and hasattr(v, s):
                        attrs[s] = getattr(v, s)
            for k in sorted(attrs):
                self.put(k)
                self.obj(attrs[k], depth + 1)
        else:
            self.put(repr(v))

    def code(self, c, depth):
        self.put("code", c.co_name, c.co_code, c.co_names, c.co_varnames)
        for k in c.co_consts:
            self.obj(k, depth + 1)

    def function(self, f, depth):
        self.put(f.__module__, f.__qualname__)
        self.code(f.__code__, depth)
        self.obj(f.__defaults__, depth + 1)
        self.obj(f.__kwdefaults__, depth + 1)
        for cell in f.__closure__ or ():
            try:
                self.obj(cell.cell_contents, depth + 1)
            except ValueError:  # empty cell
                self.put("empty-cell")
        g = f.__globals__
        for name in _global_names(f.__code__):  # what the function reads from its module
            if name in g:
                val = g[name]
                if isinstance(val, _PLAIN + (np.ndarray, np.generic, tuple)):
                    self.put(name)
                    self.obj(val, depth + 1)
                elif isinstance(val, (types.FunctionType, functools.partial)) or hasattr(val, "py_func"):
                    # a helper it calls: rebinding the name or editing the helper changes the result. Helpers
                    # of the same module are described fully (recursively); others by name and byte code
                    # (their own globals are library state, left out)
                    self.put(name)
                    inner = getattr(val, "py_func", val)
                    if isinstance(inner, types.FunctionType) and inner.__globals__ is not g:
                        self.put(inner.__module__, inner.__qualname__)
                        self.code(inner.__code__, depth + 1)
                        self.obj(inner.__defaults__, depth + 1)
                    else:
                        self.obj(val, depth + 1)


def _global_names(code):
    """Names ``code`` and its nested code objects (lambdas, comprehensions) may read as globals."""
    names = list(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            names += [n for n in _global_names(c) if n not in names]
    return names


def describe(value):
    """SHA-256 hex digest of a stable content description of ``value`` (see the module docstring).

    Equal contents give equal digests across processes; any changed number,
    string, shape or type gives another one.

    Examples
    --------
    >>> import numpy as np
    >>> describe({"k": np.array([1.0, 2.0])}) == describe({"k": np.array([1.0, 2.0])})
    True
    >>> describe(np.array([1.0, 2.0])) == describe(np.array([1.0, 2.0 + 1e-15]))
    False
    """
    w = _Writer()
    w.obj(value)
    return w.h.hexdigest()


def _block(w, b):
    w.put("block", b.name, type(b).__qualname__, b.dt)
    w.obj(list(b.input_labels))
    w.obj(list(b.output_labels))
    w.obj(list(getattr(b, "state_labels", [])))
    kernel = getattr(b, "kernel", None)
    if kernel is not None:
        w.obj(kernel)
    elif isinstance(b, control.StateSpace):
        w.obj([b.A, b.B, b.C, b.D])
    elif isinstance(b, control.TransferFunction):
        w.obj([b.num, b.den])
    elif isinstance(b, control.InterconnectedSystem):
        _loop(w, b)
    else:
        w.obj([getattr(b, "updfcn", None), getattr(b, "outfcn", None), getattr(b, "params", None)])


def _loop(w, loop):
    w.put("loop", type(loop).__qualname__, loop.dt)
    for b in loop.syslist:
        _block(w, b)
    for m in ("connect_map", "input_map", "output_map"):
        w.obj(np.asarray(getattr(loop, m)))
    w.obj(list(loop.input_labels))
    w.obj(list(loop.output_labels))


def loop_fingerprint(loop):
    """SHA-256 hex digest of a loop's wiring and of every block's parameters.

    Two loops get the same fingerprint exactly when they are built from
    blocks with the same names, types, signals, sample times and parameter
    values, wired the same way; changing one gain changes it.

    Parameters
    ----------
    loop : control.InterconnectedSystem or control.InputOutputSystem

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> make = lambda kp: sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.step([0.1, 0, 0], dt=dt),
    ...                                  sc.controller("pid", dt=dt, kp=kp))
    >>> loop_fingerprint(make(2.0)) == loop_fingerprint(make(2.0))
    True
    >>> loop_fingerprint(make(2.0)) == loop_fingerprint(make(2.5))
    False
    """
    if not isinstance(loop, control.InputOutputSystem):
        raise TypeError(f"loop must be a python-control IO system (e.g. from closed_loop), got {type(loop).__name__}")
    w = _Writer()
    if isinstance(loop, control.InterconnectedSystem):
        _loop(w, loop)
    else:
        _block(w, loop)
    return w.h.hexdigest()
