"""Batch simulation: N scenarios of one sampled loop at once, vectorised over the batch axis.

A *scenario set* maps keys to values stacked over scenarios (leading axis
``N``); the keys are spherectl's one naming of parameters (see
:mod:`spherectl.sim.scenarios`): ``"block.field"`` (``"switching.K"``,
``"motor.params"`` with a :class:`~spherectl.motor.params.ParamBatch` or a list
of :class:`~spherectl.MotorParams`, ``"disturbance.seed"``, ...), loop-wide
names (``"lam"`` moves the surface and the SMC equivalent together),
``"a.f+b.g"``, and ``"x0"`` / ``"x0.<block>"`` for initial states (default: as
:func:`spherectl.sim.initial_state`, the plant on the — possibly batched —
reference). Values are checked like the constructors' arguments.

Runs that diverge (a non-finite state or block output, ``|qdot|`` above
``qdot_max``), approach the Euler singularity (``|cos beta| < cos_margin``,
checked on every state before the plant is stepped, plus the plant's own
check inside the RK4 stages) or make a kernel raise are marked failed with the
reason, time, block and signal; their row is frozen (outputs NaN, metrics
NaN) and the other rows continue unchanged. The stepping is the one engine of
:mod:`spherectl.sim.engine` (compiled whole-loop when available).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from collections.abc import Mapping
    from typing import Any
    
    import control

import dataclasses
import sys

import numpy as np

from .._validation import check_finite_scalar, check_flag
from .engine import deprecated_limits, run_engine
from .fused import FusedLoop
from .metrics_stream import DEFAULT_CHATTER_CUTOFF, StreamingMetrics
from .scenarios import (batched_kernels, is_state_key, normalise_scenarios, scenario_count, take_scenarios)
from ..loops import check_loop, sample_time
from .initial import initial_states
from .simulate import check_memory, time_grid

__all__ = ["run_batch", "BatchResult", "take_scenarios", "scenario_count", "batched_kernels", "progress_bar",
           "normalise_scenarios"]

STATUS_OK, STATUS_FAILED = "ok", "failed"

# private aliases kept for sim/studies.py (owned elsewhere); use the public names
_normalise = normalise_scenarios


def _batch_initial_states(fl, scen, n, t0):
    """``(n, nx)`` initial states by the one policy of :func:`spherectl.sim.initial_states`."""
    x0 = None
    if "x0" in scen:
        x0 = np.asarray(scen["x0"], float)
        if x0.shape != (n, fl.nx):
            raise ValueError(f"scenario 'x0' must have shape ({n}, {fl.nx}), got {x0.shape}")
    blocks = {}
    for key, v in scen.items():
        if key.startswith("x0."):
            i = fl.block_index(key[3:])
            w = fl.xs[i].stop - fl.xs[i].start
            v = np.asarray(v, float)
            if v.shape != (n, w):
                raise ValueError(f"scenario {key!r} must have shape ({n}, {w}), got {v.shape}")
            blocks[key[3:]] = v
    X = initial_states(fl, t0, n, x0=x0, blocks=blocks)
    if not np.isfinite(X).all():
        raise ValueError("scenario initial states ('x0', 'x0.<block>') must be finite")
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
        ``"non-finite output"``, ``"<Exception>: message"``; see
        :data:`spherectl.sim.engine.REASONS`), ``""`` for runs that finished.
    t_fail : ndarray (N,)
        Time at which a run was stopped (NaN for finished runs).
    metrics : dict of ndarray
        Streaming metrics (see :data:`spherectl.sim.metrics_stream.METRIC_NAMES`),
        ``(N, 3)`` per axis or ``(N,)``; NaN for failed runs.
    outputs, states : ndarray (N, n_t, n) or None
        Full trajectories when ``keep=True`` (NaN after a failure).
    output_labels, state_labels : list of str
    fail_block, fail_signal : ndarray (N,) of str
        Block and state/signal at fault of failed runs (``""`` otherwise).
    """

    time: np.ndarray
    status: np.ndarray
    reason: np.ndarray
    t_fail: np.ndarray
    metrics: dict
    outputs: np.ndarray | None = None
    states: np.ndarray | None = None
    output_labels: list | None = None
    state_labels: list | None = None
    fail_block: np.ndarray | None = None
    fail_signal: np.ndarray | None = None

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

def _in_jupyter():
    """Whether the code runs in a Jupyter (IPython) kernel."""
    ipy = sys.modules.get("IPython")
    shell = getattr(ipy, "get_ipython", lambda: None)() if ipy is not None else None
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def progress_bar(progress, total, desc):
    """A ``tqdm.auto`` bar (works in Jupyter and terminals) or None.

    ``progress``: True, False, or None (on when stderr is a terminal or the
    code runs in a Jupyter kernel). Needs tqdm (``pip install spherectl[progress]``).
    """
    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)()) or _in_jupyter()
    if not progress:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is optional
        return None
    try:
        return tqdm(total=total, desc=desc, leave=False, delay=2.0)  # only runs longer than 2 s show a bar
    except TypeError:  # pragma: no cover - tqdm < 4.61 has no delay
        return tqdm(total=total, desc=desc, leave=False)


_progress = progress_bar  # private alias kept for sim/studies.py (owned elsewhere)


