"""The one sampled stepping engine: N scenarios (N = 1 included) of a fused loop, in time blocks.

:func:`run_engine` steps a :class:`~spherectl.sim.fused.FusedLoop` whose
kernels may be stacked over ``N`` scenarios, with python-control's sampled
semantics: at step ``k`` the block outputs ``Y_k`` are evaluated from ``x_k``
(sources at ``t_k``) and recorded; then, if ``k + 1 < n_t``,
``x_{k+1} = update_i(t_k, x_k[xs_i], u_k[i])`` for every stateful block.
:func:`spherectl.simulate` (``N = 1``) and :func:`spherectl.run_batch` both run
on it.

Time runs in blocks (:meth:`FusedLoop.source_block_length` steps). Per block,
either the compiled whole-loop step runs (``CompiledLoop.run_block`` of
:mod:`spherectl.sim.compiled`, when that package is present, numba is on and
every block has a twin) or the NumPy per-step path below, with the same
semantics and failure codes:

====  ========================  ==============================================
code  reason                    detected
====  ========================  ==============================================
1     ``"non-finite state"``    on ``x_k`` before step ``k``
2     ``"qdot limit"``          a kernel's :meth:`~spherectl.blocks.Kernel.health` (plant ``|qdot| > qdot_max``)
3     ``"singular"``            health (``|cos beta| < cos_margin``) or the plant's RK4 stage
4     ``"non-finite output"``   a block output at step ``k``
5     ``"state out of range"``  health (plant ``|q| > Q_MAX``)
9     ``"<Error>: message"``    a kernel raised
====  ========================  ==============================================

A failed row is frozen: its recorded outputs and states are NaN from the
failing step on and the other rows continue unchanged. Plant-specific checks
are kernel hooks (``health``, ``update_checked``), not special cases here.
"""
from __future__ import annotations

import dataclasses
import inspect
import warnings

import numpy as np

from .._backend import use_numba
from .._validation import check_health_limits
from ..blocks import Kernel

from .compiled import NotCompilable, compile_loop  # numba itself is imported only when a loop compiles

__all__ = ["run_engine", "run_sampled", "EngineResult", "REASONS", "compiled_loop", "check_limits",
           "NoTwinWarning"]

REASONS = {1: "non-finite state", 2: "qdot limit", 3: "singular", 4: "non-finite output", 5: "state out of range"}
KERNEL_ERROR = 9


@dataclasses.dataclass
class EngineResult:
    """Outcome of :func:`run_engine` for ``N`` rows.

    Attributes
    ----------
    time : ndarray (n_t,)
    code : ndarray (N,) int8
        0 finished, else the failure code (see the module docstring).
    k_fail : ndarray (N,) int64
        Step index of the failure (-1 for finished rows).
    reason, block, signal : ndarray (N,) of str
        Why, in which block and on which state/signal a row failed (``""`` if it did not).
    recorded : ndarray (N, n_t, m) or None
        ``Y[:, out_cols]`` per step (NaN from the failure on).
    states : ndarray (N, n_t, nx) or None
    compiled : bool
        Whether the compiled loop step ran.
    exception : Exception or None
        The first kernel exception met (code 9), for chaining.
    """

    time: np.ndarray
    code: np.ndarray
    k_fail: np.ndarray
    reason: np.ndarray
    block: np.ndarray
    signal: np.ndarray
    recorded: np.ndarray = None
    states: np.ndarray = None
    compiled: bool = False
    exception: BaseException = None

    @property
    def failed(self):
        return self.code > 0

    @property
    def t_fail(self):
        """Failure time per row (NaN for finished rows)."""
        out = np.full(self.code.shape, np.nan)
        f = self.code > 0
        out[f] = self.time[np.clip(self.k_fail[f], 0, self.time.size - 1)]
        return out


