"""Velocity estimators fed by the sensor: backward difference, Levant's differentiator, Kalman filter.

Each is a sampled block with input ``q_meas[0..2]`` and output
``qdot_est[0..2]``, written as per-axis *laws* in the declared kernel shape
(declared kernels: ``param``/``port`` fields and ports, ``law_output`` /
``law_update`` bound by name to them, :mod:`spherectl.blocks`), so that the
NumPy evaluation, the generated numba twin and generated C share one formula.
Every estimator starts on the reference (``start_signals``), as the plant
does; a run that starts the plant off the reference should give the
estimator's initial state too (``x0={"motor": ..., "estimator": ...}``).

``"difference"``
    ``v_k = a v_{k-1} + (1 - a) (y_k - y_{k-1}) / dt``, ``a = exp(-dt / tau_f)``:
    the backward difference through a first-order low-pass (time constant
    ``tau_f``). Exact on ramps (polynomials of degree 1) once on them.
``"levant"``
    Levant's robust exact differentiator of order 2 (Levant 2003,
    "Higher-order sliding modes, differentiation and output-feedback
    control", Int. J. Control 76(9-10), recursive form with
    ``lambda = (2, 1.5, 1.1)``), discretised as Livne & Levant (2014,
    "Proper discretization of homogeneous differentiators", Automatica 50)::

        v0 = -2 L^(1/3) |z0 - y|^(2/3) sign(z0 - y) + z1
        v1 = -1.5 L^(1/2) |z1 - v0|^(1/2) sign(z1 - v0) + z2
        z0+ = z0 + dt v0 + dt^2/2 z2,   z1+ = z1 + dt v1,   z2+ = z2 - 1.1 L dt sign(z2 - v1)

    with output ``z1``. ``L`` (the Lipschitz gain) bounds ``|y'''|``. On a
    quadratic the exact values ``(y, y', y'')`` are a fixed point of the
    sampled law (every error and every sign is 0). In floating point the
    rounding residue switches the signs, so the sampled estimate is exact only
    to the differentiator's sampled accuracy ``|z1 - y'| <= mu_1 L dt^2`` and
    ``|z2 - y''| <= mu_2 L dt`` (the form of Levant 2003, Theorem 6). This
    module documents, and its tests hold, ``mu_1 = 6`` and ``mu_2 = 3``: measured
    3.8 and 2.2 on quadratics started exactly, and 4.8 on ``z1`` after
    convergence on cubics with ``|y'''| = L / 2``. With measurement
    noise of amplitude ``eps`` the accuracy becomes
    ``|z1 - y'| ~ L^(1/3) eps^(2/3)``.
``"kalman"``
    The steady-state Kalman filter of the rigid body per axis, the
    constant-velocity model ``x = (q, qdot)``, ``x+ = F x + w``,
    ``F = [[1, dt], [0, 1]]``, driven by white angular acceleration of spectral
    density ``accel_noise**2`` (``Q = s^2 [[dt^3/3, dt^2/2], [dt^2/2, dt]]``),
    measured ``y = q + n`` with ``var(n) = meas_noise**2``. The gain
    ``(k1, k2) = P H^T / (H P H^T + R)`` with ``P`` from
    ``scipy.linalg.solve_discrete_are(F^T, H^T, Q, R)`` (:func:`kalman_gain`).
    States: the a-priori estimate ``(q^-, qdot^-)``; output
    ``qdot^- + k2 (y - q^-)`` (the a-posteriori velocity).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._validation import as_vec3, check_dt, check_positive
from ..blocks import Kernel, make_block, param, port

__all__ = ["DifferenceKernel", "LevantKernel", "KalmanKernel", "velocity_estimator", "kalman_gain",
           "ESTIMATORS"]

#: Estimator kinds of :func:`velocity_estimator`.
ESTIMATORS = ("difference", "levant", "kalman")


@dataclasses.dataclass(frozen=True)
class DifferenceKernel(Kernel):
    """Backward difference + first-order low-pass (per axis ``tau_f``), see the module notes."""

    tau_f: np.ndarray = param(axis=True, rule="positive", doc="low-pass time constant (s)")
    dt: float = param(rule="positive", static=True, doc="sample time (s)")

    inputs = (port("y"),)
    outputs = (port("v"),)
    states = (port("y_prev"), port("v_prev"))
    feedthrough = True
    start_signals = ("qd", "qd_dot")

    def start_state(self, values):
        qd, qd_dot = (np.asarray(v, float) for v in values)
        return np.concatenate([qd - self.dt * qd_dot, qd_dot], -1)

    @staticmethod
    def law_output(y, y_prev, v_prev, tau_f, dt):
        a = np.exp(-dt / tau_f)
        return a * v_prev + (1.0 - a) * ((y - y_prev) / dt)

    @staticmethod
    def law_update(y, y_prev, v_prev, tau_f, dt):
        a = np.exp(-dt / tau_f)
        return (y, a * v_prev + (1.0 - a) * ((y - y_prev) / dt))


@dataclasses.dataclass(frozen=True)
class LevantKernel(Kernel):
    """Levant's second-order robust exact differentiator, sampled (Livne-Levant), see the module notes."""

    L: np.ndarray = param(axis=True, rule="positive", doc="Lipschitz gain, a bound on the third derivative of y (rad/s^3)")
    dt: float = param(rule="positive", static=True, doc="sample time (s)")

    inputs = (port("y"),)
    outputs = (port("v"),)
    states = (port("z0"), port("z1"), port("z2"))
    feedthrough = False
    start_signals = ("qd", "qd_dot", "qd_ddot")

    @staticmethod
    def law_output(z1):
        return z1

    @staticmethod
    def law_update(y, z0, z1, z2, L, dt):
        e0 = z0 - y
        v0 = -2.0 * L ** (1.0 / 3.0) * np.abs(e0) ** (2.0 / 3.0) * np.sign(e0) + z1
        e1 = z1 - v0
        v1 = -1.5 * np.sqrt(L) * np.sqrt(np.abs(e1)) * np.sign(e1) + z2
        v2 = -1.1 * L * np.sign(z2 - v1)
        return (z0 + dt * v0 + 0.5 * dt * dt * z2, z1 + dt * v1, z2 + dt * v2)


