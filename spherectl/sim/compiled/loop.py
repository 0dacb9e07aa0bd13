"""``compile_loop``: one compiled step function for a whole sampled loop, and its runner."""
from __future__ import annotations

import numpy as np

from ..._backend import numba_available, use_numba
from .codegen import first_compile
from .registry import NotCompilable
from .threads import run_rows

__all__ = ["compile_loop", "CompiledLoop", "simulate_compiled", "FAILURE_CODES"]

#: Failure codes of :meth:`CompiledLoop.run_block` (0: the row ran through).
FAILURE_CODES = {1: "non-finite state", 2: "qdot limit", 3: "singular", 4: "non-finite output",
                 5: "state out of range"}


def _fused(loop, kernels=None):
    from ..fused import FusedLoop, UnsupportedBlock

    if isinstance(loop, FusedLoop):
        if kernels:
            raise ValueError("kernels can only be given with an InterconnectedSystem, not a FusedLoop")
        return loop
    try:
        return FusedLoop(loop, kernels)
    except UnsupportedBlock as exc:
        raise NotCompilable(str(exc)) from None


class CompiledLoop:
    """A sampled loop compiled into one numba step function (build with :func:`compile_loop`).

    Attributes
    ----------
    fused : FusedLoop
        The loop it was compiled from.
    spec : LoopSpec
        The step as data (block order, wiring, parameters), see :mod:`.spec`.
    n : int
        Scenarios the kernels' parameters are stacked over (1 when unbatched;
        an unbatched loop also runs any number of identical rows).
    """

    def __init__(self, fused, spec, qdot_max, cos_margin):
        self.fused = fused
        self.spec = spec
        self.n = spec.n
        self.qdot_max = float(qdot_max)
        self.cos_margin = float(cos_margin)
        self._args = {}
        from .codegen import compiled_step

        # one compiled variant for every N: rows are split over threads (see threads()), not prange
        self._step = compiled_step(spec, parallel=False)

    @property
    def nx(self):
        return self.spec.nx

    @property
    def ny(self):
        return self.spec.ny

    def _values(self, N):
        if N not in self._args:
            from .spec import loop_spec

            spec = self.spec
            if N != spec.n:
                if spec.n != 1:
                    raise ValueError(f"x has {N} rows but the loop's kernels are stacked over {spec.n} scenarios")
                spec = loop_spec(self.fused, N)
            args = []
            for blk, vals in zip(spec.blocks, spec.values):
                for (kind, *_), v in zip(blk.params, vals):
                    if kind != "scratch":
                        args.append(v)
                if blk.gather[0] == "matrix":
                    args.append(vals[-1])
                if blk.shareable:
                    args.append(np.bool_(blk.shared))
            # read-only views throughout: the unbatched loop's arrays are frozen (read-only) while a
            # re-stacked spec's are fresh, and numba types the two differently. One type for every N:
            # the one compiled step serves every batch size without a second compilation.
            self._args = {N: tuple(_readonly(a) for a in args)}  # keep one batch size (memory)
        return self._args[N]

    def run_block(self, t_block, x, out_cols, *, last=False, states=None, metrics=None, metric_cols=None, k0=0):
        """Run the steps at the times ``t_block`` on every row of ``x``.

        Step ``k`` (python-control's sampled semantics): checks on ``x_k``,
        block outputs ``Y_k`` (sources at ``t_k``), record ``Y_k[out_cols]``,
        then ``x_{k+1} = update(t_k, x_k, u_k)`` unless ``last`` and ``k`` is
        the final step of the block.

        Parameters
        ----------
        t_block : ndarray (nb,)
            Time points of the block.
        x : ndarray (N, nx), float64, C-contiguous
            States at ``t_block[0]``; overwritten with the states after the
            block (``x_{k0+nb}``, or ``x_{k0+nb-1}`` when ``last``).
        out_cols : ndarray (m,) of int64
            Columns of the block-output vector ``Y`` to record.
        last : bool
            The block ends the simulation (no update after its final step).
        states : ndarray (N, nb, nx), optional
            Filled with the states ``x_k`` at every step of the block (NaN
            from a row's failure on); C-contiguous float64.
        metrics : StreamingMetrics, optional
            Metrics of ``N`` rows, accumulated inside the step from the
            columns ``metric_cols`` of ``Y`` (``e`` then ``tau``, ``C`` each);
            ``k0``: index of ``t_block[0]`` in ``metrics.t``. A failing row's
            metrics are meaningless (the caller discards them).

        Returns
        -------
        Yrec : ndarray (N, nb, m)
            Recorded outputs; NaN from a row's failure on.
        code : ndarray (N,) of int8
            0 when the row ran through, else the first failure
            (:data:`FAILURE_CODES`): 1 non-finite state, 2 ``|qdot| > qdot_max``,
            3 ``|cos beta| < cos_margin`` or the plant's RK4 stage met the
            singularity, 4 a non-finite block output, 5 an angle beyond the
            plant's ``Q_MAX``. Codes 1, 2, 5 and the
            ``cos_margin`` check are on ``x_k`` before step ``k``; code 4 on
            ``Y_k``; an RK4 stage failure while computing ``x_{k+1}`` is
            reported at ``k + 1``.
        k_fail : ndarray (N,) of int64
            Step of the first failure relative to the block start (-1: none).
            A failed row is frozen: ``x`` keeps the last state that was
            checked (the one that failed, or ``x_k`` for an RK4 failure at
            ``k + 1``); the caller tracks failed rows across blocks (a row
            that is non-finite on entry is simply reported again).
        """
        tb = np.ascontiguousarray(t_block, dtype=float)
        if tb.ndim != 1:
            raise ValueError(f"t_block must be 1-D, got shape {tb.shape}")
        if not isinstance(x, np.ndarray) or x.dtype != np.float64 or not x.flags.c_contiguous or x.ndim != 2:
            raise TypeError("x must be a C-contiguous float64 array of shape (N, nx) (it is updated in place)")
        if x.shape[1] != self.nx:
            raise ValueError(f"x must have {self.nx} columns (the loop's states), got shape {x.shape}")
        cols = np.ascontiguousarray(out_cols, dtype=np.int64)
        if cols.ndim != 1 or (cols.size and (cols.min() < 0 or cols.max() >= self.ny)):
            raise ValueError(f"out_cols must be a 1-D array of indices in [0, {self.ny}), got {out_cols!r}")
        N, nb = x.shape[0], tb.size
        args = self._values(N)
        Yrec = np.empty((N, nb, cols.size))
        if states is None:
            Xrec = np.empty((N, nb, 0))
        else:
            Xrec = states
            if (not isinstance(Xrec, np.ndarray) or Xrec.dtype != np.float64 or not Xrec.flags.c_contiguous
                    or Xrec.shape != (N, nb, self.nx)):
                raise ValueError(f"states must be a C-contiguous float64 array of shape {(N, nb, self.nx)}")
        code = np.zeros(N, np.int8)
        kfail = np.full(N, -1, np.int64)
        if metrics is not None:
            mcols = np.ascontiguousarray(metric_cols, dtype=np.int64)
            if metrics.R != N or mcols.shape != (2 * metrics.C,):
                raise ValueError(f"metrics must be for {N} rows with 2 x {metrics.C} metric_cols, got "
                                 f"{metrics.R} rows and {mcols.shape}")
            # a tile of DFT weights shared by the rows pays off for many rows; a few read the tables
            mk0, origin, hf, MS, MX, MW, MCOS, MSIN, mb0 = metrics.compiled_args(int(k0), nb, tile=N >= TILE_ROWS)
            mon, mt = True, metrics.t
        else:
            mon, mcols, mk0, origin, hf, mt, mb0 = False, _NO_COLS, 0, 0.0, False, _NO_T, 1
            MS, MX, MW, MCOS, MSIN = _NO_S, _NO_X, _NO_W, _NO_T, _NO_T
        if nb:
            fixed = (tb, x, cols, bool(last), Yrec, Xrec, code, kfail, self.qdot_max, self.cos_margin,
                     mon, mcols, int(mk0), mt, int(k0), float(origin), bool(hf), MS, MX, MW, MCOS, MSIN, int(mb0)) + args
            first_compile(self._step, fixed)  # once, under a lock shared with other processes
            run_rows(self._step, N, fixed)
        return Yrec, code, kfail

    def source(self, parallel=False):
        """The generated Python source of the step (what a C generator would emit, in Python)."""
        from .codegen import step_source

        return step_source(self.spec, parallel)

    def output_columns(self):
        """Columns of ``Y`` that are the loop outputs, or None when the output map is not a selection."""
        fl = self.fused
        if hasattr(fl, "output_matrix"):  # FusedLoop with output_cols / output_matrix (engine branch)
            return None if fl.output_matrix is not None else np.asarray(fl.output_cols, np.int64)
        sel = fl._select
        return None if sel is None else np.arange(self.ny)[sel]