def compiled_loop(fl, *, qdot_max=None, cos_margin=None):
    """The compiled loop step of ``fl`` (``CompiledLoop``), or ``(None, reason)`` when it cannot run.

    Returns ``(compiled, reason)``; ``compiled`` is None when the compiled
    package is absent, numba is off (:func:`spherectl.set_backend`) or a block
    has no numba twin. The health limits are the blocks' own
    (:meth:`FusedLoop.health_limits`) unless overridden.
    """
    if not use_numba():
        return None, "numba is off (backend 'numpy' or numba not installed)"
    try:
        return compile_loop(fl, qdot_max=qdot_max, cos_margin=cos_margin), ""
    except (NotCompilable, ImportError) as exc:
        if getattr(exc, "missing_twin", False):
            warnings.warn(f"the loop runs on NumPy, not compiled: {exc.reason}", NoTwinWarning, stacklevel=3)
        return None, str(getattr(exc, "reason", exc))


class NoTwinWarning(RuntimeWarning):
    """A sampled loop runs on NumPy because a block's kernel has no numba twin (neither laws nor a hand twin)."""


def check_limits(qdot_max, cos_margin):
    """Validated health-limit overrides ``(qdot_max, cos_margin)``: ``qdot_max > 0`` (``inf``: no limit),
    ``0 <= cos_margin < 1``; ``None`` (kept) means the blocks' own limits (the plant's fields,
    :func:`spherectl.spherical_motor`)."""
    q = None if qdot_max is None else check_health_limits(qdot_max, 0.0)[0]
    c = None if cos_margin is None else check_health_limits(np.inf, cos_margin)[1]
    return q, c


def deprecated_limits(qdot_max, cos_margin, where, stacklevel=3):
    """Warn (``DeprecationWarning``) when ``where`` was given the old engine arguments; return them validated."""
    if qdot_max is not None or cos_margin is not None:
        warnings.warn(f"{where}(qdot_max=..., cos_margin=...) is deprecated: the health limits are plant fields, "
                      "spherical_motor(qdot_max=..., cos_margin=...) (the values given here still override them)",
                      DeprecationWarning, stacklevel=stacklevel)
    return check_limits(qdot_max, cos_margin)


class _Run:
    """State of one engine run (status arrays, diagnosis)."""

    def __init__(self, fl, t, n, row_loop):
        self.fl, self.t, self.n = fl, t, n
        self.code = np.zeros(n, np.int8)
        self.k_fail = np.full(n, -1, np.int64)
        self.reason = np.full(n, "", dtype=object)
        self.block = np.full(n, "", dtype=object)
        self.signal = np.full(n, "", dtype=object)
        self.row_loop = row_loop
        self.exception = None
        self.any = False

    def fail(self, rows, code, k, block=None, signal=None, reason=None):
        for r in np.atleast_1d(rows):
            r = int(r)
            if self.code[r]:
                continue
            self.code[r] = code
            self.k_fail[r] = k
            self.reason[r] = reason or REASONS.get(code, "failed")
            if block is not None:
                self.block[r] = self.fl.names[block] if isinstance(block, (int, np.integer)) and block >= 0 else str(block)
            if signal is not None:
                self.signal[r] = signal
            self.any = True

    def state_label(self, col):
        return self.fl.loop.state_labels[col]

    def diagnose_state(self, r, x_row, code, k, block=None):
        """Fill block/signal for a state-level failure of row ``r`` at ``x_row``."""
        fl = self.fl
        if code == 1:
            col = int(np.flatnonzero(~np.isfinite(x_row))[0])
            i = next(i for i in fl.stateful if fl.xs[i].start <= col < fl.xs[i].stop)
            self.fail(r, 1, k, i, self.state_label(col))
            return
        if block is None or block < 0:  # find the block whose health flags it
            block = -1
            for i in fl.stateful:
                h = fl.kernels[i].health(x_row[None, fl.xs[i]], self.qdot_max, self.cos_margin) if \
                    fl.kernels[i].nstates else None
                if h is not None and h[0]:
                    block = i
                    break
        if block < 0:  # e.g. an RK4 stage met the singularity, not x_k: the first block with a health hook
            block = next((i for i in fl.stateful if type(fl.kernels[i]).health is not Kernel.health), -1)
        if block >= 0:
            loc = fl.kernels[block].health_detail(x_row[fl.xs[block]], code)
            self.fail(r, code, k, block, self.state_label(fl.xs[block].start + int(loc)))
        else:
            self.fail(r, code, k)

    def diagnose_output(self, r, Y_row, k):
        fl = self.fl
        bad = ~np.isfinite(Y_row)
        # first block in evaluation order with a non-finite output: where the failure arises
        for i in fl.order:
            cols = np.flatnonzero(bad[fl.ys[i]])
            if cols.size:
                self.fail(r, 4, k, i, fl.loop.syslist[i].output_labels[int(cols[0])])
                return
        self.fail(r, 4, k)


