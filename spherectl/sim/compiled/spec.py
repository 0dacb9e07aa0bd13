"""The fused step of a sampled loop as *data*: block order, wiring, kernel parameters.

:func:`loop_spec` reads a :class:`~spherectl.sim.fused.FusedLoop` into a
:class:`LoopSpec`, which is everything a code generator needs and nothing
Python-specific:

* ``blocks``: per block, its name, kernel type, the *twin* functions (named by
  ``module:function``, see :mod:`.registry`), the slices of its states ``xs``
  and outputs ``ys`` in the concatenated state ``x`` and output vector ``Y``,
  and how its input vector is gathered from ``Y`` (a slice, an index list, or
  a matrix ``u = Y[cols] @ Mt``);
* ``shared``: time-only sources whose parameters are not stacked over
  scenarios (e.g. the reference of a Monte Carlo study) are evaluated once per
  time point for all rows;
* ``order``: the evaluation order of the outputs (sources and blocks without
  feedthrough first), ``stateful``: the blocks whose states advance;
* ``params``: the numeric parameters, one array per twin argument,
  each either stacked over scenarios (``(N,) + tail``), a static table, or a
  per-row work buffer (shape and dtype only).

:meth:`LoopSpec.structure` is the part that determines the generated code
(everything but parameter values); it is the cache key of compiled steps.
Generating C from a ``LoopSpec`` means emitting, for each twin function, its C
body (the twins are short scalar loops) and the same step skeleton as
:mod:`.codegen`.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .registry import NotCompilable, twin_for

__all__ = ["LoopSpec", "BlockSpec", "loop_spec"]


def _ref(fn):
    """``module:name`` of a module-level njit function (what the generated code imports)."""
    if fn is None:
        return None
    py = getattr(fn, "py_func", fn)
    mod, name = py.__module__, py.__name__
    import importlib

    if getattr(importlib.import_module(mod), name, None) is not fn:
        raise NotCompilable(f"twin function {mod}.{name} is not importable by that name (define it at module level)")
    return f"{mod}:{name}"


@dataclasses.dataclass(frozen=True)
class BlockSpec:
    """One block of the step (see the module docstring)."""

    name: str
    kernel: str
    output: str
    update: str | None
    check: str | None
    xs: tuple
    ys: tuple
    gather: tuple          # ("slice", a, b) | ("index", (i0, i1, ...)) | ("matrix", (cols...), nu)
    params: tuple          # per argument: (kind, dtype, ndim of one row, row) — values live in LoopSpec.values
    nu: int
    shareable: bool = False  # a time-only source (no states, no inputs): the step can evaluate it once per time point
    # ... and it is shared in this spec (its parameters are not stacked over scenarios): a run-time argument of the
    # step, not part of the structure (excluded from equality), so one compiled step serves both cases
    shared: bool = dataclasses.field(default=False, compare=False)

    @property
    def nx(self):
        return self.xs[1] - self.xs[0]


@dataclasses.dataclass(frozen=True)
class LoopSpec:
    """A sampled loop's fused step as data (see the module docstring)."""

    dt: float
    nx: int
    ny: int
    n: int
    blocks: tuple
    order: tuple
    stateful: tuple
    values: tuple          # per block: list of arrays (batched (n,)+tail, static, or scratch shape/dtype)

    def structure(self):
        """Everything that shapes the generated code (a hashable key; no parameter values)."""
        return (self.nx, self.ny, self.blocks, self.order, self.stateful)


def _gather(fl, i, nu):
    kind, g = fl.gather[i]
    if nu == 0:
        return ("slice", 0, 0), None
    if kind == "index":
        if isinstance(g, slice):
            return ("slice", int(g.start), int(g.stop)), None
        idx = np.asarray(g, np.int64)
        if idx.size and np.all(np.diff(idx) == 1):
            return ("slice", int(idx[0]), int(idx[-1]) + 1), None
        return ("index", tuple(int(v) for v in idx)), None
    cols, Mt = g
    return ("matrix", tuple(int(c) for c in cols), nu), np.ascontiguousarray(Mt, float)


def loop_spec(fused, n=1):
    """The :class:`LoopSpec` of a sampled :class:`~spherectl.sim.fused.FusedLoop` for ``n`` scenarios.

    Raises
    ------
    NotCompilable
        If the loop is continuous or a kernel has no twin.

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> spec = loop_spec(sc.sim.FusedLoop(loop))
    >>> [(b.name, b.output.split(":")[1]) for b in spec.blocks][:3]   # error, surface: twins generated from laws
    [('reference', 'reference_output'), ('error', 'output'), ('surface', 'output')]
    >>> spec.blocks[1].output.startswith("spherectl_law_")
    True
    >>> [spec.blocks[i].name for i in spec.order][:2], spec.blocks[0].shared
    (['reference', 'motor'], True)
    """
    if not fused.dt:
        raise NotCompilable("continuous-time loop (dt = 0): the compiled step is for sampled loops")
    blocks, values = [], []
    for i, k in enumerate(fused.kernels):
        try:
            tw = twin_for(k)
        except NotCompilable as exc:
            raise NotCompilable(f"block {fused.names[i]!r}: {exc.reason}", missing_twin=exc.missing_twin) from None
        out_fn, upd_fn = tw.functions(k)
        nxi = fused.xs[i].stop - fused.xs[i].start
        if nxi and upd_fn is None:
            raise NotCompilable(f"block {fused.names[i]!r}: twin of {type(k).__name__} has states but no update")
        nu = fused.us[i].stop - fused.us[i].start
        gather, Mt = _gather(fused, i, nu)
        params = list(tw.params(k, n))
        vals, desc = [], []
        for p in params:
            if p.kind == "scratch":
                vals.append((tuple(p.tail), np.dtype(p.dtype)))
                desc.append(("scratch", np.dtype(p.dtype).str, len(p.tail), "item"))
                continue
            a = p.array(n, f"block {fused.names[i]!r} ({type(k).__name__})")
            vals.append(a)
            ndim = a.ndim if p.kind == "static" else a.ndim - 1
            desc.append((p.kind, a.dtype.str, ndim, p.row))
        shareable = bool(i in fused.sources and nxi == 0 and nu == 0)
        if Mt is not None:  # the input matrix of a weighted gather: the last value, not a twin argument
            vals.append(Mt)
        blocks.append(BlockSpec(
            name=fused.names[i], kernel=f"{type(k).__module__}.{type(k).__qualname__}",
            output=_ref(out_fn), update=_ref(upd_fn) if nxi else None, check=_ref(tw.check) if nxi else None,
            xs=(fused.xs[i].start, fused.xs[i].stop), ys=(fused.ys[i].start, fused.ys[i].stop),
            gather=gather, params=tuple(desc), nu=nu, shareable=shareable,
            shared=bool(shareable and all(p.kind != "batched" or np.shape(p.value) == tuple(p.tail) for p in params))))
        values.append(vals)
    return LoopSpec(dt=float(fused.dt), nx=int(fused.nx), ny=int(fused.ny), n=int(n), blocks=tuple(blocks),
                    order=tuple(int(i) for i in fused.order), stateful=tuple(int(i) for i in fused.stateful),
                    values=tuple(values))
