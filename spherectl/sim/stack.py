"""Stack structurally identical loops into one loop plus a scenario set for the batch engine.

Build candidate loops with the ordinary constructors (so every gain goes
through the constructors' checks and derived or shared fields, such as
``lam`` in the surface *and* the model-based equivalent, stay consistent),
then run them all at once::

    loop, scen = stack_loops([closed_loop(plant, ref, controller("smc-bl", K=k, dt=dt)) for k in Ks])
    res = run_batch(loop, T, scen)

Two loops are *structurally identical* when they have the same sample time,
the same blocks (names, kernel types, input/output/state labels, in the same
order) and the same loop outputs. Every kernel field whose value differs
between loops becomes a stacked ``"block.field"`` entry: a
:class:`~spherectl.MotorParams` field becomes a
:class:`~spherectl.motor.params.ParamBatch` (:meth:`MotorParams.stack`),
numeric fields become arrays stacked on a leading scenario axis. A field
that differs but is neither (a law name, a fuzzy system, a callable) cannot
be batched and is refused, naming the block and field. A stateful block whose
default initial state (:meth:`Kernel.initial_state`) differs between loops gets
an ``"x0.<block>"`` entry, so every row starts where its own loop would.
Every kernel with stacked fields is probed once (random small states and
inputs): a kernel that would not broadcast a stacked field along the scenario
axis is refused instead of giving a silently wrong batch.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from collections.abc import Sequence
    from typing import Any
    
    import control

import dataclasses
import numbers
import types

import numpy as np

from ..motor.params import MotorParams

__all__ = ["stack_loops", "loop_structure"]


def _dt(sys):
    return 0.0 if sys.dt in (0, None) else sys.dt


def loop_structure(loop):
    """A comparable description of a loop's structure (what :func:`stack_loops` requires to be equal)."""
    blocks = []
    for s in loop.syslist:
        k = getattr(s, "kernel", None)
        blocks.append((s.name, type(k).__name__ if k is not None else type(s).__name__,
                       tuple(s.input_labels), tuple(s.output_labels), tuple(s.state_labels)))
    return {"dt": _dt(loop), "blocks": tuple(blocks), "outputs": tuple(loop.output_labels)}


def _describe_difference(a, b, i):
    if a["dt"] != b["dt"]:
        return f"loop {i} has dt={b['dt']!r}, loop 0 has dt={a['dt']!r}"
    na, nb = [x[0] for x in a["blocks"]], [x[0] for x in b["blocks"]]
    if na != nb:
        return f"loop {i} has blocks {nb}, loop 0 has {na}"
    what = ("name", "kernel type", "input labels", "output labels", "state labels")
    for ba, bb in zip(a["blocks"], b["blocks"]):
        for j, w in enumerate(what[1:], 1):
            if ba[j] != bb[j]:
                return f"block {ba[0]!r}: loop {i} has {w} {bb[j]!r}, loop 0 has {ba[j]!r}"
    return f"loop {i} has outputs {list(b['outputs'])}, loop 0 has {list(a['outputs'])}"


def _numeric(v):
    if isinstance(v, bool):
        return False
    if isinstance(v, (numbers.Real, np.floating, np.integer)):
        return True
    return isinstance(v, np.ndarray) and v.dtype.kind in "fiu"


