"""Model-based torque blocks: the SMC equivalent part and computed torque.

Both are one kernel, the inverse dynamics of a *nominal* model evaluated at a
commanded acceleration ``a``::

    tau = H_hat(q) a + N_hat(q, qdot),   a = qd_ddot + kd * edot + kp * e

The SMC equivalent part (paper eqs. (14), (21), (24) as corrected in ERRATA)
is ``kp = 0, kd = lambda``; computed torque (feedback linearisation with a
PD outer loop) has ``kp = omega^2, kd = 2 zeta omega``.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validation import as_vec3
from ..blocks import Kernel, param, make_block
from ..motor.dynamics import _inverse
from ..motor.params import MotorParams, ParamBatch, coefficients
from .common import DEFAULT_LAM, split

__all__ = ["model_equivalent", "computed_torque", "InverseDynamicsKernel"]


@dataclasses.dataclass(frozen=True)
class InverseDynamicsKernel(Kernel):
    """``tau = H_hat (qd_ddot + kd edot + kp e) + N_hat``; inputs ``qd_ddot, e, edot, q, qdot``."""
    twin = "spherectl.controllers._twin_model:TWIN_INVERSE_DYNAMICS"  # hand twin, loaded lazily

    params: Any = param(doc="nominal MotorParams of the model")
    kp: np.ndarray = param(axis=True, rule="nonnegative", doc="position gain (1/s^2)")
    kd: np.ndarray = param(axis=True, rule="positive", shared="lam", doc="rate gain (1/s); kd = lam in SMC")

    def output(self, t, x, u):
        qdd_d, e, edot, q, qdot = split(u, 3, 3, 3, 3, 3)
        return _inverse(q, qdot, qdd_d + self.kd * edot + self.kp * e, coefficients(self.params))


def _nominal(p):
    if p is None:
        return MotorParams.default()
    if not isinstance(p, (MotorParams, ParamBatch)):
        raise TypeError(f"nominal_params must be a MotorParams, got {type(p).__name__}")
    return p


def model_equivalent(nominal_params=None, lam=DEFAULT_LAM, *, name="equivalent", dt=0):
    """SMC model-based equivalent part ``tau_eq = H_hat (qd_ddot + lambda edot) + N_hat``.

    Uses the controller's *nominal* model, which may differ from the plant's.
    Inputs ``qd_ddot, e, edot, q, qdot``; output ``tau_eq``. ``N_hat`` is the
    nominal bias torque (Coriolis, centrifugal and, if modelled, gravity and
    friction) at ``(q, qdot)``.

    Parameters
    ----------
    nominal_params : MotorParams, optional
        The controller's model of the rotor (default :meth:`MotorParams.default`).
    lam : float or array_like of 3
        Sliding-surface slope ``lambda`` (1/s), ``> 0``; use the same value as
        the sliding-surface block.
    name : str
        Block name (``"equivalent"``, shared with :func:`fuzzy_equivalent` so the two swap).
    dt : float
        Sample time (s); 0 for continuous time.

    Returns
    -------
    KernelSystem

    Examples
    --------
    >>> import numpy as np
    >>> from spherectl import MotorParams
    >>> blk = model_equivalent(MotorParams(Ia=2.0, Ip=1.0), lam=5.0)
    >>> u = np.r_[[1.0, 0, 0], [0, 0, 0], [0.1, 0, 0], [0, 0, 0], [0, 0, 0]]
    >>> blk.output(0, [], u).tolist()   # H(0) = diag(2, 2, 1), a = 1 + 5 * 0.1
    [3.0, 0.0, 0.0]
    """
    kern = InverseDynamicsKernel(_nominal(nominal_params), np.zeros(3), as_vec3(lam, "lam", positive=True))
    return make_block(kern, inputs=["qd_ddot", "e", "edot", "q", "qdot"], outputs=["tau_eq"], name=name, dt=dt)


def computed_torque(nominal_params=None, omega=20.0, zeta=1.0, *, kp=None, kd=None, name="ctc", output="tau_cmd", dt=0):
    """Computed-torque controller ``tau = H_hat (qd_ddot + kd edot + kp e) + N_hat``.

    With an exact model the error obeys ``e'' + kd e' + kp e = 0``; by default
    ``kp = omega^2``, ``kd = 2 zeta omega`` (critically damped at ``omega`` rad/s).

    Parameters
    ----------
    nominal_params : MotorParams, optional
        The controller's model (default :meth:`MotorParams.default`).
    omega, zeta : float
        Outer-loop natural frequency (rad/s) and damping, used unless
        ``kp``/``kd`` are given.
    kp, kd : float or array_like of 3, optional
        Explicit outer-loop gains (>= 0 and > 0).
    """
    if kp is None:
        kp = as_vec3(omega, "omega", positive=True) ** 2
    if kd is None:
        kd = 2 * as_vec3(zeta, "zeta", positive=True) * as_vec3(omega, "omega", positive=True)
    kp = as_vec3(kp, "kp", nonnegative=True)
    kd = as_vec3(kd, "kd", positive=True)
    kern = InverseDynamicsKernel(_nominal(nominal_params), kp, kd)
    return make_block(kern, inputs=["qd_ddot", "e", "edot", "q", "qdot"], outputs=[output], name=name, dt=dt)
