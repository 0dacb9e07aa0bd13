"""Twins of the controller kernels: tracking error, filtered derivative, sliding surface,
model-based inverse dynamics (equivalent part, computed torque), switching laws,
adaptive fuzzy switching, PID and the junctions (sum, saturation, zero).

Written as loops over the three axes with the kernels' operations in the same
order. The inverse dynamics ``H(q) a + N(q, qdot)`` is the one compiled copy
of the rotor dynamics, :func:`spherectl.motor._numba_dynamics.inverse`.
Derivative-filter poles ``exp(-dt / tau_f)`` are computed once in Python by
the same :func:`~spherectl.controllers.common.lowpass_pole` the kernels use.
"""
from __future__ import annotations

import numba
import numpy as np

from ....controllers.adaptive import AdaptiveSwitchingKernel
from ....controllers.common import lowpass_pole
from ....controllers.junctions import SaturationKernel, SumKernel, ZeroKernel
from ....controllers.model_based import InverseDynamicsKernel
from ....controllers.pid import PIDKernel
from ....controllers.surface import ErrorKernel, FilteredDerivativeKernel, SurfaceKernel
from ....controllers.switching import SwitchingKernel
from ....motor._numba_dynamics import inverse
from ....motor.params import coefficients
from ..registry import Param, Twin, register_twin

__all__ = ["error_output", "error_output_measured", "filter_output", "filter_update", "surface_output",
           "inverse_dynamics_output", "switching_sign", "switching_sat", "switching_tanh", "adaptive_output",
           "adaptive_update", "pid_output", "pid_update", "sum_output", "saturation_output", "zero_output",
           "pwl_value"]


# ---------------------------------------------------------------- error, filter, surface

@numba.njit(cache=True)
def error_output_measured(t, x, u, y):
    for i in range(3):
        y[i] = u[i] - u[6 + i]
        y[3 + i] = u[3 + i] - u[9 + i]


@numba.njit(cache=True)
def error_output(t, x, u, y):
    for i in range(3):
        y[i] = u[i] - u[3 + i]


@numba.njit(cache=True)
def filter_output(t, x, u, y, tau_f, a):
    for i in range(3):
        y[i] = (u[i] - x[i]) / tau_f


@numba.njit(cache=True)
def filter_update(t, x, u, xn, tau_f, a):
    for i in range(3):
        xn[i] = a * x[i] + (1.0 - a) * u[i]
    return False


@numba.njit(cache=True)
def surface_output(t, x, u, y, lam):
    for i in range(3):
        y[i] = u[3 + i] + lam[i] * u[i]


# ---------------------------------------------------------------- inverse dynamics

@numba.njit(cache=True)
def inverse_dynamics_output(t, x, u, y, Ia, Ip, fr, mgl, kp, kd):
    # u = (qd_ddot, e, edot, q, qdot); tau = H(q) a + N(q, qdot), a = qd_ddot + kd edot + kp e
    a0 = u[0] + kd[0] * u[6] + kp[0] * u[3]
    a1 = u[1] + kd[1] * u[7] + kp[1] * u[4]
    a2 = u[2] + kd[2] * u[8] + kp[2] * u[5]
    y[0], y[1], y[2] = inverse(u[9], u[10], u[12], u[13], u[14], a0, a1, a2, Ia, Ip, fr[0], fr[1], fr[2], mgl)


def _inverse_params(k, n):
    Ia, Ip, fr, mgl = coefficients(k.params)
    return [Param(Ia), Param(Ip), Param(fr, tail=(3,)), Param(mgl), Param(k.kp, tail=(3,)), Param(k.kd, tail=(3,))]


# ---------------------------------------------------------------- switching laws

@numba.njit(cache=True)
def switching_sign(t, x, u, y, K, phi, Kv):
    for i in range(3):
        s = u[i]
        psi = 1.0 if s > 0 else (-1.0 if s < 0 else s * 0.0)
        y[i] = K[i] * psi + Kv[i] * s


