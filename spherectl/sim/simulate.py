"""``simulate()``: one entry point over python-control's simulator and spherectl's fused path.

Sampled loops run on the one stepping engine (:mod:`spherectl.sim.engine`)
as its ``N = 1`` case: compiled whole-loop when it can, NumPy kernels
otherwise; continuous loops integrate the fused right-hand side with
``scipy.integrate.solve_ivp``. The initial-state policy lives in
:mod:`spherectl.sim.initial` (shared with the batch engine; re-exported here).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from collections.abc import Mapping
    from typing import Any

import os
import warnings

import control
import numpy as np

from .._validation import SimulationError, as_float_array, check_positive
from ..loops import check_loop, sample_time
from .engine import REASONS, deprecated_limits, run_engine
from .fused import FusedLoop, UnsupportedBlock
from .initial import fused_for_state, initial_state, initial_states
from .scenarios import param_kernels

__all__ = ["simulate", "initial_state", "initial_states", "time_grid", "SimulationResult",
           "METHODS", "ON_FAIL"]

METHODS = ("auto", "python-control", "fused", "c")
ON_FAIL = ("raise", "return")


def _memory_bytes():
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 1 << 36


def check_memory(nbytes, what):
    """Refuse (``ValueError``) an allocation of ``nbytes`` larger than the machine's memory."""
    mem = _memory_bytes()
    if nbytes > mem:
        raise ValueError(f"{what} needs {nbytes:.3g} bytes, more than this machine's memory ({mem:.3g} bytes); "
                         "shorten the horizon, or use run_batch(keep=False) for metrics only")


def _loop_dt(loop):
    return sample_time(loop)


def time_grid(loop, T, output_dt=None):
    """Simulation time points: ``T`` itself if an array, else ``0..T`` at the loop's sample time
    (sampled loops) or at ``output_dt`` (continuous loops, default 1 ms).

    A time array for a sampled loop must be spaced by the loop's ``dt``
    (its blocks step by ``dt``; other points would silently mix grids).

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> time_grid(loop, 0.003).tolist()
    [0.0, 0.001, 0.002, 0.003]
    >>> time_grid(loop, [0.0, 0.002, 0.004])
    Traceback (most recent call last):
    ...
    ValueError: T is off the loop's sample grid: a sampled loop (dt = 0.001 s) needs time points spaced by dt, got spacing 0.002 s; pass a horizon T (float) or np.arange(n) * dt
    """
    dt = _loop_dt(loop)
    if np.ndim(T) == 1:
        t = as_float_array(T, "T")
        if t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("T must be a horizon (float > 0) or a strictly increasing time array")
        if dt:
            d = np.diff(t)
            if np.max(np.abs(d - dt)) > 1e-9 * dt:
                bad = d[np.argmax(np.abs(d - dt))]
                raise ValueError(f"T is off the loop's sample grid: a sampled loop (dt = {dt:g} s) needs time points "
                                 f"spaced by dt, got spacing {bad:g} s; pass a horizon T (float) or np.arange(n) * dt")
        return t
    if np.ndim(T) != 0:
        raise ValueError(f"T must be a horizon (float > 0) or a 1-D time array, got shape {np.shape(T)}")
    T = check_positive(T, "T")
    if output_dt is not None and dt:
        raise ValueError(f"output_dt is for continuous loops; a sampled loop (dt = {dt:g} s) records every sample")
    if output_dt is not None:
        output_dt = check_positive(output_dt, "output_dt")
    step = dt or (output_dt or 1e-3)
    n = T / step
    if n < 0.5:
        raise ValueError(f"T={T} is shorter than one step ({step})")
    k = round(n)
    if abs(n - k) > 1e-9 * max(1.0, n):
        what = "the loop's sample time dt" if dt else "output_dt"
        raise ValueError(f"T={T!r} is not a whole number of steps of {what} ({step:g} s): the grid would end at "
                         f"{k * step:.6g} s, not at T; pass T = k * {step:g} (e.g. {max(k, 1) * step:.6g})")
    check_memory((n + 1) * 8.0, f"the time grid of T={T:g} s at {step:g} s ({n:.3g} steps)")
    return np.arange(int(round(n)) + 1) * step


