"""Twins of the hardware blocks (issue 21): sensor, velocity estimators, transport delay, coil drive.

* Estimators: declared law kernels (:mod:`spherectl.hardware.estimators`); their
  twins are generated from the laws (:func:`spherectl.sim.compiled.registry.law_twin`).
* Sensor: the counter-based normal of :func:`spherectl.signals._twin.normal3`
  and the mid-tread quantiser; latency from the state width.
* Delay: a shift register (the width of the state gives the delay).
* Coil drive: the allocator twin (:func:`spherectl.motor._twin_torque.allocator_output`, scaled
  minimum-norm currents at ``q_meas``), ``K(q)`` of :func:`spherectl.motor._twin_torque.torque_matrix_row`
  for the back-EMF and the torque, and the exact R-L substeps with the PI of
  :class:`~spherectl.hardware.drive.CoilDriveKernel`, in the kernel's order. ``K(q)`` is evaluated
  twice per step: at ``q`` (the output's torque, kept for the update's back-EMF at the same ``q``) and
  at ``q_meas`` (the allocator's commutation). The substeps run substep by substep over all coils
  (independent chains: the coil-by-coil order is latency bound, about 3.5x slower).
"""
from __future__ import annotations

import numba
import numpy as np

from spherectl.motor._twin_torque import (_geometry, _profile_reason, allocator_output, torque_from_currents,
                                         torque_matrix_row)
from spherectl.signals._twin import normal3
from spherectl.signals.disturbance import SAMPLE_EPS
from spherectl.sim.compiled.registry import Param, Twin

__all__ = ["sensor_output", "sensor_update", "delay_output", "delay_update", "drive_output", "drive_update"]


# ---------------------------------------------------------------- sensor

@numba.njit(cache=True)
def _reading(t, u, m, res, noise, seed, dt, z):
    """``m = Q(u + noise z(seed, k))``, ``k = floor(t / dt + SAMPLE_EPS)`` (the kernel's ``reading``)."""
    any_noise = noise[0] != 0.0 or noise[1] != 0.0 or noise[2] != 0.0
    if any_noise:
        normal3(seed, np.int64(np.floor(t / dt + SAMPLE_EPS)), z)
    for i in range(3):
        y = u[i] + noise[i] * z[i] if any_noise else u[i]
        r = res[i]
        if r > 0:
            y = r * np.floor(y / r + 0.5)
        m[i] = y + 0.0


@numba.njit(cache=True)
def sensor_output(t, x, u, y, res, noise, seed, dt, z):
    n = x.shape[0]
    if n == 0:
        _reading(t, u, y, res, noise, seed, dt, z)
    else:
        for i in range(3):
            y[i] = x[n - 3 + i]


@numba.njit(cache=True)
def sensor_update(t, x, u, xn, res, noise, seed, dt, z):
    n = x.shape[0]
    for j in range(n - 1, 2, -1):
        xn[j] = x[j - 3]
    if n:
        _reading(t, u, xn[0:3], res, noise, seed, dt, z)
    return False


TWIN_SENSOR = Twin(
    functions=lambda k: (sensor_output, sensor_update),
    params=lambda k, n: [Param(k.resolution, tail=(3,)), Param(k.noise, tail=(3,)),
                         Param(k.seed, dtype=np.uint64), Param(float(k.dt)), Param.scratch((4,))])


# ---------------------------------------------------------------- delay

@numba.njit(cache=True)
def delay_output(t, x, u, y):
    n, w = x.shape[0], u.shape[0]
    if n == 0:
        for i in range(w):
            y[i] = u[i]
    else:
        for i in range(w):
            y[i] = x[n - w + i]


@numba.njit(cache=True)
def delay_update(t, x, u, xn):
    n, w = x.shape[0], u.shape[0]
    for j in range(n - 1, w - 1, -1):
        xn[j] = x[j - w]
    if n:
        for i in range(w):
            xn[i] = u[i]
    return False


TWIN_DELAY = Twin(functions=lambda k: (delay_output, delay_update), params=lambda k, n: [])


