"""Adaptive parallel fuzzy equivalent part (paper eqs. (40)-(42), (52), reading (a) of ERRATA).

Per axis ``j`` the 49 rule consequents ``theta_j`` of the paper's 7x7 rule
base are states. With ``zeta_j`` the normalised rule firing strengths
(min-AND of the triangular memberships of the scaled inputs, divided by their
sum, eq. (51)),

    tau_eq_j   = theta_j^T zeta_j(e_j, edot_j)                               (41), (52)
    theta_j'   = gamma_j S_j zeta_j(e_j, edot_j) - sigma_j (theta_j - theta0_j)   (adaptation law of (55))

with ``e = q_d - q`` and ``S = edot + lambda e``: a positive ``S`` means the
rotor lags, so the torque must grow, hence the ``+`` sign. This update
cancels the parameter-error term of the derivative of the paper's Lyapunov
function ``V = 1/2 S^T H S + sum_j |theta*_j - theta_j|^2 / (2 gamma_j)`` (43).

Robustness modifications (all documented, all off by default except the
projection):

* projection onto ``[theta_min_j, theta_max_j]`` (every consequent of axis
  ``j``): continuous time stops a consequent at a bound when the rate
  pushes it outward; sampled time clips the forward-Euler step;
* leakage (sigma-modification) ``sigma_j >= 0`` (1/s) pulls ``theta`` back to
  its initial value ``theta0`` (the scaled Table 1 centres) and bounds drift
  under noise at the price of a bias;
* dead zone: no ``S``-driven adaptation while ``|S_j| <= dead_zone_j``.

Sampled form (``dt > 0``): ``theta[k+1] = clip(theta[k] + dt * theta'(t_k))``,
the forward-Euler step of the same law at the loop's sample time, evaluated
with the inputs held over the step (zero-order hold), so ``gamma`` means the
same in both forms.

``theta0`` is the Sugeno reading of Table 1: each rule's consequent is the
peak of its output triangle (-85 ... 85) times the output scaling ``k_u``;
with the default, evenly spaced memberships ``theta0^T zeta`` is close to
(not equal to) the Mamdani centroid surface of the fixed compensator.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import as_vec3, check_positive
from ..blocks import Kernel, param, make_block
from .common import split
from .fuzzy_scaling import FuzzyScaling, fuzzy_scaling

__all__ = ["adaptive_fuzzy_equivalent", "AdaptiveFuzzyEquivalentKernel", "rule_strengths", "table_consequents",
           "triangle_params"]


def _tri(x, abc):
    """Triangle memberships of ``x[..., None]`` for terms ``abc`` of shape ``(R, 3)`` -> ``(..., R)``."""
    a, b, c = abc[..., 0], abc[..., 1], abc[..., 2]
    x = x[..., None]
    return np.maximum(0.0, np.minimum((x - a) / (b - a), (c - x) / (c - b)))


def rule_strengths(xe, xd, e_terms, d_terms):
    """Normalised rule firing strengths ``zeta`` of a full two-input triangular grid (eq. (51)).

    Parameters
    ----------
    xe, xd : ndarray, shape (...)
        Inputs in universe units (already scaled and clipped).
    e_terms, d_terms : ndarray, shape (Re, 3) and (Rd, 3)
        Triangles ``(a, b, c)`` of the two inputs.

    Returns
    -------
    ndarray, shape (..., Re * Rd)
        ``min(mu_e_i, mu_d_k) / sum`` for rule ``r = i * Rd + k`` (``e`` term major);
        sums to one.

    Examples
    --------
    >>> import numpy as np
    >>> terms = np.array([[-2.0, -1.0, 0.0], [-1.0, 0.0, 1.0], [0.0, 1.0, 2.0]])
    >>> z = rule_strengths(np.array(0.5), np.array(0.0), terms, terms)
    >>> z.round(3).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0]
    """
    mu_e, mu_d = _tri(xe, e_terms), _tri(xd, d_terms)
    w = np.minimum(mu_e[..., :, None], mu_d[..., None, :])
    w = w.reshape(w.shape[:-2] + (-1,))
    return w / ordered_sum(w)[..., None]


def ordered_sum(a):
    """``a.sum(-1)`` added left to right, ``((0 + a_0) + a_1) + ...``: the one summation order of the
    adaptive fuzzy equivalent, shared by its NumPy kernel and its compiled twin (NumPy's own ``sum`` is
    pairwise and ``einsum``'s order depends on the CPU's SIMD width)."""
    tot = np.zeros(a.shape[:-1])
    for r in range(a.shape[-1]):
        tot = tot + a[..., r]
    return tot


def triangle_params(variable):
    """``(R, 3)`` array of the ``(a, b, c)`` of a linguistic variable whose terms are all triangles
    with ``a < b < c``, and its universe; TypeError/ValueError otherwise."""
    from ..fuzzy import Triangle

    abc = []
    for lab, mf in variable.terms.items():
        if not isinstance(mf, Triangle):
            raise TypeError(f"adaptive fuzzy equivalent needs triangular input terms; {variable.name}.{lab} is "
                            f"{type(mf).__name__}")
        a, b, c = mf.params
        if not a < b < c:
            raise ValueError(f"{variable.name}.{lab}: triangle needs a < b < c, got {mf.params}")
        abc.append((a, b, c))
    abc = np.array(abc, float)
    lo, hi = variable.universe
    grid = np.linspace(lo, hi, 1001)
    if np.any(_tri(grid, abc).max(-1) <= 0):
        raise ValueError(f"the terms of {variable.name} leave part of its universe uncovered")
    return abc, (float(lo), float(hi))


def table_consequents(fis):
    """Rule consequent centres of a two-input grid FIS, ``e`` term major, shape ``(Re * Rd,)``.

    Each rule's consequent is the peak of its output triangle (for the paper's
    Table 1: -85, -56.7, ..., 85).

    Examples
    --------
    >>> from spherectl.fuzzy import paper_fis
    >>> c = table_consequents(paper_fis())
    >>> c.shape, float(c[0]), float(c[24]), float(c[48])
    ((49,), -85.0, 0.0, 85.0)
    """
    from ..fuzzy import Triangle

    out = []
    for row in fis.rule_matrix():
        for lab in row:
            if lab is None:
                raise ValueError("the FIS rule base is not a full grid (a cell has no rule)")
            mf = fis.output[lab]
            if not isinstance(mf, Triangle):
                raise TypeError(f"output term {lab!r} is {type(mf).__name__}; a triangle's peak is the consequent")
            out.append(mf.params[1])
    return np.array(out, float)


@dataclasses.dataclass(frozen=True)
class AdaptiveFuzzyEquivalentKernel(Kernel):
    """States ``theta`` (3 axes x R rules, axis-major); inputs ``e, edot, S``; output ``tau_eq``."""
    twin = "spherectl.controllers._twin_adaptive_fuzzy:TWIN_ADAPTIVE_FUZZY_EQUIVALENT"  # hand twin, loaded lazily

    derived_from = ("lam",)  # k_d from edot_max = lam e_max (fuzzy_scaling)

    e_terms: np.ndarray = param(structural=True, doc="(Re, 3) triangles on the e universe")
    d_terms: np.ndarray = param(structural=True, doc="(Rd, 3) triangles on the edot universe")
    e_range: tuple = param(structural=True, doc="e universe")
    d_range: tuple = param(structural=True, doc="edot universe")
    k_e: np.ndarray = param(axis=True, rule="positive", doc="input scaling of e (1/rad)")
    k_d: np.ndarray = param(axis=True, rule="positive", doc="input scaling of edot (s/rad)")
    gamma: np.ndarray = param(axis=True, rule="nonnegative", doc="adaptation rate (N m per (rad/s) per s)")
    theta0: np.ndarray = param(rule="finite", table=True, doc="(3, R) initial consequents (N m)")
    theta_min: np.ndarray = param(axis=True, doc="projection lower bounds (N m)")
    theta_max: np.ndarray = param(axis=True, doc="projection upper bounds (N m)")
    sigma: np.ndarray = param(axis=True, rule="nonnegative", doc="leakage (1/s)")
    dead_zone: np.ndarray = param(axis=True, rule="nonnegative", doc="no S-driven adaptation while |S| <= it (rad/s)")
    dt: float = param(rule="dt", static=True, default=0.0, doc="sample time (s); 0: continuous")

    @property
    def nrules(self):
        return self.theta0.shape[-1]

    @property
    def nstates(self):
        return 3 * self.nrules

    def initial_state(self):
        return np.asarray(self.theta0, float).reshape(-1).copy()

    def theta(self, x):
        """States as ``(..., 3, R)``."""
        return x.reshape(x.shape[:-1] + (3, self.nrules))

    def zeta(self, e, edot):
        """Normalised firing strengths, shape ``(..., 3, R)``."""
        xe = np.clip(self.k_e * e, *self.e_range)
        xd = np.clip(self.k_d * edot, *self.d_range)
        return rule_strengths(xe, xd, self.e_terms, self.d_terms)

    def output(self, t, x, u):
        e, edot, _ = split(u, 3, 3, 3)
        return ordered_sum(self.theta(x) * self.zeta(e, edot))

    def rate(self, th, e, edot, S):
        """``theta'`` before projection, shape ``(..., 3, R)``."""
        drive = np.where(np.abs(S) > self.dead_zone, self.gamma * S, 0.0)
        return drive[..., None] * self.zeta(e, edot) - self.sigma[..., None] * (th - self.theta0)

    def update(self, t, x, u):
        e, edot, S = split(u, 3, 3, 3)
        th = self.theta(x)
        rate = self.rate(th, e, edot, S)
        lo, hi = self.theta_min[..., None], self.theta_max[..., None]
        if self.dt:
            return np.clip(th + self.dt * rate, lo, hi).reshape(x.shape)
        blocked = ((th >= hi) & (rate > 0)) | ((th <= lo) & (rate < 0))
        return np.where(blocked, 0.0, rate).reshape(x.shape)

    def small_signal_plane(self, *, fit=0.1, n=21):
        """``(Kp, Kd)`` of the output at the initial ``theta``, ``S = 0`` (see ``analysis.fuzzy_plane``)."""
        from ._standin import plane_fit

        return plane_fit(self, (self.e_range, self.d_range), 3, fit=fit, n=n)

    def linear_standin(self, block, *, fit=0.1):
        """The fitted plane plus the centre-rule integrator: at ``e = edot = 0`` only the centre rule fires,
        ``theta_c' = gamma S - sigma theta_c`` (the other consequents do not move in the linearisation)."""
        from ._standin import plane_block

        return plane_block(block, *self.small_signal_plane(fit=fit), gamma=self.gamma, sigma=self.sigma)