def check_start(fl, X0, what="x0", *, qdot_max=None, cos_margin=None):
    """Refuse initial states (``(N, nx)``) that fail the kernels' health checks (naming the block and state).

    The limits are each block's own (the plant's ``qdot_max``/``cos_margin``) unless overridden here."""
    for i in fl.stateful:
        k = fl.kernels[i]
        h = k.health(X0[:, fl.xs[i]], qdot_max, cos_margin)
        if h is not None and np.any(h):
            r = int(np.flatnonzero(h)[0])
            c = int(h[r])
            loc = k.health_detail(X0[r, fl.xs[i]], c)
            lab = fl.loop.state_labels[fl.xs[i].start + loc]
            own = getattr(k, "health_limits", lambda: None)() or (None, None)
            qm = own[0] if qdot_max is None else qdot_max
            cm = own[1] if cos_margin is None else cos_margin
            raise ValueError(f"{what}: block {fl.names[i]!r} cannot start there ({REASONS.get(c, c)} on {lab} = "
                             f"{X0[r, fl.xs[i].start + loc]!r}; qdot_max={qm}, cos_margin={cm})")


# ---------------------------------------------------------------- the result

class SimulationResult(control.TimeResponseData):
    """python-control's ``TimeResponseData`` with the run's status.

    ``resp.plot()`` draws the tracking figure of a loop with ``qd``, ``q``,
    ``e`` and ``tau`` outputs (:func:`spherectl.plotting.plot_tracking`: desired
    vs actual angle, error and torque per axis; a ``matplotlib`` Figure)
    instead of python-control's one axis per output (36 stacked axes for a
    preset loop). ``resp.plot(kind="control", ...)``, or any of
    python-control's arguments (``outputs=``, ``plot_inputs=``, ``ax=``, ...),
    gives python-control's own plot (a ``ControlPlot``); so does a response
    without those signals.

    Attributes
    ----------
    status : {"ok", "failed"}
    reason : str
        Why the run stopped (``""`` when it finished; see :data:`spherectl.sim.engine.REASONS`).
    t_fail : float
        Time of the failure (NaN when it finished); outputs and states are NaN from then on.
    block, signal : str
        Block and state/signal at fault.
    method : str
        ``"compiled"``, ``"fused"``, ``"c"`` or ``"python-control"``: the engine that ran.
    """

    def __init__(self, *args, status="ok", reason="", t_fail=np.nan, block="", signal="", method="", **kw):
        super().__init__(*args, **kw)
        self.status, self.reason, self.t_fail, self.block, self.signal = status, reason, t_fail, block, signal
        self.method = method

    def plot(self, *args, kind="auto", title=None, **kwargs):
        """The tracking figure (``kind="tracking"``; the default for loops) or python-control's plot.

        Parameters
        ----------
        kind : {"auto", "tracking", "control"}
            ``"auto"``: the tracking figure when the outputs hold ``qd``, ``q``, ``e``, ``tau`` and no
            python-control argument is given, else python-control's :meth:`TimeResponseData.plot`.
        title : str, optional
            Figure title.
        *args, **kwargs
            python-control's plot arguments (``kind="control"``).
        """
        if kind not in ("auto", "tracking", "control"):
            raise ValueError(f"kind must be 'auto', 'tracking' or 'control', got {kind!r}")
        labels = set(self.output_labels or ())
        tracking = all(f"{b}[0]" in labels for b in ("qd", "q", "e", "tau"))
        if kind == "tracking" or (kind == "auto" and tracking and not args and not kwargs):
            if not tracking:
                raise ValueError("kind='tracking' needs the outputs qd, q, e and tau (a spherectl closed loop)")
            from ..plotting import plot_tracking

            return plot_tracking(self, title=title or self.title)
        if title is not None:
            kwargs["title"] = title
        return super().plot(*args, **kwargs)


def _response(loop, t, Y, X, U=None, **status):
    ok = status.get("status", "ok") == "ok"
    nin = loop.ninputs
    return SimulationResult(
        t, Y.T, X.T, np.zeros((nin, t.size)) if U is None else np.asarray(U, float).reshape(nin, t.size), issiso=False,
        output_labels=list(loop.output_labels), state_labels=list(loop.state_labels),
        input_labels=list(loop.input_labels) if nin else [], sysname=loop.name,
        title=f"Simulation of {loop.name}", return_x=True, plot_inputs=bool(nin), success=ok,
        message=None if ok else status.get("reason"), **status)


