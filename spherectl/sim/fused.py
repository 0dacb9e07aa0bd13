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
from scipy.integrate import solve_ivp

from ..blocks import Kernel, KernelSystem

__all__ = ["FusedLoop", "UnsupportedBlock"]

#: Upper bound (floats) of the buffer of precomputed source values per time block.
SOURCE_BUFFER = 2_000_000


class UnsupportedBlock(TypeError):
    """The loop contains a block the fused path cannot evaluate (not a spherectl kernel block or LTI)."""


class _LTIKernel(Kernel):
    """Kernel view of a ``control.StateSpace`` block: ``x' = A x + B u``, ``y = C x + D u``."""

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

    Raises
    ------
    UnsupportedBlock
        If a block is neither a spherectl kernel block nor LTI, or the loop has inputs.
    """

    def __init__(self, loop, kernels=None, *, precompute=True):
        if not isinstance(loop, control.InterconnectedSystem):
            raise UnsupportedBlock(f"fused simulation needs an InterconnectedSystem, got {type(loop).__name__}")
        if loop.ninputs:
            raise UnsupportedBlock("fused simulation handles loops without external inputs only")
        kernels = dict(kernels or {})
        self.loop = loop
        self.precompute = bool(precompute)
        self.dt = 0.0 if loop.dt in (0, None, True) else float(loop.dt)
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
        self.order = self._order(cmap)
        self.late = [i for i, k in enumerate(self.kernels) if not k.feedthrough and self.us[i].stop > self.us[i].start]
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
        om = np.asarray(loop.output_map, float)
        self.out_from_y = om[:, :self.ny]
        self.out_from_u = om[:, self.ny:]
        self._select = None
        if not np.any(self.out_from_u):
            rows_one = np.all(np.count_nonzero(self.out_from_y, axis=1) == 1) and np.all(self.out_from_y[self.out_from_y != 0] == 1)
            if rows_one:
                self._select = _as_slice(np.argmax(self.out_from_y != 0, axis=1))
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

    # ------------------------------------------------------------------ evaluation
    def signals(self, t, x):
        """Block outputs ``Y`` and inputs ``U`` at ``(t, x)``; shapes ``x.shape[:-1] + (ny,)``/``(nu,)``."""
        batch = x.shape[:-1]
        Y = np.zeros(batch + (self.ny,))
        U = np.zeros(batch + (self.nu,))
        for i in self.order:
            u = self._inputs(i, Y)
            U[..., self.us[i]] = u
            Y[..., self.ys[i]] = self.kernels[i].output(t, x[..., self.xs[i]], u)
        # blocks without feedthrough were evaluated before their inputs existed: gather them now
        for i in self.late:
            U[..., self.us[i]] = self._inputs(i, Y)
        return Y, U

    def _inputs(self, i, Y):
        kind, g = self.gather[i]
        if kind == "index":
            return Y[..., g]
        cols, Mt = g
        return Y[..., cols] @ Mt

    def step(self, t, x, U):
        """State derivative (continuous) or next state (sampled) given the block inputs ``U``."""
        out = np.empty_like(x)
        for i in self.stateful:
            out[..., self.xs[i]] = self.kernels[i].update(t, x[..., self.xs[i]], U[..., self.us[i]])
        return out

    def outputs(self, Y, U):
        """Loop outputs from block signals (the loop's ``output_map``)."""
        if self._select is not None:
            return Y[..., self._select]
        return Y @ self.out_from_y.T + U @ self.out_from_u.T

    def rhs(self, t, x):
        Y, U = self.signals(t, x)
        return self.step(t, x, U)

    # ------------------------------------------------------------------ fast sampled stepping
    def source_block(self, t):
        """Values of the source blocks on the time points ``t`` (a block of steps).

        Returns a list aligned with :attr:`sources`, each ``(n, nout)`` or
        ``(N, n, nout)`` for batched sources; empty when precomputation is off.
        """
        if not self.precompute:
            return []
        return [np.asarray(self.kernels[i].evaluate(t), float) for i in self.sources]

    def source_block_length(self, batch=1):
        """Time-block length keeping the source buffer below :data:`SOURCE_BUFFER` floats."""
        width = sum(self.ys[i].stop - self.ys[i].start for i in self.sources) or 1
        return int(np.clip(SOURCE_BUFFER // (width * max(1, batch)), 16, 1024))

    def evaluate(self, t, x, Y, src=None, j=0):
        """Fill ``Y`` (preallocated ``x.shape[:-1] + (ny,)``) with the block outputs at ``(t, x)``.

        ``src`` is :meth:`source_block` of a block of time points and ``j``
        the index of ``t`` in it. Returns the list of the inputs of the
        stateful blocks (aligned with :attr:`stateful`), for :meth:`advance`.
        """
        srcpos = {}
        if src:
            for n, i in enumerate(self.sources):
                v = src[n]
                Y[..., self.ys[i]] = v[j] if v.ndim == 2 else v[:, j]
                srcpos[i] = True
        kernels, xs, ys, gather = self.kernels, self.xs, self.ys, self.gather
        for i in self.order:
            if i in srcpos:
                continue
            kind, g = gather[i]
            if kind == "index":
                u = Y[..., g]
            else:
                u = Y[..., g[0]] @ g[1]
            Y[..., ys[i]] = kernels[i].output(t, x[..., xs[i]], u)
        us = []
        for i in self.stateful:
            kind, g = gather[i]
            us.append(Y[..., g] if kind == "index" else Y[..., g[0]] @ g[1])
        return us

    def advance(self, t, x, us, out=None):
        """Next state (sampled loops) from :meth:`evaluate`'s block inputs; writes into ``out`` if given."""
        if out is None:
            out = np.empty_like(x)
        for n, i in enumerate(self.stateful):
            out[..., self.xs[i]] = self.kernels[i].update(t, x[..., self.xs[i]], us[n])
        return out

    def run_sampled(self, t, x0, *, record_states=True):
        """Sampled simulation on ``t`` from ``x0`` (``(nx,)`` or ``(N, nx)``).

        Returns ``(X, Yout)`` with time on axis -2: ``(..., n_t, nx)`` and ``(..., n_t, noutputs)``.
        """
        t = np.asarray(t, float)
        x = np.array(x0, float)
        batch = x.shape[:-1]
        nt = t.size
        X = np.empty(batch + (nt, self.nx)) if record_states else None
        Yout = np.empty(batch + (nt, self.loop.noutputs))
        Y = np.zeros(batch + (self.ny,))
        blen = self.source_block_length(int(np.prod(batch)) if batch else 1)
        for k0 in range(0, nt, blen):
            tb = t[k0:k0 + blen]
            src = self.source_block(tb)
            for j in range(tb.size):
                k = k0 + j
                tk = float(tb[j])
                us = self.evaluate(tk, x, Y, src, j)
                if record_states:
                    X[..., k, :] = x
                Yout[..., k, :] = self.loop_outputs(Y)
                if k + 1 < nt:
                    x = self.advance(tk, x, us)
        return X, Yout

    def loop_outputs(self, Y):
        """Loop outputs from the block outputs ``Y`` (a column selection when the output map is one)."""
        return Y[..., self._select] if self._select is not None else self.outputs(Y, self._u_full(Y))

    def _u_full(self, Y):
        U = np.zeros(Y.shape[:-1] + (self.nu,))
        for i in range(len(self.kernels)):
            if self.ninputs[i]:
                U[..., self.us[i]] = self._inputs(i, Y)
        return U

    def simulate(self, t, x0, *, rtol=1e-7, atol=1e-9, solver="RK45", max_step=None):
        """Simulate one scenario on the time points ``t``; returns ``control.TimeResponseData``."""
        t = np.asarray(t, float)
        x0 = np.asarray(x0, float)
        if self.dt:
            X, Yout = self.run_sampled(t, x0)
        else:
            kw = {"max_step": max_step} if max_step else {}
            sol = solve_ivp(self.rhs, (t[0], t[-1]), x0, t_eval=t, method=solver, rtol=rtol, atol=atol, **kw)
            if not sol.success:
                raise RuntimeError(f"solve_ivp failed in fused simulation: {sol.message}")
            X = sol.y.T
            Yout = np.empty((t.size, self.loop.noutputs))
            for k, tk in enumerate(t):
                Y, U = self.signals(tk, X[k])
                Yout[k] = self.outputs(Y, U)
        return control.TimeResponseData(
            t, Yout.T, X.T, np.zeros((0, t.size)), issiso=False, output_labels=self.loop.output_labels,
            state_labels=self.loop.state_labels, input_labels=[], sysname=self.loop.name,
            title=f"Fused simulation of {self.loop.name}", return_x=True)
