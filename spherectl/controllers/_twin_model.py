"""Hand twins of the controller kernels that are not elementwise laws: the model-based
inverse dynamics (equivalent part, computed torque) and the adaptive fuzzy switching.

The inverse dynamics ``H(q) a + N(q, qdot)`` is the one compiled copy of the
rotor dynamics, :func:`spherectl.motor._numba_dynamics.inverse`. The other
controller kernels (error, filter, surface, switching, PID, junctions) declare
elementwise laws; their twins are generated (:func:`~spherectl.sim.compiled.registry.law_twin`).
"""
from __future__ import annotations

import numba
import numpy as np

from spherectl.motor._numba_dynamics import inverse
from spherectl.motor.params import coefficients
from spherectl.sim.compiled.registry import Param, Twin

__all__ = ["inverse_dynamics_output", "adaptive_output", "adaptive_update", "pwl_value"]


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
def adaptive_output(t, x, u, y, S_max, gamma, Kv, theta0, sigma, lo, hi, dt, XS, SA, SB, JX, JV, mu):
    M = XS.shape[0]
    for j in range(3):
        _zeta(u[j], S_max[j], XS, SA, SB, JX, JV, mu)
        acc = 0.0
        for m in range(M):
            acc += x[j * M + m] * mu[m]
        y[j] = acc + Kv[j] * u[j]


@numba.njit(cache=True)
def adaptive_update(t, x, u, xn, S_max, gamma, Kv, theta0, sigma, lo, hi, dt, XS, SA, SB, JX, JV, mu):
    M = XS.shape[0]
    for j in range(3):
        _zeta(u[j], S_max[j], XS, SA, SB, JX, JV, mu)
        g = gamma[j] * u[j]
        for m in range(M):
            th = x[j * M + m]
            v = th + dt * (g * mu[m] - sigma[j] * (th - theta0[j, m]))
            xn[j * M + m] = min(max(v, lo), hi)
    return False


def _pwl_tables(mfs):
    """Stacked, padded segment tables ``(XS, SA, SB, JX, JV)`` of PWL membership functions."""
    from spherectl.fuzzy.membership import pwl_tables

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
    M = len(k.mfs)
    return ([Param(k.S_max, tail=(3,)), Param(k.gamma, tail=(3,)), Param(k.Kv, tail=(3,)),
             Param(k.theta0, tail=(3, M)), Param(k.sigma, tail=(3,)),
             Param(float(k.theta_min)), Param(float(k.theta_max)), Param(float(k.dt))]
            + [Param.static(a) for a in tabs] + [Param.scratch((len(k.mfs),))])


def _sampled(k):
    return None if k.dt else "continuous-time state (dt = 0): the compiled step is sampled only"


TWIN_INVERSE_DYNAMICS = Twin(functions=lambda k: (inverse_dynamics_output, None),
                                          params=_inverse_params)
TWIN_ADAPTIVE_SWITCHING = Twin(functions=lambda k: (adaptive_output, adaptive_update),
                                            params=_adaptive_params, supported=_adaptive_supported)