def _fail(on_fail, loop, t, Y, X, *, reason, t_fail, block, signal, method, exc=None):
    msg = (f"simulation of {loop.name!r} failed at t = {t_fail:.6g} s: {reason}"
           + (f" in block {block!r}" if block else "") + (f", signal {signal!r}" if signal else "")
           + ". Lower the gains, shorten the step, or pass on_fail='return' to get the trajectory up to the failure")
    if on_fail == "raise":
        raise SimulationError(msg, t=t_fail, block=block or None, signal=signal or None, reason=reason) from exc
    return _response(loop, t, Y, X, status="failed", reason=reason, t_fail=t_fail, block=block, signal=signal,
                     method=method)


def _first_nonfinite(loop, t, Y, X):
    """``(k, label, block)`` of the first non-finite state or output of a finished trajectory, or None."""
    bad_x = ~np.isfinite(X).all(axis=1) if X.size else np.zeros(t.size, bool)
    bad_y = ~np.isfinite(Y).all(axis=1)
    bad = bad_x | bad_y
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    if bad_x[k]:
        lab = loop.state_labels[int(np.flatnonzero(~np.isfinite(X[k]))[0])]
        what = "non-finite state"
    else:
        lab = loop.output_labels[int(np.flatnonzero(~np.isfinite(Y[k]))[0])]
        what = "non-finite output"
    block = next((s.name for s in loop.syslist if lab in s.output_labels or lab.startswith(s.name + "_")), "")
    return k, lab, block, what


# ---------------------------------------------------------------- simulate

