"""Twin of :class:`spherectl.controllers.adaptive_fuzzy.AdaptiveFuzzyEquivalentKernel` (sampled form).

Per axis ``j``, with the scaled, clipped inputs ``xe = clip(k_e e)``, ``xd = clip(k_d edot)``,
the rule strengths of the triangular grid ``w[i Rd + k] = min(mu_e_i(xe), mu_d_k(xd))``
are normalised to ``zeta = w / sum(w)``, and

    tau_eq_j = theta_j . zeta_j
    theta_j[k+1] = clip(theta_j + dt (drive_j zeta_j - sigma_j (theta_j - theta0_j)), theta_min_j, theta_max_j)

with ``drive_j = gamma_j S_j`` outside the dead zone ``|S_j| <= dead_zone_j`` and 0 inside.
Both sums run left to right, the order of
:func:`~spherectl.controllers.adaptive_fuzzy.ordered_sum` that the NumPy kernel uses, so the twin is
bit-identical to it. The continuous form (``dt = 0``) is not
compilable (the compiled step is sampled only).
"""
from __future__ import annotations

import numba
import numpy as np

from spherectl.sim.compiled.registry import Param, Twin
from spherectl.controllers._twin_model import _sampled

__all__ = ["adaptive_fuzzy_output", "adaptive_fuzzy_update", "triangle_value"]


@numba.njit(cache=True)
def triangle_value(x, a, b, c):
    """``max(0, min((x - a) / (b - a), (c - x) / (c - b)))`` (``adaptive_fuzzy._tri``)."""
    lft = (x - a) / (b - a)
    rgt = (c - x) / (c - b)
    m = lft if lft < rgt else rgt
    return m if m > 0.0 else 0.0


@numba.njit(cache=True)
def _zeta(j, u, k_e, k_d, TE, TD, er, dr, mu_e, mu_d, w):
    """Normalised rule strengths of axis ``j`` into ``w`` (length Re * Rd, ``e`` term major)."""
    xe = min(max(k_e[j] * u[j], er[0]), er[1])
    xd = min(max(k_d[j] * u[3 + j], dr[0]), dr[1])
    Re = TE.shape[0]
    Rd = TD.shape[0]
    for i in range(Re):
        mu_e[i] = triangle_value(xe, TE[i, 0], TE[i, 1], TE[i, 2])
    for k in range(Rd):
        mu_d[k] = triangle_value(xd, TD[k, 0], TD[k, 1], TD[k, 2])
    for i in range(Re):
        for k in range(Rd):
            w[i * Rd + k] = mu_e[i] if mu_e[i] < mu_d[k] else mu_d[k]
    R = Re * Rd
    tot = 0.0
    for r in range(R):  # left to right, as adaptive_fuzzy.ordered_sum
        tot += w[r]
    for r in range(R):
        w[r] = w[r] / tot


@numba.njit(cache=True)
def adaptive_fuzzy_output(t, x, u, y, TE, TD, er, dr, k_e, k_d, gamma, theta0, lo, hi, sigma, dead_zone, dt,
                          mu_e, mu_d, w):
    """Write ``tau_eq`` of one row into ``y`` (``mu_e``, ``mu_d``, ``w``: per-row work buffers)."""
    R = w.shape[0]
    for j in range(3):
        _zeta(j, u, k_e, k_d, TE, TD, er, dr, mu_e, mu_d, w)
        acc = 0.0
        for r in range(R):
            acc += x[j * R + r] * w[r]
        y[j] = acc


@numba.njit(cache=True)
def adaptive_fuzzy_update(t, x, u, xn, TE, TD, er, dr, k_e, k_d, gamma, theta0, lo, hi, sigma, dead_zone, dt,
                          mu_e, mu_d, w):
    """Write the projected forward-Euler step ``theta[k+1]`` of one row into ``xn``; never reports a failure."""
    R = w.shape[0]
    for j in range(3):
        _zeta(j, u, k_e, k_d, TE, TD, er, dr, mu_e, mu_d, w)
        S = u[6 + j]
        drive = gamma[j] * S if abs(S) > dead_zone[j] else 0.0
        for r in range(R):
            th = x[j * R + r]
            rate = drive * w[r] - sigma[j] * (th - theta0[j, r])
            xn[j * R + r] = min(max(th + dt * rate, lo[j]), hi[j])
    return False


def _params(k, n):
    TE = np.ascontiguousarray(k.e_terms, float)
    TD = np.ascontiguousarray(k.d_terms, float)
    R = TE.shape[0] * TD.shape[0]
    return [Param.static(TE), Param.static(TD), Param.static(np.asarray(k.e_range, float)),
            Param.static(np.asarray(k.d_range, float)),
            Param(k.k_e, tail=(3,)), Param(k.k_d, tail=(3,)), Param(k.gamma, tail=(3,)), Param(k.theta0, tail=(3, R)),
            Param(k.theta_min, tail=(3,)), Param(k.theta_max, tail=(3,)), Param(k.sigma, tail=(3,)),
            Param(k.dead_zone, tail=(3,)), Param(float(k.dt)),
            Param.scratch((TE.shape[0],)), Param.scratch((TD.shape[0],)), Param.scratch((R,))]


def _supported(k):
    why = _sampled(k)
    if why:
        return why
    if np.shape(k.theta0)[-1] != np.shape(k.e_terms)[0] * np.shape(k.d_terms)[0]:
        return "theta0 is not one consequent per rule of the e x edot grid"
    return None


TWIN_ADAPTIVE_FUZZY_EQUIVALENT = Twin(
    functions=lambda k: (adaptive_fuzzy_output, adaptive_fuzzy_update), params=_params, supported=_supported)
