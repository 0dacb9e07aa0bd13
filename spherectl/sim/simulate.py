"""``simulate()``: one entry point over python-control's simulator and spherectl's fused path."""
from __future__ import annotations

import warnings

import control
import numpy as np

from .._validation import check_positive
from ..motor.plant import MotorKernel

__all__ = ["simulate", "initial_state", "time_grid", "METHODS"]

METHODS = ("auto", "python-control", "fused")


def time_grid(loop, T, output_dt=None):
    """Simulation time points: ``T`` itself if an array, else ``0..T`` at the loop's sample time
    (sampled loops) or at ``output_dt`` (continuous loops, default 1 ms)."""
    if np.ndim(T) == 1:
        t = np.asarray(T, float)
        if t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("T must be a horizon (float > 0) or a strictly increasing time array")
        return t
    T = check_positive(T, "T")
    step = loop.dt if (loop.dt not in (0, None, True)) else (output_dt or 1e-3)
    n = int(round(T / step))
    if n < 1:
        raise ValueError(f"T={T} is shorter than one step ({step})")
    return np.arange(n + 1) * step


def _blocks_with_offsets(loop):
    offs = loop.state_offset
    return [(sys, offs[i]) for i, sys in enumerate(loop.syslist)]


def initial_state(loop, x0=None, t0=0.0):
    """Full initial state vector of ``loop``.

    By default every spherectl block starts at its kernel's
    ``initial_state()`` and the plant starts *on the reference*:
    ``q(0) = q_d(0)``, ``qdot(0) = qd_dot(0)``. ``x0`` may be a full vector
    or a dict ``{block_name: state}`` overriding single blocks.
    """
    if x0 is not None and not isinstance(x0, dict):
        x = np.asarray(x0, float)
        if x.shape != (loop.nstates,):
            raise ValueError(f"x0 must have {loop.nstates} entries (states {loop.state_labels}), got shape {x.shape}")
        return x
    overrides = dict(x0 or {})
    unknown = set(overrides) - {s.name for s in loop.syslist}
    if unknown:
        raise KeyError(f"x0 names unknown block(s) {sorted(unknown)}; blocks are {[s.name for s in loop.syslist]}")
    ref = next((s for s in loop.syslist if "qd[0]" in s.output_labels and s.ninputs == 0), None)
    x = np.zeros(loop.nstates)
    for sys, off in _blocks_with_offsets(loop):
        kern = getattr(sys, "kernel", None)
        if sys.name in overrides:
            v = np.asarray(overrides[sys.name], float)
            if v.shape != (sys.nstates,):
                raise ValueError(f"x0[{sys.name!r}] must have {sys.nstates} entries, got shape {v.shape}")
        elif isinstance(kern, MotorKernel) and ref is not None:
            y = np.asarray(ref.output(t0, np.zeros(ref.nstates), np.zeros(0)), float)
            lab = ref.output_labels
            v = np.concatenate([y[[lab.index(f"qd[{i}]") for i in range(3)]],
                                y[[lab.index(f"qd_dot[{i}]") for i in range(3)]]])
        elif kern is not None:
            v = kern.initial_state()
        else:
            v = np.zeros(sys.nstates)
        x[off:off + sys.nstates] = v
    return _settle(loop, x, t0, overrides)


def _settle(loop, x, t0, overrides):
    """Start settling blocks (derivative filters) at rest on their initial input, so that an initial
    tracking error does not kick the filtered derivative; blocks named in ``overrides`` are left alone."""
    settling = [(i, sys) for i, sys in enumerate(loop.syslist)
                if getattr(getattr(sys, "kernel", None), "settles", False) and sys.name not in overrides]
    if not settling:
        return x
    from .fused import FusedLoop, UnsupportedBlock

    try:
        fused = FusedLoop(loop)
    except UnsupportedBlock:
        return x
    _, U = fused.signals(t0, x)
    for i, sys in settling:
        off = loop.state_offset[i]
        x[off:off + sys.nstates] = sys.kernel.settled_state(U[fused.us[i]])
    return x


def simulate(loop, T, x0=None, *, method="auto", output_dt=None, rtol=1e-7, atol=1e-9, solver="RK45",
             max_step=None):
    """Simulate a closed loop and return python-control's ``TimeResponseData``.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        From :func:`spherectl.closed_loop` (or any system without inputs).
    T : float or array_like
        Horizon in seconds, or the time points.
    x0 : array_like or dict, optional
        Initial state; see :func:`initial_state` (default: plant on the reference).
    method : {"auto", "python-control", "fused"}
        ``"python-control"``: ``control.input_output_response``.
        ``"fused"``: spherectl's fused evaluation of the same block kernels
        (:class:`spherectl.sim.FusedLoop`), much faster; loops with
        blocks it cannot fuse fall back to python-control with a warning.
        ``"auto"`` (default) is ``"fused"`` where possible, silently.
    output_dt : float, optional
        Output spacing for continuous loops (default 1 ms).
    rtol, atol, solver, max_step
        ``scipy.integrate.solve_ivp`` settings for continuous loops.

    Returns
    -------
    control.TimeResponseData
        Outputs named as the loop's (``resp.outputs``, ``resp.output_labels``).

    Raises
    ------
    RuntimeError
        If the ODE solver fails (the message says why).
    SingularOrientationError
        If the trajectory reaches the Euler singularity.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    t = time_grid(loop, T, output_dt)
    X0 = initial_state(loop, x0, t0=t[0])
    if method in ("auto", "fused"):
        from .fused import FusedLoop, UnsupportedBlock

        try:
            fused = FusedLoop(loop)
        except UnsupportedBlock as exc:
            if method == "fused":
                warnings.warn(f"falling back to python-control: {exc}", stacklevel=2)
        else:
            return fused.simulate(t, X0, rtol=rtol, atol=atol, solver=solver, max_step=max_step)
    kw = {}
    if loop.dt in (0, None):
        kw = {"solve_ivp_method": solver,
              "solve_ivp_kwargs": {"rtol": rtol, "atol": atol, **({"max_step": max_step} if max_step else {})}}
    return control.input_output_response(loop, t, U=0, X0=X0, t_eval=t, **kw)