def simulate(loop: control.InputOutputSystem, T: float | np.typing.ArrayLike, x0: np.typing.ArrayLike | Mapping[str, np.typing.ArrayLike] | None = None, *,
             X0: np.typing.ArrayLike | Mapping[str, np.typing.ArrayLike] | None = None, U: np.typing.ArrayLike | None = None,
             params: Mapping[str, Any] | None = None, method: str = "auto", output_dt: float | None = None,
             rtol: float = 1e-7, atol: float = 1e-9, solver: str = "RK45", max_step: float | None = None,
             on_fail: str = "raise", qdot_max: float | None = None, cos_margin: float | None = None,
             max_evals: int | None = None) -> SimulationResult:
    """Simulate a closed loop and return python-control's ``TimeResponseData``.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        From :func:`spherectl.closed_loop` (or any interconnected system).
    T : float or array_like
        Horizon in seconds, or the time points (on the ``dt`` grid for sampled loops).
    x0, X0 : array_like or dict, optional
        Initial state (``X0`` is python-control's spelling; give one); see
        :func:`initial_state` (default: plant on the reference). Must be finite
        and pass the blocks' checks (e.g. the plant's ``|qdot| <= qdot_max``).
    U : array_like, optional
        External inputs, for systems that have some (python-control's ``U``:
        a scalar or ``(ninputs, n_t)``); refused for loops without inputs.
    params : dict, optional
        Block parameters for this run, in spherectl's one naming
        (``{"switching.K": 0.01}``, or loop-wide names such as ``{"lam": 30}``
        that set every holder; see :mod:`spherectl.sim.scenarios`); python-control's
        ``params`` argument means the same.
    method : {"auto", "python-control", "fused", "c"}
        ``"python-control"``: ``control.input_output_response``.
        ``"c"``: the whole sampled loop generated as C (:func:`spherectl.codegen.c_loop`), built with
        the system C compiler (refused with :class:`~spherectl.codegen.CompilerNotFound` without one).
        ``"fused"``: spherectl's engine on the same block kernels (compiled
        whole-loop step when available, else NumPy), much faster.
        ``"auto"`` (default) is ``"fused"`` where possible; loops it cannot
        fuse (a foreign block, external inputs) fall back to python-control
        with a warning.
    output_dt : float, optional
        Output spacing for continuous loops (default 1 ms).
    rtol, atol, solver, max_step
        ``scipy.integrate.solve_ivp`` settings for continuous loops (``max_step``:
        None or ``inf`` for no limit, else a positive step in seconds).
    max_evals : int, optional
        Budget of right-hand-side evaluations of a continuous run on spherectl's
        engine (default ``max(20000, 100 x number of output points)``): a stiff,
        diverging loop makes adaptive solvers take ever smaller steps, and would
        run for minutes; past the budget the run fails (reason ``"solver step
        limit"``) as ``on_fail`` says.
    on_fail : {"raise", "return"}
        On divergence or a non-finite signal: raise :class:`~spherectl.SimulationError`
        (default) or return the result with ``status="failed"`` (outputs NaN
        from the failure on; ``reason``, ``t_fail``, ``block``, ``signal`` say
        what happened).
    qdot_max, cos_margin : float, optional
        Deprecated (``DeprecationWarning``): the health limits are plant fields,
        :func:`spherectl.spherical_motor` ``(qdot_max=..., cos_margin=...)``. Given
        here, they still override the plant's for this run.

    Returns
    -------
    SimulationResult
        A ``control.TimeResponseData``: outputs named as the loop's
        (``resp.outputs``, ``resp.output_labels``), plus ``status``, ``reason``,
        ``t_fail``, ``block``, ``signal`` and ``method``.

    Raises
    ------
    SimulationError
        A run diverged or produced a non-finite signal (the message names the
        time, the block and the signal), unless ``on_fail="return"``.
    ValueError
        Bad arguments: a time array off the ``dt`` grid, a non-finite ``x0``,
        a horizon too long for memory, an unfed block input.

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> resp = simulate(loop, 0.05, params={"lam": 30.0})
    >>> resp.status, resp.time.size, float(abs(resp.outputs[0]).max()) < 1
    ('ok', 51, True)
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if on_fail not in ON_FAIL:
        raise ValueError(f"on_fail must be one of {ON_FAIL}, got {on_fail!r}")
    if X0 is not None:
        if x0 is not None:
            raise TypeError("give the initial state once: x0 or X0 (python-control's spelling), not both")
        x0 = X0
    if not isinstance(loop, control.InputOutputSystem):
        raise TypeError(f"loop must be a python-control system (e.g. from spherectl.closed_loop), got {type(loop).__name__}")
    check_loop(loop, inputs=True)
    if loop.ninputs and U is None:
        raise ValueError(f"the system has external inputs {loop.input_labels}: pass U (python-control's convention) "
                         "or close the loop")
    if U is not None and not loop.ninputs:
        raise ValueError("U was given but the loop has no external inputs")
    qdot_max, cos_margin = deprecated_limits(qdot_max, cos_margin, "simulate")
    max_step = _check_max_step(max_step)
    t = time_grid(loop, T, output_dt)
    fl = None
    reason = ""
    if method == "c" and U is not None:
        raise ValueError("method='c' runs closed loops only (no external inputs U)")
    if method in ("auto", "fused", "c") and U is None:
        try:
            base = FusedLoop(loop)
            fl = FusedLoop(loop, param_kernels(base, params)) if params else base
        except UnsupportedBlock as exc:
            if method == "c":
                raise ValueError(f"method='c' cannot run this loop: {exc}") from None
            reason = str(exc)
    elif method in ("auto", "fused"):
        reason = "the loop has external inputs"
    if method in ("auto", "fused") and fl is None:
        warnings.warn(f"simulate(method={method!r}) falls back to python-control: {reason}", stacklevel=2)
    if fl is None:
        return _simulate_python_control(loop, t, x0, U, params, rtol, atol, solver, max_step, on_fail, max_evals)
    kernels = {n: k for n, k in zip(fl.names, fl.kernels)}
    X0v = initial_state(loop, x0, t0=float(t[0]), kernels=kernels)
    check_start(fl, X0v[None], qdot_max=qdot_max, cos_margin=cos_margin)
    check_memory(t.size * (fl.nx + loop.noutputs) * 8.0 * 2, f"recording {t.size} steps of {loop.name!r}")
    if not fl.dt:
        if method == "c":
            raise ValueError("method='c' needs a sampled loop (dt > 0); continuous loops run with method='fused'")
        return _simulate_continuous(fl, loop, t, X0v, rtol, atol, solver, max_step, on_fail, max_evals)
    compiled = "auto"
    if method == "c":  # the loop's generated C step (spherectl.codegen) through the same engine
        from ..codegen import c_loop

        compiled = c_loop(fl, qdot_max=qdot_max, cos_margin=cos_margin)
    res = run_engine(fl, t, X0v[None], record=True, record_states=True, qdot_max=qdot_max, cos_margin=cos_margin,
                     compiled=compiled)
    Y = fl.outputs_from_columns(res.recorded[0])
    X = res.states[0]
    how = "c" if method == "c" else ("compiled" if res.compiled else "fused")
    if res.code[0]:
        return _fail(on_fail, loop, t, Y, X, reason=res.reason[0], t_fail=float(res.t_fail[0]), block=res.block[0],
                     signal=res.signal[0], method=how, exc=res.exception)
    return _response(loop, t, Y, X, method=how)



def _check_max_step(max_step):
    """``max_step`` of ``solve_ivp``: None or ``inf`` (no limit), else a positive finite step (s)."""
    if max_step is None:
        return None
    if isinstance(max_step, (bool, np.bool_)) or not isinstance(max_step, (int, float, np.integer, np.floating)):
        raise TypeError(f"max_step must be None (no limit) or a positive number of seconds, got {max_step!r}")
    if max_step == np.inf:
        return None
    if not max_step > 0 or not np.isfinite(max_step):
        raise ValueError(f"max_step must be None or inf (no limit) or a positive step in seconds, got {max_step!r}")
    return float(max_step)


#: Default right-hand-side evaluation budget of a continuous run: per output point, and at least.
EVALS_PER_POINT, MIN_EVALS = 100, 20_000


def _check_max_evals(max_evals, n_points):
    """The right-hand-side evaluation budget of a continuous run (default ``max(MIN_EVALS, 100 n_points)``)."""
    if max_evals is None:
        return max(MIN_EVALS, EVALS_PER_POINT * n_points)
    from .._validation import check_count

    return check_count(max_evals, "max_evals")


def _solver_class(solver):
    """The ``scipy.integrate`` ODE solver class named ``solver`` (a ``solve_ivp`` method name or class)."""
    import scipy.integrate as si

    methods = {m: getattr(si, m) for m in ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")}
    if isinstance(solver, type) and issubclass(solver, si.OdeSolver):
        return solver
    if isinstance(solver, str) and solver in methods:
        return methods[solver]
    raise ValueError(f"solver must be one of {sorted(methods)} (scipy.integrate.solve_ivp methods) or an "
                     f"OdeSolver class, got {solver!r}")


def _budgeted(cls, max_evals):
    """``cls`` failing (as ``solve_ivp`` reports a failure) once it has spent ``max_evals`` evaluations; for
    python-control's simulator, which calls ``solve_ivp`` itself."""
    class Budgeted(cls):
        def _step_impl(self):
            if self.nfev >= max_evals:
                return False, (f"solver step limit: the {cls.__name__} solver spent its budget of {max_evals} "
                               f"right-hand-side evaluations by t = {self.t:.6g} s (raise max_evals)")
            return super()._step_impl()

    Budgeted.__name__ = Budgeted.__qualname__ = f"Budgeted{cls.__name__}"
    return Budgeted