def _same(a, b, depth=0):
    """Value equality for kernel fields (arrays, numbers, params, nested dataclasses, tuples, and plain
    objects such as a fuzzy system compared attribute by attribute)."""
    if a is b:
        return True
    if depth > 20:
        return False
    if _numeric(a) or _numeric(b):
        if not (_numeric(a) and _numeric(b)):
            return False
        a, b = np.asarray(a), np.asarray(b)
        nan_ok = a.dtype.kind == "f" and b.dtype.kind == "f"
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=nan_ok))
    if type(a) is not type(b):
        return False
    if isinstance(a, MotorParams):
        return a == b
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y, depth + 1) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k], depth + 1) for k in a)
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return all(_same(getattr(a, f.name), getattr(b, f.name), depth + 1) for f in dataclasses.fields(a))
    if isinstance(a, (str, bytes, type(None), type, types.FunctionType, types.BuiltinFunctionType,
                      types.MethodType, types.ModuleType)):
        return a == b
    if hasattr(a, "__dict__") and type(a).__eq__ is object.__eq__:
        return _same(vars(a), vars(b), depth + 1)
    try:
        eq = a == b
    except Exception:  # noqa: BLE001 - objects without a usable equality are "different"
        return False
    return eq is True or (isinstance(eq, (bool, np.bool_)) and bool(eq))


def stack_loops(loops: Sequence[control.InterconnectedSystem]) -> tuple[control.InterconnectedSystem, dict[str, Any]]:
    """``(loop, scenarios)`` for :func:`spherectl.run_batch` from structurally identical loops.

    Parameters
    ----------
    loops : sequence of control.InterconnectedSystem
        Loops from :func:`spherectl.closed_loop` (at least one), identical in
        structure (sample time, block names, kernel types, signal labels, loop
        outputs) and differing only in kernel parameter values.

    Returns
    -------
    loop : control.InterconnectedSystem
        The first loop (the template).
    scenarios : dict
        ``{"block.field": values stacked over the loops}`` for every kernel
        field that differs (``ParamBatch`` for :class:`MotorParams` fields);
        scenario ``i`` of ``run_batch(loop, T, scenarios)`` is ``loops[i]``.
        Empty when all loops are equal (pass ``n=len(loops)`` then).

    Raises
    ------
    ValueError
        If the loops differ in structure (the message names the first
        difference) or in a field that cannot be stacked.
    TypeError
        If ``loops`` is not a non-empty sequence of interconnected systems.

    Examples
    --------
    >>> import spherectl as sc
    >>> def loop(K):
    ...     ctrl = sc.controller("smc-bl", K=K, dt=1e-3)
    ...     return sc.closed_loop(sc.spherical_motor(dt=1e-3), sc.references.circle(0.3, 4.0, dt=1e-3), ctrl)
    >>> base, scen = stack_loops([loop(0.002), loop(0.004), loop(0.008)])
    >>> list(scen), scen["switching.K"][:, 0].tolist()
    (['switching.K'], [0.002, 0.004, 0.008])
    """
    if isinstance(loops, (str, bytes)) or not hasattr(loops, "__len__"):
        raise TypeError(f"loops must be a sequence of loops, got {type(loops).__name__}")
    loops = list(loops)
    if not loops:
        raise ValueError("loops must hold at least one loop")
    bad = [i for i, lp in enumerate(loops) if not hasattr(lp, "syslist")]
    if bad:
        raise TypeError(f"loops[{bad[0]}] is a {type(loops[bad[0]]).__name__}, not an interconnected loop "
                        "(build it with spherectl.closed_loop)")
    ref = loop_structure(loops[0])
    for i, lp in enumerate(loops[1:], 1):
        st = loop_structure(lp)
        if st != ref:
            raise ValueError(f"loops are not structurally identical: {_describe_difference(ref, st, i)}")
    scen = {}
    for j, sys0 in enumerate(loops[0].syslist):
        k0 = getattr(sys0, "kernel", None)
        if k0 is None or not dataclasses.is_dataclass(k0):
            continue
        kernels = [lp.syslist[j].kernel for lp in loops]
        for f in dataclasses.fields(k0):
            vals = [getattr(k, f.name) for k in kernels]
            if all(_same(vals[0], v) for v in vals[1:]):
                continue
            key = f"{sys0.name}.{f.name}"
            if all(isinstance(v, MotorParams) for v in vals):
                scen[key] = MotorParams.stack(vals)
            elif all(_numeric(v) for v in vals):
                shapes = {np.shape(v) for v in vals}
                if len(shapes) > 1:
                    raise ValueError(f"field {key!r} has different shapes across loops: {sorted(shapes)}")
                scen[key] = np.stack([np.asarray(v) for v in vals])
            else:
                kinds = sorted({type(v).__name__ for v in vals})
                raise ValueError(f"field {key!r} differs between loops but holds {'/'.join(kinds)} values, "
                                 "which cannot be stacked (only numbers, arrays and MotorParams can); "
                                 "build the loops with the same value")
        if k0.nstates:
            # a kernel's default initial state may derive from its fields (the adaptive law's theta0
            # from K0, phi0): stack it per loop, so the batch starts each row where that loop would
            x0s = [np.asarray(k.initial_state(), float) for k in kernels]
            if not all(np.array_equal(x0s[0], x) for x in x0s[1:]):
                scen[f"x0.{sys0.name}"] = np.stack(x0s)
    _check_batched(loops, scen)
    return loops[0], scen