@numba.njit(cache=True)
def switching_sat(t, x, u, y, K, phi, Kv):
    for i in range(3):
        s = u[i]
        v = s / phi[i]
        psi = -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
        y[i] = K[i] * psi + Kv[i] * s


@numba.njit(cache=True)
def switching_tanh(t, x, u, y, K, phi, Kv):
    for i in range(3):
        s = u[i]
        y[i] = K[i] * np.tanh(s / phi[i]) + Kv[i] * s


_LAWS = {"sign": switching_sign, "sat": switching_sat, "tanh": switching_tanh}


# ---------------------------------------------------------------- adaptive fuzzy switching

@numba.njit(cache=True)
def pwl_value(x, XS, SA, SB, JX, JV, m):
    """Value at ``x`` of PWL function ``m`` of the stacked tables (membership.pwl_eval_table)."""
    nk = XS.shape[1]
    j = 0
    for i in range(nk):
        if x >= XS[m, i]:
            j += 1
    v = SA[m, j] + SB[m, j] * x
    for i in range(JX.shape[1]):
        if JX[m, i] == x and JV[m, i] > v:
            v = JV[m, i]
    return v


@numba.njit(cache=True)
def _zeta(s, S_max, XS, SA, SB, JX, JV, mu):
    c = min(max(s / S_max, -1.0), 1.0)
    M = XS.shape[0]
    tot = 0.0
    for m in range(M):
        mu[m] = pwl_value(c, XS, SA, SB, JX, JV, m)
        tot += mu[m]
    for m in range(M):
        mu[m] = mu[m] / tot


@numba.njit(cache=True)
def adaptive_output(t, x, u, y, S_max, gamma, Kv, lo, hi, dt, XS, SA, SB, JX, JV, mu):
    M = XS.shape[0]
    for j in range(3):
        _zeta(u[j], S_max[j], XS, SA, SB, JX, JV, mu)
        acc = 0.0
        for m in range(M):
            acc += x[j * M + m] * mu[m]
        y[j] = acc + Kv[j] * u[j]


@numba.njit(cache=True)
def adaptive_update(t, x, u, xn, S_max, gamma, Kv, lo, hi, dt, XS, SA, SB, JX, JV, mu):
    M = XS.shape[0]
    for j in range(3):
        _zeta(u[j], S_max[j], XS, SA, SB, JX, JV, mu)
        g = gamma[j] * u[j]
        for m in range(M):
            v = x[j * M + m] + dt * (g * mu[m])
            xn[j * M + m] = min(max(v, lo), hi)
    return False


def _pwl_tables(mfs):
    """Stacked, padded segment tables ``(XS, SA, SB, JX, JV)`` of PWL membership functions."""
    from ....fuzzy.membership import pwl_tables

    knots = [mf.breakpoints for mf in mfs]
    K = max(len(xs) for xs, _ in knots)
    tabs = [pwl_tables(xs, ys) for xs, ys in knots]
    J = max(len(t[2]) for t in tabs)
    M = len(mfs)
    XS = np.full((M, K), np.inf)
    SA = np.zeros((M, K + 1))
    SB = np.zeros((M, K + 1))
    JX = np.full((M, J), np.nan)
    JV = np.full((M, J), -np.inf)
    for m, ((xs, ys), (sa, sb, jx, jv)) in enumerate(zip(knots, tabs)):
        k = len(xs)
        XS[m, :k] = xs
        SA[m, :k + 1] = sa
        SA[m, k + 1:] = sa[-1]
        SB[m, :k + 1] = sb
        JX[m, :len(jx)] = jx
        JV[m, :len(jv)] = jv
    return XS, SA, SB, JX, JV


def _adaptive_supported(k):
    if not k.dt:
        return "continuous-time adaptation (dt = 0): the compiled step is sampled only"
    if not all(getattr(mf, "piecewise_linear", False) for mf in k.mfs):
        return "memberships are not piecewise linear"
    return None


def _adaptive_params(k, n):
    tabs = _pwl_tables(k.mfs)
    return ([Param(k.S_max, tail=(3,)), Param(k.gamma, tail=(3,)), Param(k.Kv, tail=(3,)),
             Param(float(k.theta_min)), Param(float(k.theta_max)), Param(float(k.dt))]
            + [Param.static(a) for a in tabs] + [Param.scratch((len(k.mfs),))])