def _integrate(fun, t, x0, solver, rtol, atol, max_step, max_evals):
    """``solve_ivp(fun, (t[0], t[-1]), x0, t_eval=t, ...)`` step by step, stopped after ``max_evals``
    right-hand-side evaluations (a stiff, diverging loop makes adaptive solvers take ever smaller steps).

    Returns ``(X, status, message, t_stop, reached)``: ``X`` ``(n_t, nx)``, its first ``reached`` rows
    computed (NaN after); ``status`` 0 (finished), -1 (solver failed) or -2 (evaluation budget spent).
    """
    cls = _solver_class(solver)
    kw = {"max_step": max_step} if max_step else {}
    ode = cls(fun, float(t[0]), np.asarray(x0, float), float(t[-1]), rtol=rtol, atol=atol, **kw)
    X = np.full((t.size, np.size(x0)), np.nan)
    X[0] = x0
    i = 1  # next output point (t[0] is the initial state, as solve_ivp's t_eval includes it)
    while True:
        message = ode.step()
        if ode.status == "failed":
            return X, -1, message, float(ode.t), i
        i_new = int(np.searchsorted(t, ode.t, side="right"))
        if i_new > i:
            X[i:i_new] = ode.dense_output()(t[i:i_new]).T
            i = i_new
        if ode.status == "finished":
            return X, 0, "", float(ode.t), i
        if ode.nfev >= max_evals:
            return X, -2, (f"the {solver} solver spent its budget of {max_evals} right-hand-side evaluations "
                           f"by t = {ode.t:.6g} s (last step {ode.t - ode.t_old:.3g} s): a stiff or diverging loop; "
                           "lower the gains, use a sampled loop (dt > 0) or a stiff solver ('Radau', 'BDF'), "
                           "or raise max_evals"), float(ode.t), i