#: Share of a block's largest output below which the batch probe's absolute floor does not go (see
#: :func:`_check_batched`).
FLOOR_SHARE = 1e-4


def _check_batched(loops, scen, rtol=1e-12):
    """Probe every kernel with stacked fields: row ``i`` of the batched kernel must compute what loop ``i``'s
    own kernel computes (outputs and updates at random small states and inputs). A kernel that does not
    broadcast a batched field along the scenario axis (e.g. a scalar field stacked as ``(N,)`` meeting
    ``(N, 3)`` signals) would otherwise give silently wrong batches; it is refused, naming the fields."""
    from .batch import batched_kernels

    fields = {k: v for k, v in scen.items() if not k.startswith("x0")}
    if not fields:
        return
    n = len(loops)
    rng = np.random.default_rng(0)
    batched = batched_kernels(loops[0], fields, n)
    for name, kb in batched.items():
        j = [s.name for s in loops[0].syslist].index(name)
        sys0 = loops[0].syslist[j]
        x = 0.1 * rng.standard_normal((n, sys0.nstates))
        u = 0.1 * rng.standard_normal((n, sys0.ninputs))
        which = sorted(k.split(".", 1)[1] for k in fields if k.split(".", 1)[0] == name)
        for what in ("output", "update") if sys0.nstates else ("output",):
            try:
                with np.errstate(all="ignore"):
                    yb = np.asarray(getattr(kb, what)(0.3, x, u), float)
                    rows = [np.asarray(getattr(lp.syslist[j].kernel, what)(0.3, x[i:i + 1], u[i:i + 1]), float)
                            for i, lp in enumerate(loops)]
                # absolute floor: rtol x each output channel's scale over the rows, but at least
                # rtol x FLOOR_SHARE of the block's largest output. An exact centroid that should be 0 comes
                # out as +-1e-19 in another summation order (batch vs one row), and a channel can be ~0 in
                # every row (then its own scale is that noise); a field that does not broadcast gives
                # differences of the order of the channel itself, which the floor cannot hide unless the
                # block's outputs span more than 1 / FLOOR_SHARE
                ref = np.concatenate(rows)
                mag = np.where(np.isfinite(ref), np.abs(ref), 0.0)
                scale = np.maximum(np.max(mag, axis=0), FLOOR_SHARE * np.max(mag, initial=0.0))
                ok = yb.shape[0] == n and all(np.allclose(yb[i:i + 1], r, rtol=rtol, atol=rtol * scale,
                                                          equal_nan=True) for i, r in enumerate(rows))
            except (ValueError, IndexError) as exc:
                ok, why = False, f" ({type(exc).__name__}: {exc})"
            else:
                why = ""
            if not ok:
                raise ValueError(f"block {name!r} ({type(kb).__name__}) does not batch the field(s) {which} "
                                 f"correctly: its batched {what}() differs from the loops' own kernels{why}; "
                                 "build the loops with equal values of these fields")
