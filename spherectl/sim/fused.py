"""Fused evaluation of an interconnected loop through its blocks' kernels.

python-control evaluates an ``InterconnectedSystem`` by iterating every
subsystem's output function until the signals stop changing, several times
per right-hand-side call. :class:`FusedLoop` reads the same interconnection
(``connect_map``, ``output_map``), orders the blocks once so that each block
is evaluated exactly once per step (blocks without feedthrough first), and
calls each block's kernel directly. The same object runs one scenario
(state shape ``(nx,)``) or a batch (``(N, nx)``) with batch-stacked kernels.

Sampled-data loops (``dt > 0``) step exactly as python-control does: outputs
at ``t_k`` from ``x_k``, then ``x_{k+1} = f(t_k, x_k, u_k)``; continuous loops
integrate the fused right-hand side with ``scipy.integrate.solve_ivp``.

Speed (sampled loops): time-only source blocks (references, disturbances:
no states, no inputs, with a vectorised ``kernel.evaluate(t)``) are
evaluated once per block of time steps instead of once per step (their
values can differ from the per-step evaluation in the last bit, since NumPy
may use SIMD ``sin``/``cos`` on arrays; pass ``precompute=False`` for a
bit-for-bit replica of python-control); block inputs are gathered by slices
where the wiring allows; and the plant's RK4 step runs compiled when numba is
available (see :mod:`spherectl.motor._numba_plant`).
"""
from __future__ import annotations

import control
import numpy as np
from ..blocks import Kernel, KernelSystem
from ..loops import sample_time

__all__ = ["FusedLoop", "UnsupportedBlock"]

#: Upper bound (floats) of the buffer of precomputed source values per time block.
SOURCE_BUFFER = 2_000_000


class UnsupportedBlock(TypeError):
    """The loop contains a block the fused path cannot evaluate (not a spherectl kernel block or LTI)."""


class _LTIKernel(Kernel):
    """Kernel view of a ``control.StateSpace`` block: ``x' = A x + B u``, ``y = C x + D u``."""
    twin = "spherectl.sim._twin_lti:TWIN_LTI"  # hand twin, loaded lazily

    def __init__(self, sys):
        self.A, self.B, self.C, self.D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
        self.nstates = self.A.shape[0]
        self.feedthrough = bool(np.any(self.D))

    def output(self, t, x, u):
        return x @ self.C.T + u @ self.D.T

    def update(self, t, x, u):
        return x @ self.A.T + u @ self.B.T


def _as_slice(idx):
    """A slice equal to the integer index array ``idx`` when it is a contiguous ascending range."""
    idx = np.asarray(idx)
    if idx.size and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


class _ForeignKernel(Kernel):
    """Kernel view of a foreign python-control block, one scenario at a time (initial states only)."""

    def __init__(self, sys):
        self.sys = sys
        self.nstates = sys.nstates

    def output(self, t, x, u):
        return np.atleast_2d(np.asarray(self.sys._out(t, np.ravel(x), np.ravel(u)), float)).reshape(np.shape(x)[:-1] + (-1,))

    def update(self, t, x, u):
        return np.asarray(self.sys._rhs(t, np.ravel(x), np.ravel(u)), float).reshape(np.shape(x))