# ---------------------------------------------------------------- PID

@numba.njit(cache=True)
def _pid_raw(x, e, kp, ki, kd, tf, i):
    return kp[i] * e + ki[i] * x[i] + kd[i] * ((e - x[3 + i]) / tf)


@numba.njit(cache=True)
def pid_output(t, x, u, y, kp, ki, kd, tf, u_max, a, dt):
    for i in range(3):
        v = _pid_raw(x, u[i], kp, ki, kd, tf, i)
        y[i] = -u_max[i] if v < -u_max[i] else (u_max[i] if v > u_max[i] else v)


@numba.njit(cache=True)
def pid_update(t, x, u, xn, kp, ki, kd, tf, u_max, a, dt):
    for i in range(3):
        e = u[i]
        v = _pid_raw(x, e, kp, ki, kd, tf, i)
        sv = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
        se = 1.0 if e > 0 else (-1.0 if e < 0 else 0.0)
        ei = 0.0 if (abs(v) >= u_max[i] and sv == se) else e
        xn[3 + i] = a * x[3 + i] + (1.0 - a) * e
        xn[i] = x[i] + dt * ei
    return False


# ---------------------------------------------------------------- junctions

@numba.njit(cache=True)
def sum_output(t, x, u, y, n):
    for i in range(3):
        acc = u[i]
        for k in range(1, n):
            acc += u[3 * k + i]
        y[i] = acc


@numba.njit(cache=True)
def saturation_output(t, x, u, y, lim):
    for i in range(3):
        v = u[i]
        y[i] = -lim[i] if v < -lim[i] else (lim[i] if v > lim[i] else v)


@numba.njit(cache=True)
def zero_output(t, x, u, y):
    for i in range(3):
        y[i] = 0.0


def _sampled(k):
    return None if k.dt else "continuous-time state (dt = 0): the compiled step is sampled only"


def _axis(*names):
    return lambda k, n: [Param(getattr(k, f), tail=(3,)) for f in names]


register_twin(ErrorKernel, Twin(functions=lambda k: (error_output_measured if k.measured else error_output, None),
                                params=lambda k, n: []))
register_twin(FilteredDerivativeKernel, Twin(
    functions=lambda k: (filter_output, filter_update),
    params=lambda k, n: [Param(k.tau_f), Param(lowpass_pole(np.asarray(k.tau_f, float), k.dt))],
    supported=_sampled))
register_twin(SurfaceKernel, Twin(functions=lambda k: (surface_output, None), params=_axis("lam")))
register_twin(InverseDynamicsKernel, Twin(functions=lambda k: (inverse_dynamics_output, None),
                                          params=_inverse_params))
register_twin(SwitchingKernel, Twin(functions=lambda k: (_LAWS[k.law], None), params=_axis("K", "phi", "Kv"),
                                    supported=lambda k: None if k.law in _LAWS else f"unknown law {k.law!r}"))
register_twin(AdaptiveSwitchingKernel, Twin(functions=lambda k: (adaptive_output, adaptive_update),
                                            params=_adaptive_params, supported=_adaptive_supported))
register_twin(PIDKernel, Twin(
    functions=lambda k: (pid_output, pid_update),
    params=lambda k, n: [Param(k.kp, tail=(3,)), Param(k.ki, tail=(3,)), Param(k.kd, tail=(3,)), Param(k.tf),
                         Param(k.u_max, tail=(3,)), Param(lowpass_pole(np.asarray(k.tf, float), k.dt)),
                         Param(float(k.dt))],
    supported=_sampled))
register_twin(SumKernel, Twin(functions=lambda k: (sum_output, None),
                              params=lambda k, n: [Param(int(k.n), dtype=np.int64)]))
register_twin(SaturationKernel, Twin(functions=lambda k: (saturation_output, None), params=_axis("limit")))
register_twin(ZeroKernel, Twin(functions=lambda k: (zero_output, None), params=lambda k, n: []))