def run_batch(loop: control.InterconnectedSystem, T: float | np.typing.ArrayLike, scenarios: Mapping[str, Any] | None = None, *,
              n: int | None = None, keep: bool = False, metrics: bool = True, t_start: float | None = None,
              cutoff: float = DEFAULT_CHATTER_CUTOFF, hf: bool = True, qdot_max: float | None = None,
              cos_margin: float | None = None, precompute: bool = True, progress: bool | None = None,
              compiled: str | bool = "auto", method: str | None = None) -> BatchResult:
    """Simulate ``N`` scenarios of a sampled loop at once.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A sampled (``dt > 0``) loop from :func:`spherectl.closed_loop` with
        outputs ``e[0..2]`` and ``tau[0..2]`` (for the metrics).
    T : float or array_like
        Horizon (s) or time points on the loop's ``dt`` grid, as for :func:`spherectl.simulate`.
    scenarios : dict, optional
        Scenario set (see the module docstring).
    n : int, optional
        Number of scenarios when ``scenarios`` is empty (identical runs); a positive integer.
    keep : bool
        Keep full trajectories (``(N, n_t, n)`` memory); otherwise only the
        streaming metrics are kept (``O(N)`` memory).
    metrics : bool
        Compute the streaming metrics of ``e`` and ``tau``.
    t_start, cutoff, hf
        Metric window start, chattering cutoff (Hz) and whether to compute
        the HF power fraction (see :class:`~spherectl.sim.metrics_stream.StreamingMetrics`).
    qdot_max, cos_margin : float, optional
        Deprecated (``DeprecationWarning``): the health limits are plant fields,
        :func:`spherectl.spherical_motor` ``(qdot_max=..., cos_margin=...)`` (a run whose
        ``|qdot|`` exceeds ``qdot_max`` is stopped as diverged, one whose ``|cos beta|``
        falls below ``cos_margin`` as singular). Given here, they override the plant's.
    precompute : bool
        Evaluate source blocks per block of time steps (:class:`FusedLoop`).
    progress : bool or None
        ``tqdm.auto`` progress over time, shown once a run takes longer than 2 s (None,
        the default: when stderr is a terminal or in Jupyter; needs tqdm).
    compiled : "auto" or bool
        Use the compiled whole-loop step when it can run (``"auto"``), or never (False).
    method : {None, "c"}
        ``"c"``: run the ``N`` scenarios inside the loop's generated C step
        (:func:`spherectl.codegen.c_loop`; needs a C compiler, refused with
        :class:`~spherectl.codegen.CompilerNotFound` otherwise). None: as ``compiled`` says.

    Returns
    -------
    BatchResult

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 4.0, dt=dt),
    ...                       sc.controller("smc", dt=dt))
    >>> r = run_batch(loop, 0.05, {"switching.K": [0.004, 1e3]})
    >>> r.status.tolist(), r.reason[1]
    (['ok', 'failed'], 'qdot limit')
    """
    if not sample_time(loop):
        raise ValueError("run_batch needs a sampled loop (every block with dt > 0)")
    check_loop(loop)
    qdot_max, cos_margin = deprecated_limits(qdot_max, cos_margin, "run_batch")
    keep, metrics, hf, precompute = (check_flag(v, k) for k, v in
                                     (("keep", keep), ("metrics", metrics), ("hf", hf), ("precompute", precompute)))
    scen = normalise_scenarios(scenarios)
    N = scenario_count(scen, n)
    t = time_grid(loop, T)
    if t_start is not None:
        t_start = check_finite_scalar(t_start, "t_start")
        if not t[0] <= t_start <= t[-1]:
            raise ValueError(f"t_start={t_start!r} must lie within the horizon [{t[0]:g}, {t[-1]:g}] s "
                             "(the metric window starts there)")
    base = FusedLoop(loop, precompute=precompute)
    kernels = batched_kernels(base, scen, N)
    fl = FusedLoop(loop, kernels, precompute=precompute)
    if method is not None:
        if method != "c":
            raise ValueError(f"method must be None or 'c', got {method!r}")
        from ..codegen import c_loop

        compiled = c_loop(fl, qdot_max=qdot_max, cos_margin=cos_margin)
    x0 = _batch_initial_states(fl, scen, N, float(t[0]))
    nt = t.size
    out_cols = fl.output_cols
    m0 = out_cols.size
    acc = mcols = None
    if metrics:
        mcols = np.concatenate([fl.signal_columns("e"), fl.signal_columns("tau")]).astype(np.int64)
        acc = StreamingMetrics(t, (N, 3), t_start=t_start, cutoff=cutoff, hf=hf)
    cols = np.asarray(out_cols if keep else out_cols[:0], np.int64)
    if keep:
        check_memory(float(N) * nt * (fl.nx + cols.size) * 8.0, f"keeping {N} x {nt} steps")
    rows = {}

    def row_loop(r):
        if r not in rows:
            sub = take_scenarios({k: v for k, v in scen.items() if not is_state_key(k)}, [r])
            rows[r] = FusedLoop(loop, batched_kernels(base, sub, 1) if sub else None, precompute=precompute)
        return rows[r]

    bar = progress_bar(progress, nt, "batch")
    try:
        res = run_engine(fl, t, x0, out_cols=cols, record=keep, record_states=keep, metrics=acc, metric_cols=mcols,
                         qdot_max=qdot_max, cos_margin=cos_margin, compiled=compiled, row_loop=row_loop,
                         progress=bar)
    finally:
        if bar is not None:
            bar.close()
    failed = res.code > 0
    with np.errstate(all="ignore"):
        met = acc.result() if acc is not None else {}
    for v in met.values():
        v[failed] = np.nan
    outputs = fl.outputs_from_columns(res.recorded[:, :, :m0]) if keep else None
    status = np.where(failed, STATUS_FAILED, STATUS_OK)
    return BatchResult(t, status.astype(str), res.reason, res.t_fail, met, outputs, res.states,
                       list(loop.output_labels), list(loop.state_labels), res.block, res.signal)
