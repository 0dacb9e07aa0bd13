"""Adaptive fuzzy switching term (paper eqs. (50)-(55), as read in ERRATA).

Per axis ``j``, ``M`` membership functions on ``S_j`` give normalised
firing strengths ``zeta_j(S_j)`` (they sum to one); the switching torque is

    tau_sw_j = theta_j^T zeta_j(S_j) + Kv_j S_j,
    theta_j' = gamma_j S_j zeta_j(S_j) - sigma_j (theta_j - theta0_j)   (continuous; forward Euler when sampled)

with optional projection of each ``theta`` onto ``[theta_min, theta_max]``.
With ``V = 1/2 S^T H S + sum_j |theta_j - theta_j*|^2 / (2 gamma_j)`` and
``e = q_d - q`` this update cancels the parameter-error term of ``Vdot``
(the paper's Lyapunov argument), so ``V`` does not increase once the ideal
``theta*`` dominates the uncertainty. The initial ``theta`` is set so that
``theta^T zeta(S) = K0 sat(S / phi0)`` at the membership peaks. The
leakage ``sigma >= 0`` (sigma-modification, default 0: the paper's law) pulls
``theta`` back to that initial map, so a charge taken up while the loop
reaches the surface does not stay once it slides.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validation import as_vec3
from ..blocks import Kernel, param, make_block
from .common import check_signal_name

__all__ = ["adaptive_switching", "AdaptiveSwitchingKernel"]


@dataclasses.dataclass(frozen=True)
class AdaptiveSwitchingKernel(Kernel):
    """States ``theta`` (3 axes x M, axis-major); input ``S``; output ``tau_sw``."""
    twin = "spherectl.controllers._twin_model:TWIN_ADAPTIVE_SWITCHING"  # hand twin, loaded lazily

    mfs: Any = param(structural=True, doc="tuple of M membership functions on the normalised surface S / S_max")
    S_max: np.ndarray = param(axis=True, rule="positive", doc="surface normalisation (rad/s)")
    gamma: np.ndarray = param(axis=True, rule="nonnegative", doc="adaptation rate")
    Kv: np.ndarray = param(axis=True, rule="nonnegative", doc="linear gain (N m s/rad)")
    theta0: np.ndarray = param(rule="finite", table=True, doc="(3, M) initial consequents (N m)")
    sigma: np.ndarray = param(axis=True, rule="nonnegative", doc="leakage towards theta0 (1/s)")
    theta_min: float = param(default=-np.inf, doc="projection lower bound (N m)")
    theta_max: float = param(default=np.inf, doc="projection upper bound (N m)")
    dt: float = param(rule="dt", static=True, default=0.0, doc="sample time (s); 0: continuous")

    @property
    def nstates(self):
        return 3 * len(self.mfs)

    def initial_state(self):
        # theta0 is (3, M), or (N, 3, M) when batched over scenarios: flatten the last two axes only
        return self.theta0.reshape(self.theta0.shape[:-2] + (-1,)).copy()

    def zeta(self, S):
        """Normalised firing strengths, shape ``S.shape + (M,)``."""
        s = np.clip(S / self.S_max, -1.0, 1.0)
        mu = np.stack([mf(s) for mf in self.mfs], -1)
        return mu / mu.sum(-1, keepdims=True)

    def _theta(self, x):
        return x.reshape(x.shape[:-1] + (3, len(self.mfs)))

    def output(self, t, x, u):
        return np.einsum("...jm,...jm->...j", self._theta(x), self.zeta(u)) + self.Kv * u

    def update(self, t, x, u):
        th = self._theta(x)
        rate = (self.gamma * u)[..., None] * self.zeta(u) - self.sigma[..., None] * (th - self.theta0)
        if self.dt:
            new = np.clip(th + self.dt * rate, self.theta_min, self.theta_max)
            return new.reshape(x.shape)
        # projection: stop adapting a parameter at its bound when pushed outward
        blocked = ((th >= self.theta_max) & (rate > 0)) | ((th <= self.theta_min) & (rate < 0))
        return np.where(blocked, 0.0, rate).reshape(x.shape)


def adaptive_switching(K0=0.005, phi0=0.05, *, n_mf=7, S_max=1.0, gamma=0.05, Kv=0.0,
                       theta_bounds=(-np.inf, np.inf), leakage=0.0, input="S", name="switching", dt=0):
    """Adaptive fuzzy switching block: input ``S``, output ``tau_sw``, states ``theta``.

    Parameters
    ----------
    K0, phi0 : float or array_like of 3
        Initial map ``theta^T zeta(S) ~ K0 sat(S/phi0)`` (N m, rad/s).
    n_mf : int
        Membership functions per axis (odd, >= 3), evenly spaced triangles
        with shoulders over ``[-S_max, S_max]`` (from :mod:`spherectl.fuzzy`).
    S_max : float or array_like of 3
        Range of ``S`` covered by the memberships (rad/s); beyond it the
        end shoulders fire fully.
    gamma : float or array_like of 3
        Adaptation rate, ``>= 0`` (``0`` freezes ``theta``).
    Kv : float or array_like of 3
        Optional linear term ``Kv S`` (the modified PD of eq. (35)).
    theta_bounds : (float, float)
        Projection bounds for every ``theta`` entry.
    leakage : float or array_like of 3
        ``sigma >= 0`` (1/s): ``theta`` relaxes to its initial map at this rate (0: the paper's law).
    input : str
        Surface signal it acts on (``"S"``; ``"S_f"`` for the filtered surface).
    name : str
        Block name.
    dt : float
        Sample time (0: continuous; sampled: forward-Euler update at ``dt``).

    Examples
    --------
    >>> import numpy as np
    >>> blk = adaptive_switching(K0=0.01, phi0=0.5, S_max=1.0, gamma=0.0)
    >>> blk.output(0, blk.kernel.initial_state(), [1.0, 0.0, -1.0]).round(6).tolist()
    [0.01, 0.0, -0.01]
    """
    from ..fuzzy.variables import evenly_spaced_triangles

    if not isinstance(n_mf, (int, np.integer)) or n_mf < 3 or n_mf % 2 == 0:
        raise ValueError(f"n_mf must be an odd integer >= 3, got {n_mf!r}")
    lo, hi = theta_bounds
    if not lo < hi:
        raise ValueError(f"theta_bounds must satisfy lo < hi, got {theta_bounds!r}")
    K0 = as_vec3(K0, "K0", nonnegative=True)
    phi0 = as_vec3(phi0, "phi0", positive=True)
    S_max = as_vec3(S_max, "S_max", positive=True)
    mfs = tuple(evenly_spaced_triangles((-1.0, 1.0), [f"m{i}" for i in range(n_mf)], ends="shoulder").values())
    centres = np.linspace(-1.0, 1.0, n_mf)
    theta0 = np.clip(K0[:, None] * np.clip(centres[None, :] * S_max[:, None] / phi0[:, None], -1, 1), lo, hi)
    kern = AdaptiveSwitchingKernel(mfs, S_max, as_vec3(gamma, "gamma", nonnegative=True),
                                   as_vec3(Kv, "Kv", nonnegative=True), theta0,
                                   as_vec3(leakage, "leakage", nonnegative=True), float(lo), float(hi), float(dt))
    states = [f"theta[{j},{m}]" for j in range(3) for m in range(n_mf)]
    return make_block(kern, inputs=[check_signal_name(input, "input")], outputs=["tau_sw"], states=states, name=name,
                      dt=dt)