def _simulate_continuous(fl, loop, t, x0, rtol, atol, solver, max_step, on_fail, max_evals=None):
    max_evals = _check_max_evals(max_evals, t.size)
    X, status, message, t_stop, reached = _integrate(fl.rhs, t, x0, solver, rtol, atol, max_step, max_evals)
    Y = np.full((t.size, fl.ny), np.nan)
    for k in range(reached):
        fl.evaluate(t[k], X[k], Y[k])
    Yout = fl.loop_outputs(Y)
    if status:
        reason = "solver step limit" if status == -2 else "solver failed"
        bad = _first_nonfinite(loop, t[:reached], Yout[:reached], X[:reached])
        if bad is not None:  # it went non-finite before the solver gave up: report that first
            return _finish(loop, t, Yout, X, on_fail, "fused")
        return _fail(on_fail, loop, t, Yout, X, reason=f"{reason}: {message}", t_fail=t_stop, block="", signal="",
                     method="fused")
    return _finish(loop, t, Yout, X, on_fail, "fused")


def _finish(loop, t, Y, X, on_fail, method, exc=None, U=None):
    bad = _first_nonfinite(loop, t, Y, X)
    if bad is None:
        return _response(loop, t, Y, X, U, method=method)
    k, lab, block, what = bad
    Y, X = Y.copy(), X.copy()
    Y[k:] = np.nan
    X[k:] = np.nan
    return _fail(on_fail, loop, t, Y, X, reason=what, t_fail=float(t[k]), block=block, signal=lab, method=method,
                 exc=exc)


def _locate_failure(loop, t, x0, params):
    """After python-control failed: ``(message, result)`` of spherectl's engine on the same loop, or None."""
    if loop.ninputs or not _loop_dt(loop):
        return None
    try:
        r = simulate(loop, t, x0, params=params, method="fused", on_fail="return")
    except Exception:  # noqa: BLE001 - a diagnosis only; the original error is raised
        return None
    if r.status == "ok":
        return None
    return (f"spherectl's engine finds {r.reason} at t = {r.t_fail:.6g} s in block {r.block!r}, signal "
            f"{r.signal!r}"), r


def _simulate_python_control(loop, t, x0, U, params, rtol, atol, solver, max_step, on_fail, max_evals=None):
    if params:
        fl = fused_for_state(loop)
        if fl is not None:
            param_kernels(fl, params)  # same naming and checks as the fused path
    X0v = initial_state(loop, x0, t0=float(t[0]))
    kw = {}
    if not _loop_dt(loop):
        kw = {"solve_ivp_method": _budgeted(_solver_class(solver), _check_max_evals(max_evals, t.size)),
              "solve_ivp_kwargs": {"rtol": rtol, "atol": atol, **({"max_step": max_step} if max_step else {})}}
    with np.errstate(all="ignore"):
        try:
            r = control.input_output_response(loop, t, U=0 if U is None else U, X0=X0v, t_eval=t,
                                              params=dict(params or {}), **kw)
        except (RuntimeError, ArithmeticError) as exc:
            if on_fail == "raise" and isinstance(exc, SimulationError):
                raise
            where = _locate_failure(loop, t, x0, params)
            if on_fail == "raise":
                raise SimulationError(f"python-control's simulator failed on {loop.name!r}: {exc}"
                                      + (f"; {where[0]}" if where else ""), reason=str(exc),
                                      t=where[1].t_fail if where else None, block=where[1].block if where else None,
                                      signal=where[1].signal if where else None) from exc
            if where:
                return where[1]
            nan = np.full((t.size, loop.noutputs), np.nan)
            t_f = getattr(exc, "t", None)
            return _response(loop, t, nan, np.full((t.size, loop.nstates), np.nan), status="failed",
                             reason=getattr(exc, "reason", "") or str(exc), t_fail=float(t[0] if t_f is None else t_f),
                             method="python-control")
    Y = np.atleast_2d(r.outputs).reshape(loop.noutputs, -1).T
    X = np.atleast_2d(r.states).reshape(loop.nstates, -1).T
    return _finish(loop, t, Y, X, on_fail, "python-control", U=np.atleast_2d(r.inputs) if loop.ninputs else None)