class FusedLoop:
    """A loop prepared for fused (single-pass, kernel-level) evaluation.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        Built from spherectl blocks and/or ``control.StateSpace`` blocks,
        with no external inputs.
    kernels : dict, optional
        ``{block_name: kernel}`` replacing blocks' kernels, e.g. with
        batch-stacked parameters (see :meth:`spherectl.blocks.Kernel.batched`).
    precompute : bool
        Evaluate time-only source blocks on blocks of time steps in sampled
        simulations (default True; see the module docstring).
    foreign : bool
        Accept foreign python-control blocks through their own (one-scenario)
        functions; used for initial states only, never for simulation.

    Raises
    ------
    UnsupportedBlock
        If a block is neither a spherectl kernel block nor LTI, or the loop has inputs.

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> fl = FusedLoop(loop)
    >>> [fl.names[i] for i in fl.stateful], fl.nx
    (['motor'], 6)
    """

    def __init__(self, loop, kernels=None, *, precompute=True, foreign=False):
        if not isinstance(loop, control.InterconnectedSystem):
            raise UnsupportedBlock(f"fused simulation needs an InterconnectedSystem, got {type(loop).__name__}")
        if loop.ninputs:
            raise UnsupportedBlock("fused simulation handles loops without external inputs only")
        kernels = dict(kernels or {})
        self.loop = loop
        self.current = None
        self.precompute = bool(precompute)
        self.dt = sample_time(loop)
        self.names = [sys.name for sys in loop.syslist]
        self.kernels, self.xs, self.us, self.ys = [], [], [], []
        x_off = u_off = y_off = 0
        for sys in loop.syslist:
            if sys.name in kernels:
                k = kernels.pop(sys.name)
            elif isinstance(sys, KernelSystem):
                k = sys.kernel
            elif isinstance(sys, control.StateSpace):
                k = _LTIKernel(sys)
            elif foreign:
                k = _ForeignKernel(sys)
            else:
                raise UnsupportedBlock(f"block {sys.name!r} ({type(sys).__name__}) is not a spherectl kernel block or LTI")
            self.kernels.append(k)
            self.xs.append(slice(x_off, x_off + sys.nstates))
            self.us.append(slice(u_off, u_off + sys.ninputs))
            self.ys.append(slice(y_off, y_off + sys.noutputs))
            x_off += sys.nstates
            u_off += sys.ninputs
            y_off += sys.noutputs
        if kernels:
            raise KeyError(f"kernels given for unknown block(s) {sorted(kernels)}")
        self.nx, self.nu, self.ny = x_off, u_off, y_off
        cmap = np.asarray(loop.connect_map, float)
        self.connect_map = cmap
        self.order = self._order(cmap)
        self.stateful = [i for i in range(len(self.kernels)) if self.xs[i].stop > self.xs[i].start]
        self.ninputs = [s.stop - s.start for s in self.us]
        # per-block gather of its inputs from the concatenated block outputs
        self.gather = []
        for i in range(len(self.kernels)):
            M = cmap[self.us[i]]
            cols = np.flatnonzero(np.any(M != 0, axis=0))
            one_hot = np.all(np.count_nonzero(M, axis=1) == 1) and np.all(M[M != 0] == 1)
            if one_hot and M.shape[0]:
                self.gather.append(("index", _as_slice(np.argmax(M != 0, axis=1))))
            else:
                self.gather.append(("matrix", (cols, M[:, cols].T)))
        # loop outputs are linear in the block outputs Y (block inputs are, through the connect map):
        # outputs = Y @ W.T with W = output_map[:, :ny] + output_map[:, ny:] @ connect_map
        om = np.asarray(loop.output_map, float)
        W = om[:, :self.ny] + om[:, self.ny:] @ cmap
        rows_one = np.all(np.count_nonzero(W, axis=1) == 1) and np.all(W[W != 0] == 1)
        if rows_one:
            #: columns of Y holding the loop outputs (a selection), and no matrix
            self.output_cols = np.argmax(W != 0, axis=1).astype(np.int64)
            self.output_matrix = None
        else:
            self.output_cols = np.flatnonzero(np.any(W != 0, axis=0)).astype(np.int64)
            self.output_matrix = W[:, self.output_cols]
        self._out_index = _as_slice(self.output_cols) if self.output_matrix is None else None
        # time-only source blocks (no states, no inputs, vectorised evaluate)
        self.sources = [i for i, k in enumerate(self.kernels)
                        if self.xs[i].stop == self.xs[i].start and self.ninputs[i] == 0
                        and callable(getattr(k, "evaluate", None))]

    def _order(self, cmap):
        n = len(self.kernels)
        deps = []
        for i in range(n):
            d = set()
            if self.kernels[i].feedthrough:
                rows = cmap[self.us[i]]
                for j in range(n):
                    if np.any(rows[:, self.ys[j]]):
                        d.add(j)
            deps.append(d)
        order, done = [], set()
        while len(order) < n:
            ready = [i for i in range(n) if i not in done and deps[i] <= done]
            if not ready:
                names = [self.loop.syslist[i].name for i in range(n) if i not in done]
                raise ValueError(f"algebraic loop among blocks {names}: every cycle needs a block without feedthrough")
            for i in ready:
                order.append(i)
                done.add(i)
        return order

    def block_index(self, name):
        """Position of the block called ``name`` in the loop."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no block named {name!r}; blocks are {self.names}") from None

    def output_index(self, base, n=3):
        """Columns of the loop outputs ``base[0..n-1]``."""
        labels = list(self.loop.output_labels)
        try:
            return [labels.index(f"{base}[{i}]") for i in range(n)]
        except ValueError:
            raise KeyError(f"the loop has no outputs {base}[0..{n - 1}]") from None

    def signal_columns(self, base, n=3):
        """Columns of ``Y`` (block outputs) carrying the loop signal ``base[0..n-1]``."""
        labels = [lab for sys in self.loop.syslist for lab in sys.output_labels]
        try:
            return np.array([labels.index(f"{base}[{i}]") for i in range(n)], np.int64)
        except ValueError:
            raise KeyError(f"no block outputs {base}[0..{n - 1}]") from None

    def block_of_column(self, col):
        """``(block index, output label)`` of the column ``col`` of ``Y``."""
        for i, s in enumerate(self.ys):
            if s.start <= col < s.stop:
                return i, self.loop.syslist[i].output_labels[col - s.start]
        raise IndexError(col)

    # ------------------------------------------------------------------ evaluation (one evaluator)
    def evaluate(self, t, x, Y, src=None, j=0):
        """Fill ``Y`` (preallocated ``x.shape[:-1] + (ny,)``) with the block outputs at ``(t, x)``.

        ``src`` is :meth:`source_block` of a block of time points and ``j``
        the index of ``t`` in it (``None``: sources evaluated at ``t``). Returns
        the list of the inputs of the stateful blocks (aligned with
        :attr:`stateful`), for :meth:`advance`. :attr:`current` is the index
        of the block being evaluated (for error reports).
        """
        kernels, xs, ys, gather = self.kernels, self.xs, self.ys, self.gather
        skip = ()
        if src:
            for n, i in enumerate(self.sources):
                v = src[n]
                Y[..., ys[i]] = v[j] if v.ndim == 2 else v[:, j]
            skip = self.sources
        for i in self.order:
            if i in skip:
                continue
            self.current = i
            kind, g = gather[i]
            if kind == "index":
                u = Y[..., g]
            else:
                u = Y[..., g[0]] @ g[1]
            Y[..., ys[i]] = kernels[i].output(t, x[..., xs[i]], u)
        self.current = None
        return [self.block_inputs(i, Y) for i in self.stateful]

    def block_inputs(self, i, Y):
        """Inputs of block ``i`` gathered from the block outputs ``Y``."""
        kind, g = self.gather[i]
        return Y[..., g] if kind == "index" else Y[..., g[0]] @ g[1]

    def signals(self, t, x):
        """Block outputs ``Y`` and inputs ``U`` at ``(t, x)``; shapes ``x.shape[:-1] + (ny,)``/``(nu,)``."""
        Y = np.zeros(x.shape[:-1] + (self.ny,))
        self.evaluate(t, x, Y)
        U = np.zeros(x.shape[:-1] + (self.nu,))
        for i in range(len(self.kernels)):
            if self.ninputs[i]:
                U[..., self.us[i]] = self.block_inputs(i, Y)
        return Y, U

    def advance(self, t, x, us, out=None):
        """Next state (sampled loops) or derivative (continuous) from :meth:`evaluate`'s block inputs."""
        if out is None:
            out = np.empty_like(x)
        for n, i in enumerate(self.stateful):
            self.current = i
            out[..., self.xs[i]] = self.kernels[i].update(t, x[..., self.xs[i]], us[n])
        self.current = None
        return out

    def advance_checked(self, t, x, us, out=None):
        """:meth:`advance` through the kernels' :meth:`~spherectl.blocks.Kernel.update_checked`.

        Returns ``(x_next, bad, block)``: ``bad`` flags rows a kernel refused to
        step (e.g. the plant met the singularity) and ``block`` the index of the
        first such block per row (-1 where none).
        """
        if out is None:
            out = np.empty_like(x)
        bad = blk = None
        for n, i in enumerate(self.stateful):
            self.current = i
            xn, b = self.kernels[i].update_checked(t, x[..., self.xs[i]], us[n])
            out[..., self.xs[i]] = xn
            if b is not None and b.any():
                b = np.asarray(b, bool).reshape(x.shape[:-1])
                if bad is None:
                    bad = np.zeros(x.shape[:-1], bool)
                    blk = np.full(x.shape[:-1], -1, np.int64)
                blk[b & ~bad] = i
                bad |= b
        self.current = None
        return out, bad, blk

    def rhs(self, t, x):
        """Right-hand side of a continuous loop (fused evaluation, then the stateful blocks' derivatives)."""
        Y = np.zeros(x.shape[:-1] + (self.ny,))
        return self.advance(t, x, self.evaluate(t, x, Y))

    @property
    def _select(self):
        """Deprecated (0.1 name, still read by ``sim/compiled/loop.py``): the loop outputs as an index of
        ``Y`` when they are a selection, else None. Use :attr:`output_cols` / :attr:`output_matrix`."""
        return self._out_index if self.output_matrix is None else None

    def loop_outputs(self, Y):
        """Loop outputs from the block outputs ``Y`` (the one output path)."""
        if self.output_matrix is None:
            return Y[..., self._out_index]
        return Y[..., self.output_cols] @ self.output_matrix.T

    def outputs_from_columns(self, Yc):
        """Loop outputs from the recorded columns ``Y[..., output_cols]``."""
        return Yc if self.output_matrix is None else Yc @ self.output_matrix.T

    # ------------------------------------------------------------------ fast sampled stepping
    def source_block(self, t):
        """Values of the source blocks on the time points ``t`` (a block of steps).

        Returns a list aligned with :attr:`sources`, each ``(n, nout)`` or
        ``(N, n, nout)`` for batched sources; empty when precomputation is off.
        """
        if not self.precompute:
            return []
        return [np.asarray(self.kernels[i].evaluate(t), float) for i in self.sources]

    def health_limits(self):
        """The one ``(qdot_max, cos_margin)`` of the blocks' health checks (:meth:`Kernel.health_limits`,
        the plant's fields): ``(inf, 0.0)`` when no block checks, None when blocks hold different limits."""
        lims = {lim for lim in (getattr(k, "health_limits", lambda: None)() for k in self.kernels) if lim is not None}
        if not lims:
            return (np.inf, 0.0)
        return lims.pop() if len(lims) == 1 else None

    def source_block_length(self, batch=1):
        """Time-block length keeping the source buffer below :data:`SOURCE_BUFFER` floats."""
        width = sum(self.ys[i].stop - self.ys[i].start for i in self.sources) or 1
        return int(np.clip(SOURCE_BUFFER // (width * max(1, batch)), 16, 1024))
