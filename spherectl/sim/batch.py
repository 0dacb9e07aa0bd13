"""Batch simulation: N scenarios of one sampled loop at once, vectorised over the batch axis.

A *scenario set* is a dict mapping ``"block.field"`` to values stacked over
scenarios (leading axis ``N``), applied with :meth:`spherectl.blocks.Kernel.batched`:

* ``"motor.params"``: a :class:`~spherectl.motor.params.ParamBatch` (or a list
  of :class:`~spherectl.MotorParams`) — perturbed plants;
* ``"disturbance.seed"`` (``(N,)`` integers), ``"disturbance.power"`` (``(N,)`` or ``(N, 3)``);
* any kernel field, e.g. ``"switching.K"``, ``"switching.phi"``,
  ``"surface.lam"``, ``"equivalent.kd"``, ``"reference.radius"``; a per-axis field given
  as ``(N,)`` is broadcast to ``(N, 3)``;
* ``"x0"`` (``(N, nx)``) or ``"x0.<block>"`` (``(N, nstates)``): initial states
  (default: as :func:`spherectl.sim.simulate.initial_state`, the plant on the
  — possibly batched — reference).

A key may name several fields separated by ``+`` to set them together
(``"surface.lam+equivalent.kd"`` sweeps the SMC slope consistently).

Runs that diverge (a non-finite state, ``|qdot|`` above ``qdot_max``), approach
the Euler singularity (``|cos beta| < cos_margin``, checked on every state
before the plant is stepped, plus the plant's own check inside the RK4 stages)
or make a kernel raise are marked failed with the reason and time; their row is
frozen (parked on its initial state, outputs ignored, metrics NaN) and the
other rows continue unchanged.
"""
from __future__ import annotations

import dataclasses
import sys
import warnings

import numpy as np

from .._validation import SingularOrientationError
from ..motor import _numba_plant
from ..motor.params import MotorParams, ParamBatch
from ..motor.plant import MotorKernel
from .fused import FusedLoop
from .metrics_stream import StreamingMetrics
from .simulate import initial_state, time_grid

__all__ = ["run_batch", "BatchResult", "take_scenarios", "scenario_count", "batched_kernels"]

STATUS_OK, STATUS_FAILED = "ok", "failed"


# ---------------------------------------------------------------- scenario sets

def _is_param_list(v):
    return isinstance(v, (list, tuple)) and v and all(isinstance(p, MotorParams) for p in v)


def _normalise(scenarios):
    out = {}
    for key, v in dict(scenarios or {}).items():
        if not isinstance(key, str) or not key:
            raise TypeError(f"scenario keys must be 'block.field' strings, got {key!r}")
        if _is_param_list(v):
            v = MotorParams.stack(v)
        elif not isinstance(v, ParamBatch):
            v = np.asarray(v)
        out[key] = v
    return out


def _length(v):
    return len(v.Ia) if isinstance(v, ParamBatch) else (v.shape[0] if np.ndim(v) else None)


def scenario_count(scenarios, n=None):
    """Number of scenarios ``N`` of a scenario set (all values must agree; ``n`` when the set is empty)."""
    lens = {k: _length(v) for k, v in _normalise(scenarios).items()}
    bad = [k for k, v in lens.items() if v is None]
    if bad:
        raise ValueError(f"scenario values must be stacked over scenarios (leading axis N); {bad} are scalars")
    vals = set(lens.values())
    if n is not None:
        vals.add(int(n))
    if len(vals) > 1:
        raise ValueError(f"scenario values have different lengths: {lens}" + (f" and n={n}" if n is not None else ""))
    if not vals:
        raise ValueError("give scenario values or n")
    return vals.pop()


def take_scenarios(scenarios, idx):
    """The scenario set restricted to the scenario indices ``idx`` (keeps the batch axis)."""
    idx = np.asarray(idx, np.int64)
    out = {}
    for k, v in _normalise(scenarios).items():
        out[k] = ParamBatch(*(np.asarray(f)[idx] for f in v)) if isinstance(v, ParamBatch) else v[idx]
    return out


