"""Twin of :class:`spherectl.motor.plant.MotorKernel` (sampled: zero-order-hold RK4).

The step itself is the plant's own compiled row step
(:func:`spherectl.motor._numba_dynamics.zoh_row`, which the plant's batch
kernel runs for every row), so the math exists once.
"""
from __future__ import annotations

import numba
import numpy as np

from spherectl.motor import plant as _plant
from spherectl.motor._numba_dynamics import zoh_row
from spherectl.motor.params import coefficients
from spherectl.sim.compiled.registry import Param, Twin

__all__ = ["motor_output", "motor_update", "motor_update_dist", "motor_check"]

#: Angles beyond this (rad) lose sin/cos accuracy: health code 5 (the plant kernel's Q_MAX where it has one).
Q_MAX = float(getattr(_plant, "Q_MAX", 1e6))


@numba.njit(cache=True)
def motor_output(t, x, u, y, Ia, Ip, fr, mgl, h, nsub, tol):
    for i in range(6):
        y[i] = x[i]


@numba.njit(cache=True)
def _step(x, t0, t1, t2, xn, Ia, Ip, fr, mgl, h, nsub, tol):
    y0, y1, y2, y3, y4, y5, bad = zoh_row(x[0], x[1], x[2], x[3], x[4], x[5], t0, t1, t2,
                                          Ia, Ip, fr[0], fr[1], fr[2], mgl, h, nsub, tol)
    xn[0], xn[1], xn[2], xn[3], xn[4], xn[5] = y0, y1, y2, y3, y4, y5
    return bad


@numba.njit(cache=True)
def motor_update(t, x, u, xn, Ia, Ip, fr, mgl, h, nsub, tol):
    return _step(x, u[0], u[1], u[2], xn, Ia, Ip, fr, mgl, h, nsub, tol)


@numba.njit(cache=True)
def motor_update_dist(t, x, u, xn, Ia, Ip, fr, mgl, h, nsub, tol):
    return _step(x, u[0] + u[3], u[1] + u[4], u[2] + u[5], xn, Ia, Ip, fr, mgl, h, nsub, tol)


@numba.njit(cache=True)
def motor_check(x, qdot_max, cos_margin):
    """2: a rate above ``qdot_max``; 3: ``|cos beta| < cos_margin``; 5: an angle above ``Q_MAX``; 0: fine."""
    m = 0.0
    for i in range(3, 6):
        a = abs(x[i])
        if a > m:
            m = a
    if m > qdot_max:
        return 2
    if abs(np.cos(x[1])) < cos_margin:
        return 3
    if abs(x[0]) > Q_MAX or abs(x[1]) > Q_MAX or abs(x[2]) > Q_MAX:
        return 5
    return 0


def _params(k, n):
    Ia, Ip, fr, mgl = coefficients(k.params)
    h = float(k.dt / k.substeps)
    return [Param(Ia), Param(Ip), Param(fr, tail=(3,)), Param(mgl), Param(h),
            Param(int(k.substeps), dtype=np.int64), Param(float(k.tol))]


TWIN_MOTOR = Twin(
    functions=lambda k: (motor_output, motor_update_dist if k.disturbance else motor_update),
    params=_params,
    check=motor_check,
    supported=lambda k: None if k.dt else "continuous-time plant (dt = 0): the compiled step is sampled only",
)