def adaptive_fuzzy_equivalent(fis=None, *, scaling=None, e_max=None, edot_max=None, lam=None, tau_max=None,
                              gamma=1.0, theta_bound=3.0, leakage=0.0, dead_zone=0.0, edot="edot",
                              name="equivalent", dt=0):
    """Adaptive fuzzy equivalent block: inputs ``e, edot, S``, output ``tau_eq``, states ``theta``.

    Parameters
    ----------
    fis : MamdaniFIS, optional
        Two-input FIS on a full rule grid with triangular terms (default the
        paper's Table 1, :func:`spherectl.fuzzy.paper_fis`): its input
        memberships define ``zeta`` and its rule table the initial consequents.
    scaling : FuzzyScaling, optional
        Input/output scalings (:func:`~spherectl.controllers.fuzzy_scaling`);
        otherwise built from ``e_max``, ``edot_max``/``lam`` and ``tau_max``.
    gamma : float or array_like of 3
        Adaptation rate ``>= 0`` (N m per rad/s per s; ``0`` freezes ``theta``).
    theta_bound : float
        Projection bounds ``|theta_j| <= theta_bound * tau_max_j`` (every rule).
    leakage : float or array_like of 3
        Sigma-modification rate ``>= 0`` (1/s), pulling ``theta`` to ``theta0``.
    dead_zone : float or array_like of 3
        No ``S``-driven adaptation while ``|S_j| <= dead_zone`` (rad/s).
    edot : str
        Input signal used as the error rate: ``"edot"`` (the measured
        ``qd_dot - qdot``, the paper's definition) or e.g. ``"edot_f"``
        (the filtered derivative).
    name : str
        Block name; ``"equivalent"`` swaps it for the fixed compensator.
    dt : float
        Sample time (0: continuous).

    Examples
    --------
    >>> import numpy as np
    >>> blk = adaptive_fuzzy_equivalent(e_max=0.01, lam=20.0, tau_max=0.002, gamma=2.0, dt=1e-3)
    >>> k = blk.kernel
    >>> x0 = k.initial_state()
    >>> u = np.r_[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]   # on target, S_0 = 0.1 rad/s
    >>> blk.output(0, x0, u).tolist()                                   # the centre rule Z/Z gives 0
    [0.0, 0.0, 0.0]
    >>> x1 = k.update(0, x0, u)
    >>> round(float(blk.output(0, x1, u)[0]), 6)                        # dt * gamma * S = 2e-4 N m
    0.0002
    """
    if fis is None:
        from ..fuzzy import paper_fis

        fis = paper_fis()
    if scaling is None:
        if e_max is None:
            raise ValueError("give scaling=fuzzy_scaling(...) or the envelope e_max (with edot_max or lam)")
        scaling = fuzzy_scaling(fis, e_max=e_max, edot_max=edot_max, lam=lam, tau_max=tau_max)
    elif not isinstance(scaling, FuzzyScaling):
        raise TypeError(f"scaling must be a FuzzyScaling, got {type(scaling).__name__}")
    if not (hasattr(fis, "inputs") and hasattr(fis, "rule_matrix")):
        raise TypeError(f"fis must be a two-input MamdaniFIS with a full rule grid (its memberships define zeta); "
                        f"got {type(fis).__name__} (a lookup table has no rules to adapt)")
    if len(fis.inputs) != 2:
        raise ValueError("the adaptive fuzzy equivalent needs a two-input FIS (e, edot)")
    e_terms, e_range = triangle_params(fis.inputs[0])
    d_terms, d_range = triangle_params(fis.inputs[1])
    theta0 = scaling.k_u[:, None] * table_consequents(fis)[None, :]
    bound = check_positive(theta_bound, "theta_bound") * scaling.tau_max
    if not isinstance(edot, str) or not edot:
        raise TypeError(f"edot must be a signal name such as 'edot' or 'edot_f', got {edot!r}")
    kern = AdaptiveFuzzyEquivalentKernel(
        e_terms, d_terms, e_range, d_range, scaling.k_e, scaling.k_d, as_vec3(gamma, "gamma", nonnegative=True),
        theta0, -bound, bound, as_vec3(leakage, "leakage", nonnegative=True),
        as_vec3(dead_zone, "dead_zone", nonnegative=True), float(dt))
    R = theta0.shape[1]
    states = [f"theta[{j},{r}]" for j in range(3) for r in range(R)]
    return make_block(kern, inputs=["e", edot, "S"], outputs=["tau_eq"], states=states, name=name, dt=dt)