def _readonly(a):
    if isinstance(a, np.ndarray) and a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


#: Rows from which a block's DFT weights are built once as a tile (fewer rows read them from the tables).
TILE_ROWS = 64
_NO_COLS = np.zeros(0, np.int64)
_NO_T = np.zeros(1)
_NO_S = np.zeros((0, 0))
_NO_X = np.zeros((0, 0, 0))
_NO_W = np.zeros((0, 0))


def compile_loop(fused, *, qdot_max=None, cos_margin=None):
    """Compile a sampled loop into one numba step function.

    Parameters
    ----------
    fused : FusedLoop or control.InterconnectedSystem
        The loop (kernels possibly stacked over ``N`` scenarios with
        :meth:`~spherectl.blocks.Kernel.batched`).
    qdot_max, cos_margin : float, optional
        Health limits of :meth:`CompiledLoop.run_block` (rad/s; ``|cos beta|``); default the
        blocks' own (the plant's fields, :meth:`~spherectl.sim.fused.FusedLoop.health_limits`).

    Returns
    -------
    CompiledLoop

    Raises
    ------
    NotCompilable
        numba is missing or switched off (``spherectl.set_backend("numpy")``),
        the loop is continuous-time, or a block kernel has no numba twin (the
        message names it).

    Examples
    --------
    >>> import numpy as np, spherectl as sc
    >>> from spherectl.sim.compiled import compile_loop
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> cl = compile_loop(sc.sim.FusedLoop(loop))
    >>> x = sc.sim.initial_state(loop)[None].copy()
    >>> Y, code, k_fail = cl.run_block(np.arange(100) * dt, x, cl.output_columns(), last=True)
    >>> Y.shape, int(code[0])
    ((1, 100, 36), 0)
    """
    if not numba_available():
        raise NotCompilable("numba is not installed (pip install spherectl[fast])")
    if not use_numba():
        raise NotCompilable("the backend is 'numpy' (spherectl.set_backend)")
    from .spec import loop_spec

    fl = _fused(fused)
    if qdot_max is None or cos_margin is None:
        own = fl.health_limits()
        if own is None:
            raise NotCompilable("the blocks hold different health limits (qdot_max, cos_margin); the compiled "
                                "step checks one pair")
        qdot_max = own[0] if qdot_max is None else qdot_max
        cos_margin = own[1] if cos_margin is None else cos_margin
    spec = loop_spec(fl, _infer_n(fl))
    return CompiledLoop(fl, spec, qdot_max, cos_margin)