def _fit_field(kernel, field, value, n):
    """Shape ``value`` (stacked over ``n`` scenarios) like ``(n,) + shape(kernel.field)``."""
    if isinstance(value, ParamBatch):
        return value
    base = getattr(kernel, field)
    if isinstance(base, MotorParams):
        raise TypeError(f"field {field!r} holds MotorParams: pass a ParamBatch or a list of MotorParams")
    target = (n,) + np.shape(base)
    v = np.asarray(value)
    if v.shape == target:
        return v
    if v.ndim < len(target):
        v = v.reshape(v.shape + (1,) * (len(target) - v.ndim))
    return np.ascontiguousarray(np.broadcast_to(v, target))


def batched_kernels(fused_or_loop, scenarios, n=None):
    """``{block_name: batched kernel}`` for a scenario set (``x0`` keys are ignored)."""
    fl = fused_or_loop if isinstance(fused_or_loop, FusedLoop) else FusedLoop(fused_or_loop)
    scen = _normalise(scenarios)
    n = scenario_count(scen, n)
    fields = {}
    for key, v in scen.items():
        if key == "x0" or key.startswith("x0."):
            continue
        for path in key.split("+"):
            block, _, field = path.strip().partition(".")
            if not field:
                raise ValueError(f"scenario key {path!r} must be 'block.field'")
            i = fl.block_index(block)
            k = fl.kernels[i]
            if not dataclasses.is_dataclass(k) or field not in {f.name for f in dataclasses.fields(k)}:
                names = [f.name for f in dataclasses.fields(k)] if dataclasses.is_dataclass(k) else []
                raise KeyError(f"block {block!r} ({type(k).__name__}) has no field {field!r}; fields: {names}")
            fields.setdefault(block, {})[field] = _fit_field(k, field, v, n)
    return {b: fl.kernels[fl.block_index(b)].batched(**f) for b, f in fields.items()}


def _initial_states(fl, loop, scen, n, t0):
    """``(n, nx)`` initial states, mirroring :func:`initial_state` with batched kernels."""
    X = np.tile(initial_state(loop, None, t0=t0), (n, 1))
    ref = next((i for i, s in enumerate(loop.syslist) if "qd[0]" in s.output_labels and s.ninputs == 0), None)
    for i, k in enumerate(fl.kernels):
        xs = fl.xs[i]
        if xs.stop == xs.start:
            continue
        if isinstance(k, MotorKernel) and ref is not None:
            if ref is not None and fl.kernels[ref] is not loop.syslist[ref].kernel:
                y = np.asarray(fl.kernels[ref].output(t0, np.zeros((n, 0)), np.zeros((n, 0))), float)
                y = np.broadcast_to(y, (n, y.shape[-1]))
                lab = loop.syslist[ref].output_labels
                X[:, xs] = np.concatenate([y[:, [lab.index(f"qd[{j}]") for j in range(3)]],
                                           y[:, [lab.index(f"qd_dot[{j}]") for j in range(3)]]], -1)
        elif k is not getattr(loop.syslist[i], "kernel", None):
            X[:, xs] = np.broadcast_to(np.asarray(k.initial_state(), float), (n, xs.stop - xs.start))
    if "x0" in scen:
        v = np.asarray(scen["x0"], float)
        if v.shape != (n, fl.nx):
            raise ValueError(f"scenario 'x0' must have shape ({n}, {fl.nx}), got {v.shape}")
        X[:] = v
    for key, v in scen.items():
        if key.startswith("x0."):
            i = fl.block_index(key[3:])
            w = fl.xs[i].stop - fl.xs[i].start
            v = np.asarray(v, float)
            if v.shape != (n, w):
                raise ValueError(f"scenario {key!r} must have shape ({n}, {w}), got {v.shape}")
            X[:, fl.xs[i]] = v
    # settling blocks (derivative filters) start at rest on their batched initial input, as initial_state does
    overridden = {key[3:] for key in scen if key.startswith("x0.")}
    settling = [i for i, k in enumerate(fl.kernels)
                if getattr(k, "settles", False) and loop.syslist[i].name not in overridden]
    if settling and "x0" not in scen:
        _, U = fl.signals(t0, X)
        for i in settling:
            X[:, fl.xs[i]] = np.broadcast_to(fl.kernels[i].settled_state(U[:, fl.us[i]]), (n, fl.xs[i].stop - fl.xs[i].start))
    return X