@dataclasses.dataclass(frozen=True)
class KalmanKernel(Kernel):
    """Steady-state Kalman filter (constant-velocity rigid body per axis), gains ``k1``, ``k2``."""

    k1: np.ndarray = param(axis=True, rule="nonnegative", doc="position gain of the innovation")
    k2: np.ndarray = param(axis=True, rule="nonnegative", doc="velocity gain of the innovation (1/s)")
    dt: float = param(rule="positive", static=True, doc="sample time (s)")

    inputs = (port("y"),)
    outputs = (port("v"),)
    states = (port("qp"), port("vp"))
    feedthrough = True
    start_signals = ("qd", "qd_dot")

    @staticmethod
    def law_output(y, qp, vp, k2):
        return vp + k2 * (y - qp)

    @staticmethod
    def law_update(y, qp, vp, k1, k2, dt):
        r = y - qp
        vf = vp + k2 * r
        return (qp + k1 * r + dt * vf, vf)


def kalman_gain(dt, accel_noise, meas_noise):
    """Steady-state Kalman gains ``(k1, k2)`` per axis of the constant-velocity model (module notes).

    Parameters
    ----------
    dt : float
        Sample time (s).
    accel_noise : float or array_like (3,)
        Square root of the spectral density of the white angular acceleration
        (rad/s^2/sqrt(Hz)), > 0.
    meas_noise : float or array_like (3,)
        Standard deviation of the measurement noise (rad), > 0.

    Returns
    -------
    (k1, k2) : ndarray (3,), ndarray (3,)

    Examples
    --------
    >>> k1, k2 = kalman_gain(1e-3, 50.0, 1e-3)
    >>> bool(np.all((0 < k1) & (k1 < 1))), bool(np.all(k2 > 0))
    (True, True)
    """
    from scipy.linalg import solve_discrete_are

    dt = check_positive(dt, "dt")
    sa = as_vec3(accel_noise, "accel_noise", positive=True)
    sm = as_vec3(meas_noise, "meas_noise", positive=True)
    F = np.array([[1.0, dt], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    k1, k2 = np.empty(3), np.empty(3)
    for i in range(3):
        Q = sa[i] ** 2 * np.array([[dt ** 3 / 3, dt ** 2 / 2], [dt ** 2 / 2, dt]])
        R = np.array([[sm[i] ** 2]])
        P = solve_discrete_are(F.T, H.T, Q, R)
        K = P @ H.T / (H @ P @ H.T + R)
        k1[i], k2[i] = K[0, 0], K[1, 0]
    return k1, k2


def velocity_estimator(kind="kalman", *, dt, tau_f=0.002, L=2e4, accel_noise=3.0, meas_noise=None,
                       resolution=0.0, inputs="q_meas", outputs="qdot_est", name="estimator"):
    """Velocity estimator block (see the module notes for each kind).

    Parameters
    ----------
    kind : {"difference", "levant", "kalman"}
    dt : float
        Sample time (> 0, keyword).
    tau_f : float or array_like (3,)
        ``"difference"``: low-pass time constant (s), default 2 ms.
    L : float or array_like (3,)
        ``"levant"``: Lipschitz gain, a bound on ``|q'''|`` (rad/s^3), default ``2e4``.
        In a closed loop ``q'''`` is that of the *loop*, not of the reference: a
        switching torque that changes every sample makes ``qdd`` jump, so ``L``
        must be far above the reference jerk (about 1.4 rad/s^3 on the default
        circle). ``2e4`` gave the smallest RMS for ``proposed`` on the nominal
        circle among 20, 200, 2e3, 2e4, 2e5 (``smc-bl`` needs 2e5 and is still
        worse than with the Kalman filter; at 200 both lose the circle).
    accel_noise : float or array_like (3,)
        ``"kalman"``: acceleration noise density (rad/s^2/sqrt(Hz)), default 3 (see
        :data:`spherectl.hardware.bundle.REALISTIC`).
    meas_noise : float or array_like (3,), optional
        ``"kalman"``: measurement noise std (rad). Default: that of a
        quantiser of step ``resolution`` (``resolution / sqrt(12)``), and at
        least ``1e-6`` rad.
    resolution : float or array_like (3,)
        ``"kalman"``: the sensor's quantisation step, for the default ``meas_noise``.
    inputs, outputs, name : str
        Signal base names and block name.

    Returns
    -------
    KernelSystem
        Input ``q_meas[0..2]``, output ``qdot_est[0..2]``.

    Examples
    --------
    >>> import numpy as np
    >>> est = velocity_estimator("difference", dt=1e-3)
    >>> k = est.kernel
    >>> x = np.r_[[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]     # last reading 0, last estimate 0.5 rad/s
    >>> bool(np.allclose(k.output(0.0, x, [5e-4] * 3), 0.5))   # on the ramp 0.5 rad/s: exact
    True
    """
    dt = check_dt(dt)
    if not dt:
        raise ValueError("velocity_estimator needs a sample time dt > 0 (it is a sampled estimator)")
    if kind == "difference":
        kern = DifferenceKernel(tau_f=as_vec3(tau_f, "tau_f", positive=True), dt=dt)
    elif kind == "levant":
        kern = LevantKernel(L=as_vec3(L, "L", positive=True), dt=dt)
    elif kind == "kalman":
        res = as_vec3(resolution, "resolution", nonnegative=True)
        sm = np.maximum(res / math.sqrt(12.0), 1e-6) if meas_noise is None else as_vec3(meas_noise, "meas_noise",
                                                                                         positive=True)
        k1, k2 = kalman_gain(dt, accel_noise, sm)
        kern = KalmanKernel(k1=k1, k2=k2, dt=dt)
    else:
        raise ValueError(f"kind must be one of {ESTIMATORS}, got {kind!r}")
    states = [f"{p.name}[{i}]" for p in kern.states for i in range(3)]
    return make_block(kern, inputs=[inputs], outputs=[outputs], states=states, name=name, dt=dt)