def run_engine(fl, t, x0, *, out_cols=None, record=True, record_states=False, consume=None, qdot_max=None,
               cos_margin=None, compiled="auto", row_loop=None, progress=None, metrics=None, metric_cols=None):
    """Step ``N`` scenarios of the sampled fused loop ``fl`` on the time grid ``t`` from ``x0`` ``(N, nx)``.

    Parameters
    ----------
    fl : FusedLoop
        Kernels possibly stacked over the ``N`` scenarios.
    t : ndarray (n_t,)
        Time points on the loop's ``dt`` grid.
    x0 : ndarray (N, nx)
    out_cols : array of int, optional
        Columns of the block outputs ``Y`` to record / consume (default
        ``fl.output_cols``, the loop outputs).
    record : bool
        Keep ``Y[:, out_cols]`` for every step (``(N, n_t, m)`` memory).
    record_states : bool
        Keep the states (``(N, n_t, nx)``).
    consume : callable, optional
        ``consume(k0, Yb)`` with ``Yb`` ``(N, nb, m)`` per time block (NaN for
        failed rows), e.g. streaming metrics.
    qdot_max, cos_margin : float, optional
        Overrides of the blocks' health limits (default: their own, the plant's
        ``qdot_max``/``cos_margin`` fields; :meth:`~spherectl.blocks.Kernel.health_limits`).
    compiled : "auto", bool or CompiledLoop
        ``"auto"``: the compiled loop step when it can run; ``False``: NumPy.
    row_loop : callable, optional
        ``row_loop(r) -> FusedLoop`` of scenario ``r`` alone: isolates a row
        whose kernels raise (without it, every row still running fails).
    progress : object with ``update(n)``, optional
    metrics : StreamingMetrics, optional
        Streaming metrics of the ``N`` rows, fed from the columns
        ``metric_cols`` of ``Y`` (``e`` then ``tau``): inside the compiled
        step when it runs (nothing recorded), else from recorded columns
        with :meth:`~spherectl.sim.metrics_stream.StreamingMetrics.update_block`.
        The metrics of failed rows are meaningless (discard them).

    Returns
    -------
    EngineResult

    Examples
    --------
    >>> import spherectl as sc
    >>> from spherectl.sim import FusedLoop, initial_states, time_grid
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 4.0, dt=dt),
    ...                       sc.controller("smc", dt=dt))
    >>> fl = FusedLoop(loop, sc.sim.batched_kernels(loop, {"switching.K": [0.004, 1e3]}))
    >>> res = run_engine(fl, time_grid(loop, 0.05), initial_states(fl, 0.0, 2), compiled=False)
    >>> res.code.tolist(), res.reason.tolist(), res.block.tolist()
    ([0, 2], ['', 'qdot limit'], ['', 'motor'])
    """
    t = np.asarray(t, float)
    nt = t.size
    x = np.array(x0, dtype=float, order="C")
    if x.ndim != 2 or x.shape[1] != fl.nx:
        raise ValueError(f"x0 must have shape (N, {fl.nx}), got {x.shape}")
    N = x.shape[0]
    cols = np.asarray(fl.output_cols if out_cols is None else out_cols, np.int64)
    qdot_max, cos_margin = check_limits(qdot_max, cos_margin)
    if not (compiled is None or isinstance(compiled, bool) or hasattr(compiled, "run_block")
            or (isinstance(compiled, str) and compiled == "auto")):
        raise ValueError(f"compiled must be 'auto', True, False or a CompiledLoop, got {compiled!r}")
    run = _Run(fl, t, N, row_loop)
    run.qdot_max, run.cos_margin = qdot_max, cos_margin
    rec = np.empty((N, nt, cols.size)) if record else None
    X = np.empty((N, nt, fl.nx)) if record_states else None
    cl = None
    if compiled is True or compiled == "auto":
        cl, _ = compiled_loop(fl, qdot_max=qdot_max, cos_margin=cos_margin)
    elif compiled is not False and compiled is not None:
        cl = compiled
    blen = fl.source_block_length(N)
    m_in = metrics is not None and cl is not None and _takes_metrics(cl)  # metrics inside the compiled step
    m_rec = metrics is not None and not m_in
    nrec = cols.size
    if m_rec:
        metric_cols = np.asarray(metric_cols, np.int64)
        cols = np.concatenate([cols, metric_cols])
    mkw = {"metrics": metrics, "metric_cols": metric_cols} if m_in else {}
    states_kw = cl is not None and record_states and _records_states(cl)
    if cl is not None and record_states and not states_kw:
        blen = 1  # this compiled step returns states only at block ends
    x_safe = x.copy()
    compiled_ran = cl is not None
    for k0 in range(0, nt, blen):
        tb = t[k0:k0 + blen]
        nb = tb.size
        last = k0 + nb >= nt
        if cl is not None:
            x_start = x.copy()
            try:
                if states_kw:
                    Xb = np.empty((N, nb, fl.nx))
                    Yb, cb, kfb = cl.run_block(tb, x, cols, last=last, states=Xb, **mkw, **({"k0": k0} if mkw else {}))
                    X[:, k0:k0 + nb] = Xb
                else:
                    if record_states:
                        X[:, k0] = x
                    Yb, cb, kfb = cl.run_block(tb, x, cols, last=last, **mkw, **({"k0": k0} if mkw else {}))
            except (ArithmeticError, ValueError, RuntimeError):
                # the compiled step raised (numba raises ZeroDivisionError where NumPy gives inf): redo this
                # block and the rest on the NumPy kernels, which report the fault per row (codes 1-9)
                x[:] = x_start
                x_safe[:] = x_start
                cl = None
                if m_in:  # the metrics go on from recorded columns (same accumulators)
                    m_in, m_rec, mkw = False, True, {}
                    metric_cols = np.asarray(metric_cols, np.int64)
                    cols = np.concatenate([cols, metric_cols])
        if cl is not None:
            Yb = np.asarray(Yb)
            new = np.flatnonzero((cb > 0) & (run.code == 0))
            for r in new:
                _diagnose_compiled(run, r, int(cb[r]), k0 + int(kfb[r]), x[r])
        else:
            Yb = _numpy_block(run, fl, tb, k0, x, x_safe, cols, last, X)
        if run.any:
            for r in np.flatnonzero(run.code > 0):
                j0 = run.k_fail[r] - k0
                if j0 < nb:
                    Yb[r, max(j0, 0):] = np.nan
        if m_rec:
            C = metrics.C
            with np.errstate(all="ignore"):  # failed rows hold NaN (their metrics are discarded)
                metrics.update_block(k0, Yb[:, :, nrec:nrec + C], Yb[:, :, nrec + C:nrec + 2 * C])
            Yb = Yb[:, :, :nrec]
        if rec is not None:
            rec[:, k0:k0 + nb] = Yb
        if consume is not None:
            consume(k0, Yb)
        if progress is not None:
            progress.update(nb)
    if X is not None and run.any:
        for r in np.flatnonzero(run.code > 0):
            X[r, max(run.k_fail[r], 0):] = np.nan
    return EngineResult(t, run.code, run.k_fail, run.reason.astype(str), run.block.astype(str),
                        run.signal.astype(str), rec, X, compiled_ran, run.exception)