# ---------------------------------------------------------------- coil drive

@numba.njit(cache=True)
def drive_output(t, x, u, y, poles, pol, coils, k_t, phi_max, Rc, Lc, Vs, Kp, Ki, i_max, rcond, substeps, on_sub,
                 dt, Rw, K, iref, eb, v, Kq, qk):
    C = coils.shape[0]
    torque_from_currents(u[6], u[7], u[8], x[0:C], poles, pol, coils, k_t, phi_max, Rw, Kq, y)
    qk[0] = u[6]
    qk[1] = u[7]
    qk[2] = u[8]
    qk[3] = 1.0  # Kq holds K(q) at qk: the update of the same step reuses it for the back-EMF
    for j in range(C):
        y[3 + j] = x[j]
        y[3 + C + j] = x[2 * C + j]
    y[3 + 2 * C] = x[3 * C]


@numba.njit(cache=True)
def drive_update(t, x, u, xn, poles, pol, coils, k_t, phi_max, Rc, Lc, Vs, Kp, Ki, i_max, rcond, substeps, on_sub,
                 dt, Rw, K, iref, eb, v, Kq, qk):
    C = coils.shape[0]
    allocator_output(t, x, u[0:6], iref, poles, pol, coils, k_t, phi_max, rcond, i_max, Rw, K)
    # back-EMF e = K(q)^T E_s(q) qdot (K(q) from this step's output when it was computed at this q)
    q0, q1, q2 = u[6], u[7], u[8]
    if not (qk[3] == 1.0 and qk[0] == q0 and qk[1] == q1 and qk[2] == q2):
        torque_matrix_row(q0, q1, q2, poles, pol, coils, k_t, phi_max, Rw, Kq)
    K = Kq
    sa, ca = np.sin(q0), np.cos(q0)
    sb, cb = np.sin(q1), np.cos(q1)
    w0 = u[9] + sb * u[11]
    w1 = ca * u[10] + (-sa * cb) * u[11]
    w2 = sa * u[10] + (ca * cb) * u[11]
    for j in range(C):
        eb[j] = K[0, j] * w0 + K[1, j] * w1 + K[2, j] * w2
    n = np.int64(substeps)
    h = dt / n
    a = np.exp(-h * Rc / Lc)
    sub = on_sub != 0.0
    h_pi = h if sub else dt
    for j in range(C):
        xn[j] = x[j]
        xn[C + j] = x[C + j]
    nsat = 0.0
    for s in range(n):
        if sub or s == 0:
            anyout = False
            for j in range(C):
                err = iref[j] - xn[j]
                vu = Kp * err + xn[C + j]
                vj = min(max(vu, -Vs), Vs)
                out = abs(vu) > Vs
                if out:
                    anyout = True
                if out and err * vu > 0:
                    xn[C + j] = xn[C + j] + 0.0
                else:
                    xn[C + j] = xn[C + j] + Ki * h_pi * err
                v[j] = vj
            if anyout:
                nsat += 1.0
        for j in range(C):
            xn[j] = a * xn[j] + (1.0 - a) * ((v[j] - eb[j]) / Rc)
    for j in range(C):
        xn[2 * C + j] = v[j]
    xn[3 * C] = nsat / (n if sub else 1)
    return False


def _drive_params(k, n):
    C = k.layout.n_coils
    return (_geometry(k) + [Param(k.R), Param(k.L), Param(k.V_supply), Param(k.Kp), Param(k.Ki), Param(k.i_max),
                            Param(float(k.rcond)), Param(float(k.substeps)), Param(1.0 if k.pi == "substep" else 0.0),
                            Param(float(k.dt)), Param.scratch((3, 3)), Param.scratch((3, C)), Param.scratch((C,)),
                            Param.scratch((C,)), Param.scratch((C,)), Param.scratch((3, C)), Param.scratch((4,))])


TWIN_COIL_DRIVE = Twin(functions=lambda k: (drive_output, drive_update), params=_drive_params,
                                    supported=lambda k: _profile_reason(k.layout))