# ---------------------------------------------------------------- result

@dataclasses.dataclass
class BatchResult:
    """Result of :func:`run_batch`.

    Attributes
    ----------
    time : ndarray (n_t,)
    status : ndarray (N,) of str
        ``"ok"`` or ``"failed"``.
    reason : ndarray (N,) of str
        Why a run failed (``"non-finite state"``, ``"qdot limit"``, ``"singular"``,
        ``"<Exception>: message"``), ``""`` for runs that finished.
    t_fail : ndarray (N,)
        Time at which a run was stopped (NaN for finished runs).
    metrics : dict of ndarray
        Streaming metrics (see :data:`spherectl.sim.metrics_stream.METRIC_NAMES`),
        ``(N, 3)`` per axis or ``(N,)``; NaN for failed runs.
    outputs, states : ndarray (N, n_t, n) or None
        Full trajectories when ``keep=True`` (NaN after a failure).
    output_labels, state_labels : list of str
    """

    time: np.ndarray
    status: np.ndarray
    reason: np.ndarray
    t_fail: np.ndarray
    metrics: dict
    outputs: np.ndarray = None
    states: np.ndarray = None
    output_labels: list = None
    state_labels: list = None

    @property
    def n(self):
        return self.status.size

    @property
    def ok(self):
        return self.status == STATUS_OK

    def signal(self, base, n=3):
        """Trajectory of the loop outputs ``base[0..n-1]``, ``(N, n_t, n)`` (needs ``keep=True``)."""
        if self.outputs is None:
            raise ValueError("trajectories were not kept: run with keep=True")
        cols = [self.output_labels.index(f"{base}[{i}]") for i in range(n)]
        return self.outputs[:, :, cols]

    def response(self, i):
        """Scenario ``i`` as a ``control.TimeResponseData`` (needs ``keep=True``)."""
        import control

        if self.outputs is None:
            raise ValueError("trajectories were not kept: run with keep=True")
        return control.TimeResponseData(self.time, self.outputs[i].T, self.states[i].T, np.zeros((0, self.time.size)),
                                        issiso=False, output_labels=self.output_labels, state_labels=self.state_labels,
                                        input_labels=[], return_x=True)


# ---------------------------------------------------------------- engine

def _progress(progress, total, desc):
    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)())
    if not progress:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is optional
        return None
    return tqdm(total=total, desc=desc, leave=False)