def _takes_metrics(cl):
    """Whether ``cl.run_block`` accumulates streaming metrics (``metrics=``, ``metric_cols=``, ``k0=``)."""
    try:
        return "metrics" in inspect.signature(cl.run_block).parameters
    except (TypeError, ValueError):  # pragma: no cover - builtins without signatures
        return False


def run_sampled(fl, t, x0, *, record_states=True):
    """Sampled simulation of the fused loop ``fl`` on ``t`` from ``x0`` (``(nx,)`` or ``(N, nx)``), NumPy kernels.

    :func:`run_engine` with ``compiled=False`` and no ``qdot``/``cos`` limits (the
    reference the compiled step is tested against). This was ``FusedLoop.run_sampled``:
    it lives here so that the fused loop does not import the engine that imports it.

    Returns
    -------
    (X, Yout) : ndarray ``(..., n_t, nx)`` or None, ndarray ``(..., n_t, noutputs)``
        Time on axis -2; failed rows hold NaN from their failure on.

    Examples
    --------
    >>> import numpy as np, spherectl as sc
    >>> from spherectl.sim import FusedLoop, initial_state, time_grid
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=1e-3), sc.references.step(0.1, dt=1e-3),
    ...                       sc.controller("ctc", dt=1e-3))
    >>> X, Y = run_sampled(FusedLoop(loop), time_grid(loop, 0.01), initial_state(loop))
    >>> X.shape, Y.shape
    ((11, 6), (11, 30))
    """
    x0 = np.asarray(x0, float)
    single = x0.ndim == 1
    res = run_engine(fl, t, x0[None] if single else x0, record_states=record_states, compiled=False,
                     qdot_max=np.inf, cos_margin=0.0)
    X, Y = res.states, fl.outputs_from_columns(res.recorded)
    return (X[0] if single and X is not None else X), (Y[0] if single else Y)


