"""Tracking error, filtered derivative and sliding surface blocks.

Sign convention: ``e = q_d - q`` (desired minus actual), ``edot = qd_dot - qdot``
and ``S = edot + lambda * e`` with ``lambda`` a positive diagonal.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import check_dt, check_positive
from ..blocks import Kernel, make_block, param, port
from .common import DEFAULT_LAM, check_signal_name, derivative_filter_output, lowpass_next, lowpass_pole, lowpass_rate

__all__ = ["tracking_error", "filtered_derivative", "sliding_surface",
           "ErrorKernel", "FilteredDerivativeKernel", "SurfaceKernel"]


@dataclasses.dataclass(frozen=True)
class ErrorKernel(Kernel):
    """``e = qd - q`` and, when ``measured``, ``edot = qd_dot - qdot``."""

    measured: bool = param(structural=True, choices=(True, False), default=True,
                           doc="inputs (qd, qd_dot, q, qdot) -> (e, edot); else (qd, q) -> e")

    def ports(self):
        if self.measured:
            return (port("qd"), port("qd_dot"), port("q"), port("qdot")), (), (port("e"), port("edot"))
        return (port("qd"), port("q")), (), (port("e"),)

    def law_function(self, kind):
        if kind != "output":
            return None
        return _error_measured if self.measured else _error


def _error_measured(qd, qd_dot, q, qdot):
    return (qd - q, qd_dot - qdot)


def _error(qd, q):
    return qd - q


def tracking_error(*, derivative="measured", name="error", dt=0):
    """Tracking-error block ``e = q_d - q``.

    Parameters
    ----------
    derivative : {"measured", "none"}
        ``"measured"``: inputs ``qd, qd_dot, q, qdot``, outputs ``e, edot``
        (``edot = qd_dot - qdot``). ``"none"``: inputs ``qd, q``, output ``e``
        only (pair it with :func:`filtered_derivative`, the paper's eq. (37)).
    name, dt
        Block name and sample time (0: continuous).

    Examples
    --------
    >>> import numpy as np
    >>> blk = tracking_error()
    >>> u = np.r_[[0.1, 0.2, 0.3], [1, 1, 1], [0.0, 0.2, 0.1], [0.5, 1, 2]]
    >>> blk.output(0, [], u).round(3).tolist()
    [0.1, 0.0, 0.2, 0.5, 0.0, -1.0]
    """
    if derivative not in ("measured", "none"):
        raise ValueError(f"derivative must be 'measured' or 'none', got {derivative!r}")
    if derivative == "measured":
        return make_block(ErrorKernel(True), inputs=["qd", "qd_dot", "q", "qdot"], outputs=["e", "edot"], name=name, dt=dt)
    return make_block(ErrorKernel(False), inputs=["qd", "q"], outputs=["e"], name=name, dt=dt)


@dataclasses.dataclass(frozen=True)
class FilteredDerivativeKernel(Kernel):
    """Per-axis ``s / (tau_f s + 1)`` (states: the low-pass of the input)."""

    tau_f: float = param(rule="positive", default=0.1, doc="filter time constant (s)")
    dt: float = param(rule="dt", static=True, default=0.0, doc="sample time (s); 0: continuous")

    inputs, outputs, states = (port("e"),), (port("edot"),), (port("x"),)
    derived = {"a": False}
    settles = True

    def settled_state(self, u):
        """The filter at rest on input ``u``: low-pass state ``x = u``, derivative output 0."""
        return np.array(u, dtype=float, copy=True)

    def derive(self):
        return {"a": lowpass_pole(self.tau_f, self.dt)}

    law_output = staticmethod(derivative_filter_output)
    law_update = staticmethod(lowpass_next)
    law_deriv = staticmethod(lowpass_rate)


def filtered_derivative(tau_f=0.1, *, inputs="e", outputs="edot", name="edot_filter", dt=0):
    """Linear block ``edot = s / (tau_f s + 1) e`` per axis (the paper's eqs. (36)-(37)).

    Realised with the low-pass state ``x`` (``x' = (e - x)/tau_f``, output
    ``(e - x)/tau_f``); sampled with ``dt > 0`` by the exact zero-order-hold
    discretisation. Start its state at ``e(0)`` to avoid an initial kick
    (``spherectl.simulate`` does).

    Examples
    --------
    >>> import control, numpy as np
    >>> blk = filtered_derivative(0.1)
    >>> lin = control.linearize(blk, np.zeros(3), np.zeros(3))
    >>> H = control.ss2tf(lin[0, 0]).minreal()   # lin[0, 0] keeps all 3 filter states
    >>> [round(float(c), 3) for c in H.num[0][0]], [round(float(c), 3) for c in H.den[0][0]]
    ([10.0, 0.0], [1.0, 10.0])
    """
    tau_f = check_positive(tau_f, "tau_f")
    dt = check_dt(dt)
    if dt and dt >= 10 * tau_f:
        raise ValueError(f"dt={dt} is too coarse for tau_f={tau_f}: need dt < 10*tau_f")
    return make_block(FilteredDerivativeKernel(tau_f, dt), inputs=[inputs], outputs=[outputs],
                      states=[f"x[{i}]" for i in range(3)], name=name, dt=dt)


@dataclasses.dataclass(frozen=True)
class SurfaceKernel(Kernel):
    """``S = edot + lam * e`` (``lam`` per axis)."""

    lam: np.ndarray = param(axis=True, rule="positive", shared="lam",
                            doc="surface slope (1/s); loop-wide: also the model equivalent's kd")
    inputs, outputs = (port("e"), port("edot")), (port("S"),)

    @staticmethod
    def law_output(e, edot, lam):
        return edot + lam * e


def sliding_surface(lam=DEFAULT_LAM, *, edot="edot", output="S", name="surface", dt=0):
    """Sliding-surface block: inputs ``e, edot``, output ``S = edot + lambda e``.

    Parameters
    ----------
    lam : float or array_like of 3
        Surface slope per axis, ``> 0`` (1/s). Large values react fast but
        amplify noise and, with sampling, lose stability (paper's claim 3).
    edot : str
        Error-rate input signal: ``"edot"`` (measured ``qd_dot - qdot``) or
        e.g. ``"edot_f"`` (the filtered derivative of eqs. (36)-(37)).
    output : str
        Output signal name (``"S"``; ``"S_f"`` for the filtered surface).
    name, dt
        Block name and sample time (0: continuous).

    Examples
    --------
    >>> blk = sliding_surface(10.0, edot="edot_f", output="S_f", name="surface_f")
    >>> blk.input_labels[3], blk.output_labels[0], blk.output(0, [], [0.1, 0, 0, 1.0, 0, 0]).tolist()
    ('edot_f[0]', 'S_f[0]', [2.0, 0.0, 0.0])
    """
    return make_block(SurfaceKernel(lam), inputs=["e", check_signal_name(edot, "edot")],
                      outputs=[check_signal_name(output, "output")], name=name, dt=dt)
