"""Per-axis PID with derivative filter and clamping anti-windup."""
from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import check_dt
from ..blocks import Kernel, make_block, param, port
from .common import derivative_filter_output, lowpass_next, lowpass_pole, lowpass_rate

__all__ = ["pid", "PIDKernel"]


def pid_raw(e, I, xf, kp, ki, kd, tf):
    """The unsaturated PID output ``kp e + ki I + kd (e - xf) / tf`` (an elementwise law)."""
    return kp * e + ki * I + kd * derivative_filter_output(xf, e, tf)


def pid_integrand(e, v, u_max):
    """Clamping anti-windup: ``0`` while ``|v| >= u_max`` and ``e`` drives ``v`` further, else ``e``."""
    return np.where(np.abs(v) >= u_max, np.where(np.sign(v) == np.sign(e), 0.0, e), e)


@dataclasses.dataclass(frozen=True)
class PIDKernel(Kernel):
    """``u = kp e + ki I + kd D``, ``D = s/(tf s + 1) e``; states ``(I, x_filter)``.

    Anti-windup by clamping: with a limit ``u_max`` the integrator stops
    while the unsaturated output exceeds the limit and ``e`` would drive it
    further; the output is clipped to ``+-u_max``.
    """

    kp: np.ndarray = param(axis=True, rule="nonnegative", doc="proportional gain (N m/rad)")
    ki: np.ndarray = param(axis=True, rule="nonnegative", doc="integral gain (N m/(rad s))")
    kd: np.ndarray = param(axis=True, rule="nonnegative", doc="derivative gain (N m s/rad)")
    tf: float = param(rule="positive", doc="derivative filter time constant (s)")
    u_max: np.ndarray = param(axis=True, rule="positive_inf", doc="output limit (N m); inf: none")
    dt: float = param(rule="dt", static=True, default=0.0, doc="sample time (s); 0: continuous")

    inputs, outputs, states = (port("e"),), (port("u"),), (port("I"), port("xf"))
    derived = {"a": False}

    def derive(self):
        return {"a": lowpass_pole(self.tf, self.dt)}

    @staticmethod
    def law_output(e, I, xf, kp, ki, kd, tf, u_max):
        return np.clip(pid_raw(e, I, xf, kp, ki, kd, tf), -u_max, u_max)

    @staticmethod
    def law_update(e, I, xf, kp, ki, kd, tf, u_max, dt, a):
        ei = pid_integrand(e, pid_raw(e, I, xf, kp, ki, kd, tf), u_max)
        return (I + dt * ei, lowpass_next(xf, e, a))

    @staticmethod
    def law_deriv(e, I, xf, kp, ki, kd, tf, u_max):
        ei = pid_integrand(e, pid_raw(e, I, xf, kp, ki, kd, tf), u_max)
        return (ei, lowpass_rate(xf, e, tf))


def pid(kp, ki=0.0, kd=0.0, *, tf=0.01, u_max=np.inf, name="pid", output="tau_cmd", dt=0):
    """Per-axis PID block: input ``e``, output ``tau_cmd`` (states: integrals, filter).

    Parameters
    ----------
    kp, ki, kd : float or array_like of 3
        Gains (>= 0), SI units (N m/rad, N m/(rad s), N m s/rad).
    tf : float
        Derivative filter time constant (s), ``D = s/(tf s + 1) e``.
    u_max : float or array_like of 3
        Output limit (N m) per axis, ``> 0``; ``inf`` means no limit (on that axis only:
        ``[0.01, inf, 0.01]`` limits axes 0 and 2). Enables clamping anti-windup.
    dt : float
        Sample time; integrator by forward Euler, filter by exact ZOH.

    Examples
    --------
    >>> import numpy as np
    >>> blk = pid(2.0, 1.0, 0.0)
    >>> blk.output(0, np.r_[[0.5, 0, 0], [0, 0, 0]], [1.0, 0, 0]).tolist()
    [2.5, 0.0, 0.0]
    """
    kern = PIDKernel(kp, ki, kd, tf, u_max, check_dt(dt))
    states = [f"int[{i}]" for i in range(3)] + [f"filt[{i}]" for i in range(3)]
    return make_block(kern, inputs=["e"], outputs=[output], states=states, name=name, dt=dt)
