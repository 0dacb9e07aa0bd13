"""Super-twisting sliding mode (Levant's second-order sliding mode) switching term.

Per axis, with ``e = q_d - q`` and ``S = edot + lambda e``::

    tau_sw = k1 |S|^(1/2) sign(S) + v + Kv S,     v' = k2 sign(S)

The torque is continuous (the discontinuity is integrated into ``v``), so a
loop with it does not chatter the way ``K sign(S)`` does. With an exact
equivalent part on a plant ``J qdd = tau + d`` the surface obeys
``S' = -(k1/J) |S|^(1/2) sign(S) - (v + d)/J``: the classic super-twisting
system in ``x1 = S``, ``x2 = -(v + d)/J`` with the perturbation ``-d'/J``.
Moreno and Osorio (2012, IEEE TAC 57(4)) give the quadratic Lyapunov
function ``V = zeta^T P zeta``, ``zeta = (|x1|^(1/2) sign x1, x2)``, with
which ``V' <= -gamma V^(1/2)`` when ``|d'| / J <= delta`` and the gains make
a 2x2 matrix inequality feasible; then ``S`` reaches zero before
``T = 2 V(0)^(1/2) / gamma``. :func:`sta_gains` returns Levant's classical
choice ``k1 = 1.5 sqrt(L)``, ``k2 = 1.1 L`` (Levant 1998) scaled by the
inertia, with ``L`` a bound on ``|d'|/J``. That choice does not satisfy the
quadratic Moreno-Osorio inequality; ``k1 = 2 sqrt(L)``, ``k2 = 1.5 L`` does,
and the tests check the reaching time against the bound for it (the quadratic
bound is very conservative: about 2e3 s where ``S`` reaches zero in 0.4 s).

Sampled form (``dt > 0``): the integral state is advanced by forward Euler,
``v[k+1] = v[k] + dt k2 sign(S[k])``, and the output uses the current sample
of ``S``; at 1 kHz the surface then stays in an ``O(dt^2)`` band once reached
(the accuracy order of the sampled super-twisting algorithm).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import check_dt, check_positive
from .common import DEFAULT_LAM
from ..blocks import Kernel, make_block, param, port

__all__ = ["super_twisting", "SuperTwistingKernel", "sta_gains", "STA_DEFAULT_GAINS"]


@dataclasses.dataclass(frozen=True)
class SuperTwistingKernel(Kernel):
    """States ``v`` (3); input ``S``; output ``tau_sw = k1 |S|^(1/2) sign(S) + v + Kv S``."""

    k1: np.ndarray = param(axis=True, rule="positive", doc="gain of |S|^(1/2) sign S (N m/(rad/s)^(1/2))")
    k2: np.ndarray = param(axis=True, rule="positive", doc="integral gain (N m/s)")
    Kv: np.ndarray = param(axis=True, rule="nonnegative", default=0.0, doc="linear gain (N m s/rad)")
    sigma: np.ndarray = param(axis=True, rule="nonnegative", default=0.0, doc="leakage of v (1/s); 0: Levant's law")
    dt: float = param(rule="dt", static=True, default=0.0, doc="sample time (s); 0: continuous")

    inputs = (port("S"),)
    outputs = (port("tau_sw"),)
    states = (port("v"),)
    feedthrough = True
    discontinuous = True  # v' = k2 sign(S): adaptive ODE solvers cannot integrate it reliably

    @staticmethod
    def law_output(S, v, k1, Kv):
        return k1 * np.sqrt(np.abs(S)) * np.sign(S) + v + Kv * S

    @staticmethod
    def law_update(S, v, k2, sigma, dt):
        return v + dt * (k2 * np.sign(S) - sigma * v)

    @staticmethod
    def law_deriv(S, v, k2, sigma):
        return k2 * np.sign(S) - sigma * v


def super_twisting(k1, k2, *, Kv=0.0, leakage=0.0, name="switching", dt=0):
    """Super-twisting switching block: input ``S``, output ``tau_sw``, states ``v``.

    Parameters
    ----------
    k1 : float or array_like of 3
        Gain of ``|S|^(1/2) sign(S)`` (N m / (rad/s)^(1/2)), ``> 0``.
    k2 : float or array_like of 3
        Integral gain (N m / s), ``> 0``: ``v' = k2 sign(S)``.
    Kv : float or array_like of 3
        Optional linear term ``Kv S`` (N m s / rad), ``>= 0``.
    leakage : float or array_like of 3
        ``sigma >= 0`` (1/s): ``v' = k2 sign(S) - sigma v``. 0 (default) is Levant's law; with
        ``sigma > 0`` the integral holds at most ``k2 / sigma`` of a steady load, so a fuzzy equivalent
        beside it (``proposed-sta``) keeps carrying the slowly varying torque.
    name : str
    dt : float
        Sample time (0: continuous).

    Examples
    --------
    >>> import numpy as np
    >>> blk = super_twisting(2.0, 5.0, dt=1e-3)
    >>> blk.output(0, np.array([0.1, 0.0, 0.0]), np.array([0.25, -0.04, 0.0])).tolist()
    [1.1, -0.4, 0.0]
    >>> blk.kernel.update(0, np.zeros(3), np.array([0.25, -0.04, 0.0])).tolist()
    [0.005, -0.005, 0.0]
    """
    kern = SuperTwistingKernel(k1, k2, Kv, leakage, check_dt(dt))
    return make_block(kern, inputs=["S"], outputs=["tau_sw"], states=[f"v[{i}]" for i in range(3)],
                      name=name, dt=dt)


def sta_gains(L, inertia=1.0):
    """Levant's sufficient super-twisting gains ``k1 = 1.5 sqrt(L) J``, ``k2 = 1.1 L J``.

    Parameters
    ----------
    L : float
        Bound on ``|d'| / J`` (rad/s^3): the derivative of the matched
        perturbation of ``S'`` (``d`` the torque disturbance and model error).
    inertia : float
        ``J`` (kg m^2): converts the normalised gains into torque gains.

    Returns
    -------
    (k1, k2) : tuple of float

    Examples
    --------
    >>> sta_gains(4.0, inertia=0.5)
    (1.5, 2.2)
    """
    L = check_positive(L, "L")
    J = check_positive(inertia, "inertia")
    return 1.5 * np.sqrt(L) * J, 1.1 * L * J


#: Default gains of the super-twisting presets (SI units); see :func:`sta_blocks`.
STA_DEFAULT_GAINS = {
    "sta": {"lam": DEFAULT_LAM, "k1": 0.01, "k2": 0.05, "Kv": 0.0},
    "proposed-sta": {"lam": DEFAULT_LAM, "k1": 0.01, "k2": 0.05, "Kv": 0.1, "leakage_v": 10.0, "tau_f": 0.1,
                     "e_max": None,
                     "edot_max": None, "tau_max": None, "tau_margin": 1.0, "fis": None, "fis_edot": "measured"},
}