def _infer_n(fl):
    """Number of scenarios the kernels are stacked over (1 when none is)."""
    from .registry import twin_for

    sizes = set()
    for name, k in zip(fl.names, fl.kernels):
        try:
            tw = twin_for(k)
        except NotCompilable as exc:
            raise NotCompilable(f"block {name!r}: {exc.reason}", missing_twin=exc.missing_twin) from None
        for p in tw.params(k, 1):
            if p.kind != "batched":
                continue
            a = np.asarray(p.value)
            if a.ndim == len(p.tail) + 1:
                sizes.add(a.shape[0])
    sizes.discard(1)
    if len(sizes) > 1:
        raise ValueError(f"kernels are stacked over different numbers of scenarios: {sorted(sizes)}")
    return sizes.pop() if sizes else 1


def simulate_compiled(loop, t, x0, *, kernels=None, qdot_max=None, cos_margin=None):
    """Simulate a sampled loop with the compiled step on the time points ``t``.

    Parameters
    ----------
    loop : control.InterconnectedSystem or FusedLoop or CompiledLoop
    t : array_like (nt,)
    x0 : array_like (nx,) or (N, nx)
        Initial state(s) (e.g. :func:`spherectl.sim.initial_state`).
    kernels : dict, optional
        ``{block: kernel}`` replacements (e.g. batched kernels), as for FusedLoop.

    Returns
    -------
    control.TimeResponseData
        For a 1-D ``x0`` (outputs and states named as the loop's).
    (outputs, code, k_fail) : (N, nt, noutputs) ndarray, (N,) int8, (N,) int64
        For a 2-D ``x0``.

    Raises
    ------
    NotCompilable
        As :func:`compile_loop`.
    RuntimeError
        For a 1-D ``x0`` whose run failed (the message gives the reason and time).

    Examples
    --------
    >>> import numpy as np, spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> t = np.arange(201) * dt
    >>> resp = simulate_compiled(loop, t, sc.sim.initial_state(loop))
    >>> e = resp.outputs[resp.output_labels.index("e[1]")]
    >>> bool(np.abs(e).max() < 1e-3)   # the rotor tracks the circle
    True
    """
    import control

    cl = loop if isinstance(loop, CompiledLoop) else compile_loop(_fused(loop, kernels), qdot_max=qdot_max,
                                                                  cos_margin=cos_margin)
    t = np.asarray(t, float)
    x = np.array(x0, dtype=float, ndmin=1)
    single = x.ndim == 1
    x = np.ascontiguousarray(np.atleast_2d(x))
    cols = cl.output_columns()
    X = np.empty((x.shape[0], t.size, cl.nx)) if single else None
    Yrec, code, kf = cl.run_block(t, x, np.arange(cl.ny) if cols is None else cols, last=True, states=X)
    out = Yrec if cols is not None else cl.fused.loop_outputs(Yrec)
    if not single:
        return out, code, kf
    if code[0]:
        raise RuntimeError(f"compiled simulation failed at t = {t[kf[0]] if kf[0] < t.size else t[-1]:g} s: "
                           f"{FAILURE_CODES[int(code[0])]}")
    lp = cl.fused.loop
    return control.TimeResponseData(t, out[0].T, X[0].T, np.zeros((0, t.size)), issiso=False,
                                    output_labels=lp.output_labels, state_labels=lp.state_labels, input_labels=[],
                                    sysname=lp.name, title=f"Compiled simulation of {lp.name}", return_x=True)