class _Engine:
    """Stepping of a batched FusedLoop with failure masking."""

    def __init__(self, loop, scen, n, *, qdot_max, cos_margin, precompute):
        self.loop = loop
        self.scen = scen
        self.n = n
        base = FusedLoop(loop, precompute=precompute)
        self.kernels = batched_kernels(base, scen, n)
        self.fl = FusedLoop(loop, self.kernels, precompute=precompute)
        self.precompute = precompute
        self.plants = [i for i, k in enumerate(self.fl.kernels) if isinstance(k, MotorKernel)]
        self.qdot_max = float(qdot_max)
        self.cos_margin = float(cos_margin)
        self._rows = {}

    # -- per-row fallback -------------------------------------------------------------
    def row_loop(self, r):
        if r not in self._rows:
            sub = take_scenarios(self.scen, [r])
            self._rows[r] = FusedLoop(self.loop, batched_kernels(self.loop, sub, 1) if sub else None,
                                      precompute=self.precompute)
        return self._rows[r]

    def check(self, x):
        """Per-row failure reason codes at state ``x`` (0: fine)."""
        code = np.zeros(self.n, np.int8)
        fin = np.isfinite(x).all(axis=1)
        code[~fin] = 1
        for i in self.plants:
            xs = x[:, self.fl.xs[i]]
            with np.errstate(invalid="ignore"):
                fast = np.abs(xs[:, 3:6]).max(axis=1) > self.qdot_max
                sing = np.abs(np.cos(xs[:, 1])) < self.cos_margin
            code[(code == 0) & fast] = 2
            code[(code == 0) & sing] = 3
        return code

    def advance(self, t, x, us):
        """Next state and per-row failure flags of the plant step (no exception for singular rows)."""
        fl = self.fl
        out = np.empty_like(x)
        bad = np.zeros(self.n, bool)
        for n_, i in enumerate(fl.stateful):
            k = fl.kernels[i]
            xi = x[:, fl.xs[i]]
            if isinstance(k, MotorKernel) and k.dt and _numba_plant.use_numba():
                xn, b = k.step_masked(xi, k.torque(us[n_]))
                bad |= b
            else:
                xn = k.update(t, xi, us[n_])
            out[:, fl.xs[i]] = xn
        return out, bad

    def step_rows(self, t, x, rows, j, advance, src_row):
        """Evaluate and step the given rows one by one (after a batch exception)."""
        Yr, xn, err = {}, {}, {}
        for r in rows:
            fl = self.row_loop(r)
            try:
                Y = np.zeros((1, fl.ny))
                with warnings.catch_warnings(), np.errstate(all="ignore"):
                    warnings.simplefilter("ignore")
                    us = fl.evaluate(t, x[r:r + 1], Y, src_row(r), j)
                    xr = fl.advance(t, x[r:r + 1], us) if advance else x[r:r + 1]
                Yr[r], xn[r] = Y[0], xr[0]
            except (ArithmeticError, ValueError) as exc:  # SingularOrientationError is a ValueError
                err[r] = "singular" if isinstance(exc, SingularOrientationError) else f"{type(exc).__name__}: {exc}"[:200]
        return Yr, xn, err


_REASONS = {1: "non-finite state", 2: "qdot limit", 3: "singular"}