def _records_states(cl):
    """Whether ``cl.run_block`` takes ``states=`` (an ``(N, nb, nx)`` array filled with ``x_k``)."""
    try:
        return "states" in inspect.signature(cl.run_block).parameters
    except (TypeError, ValueError):  # pragma: no cover - builtins without signatures
        return False


def _diagnose_compiled(run, r, code, k, x_row):
    fl = run.fl
    if code in (1, 2, 3, 5):
        run.diagnose_state(r, x_row, code, k)
        return
    # non-finite block output: re-evaluate the frozen state with the NumPy kernels to name the block
    row = run.row_loop(r) if run.row_loop is not None else (fl if run.n == 1 else None)
    if row is None:
        run.fail(r, code, k)
        return
    Y = np.zeros((1, row.ny))
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            row.evaluate(float(run.t[k]), x_row[None], Y)
        except Exception:  # noqa: BLE001 - diagnosis only
            run.fail(r, code, k)
            return
    run.diagnose_output(r, Y[0], k)


def _numpy_block(run, fl, tb, k0, x, x_safe, cols, last, X):
    """One time block on the NumPy kernels; updates ``x`` in place, returns ``(N, nb, m)`` recordings.

    Floating-point warnings are silenced here: non-finite values are detected and reported by the
    engine itself (codes 1 and 4) at the step where they arise.
    """
    with np.errstate(all="ignore"):
        return _numpy_steps(run, fl, tb, k0, x, x_safe, cols, X)


