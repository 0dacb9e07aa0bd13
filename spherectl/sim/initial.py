"""The initial-state policy, in one place: where every block of a loop starts.

:func:`initial_states` (a fused loop, ``N`` scenarios) is the policy;
:func:`initial_state` applies it to a python-control loop (with ``x0``
overrides per block). :func:`spherectl.simulate`, :func:`spherectl.run_batch`
and the studies all start from here.
"""
from __future__ import annotations

import control
import numpy as np

from .._validation import as_float_array
from .fused import FusedLoop, UnsupportedBlock

__all__ = ["initial_state", "initial_states"]


def _signal_values(fl, Y, base, n):
    """Values ``(N, width)`` of the loop signal ``base[...]`` in the block outputs ``Y`` (None if absent)."""
    labels = [lab for sys in fl.loop.syslist for lab in sys.output_labels]
    cols = [j for j, lab in enumerate(labels) if lab.split("[")[0] == base]
    return Y[:, cols] if cols else None


def initial_states(fl, t0=0.0, n=1, *, x0=None, blocks=None):
    """Initial states ``(n, nx)`` of the (possibly batched) fused loop ``fl``: the one policy.

    Every block starts at its kernel's :meth:`~spherectl.blocks.Kernel.initial_state`,
    except that a kernel declaring :attr:`~spherectl.blocks.Kernel.start_signals`
    (the plant: ``("qd", "qd_dot")``) starts on the initial values of those
    signals when time-only source blocks (the reference) output them, and
    settling blocks (derivative filters) start at rest on their initial input.
    ``x0`` (``(n, nx)``) replaces everything; ``blocks`` maps block names to
    ``(n, nstates)`` states for single blocks (left alone by the settling).
    """
    blocks = dict(blocks or {})
    X = np.zeros((n, fl.nx))
    if x0 is not None:
        X[:] = x0
        return X
    # time-only source outputs at t0 (references, disturbances): no states, no inputs
    Y = np.full((n, fl.ny), np.nan)
    for i, k in enumerate(fl.kernels):
        if fl.xs[i].stop == fl.xs[i].start and fl.ninputs[i] == 0:
            y = np.asarray(k.output(t0, np.zeros((n, 0)), np.zeros((n, 0))), float)
            Y[:, fl.ys[i]] = np.broadcast_to(y, (n, fl.ys[i].stop - fl.ys[i].start))
    for i in fl.stateful:
        k, xs, name = fl.kernels[i], fl.xs[i], fl.names[i]
        w = xs.stop - xs.start
        if name in blocks:
            X[:, xs] = blocks[name]
            continue
        vals = [_signal_values(fl, Y, s, n) for s in k.start_signals]
        if k.start_signals and all(v is not None and np.isfinite(v).all() for v in vals):
            X[:, xs] = np.broadcast_to(k.start_state(vals), (n, w))
        else:
            X[:, xs] = np.broadcast_to(np.asarray(k.initial_state(), float), (n, w))
    settling = [i for i in fl.stateful if getattr(fl.kernels[i], "settles", False) and fl.names[i] not in blocks]
    if settling:
        Yall = np.zeros((n, fl.ny))
        with np.errstate(all="ignore"):
            fl.evaluate(t0, X, Yall)
        for i in settling:
            u = fl.block_inputs(i, Yall)
            X[:, fl.xs[i]] = np.broadcast_to(fl.kernels[i].settled_state(u), (n, fl.xs[i].stop - fl.xs[i].start))
    return X


def fused_for_state(loop, kernels=None):
    """The fused loop of ``loop`` for working out start states (foreign blocks allowed), or None if it cannot fuse."""
    try:
        return FusedLoop(loop, kernels, foreign=True)
    except (UnsupportedBlock, ValueError):
        return None


def initial_state(loop, x0=None, t0=0.0, *, kernels=None):
    """Full initial state vector of ``loop``.

    By default every spherectl block starts at its kernel's
    ``initial_state()`` and the plant starts *on the reference*:
    ``q(0) = q_d(0)``, ``qdot(0) = qd_dot(0)`` (see :func:`initial_states`).
    ``x0`` may be a full vector or a dict ``{block_name: state}`` overriding
    single blocks. Values must be finite.

    Examples
    --------
    >>> import numpy as np, spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> x = initial_state(loop)
    >>> ref = sc.references.circle(0.3, 4.0, dt=dt).kernel.evaluate([0.0])[0]
    >>> bool(np.array_equal(x, ref[:6]))      # q(0) = qd(0), qdot(0) = qd_dot(0)
    True
    """
    if x0 is not None and not isinstance(x0, dict):
        x = as_float_array(x0, "x0")
        if x.shape != (loop.nstates,):
            raise ValueError(f"x0 must have {loop.nstates} entries (states {loop.state_labels}), got shape {x.shape}")
        return x.copy()
    if not isinstance(loop, control.InterconnectedSystem):  # a single block
        k = getattr(loop, "kernel", None)
        if isinstance(x0, dict):
            raise TypeError("x0 as a dict names blocks of a loop; give a single system's state as an array")
        return np.asarray(k.initial_state(), float) if k is not None and loop.nstates else np.zeros(loop.nstates)
    overrides = dict(x0 or {})
    names = [s.name for s in loop.syslist]
    unknown = set(overrides) - set(names)
    if unknown:
        raise KeyError(f"x0 names unknown block(s) {sorted(unknown)}; blocks are {names}")
    blocks = {}
    for name, v in overrides.items():
        sys = loop.syslist[names.index(name)]
        v = as_float_array(v, f"x0[{name!r}]")
        if v.shape != (sys.nstates,):
            raise ValueError(f"x0[{name!r}] must have {sys.nstates} entries, got shape {v.shape}")
        blocks[name] = v
    fl = fused_for_state(loop, kernels)
    if fl is None:  # external inputs or an algebraic loop among foreign blocks: kernel defaults only
        x = np.zeros(loop.nstates)
        for i, sys in enumerate(loop.syslist):
            off = loop.state_offset[i]
            k = getattr(sys, "kernel", None)
            v = blocks.get(sys.name, k.initial_state() if k is not None and sys.nstates else np.zeros(sys.nstates))
            x[off:off + sys.nstates] = v
        return x
    return initial_states(fl, t0, 1, blocks={k: v[None] for k, v in blocks.items()})[0]