def run_batch(loop, T, scenarios=None, *, n=None, keep=False, metrics=True, t_start=None, cutoff=20.0, hf=True,
              qdot_max=1e3, cos_margin=1e-2, precompute=True, progress=False):
    """Simulate ``N`` scenarios of a sampled loop at once.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A sampled (``dt > 0``) loop from :func:`spherectl.closed_loop` with
        outputs ``e[0..2]`` and ``tau[0..2]`` (for the metrics).
    T : float or array_like
        Horizon (s) or time points, as for :func:`spherectl.simulate`.
    scenarios : dict, optional
        Scenario set (see the module docstring).
    n : int, optional
        Number of scenarios when ``scenarios`` is empty (identical runs).
    keep : bool
        Keep full trajectories (``(N, n_t, n)`` memory); otherwise only the
        streaming metrics are kept (``O(N)`` memory).
    metrics : bool
        Compute the streaming metrics of ``e`` and ``tau``.
    t_start, cutoff, hf
        Metric window start, chattering cutoff (Hz) and whether to compute
        the HF power fraction (see :class:`~spherectl.sim.metrics_stream.StreamingMetrics`).
    qdot_max : float
        A run whose ``|qdot|`` exceeds this (rad/s) is stopped as diverged.
    cos_margin : float
        A run whose ``|cos beta|`` falls below this is stopped as singular
        (before the plant kernel's own check, ``1e-6``, would raise).
    precompute : bool
        Evaluate source blocks per block of time steps (:class:`FusedLoop`).
    progress : bool or None
        tqdm progress over time blocks (None: only when stderr is a terminal).

    Returns
    -------
    BatchResult
    """
    if loop.dt in (0, None, True):
        raise ValueError("run_batch needs a sampled loop (every block with dt > 0)")
    scen = _normalise(scenarios)
    N = scenario_count(scen, n)
    t = time_grid(loop, T)
    eng = _Engine(loop, scen, N, qdot_max=qdot_max, cos_margin=cos_margin, precompute=precompute)
    fl = eng.fl
    x0 = _initial_states(fl, loop, scen, N, float(t[0]))
    x = x0.copy()
    nt = t.size
    sel = fl._select
    ycols = np.arange(fl.ny)[sel] if sel is not None else None
    if metrics:
        e_cols = ycols[fl.output_index("e")] if ycols is not None else None
        tau_cols = ycols[fl.output_index("tau")] if ycols is not None else None
        acc = StreamingMetrics(t, (N, 3), t_start=t_start, cutoff=cutoff, hf=hf)
    outputs = np.empty((N, nt, loop.noutputs)) if keep else None
    states = np.empty((N, nt, fl.nx)) if keep else None
    code = np.zeros(N, np.int8)  # 0 running, >0 failed
    reason = np.full(N, "", dtype=object)
    t_fail = np.full(N, np.nan)
    failed_any = False
    Y = np.zeros((fl.ny, N)).T  # column-major: each signal contiguous over the batch
    blen = fl.source_block_length(N)
    bar = _progress(progress, nt, "batch")

    def fail(rows, why, tk):
        nonlocal failed_any
        rows = np.asarray(rows)
        rows = rows[code[rows] == 0]
        if rows.size:
            code[rows] = 9
            reason[rows] = why
            t_fail[rows] = tk
            failed_any = True

    for k0 in range(0, nt, blen):
        tb = t[k0:k0 + blen]
        src = fl.source_block(tb)
        for j in range(tb.size):
            k = k0 + j
            tk = float(tb[j])
            if failed_any:
                x[code > 0] = x0[code > 0]  # park failed rows on a safe state
            c = eng.check(x)
            c[code > 0] = 0
            if c.any():
                for v, why in _REASONS.items():
                    fail(np.flatnonzero(c == v), why, tk)
                x[code > 0] = x0[code > 0]
            try:
                with np.errstate(all="ignore"):
                    us = fl.evaluate(tk, x, Y, src, j)
                    xn, bad = eng.advance(tk, x, us) if k + 1 < nt else (None, None)
            except (ArithmeticError, ValueError):
                rows = np.flatnonzero(code == 0)
                Yr, xr, err = eng.step_rows(tk, x, rows, j, k + 1 < nt,
                                            lambda r: [v[r:r + 1] if v.ndim == 3 else v for v in src] if src else None)
                for r, why in err.items():
                    fail([r], why, float(t[k + 1]) if why == "singular" and k + 1 < nt else tk)
                xn = x.copy()
                for r in Yr:
                    Y[r] = Yr[r]
                    xn[r] = xr[r]
                bad = np.zeros(N, bool)
                us = None
            yo = fl.loop_outputs(Y) if (keep or (metrics and e_cols is None)) else None
            if metrics:
                with np.errstate(all="ignore"):  # failed rows may hold garbage; their metrics become NaN
                    if e_cols is not None:
                        acc.update(k, Y[:, e_cols], Y[:, tau_cols])
                    else:
                        acc.update(k, yo[:, fl.output_index("e")], yo[:, fl.output_index("tau")])
            if keep:
                states[:, k] = x
                outputs[:, k] = yo
            if xn is not None:
                if bad is not None and bad.any():
                    fail(np.flatnonzero(bad), "singular", float(t[k + 1]))
                x = xn
        if bar is not None:
            bar.update(tb.size)
    if bar is not None:
        bar.close()
    status = np.where(code > 0, STATUS_FAILED, STATUS_OK)
    with np.errstate(all="ignore"):
        res = acc.result() if metrics else {}
    failed = code > 0
    for v in res.values():
        v[failed] = np.nan
    if keep and failed.any():
        for r in np.flatnonzero(failed):
            kf = int(np.searchsorted(t, t_fail[r]))
            outputs[r, kf:] = np.nan
            states[r, kf:] = np.nan
    return BatchResult(t, status.astype(str), reason.astype(str), t_fail, res, outputs, states,
                       list(loop.output_labels), list(loop.state_labels))