def _numpy_steps(run, fl, tb, k0, x, x_safe, cols, X):
    N = x.shape[0]
    nb = tb.size
    nt = run.t.size
    try:
        src = fl.source_block(tb)
    except (ArithmeticError, ValueError, RuntimeError):
        src = []  # a source refuses some time of this block: evaluate step by step to find where
    Y = np.zeros((fl.ny, N)).T  # column-major: each signal contiguous over the batch
    Yt = np.empty((nb, N, cols.size))  # time-major: each step's recording is contiguous
    sel = fl_slice(cols)
    health = [(i, fl.xs[i], fl.kernels[i]) for i in fl.stateful if type(fl.kernels[i]).health is not Kernel.health]
    qm, cm = run.qdot_max, run.cos_margin
    code = run.code
    isfinite = np.isfinite
    # one scenario: hand the kernels 1-D rows (views), ~10 % cheaper than (1, n) arrays and the exact
    # arithmetic of python-control's per-system calls
    xv, Yv = (x[0], Y[0]) if N == 1 else (x, Y)
    for j in range(nb):
        k = k0 + j
        tk = float(tb[j])
        # ---- state checks on x_k
        if not isfinite(x.sum()):  # one reduction; the per-row check only when something is off
            fin = isfinite(x).all(axis=1)
            for r in np.flatnonzero(~fin & (code == 0)):  # (an overflowing sum of finite values finds none)
                run.diagnose_state(r, x[r], 1, k)
        for i, xs, kern in health:
            h = kern.health(x[:, xs], qm, cm)
            if h is not None and h.any():
                for r in np.flatnonzero((h > 0) & (code == 0)):
                    run.diagnose_state(r, x[r], int(h[r]), k, i)
        if run.any:
            dead = code > 0
            x[dead] = x_safe[dead]  # park failed rows on a safe state (their outputs are discarded)
        if X is not None:
            X[:, k] = x
        # ---- outputs and the step
        try:
            us = fl.evaluate(tk, xv, Yv, src, j)
            if k + 1 < nt:
                xn, bad, blk = fl.advance_checked(tk, xv, us)
                if bad is not None and N == 1:
                    bad, blk = bad.reshape(1), blk.reshape(1)
            else:
                xn = bad = None
        except (ArithmeticError, ValueError, RuntimeError) as exc:
            us = None
            xn, bad, blk = _rows_one_by_one(run, fl, tk, k, x, Y, src, j, exc)
        Yt[j] = Y[:, sel]
        # non-finite outputs that matter reach the recorded signals or a stateful block's inputs in this
        # very step (feedthrough): check those (cheap), then name the first block in evaluation order
        if not (isfinite(Yt[j].sum()) and (us is None or all(isfinite(u.sum()) for u in us))):
            fin = isfinite(Y).all(axis=1)
            for r in np.flatnonzero(~fin & (code == 0)):
                run.diagnose_output(r, Y[r], k)
        if xn is not None:
            if bad is not None:
                for r in np.flatnonzero(bad & (code == 0)):
                    run.diagnose_state(r, x[r], 3, k + 1, int(blk[r]))
            xv[:] = xn
    return Yt.transpose(1, 0, 2)


def fl_slice(cols):
    """``cols`` as a slice when it is a contiguous ascending range (cheaper indexing)."""
    cols = np.asarray(cols)
    if cols.size and np.all(np.diff(cols) == 1):
        return slice(int(cols[0]), int(cols[-1]) + 1)
    return cols


def _rows_one_by_one(run, fl, tk, k, x, Y, src, j, exc):
    """After a kernel raised on the batch: evaluate and step the running rows one by one."""
    N = x.shape[0]
    block = fl.current
    fl.current = None
    if run.exception is None:
        run.exception = exc
    if run.row_loop is None or N == 1:
        rows = np.flatnonzero(run.code == 0)
        run.fail(rows, KERNEL_ERROR, k, block if block is not None else "",
                 reason=f"{type(exc).__name__}: {exc}"[:300])
        return None, None, None
    xn = x.copy()
    bad = np.zeros(N, bool)
    blk = np.full(N, -1, np.int64)
    for r in np.flatnonzero(run.code == 0):
        rl = run.row_loop(r)
        Yr = np.zeros((1, rl.ny))
        src_r = [v[r:r + 1] if v.ndim == 3 else v for v in src] if src else None
        try:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                us = rl.evaluate(tk, x[r:r + 1], Yr, src_r, j)
                if k + 1 < run.t.size:
                    xr, b, bk = rl.advance_checked(tk, x[r:r + 1], us)
                    xn[r] = xr[0]
                    if b is not None and b[0]:
                        bad[r], blk[r] = True, bk[0]
            Y[r] = Yr[0]
        except (ArithmeticError, ValueError, RuntimeError) as e:
            b = rl.current
            run.fail(r, KERNEL_ERROR, k, b if b is not None else "", reason=f"{type(e).__name__}: {e}"[:300])
            Y[r] = np.nan
    return xn, bad, blk
