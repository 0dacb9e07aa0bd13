"""Claim 4 on the paper's own Lyapunov function (eq. (43)).

With ``e = q_d - q``, ``S = edot + lam e`` (the *measured* ``edot = qd_dot - qdot``:
the proof differentiates this ``S``, so it does not cover a surface built on
the filtered derivative), the reference velocity ``qr_dot = qd_dot + lam e``
and the Christoffel Coriolis matrix ``C`` of the true plant (``Hdot - 2C``
skew-symmetric),

    H Sdot + C S = f_r - tau,    f_r = H(q) qr_ddot + C(q, qdot) qr_dot + G(q)

is the torque that would keep ``S`` constant: what the fuzzy equivalent is
meant to approximate (the paper's ``Delta f`` (49) is ``f_r`` minus the fuzzy
output). With the adaptive equivalent ``theta^T zeta``, its law
``theta' = gamma S zeta`` and any fixed ``theta*``,

    V     = 1/2 S^T H S + sum_j |theta*_j - theta_j|^2 / (2 gamma_j)          (43)
    Vdot  = sum_j S_j (e_mj - tau_sw_j),    e_mj = f_rj - theta*_j^T zeta_j      (55)-(57)

where ``tau_sw`` is everything else the controller adds (here the adaptive
switching term and ``Kv S``). Writing ``tau_sw_j = alpha_j S_j`` (``alpha_j`` the
measured effective gain, ``Kv`` plus the switching term's slope), ``V`` falls
when ``alpha_j |S_j| > |e_mj|`` on every axis (eqs. (45), (58), (60) as read in
ERRATA). ``theta*`` is estimated by least squares of ``f_r`` on ``zeta`` along a
long noise-free run, so ``e_m`` is the measured approximation error.
"""
from __future__ import annotations

import numpy as np

from ..analysis.metrics import signal
from ..motor.dynamics import coriolis_matrix, gravity_torque, inertia_matrix

__all__ = ["surface_torque", "fit_theta_star", "lyapunov_terms", "paper_lyapunov"]


def surface_torque(q, qdot, qr_dot, qr_ddot, params):
    """``f_r = H(q) qr_ddot + C(q, qdot) qr_dot + G(q)`` of the true plant, shape (n, 3).

    With ``qr_dot = qd_dot + lam e`` and ``qr_ddot = qd_ddot + lam edot`` this is the
    torque that keeps ``S`` constant (``H Sdot + C S = f_r - tau``; bearing friction,
    absent on the default rotor, is not included).
    """
    H = inertia_matrix(q, params)
    C = coriolis_matrix(q, qdot, params)
    return np.einsum("...ij,...j->...i", H, qr_ddot) + np.einsum("...ij,...j->...i", C, qr_dot) + gravity_torque(q, params)


def fit_theta_star(zeta, f_r):
    """Least-squares consequents ``theta*_j = argmin sum_t (f_rj - theta_j^T zeta_j)^2`` per axis.

    ``zeta``: (n, 3, R); ``f_r``: (n, 3). Rules that never fire get 0 (minimum norm);
    they do not enter ``Vdot``.
    """
    return np.stack([np.linalg.lstsq(zeta[:, j, :], f_r[:, j], rcond=None)[0] for j in range(3)])


def lyapunov_terms(S, H, theta, theta_star, zeta, gamma, f_r, tau_sw):
    """The terms of the paper's Lyapunov argument along a trajectory.

    Parameters
    ----------
    S : (n, 3)
    H : (n, 3, 3)
        True inertia matrix along the trajectory.
    theta, theta_star : (n, 3, R) and (3, R)
    zeta : (n, 3, R)
        Normalised firing strengths at the samples.
    gamma : (3,)
        Adaptation rates (> 0).
    f_r : (n, 3)
        See :func:`surface_torque`.
    tau_sw : (n, 3)
        The rest of the control torque (switching + ``Kv S``).

    Returns
    -------
    dict of arrays
        ``V``, ``V_S`` (``1/2 S^T H S`` alone), ``rate`` (predicted ``Vdot``,
        eq. (57)), ``e_m`` (n, 3), ``alpha`` (n, 3), ``condition`` (n,) bool:
        ``alpha_j |S_j| > |e_mj|`` on every axis.
    """
    V_S = 0.5 * np.einsum("ni,nij,nj->n", S, H, S)
    phi = theta_star[None] - theta
    V = V_S + np.sum(np.sum(phi**2, -1) / (2 * np.asarray(gamma, float)), -1)
    e_m = f_r - np.einsum("jr,njr->nj", theta_star, zeta)
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.where(S != 0, tau_sw / S, 0.0)
    cond = np.all(np.sign(S) * tau_sw > np.abs(e_m), axis=1)
    rate = np.sum(S * (e_m - tau_sw), axis=1)
    return {"V": V, "V_S": V_S, "rate": rate, "e_m": e_m, "alpha": alpha, "condition": cond}


def _trajectory(result):
    """Signals, states and kernels of an adaptive-equivalent run needed by the Lyapunov terms."""
    from ..controllers import DEFAULT_GAINS, controller
    from ..controllers.adaptive_fuzzy import AdaptiveFuzzyEquivalentKernel

    s, r = result.case, result.response
    ctrl = controller(s.controller, s.nominal, dt=s.dt, **s.gains)
    k = ctrl.block("equivalent").kernel
    if not isinstance(k, AdaptiveFuzzyEquivalentKernel):
        raise TypeError(f"controller {s.controller!r} has no adaptive fuzzy equivalent (its theta are not states)")
    lam = np.asarray(s.gains.get("lam", DEFAULT_GAINS[s.controller]["lam"]), float)
    labels = list(r.state_labels)
    cols = [labels.index(f"equivalent_theta[{j},{i}]") for j in range(3) for i in range(k.nrules)]
    theta = np.asarray(r.states)[cols].T.reshape(-1, 3, k.nrules)
    q, qdot = signal(r, "q"), signal(r, "qdot")
    qd_dot, qd_ddot = signal(r, "qd_dot"), signal(r, "qd_ddot")
    # the Lyapunov argument is on the plant's true error and surface; the FIS's firing strengths are those of
    # what the controller saw (with a sensor in the loop, its measured e and estimated edot; in an ideal loop
    # the error block's e is qd - q, bit for bit)
    e, edot = signal(r, "qd") - q, qd_dot - qdot
    S = edot + lam * e
    e_seen = signal(r, "e")
    zeta = k.zeta(e_seen, signal(r, "edot") if "edot[0]" in ctrl.block("equivalent").input_labels
                  else signal(r, "edot_f"))
    f_r = surface_torque(q, qdot, qd_dot + lam * e, qd_ddot + lam * edot, s.plant_params)
    # the torque the plant receives (the drive's output when there is one) minus the fuzzy equivalent: the
    # switching part, plus whatever delay and drive add (noise excluded)
    tau_sw = signal(r, "tau") - signal(r, "tau_eq")
    return {"t": r.time, "S": S, "H": inertia_matrix(q, s.plant_params), "theta": theta, "zeta": zeta, "f_r": f_r,
            "tau_sw": tau_sw, "gamma": k.gamma}


def _wilson(k, n, confidence=0.95):
    """Wilson score interval of a proportion ``k / n`` (NaNs for ``n = 0``).

    :func:`scipy.stats.binomtest` ``(k, n).proportion_ci(method="wilson")`` (no
    continuity correction; ``z = norm.ppf(0.975) = 1.95996...``, where the
    hand-written form before used 1.96: the bounds move in the 5th digit).
    """
    if n == 0:
        return float("nan"), float("nan")
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def paper_lyapunov(result, fit_result=None, *, band=0.0):
    """Claim-4 evidence on eq. (43) for adaptive-equivalent runs, pooled over the runs given.

    A sliding-mode run is discontinuous: a last-bit difference (another
    backend, another summation order) flips a switching decision and moves
    the trajectory, so sample-level statistics of *one* run vary with it. Pass
    several runs (e.g. from initial errors in several directions) to pool
    their samples; ``theta*`` is then fitted on all the fit runs together.

    Parameters
    ----------
    result : CaseResult or sequence of them
        The run(s) to examine (responses must be kept).
    fit_result : CaseResult or sequence of them, optional
        Long noise-free run(s) to estimate one ``theta*`` on (default the examined runs).
    band : float
        Only samples with every ``|S_j| > band`` (rad/s) are counted.

    Returns
    -------
    dict
        ``cond_fraction`` (share of counted samples where the paper's condition
        holds), ``n_cond`` (how many), ``v_fall_cond`` / ``vs_fall_cond`` (share
        of those where ``V`` / ``V_S`` fell over the next step) and
        ``v_fall_cond_lo`` / ``v_fall_cond_hi`` (its 95 % Wilson interval),
        ``v_fall_all`` / ``vs_fall_all`` (over all counted samples),
        ``rate_agreement`` (RMS of the measured ``dV/dt`` minus eq. (57),
        relative to the RMS of eq. (57), where the condition holds), ``em_rms``
        (RMS approximation error, N m), ``alpha_median`` (N m s/rad),
        ``v_ratio`` (median over runs of final over initial V), ``n`` (counted
        samples), ``runs``.
    """
    runs = list(result) if isinstance(result, (list, tuple)) else [result]
    fits = runs if fit_result is None else (list(fit_result) if isinstance(fit_result, (list, tuple))
                                            else [fit_result])
    if not runs or not fits:
        raise ValueError("paper_lyapunov needs at least one run and one fit run")
    from .scenario import CaseResult

    for what, group in (("run", runs), ("fit run", fits)):
        for r in group:
            if not isinstance(r, CaseResult):
                raise TypeError(f"paper_lyapunov: each {what} must be a CaseResult (pass one or a list of them), "
                                f"got {type(r).__name__}")
            if r.response is None:
                raise ValueError(f"paper_lyapunov: {what} {r.case.name!r} has no response "
                                 f"({r.metrics.get('status', 'not kept')}); it needs finished runs with responses")
    trs = [_trajectory(r) for r in runs]
    fts = trs if fit_result is None else [_trajectory(f) for f in fits]
    theta_star = fit_theta_star(np.concatenate([f["zeta"] for f in fts]), np.concatenate([f["f_r"] for f in fts]))
    parts = {k: [] for k in ("dV", "dVS", "counted", "cond", "rate", "dt", "e_m", "alpha")}
    v_ratio = []
    for tr in trs:
        L = lyapunov_terms(tr["S"], tr["H"], tr["theta"], theta_star, tr["zeta"], tr["gamma"], tr["f_r"],
                           tr["tau_sw"])
        counted = np.all(np.abs(tr["S"]) > band, axis=1)[:-1]
        parts["dV"].append(np.diff(L["V"]))
        parts["dVS"].append(np.diff(L["V_S"]))
        parts["counted"].append(counted)
        parts["cond"].append(L["condition"][:-1] & counted)
        parts["rate"].append(L["rate"][:-1])
        parts["dt"].append(np.diff(tr["t"]))
        parts["e_m"].append(L["e_m"])
        parts["alpha"].append(L["alpha"])
        v_ratio.append(L["V"][-1] / L["V"][0])
    P = {k: np.concatenate(v) for k, v in parts.items()}
    dV, dVS, counted, cond, rate, dt = (P[k] for k in ("dV", "dVS", "counted", "cond", "rate", "dt"))

    def rel_rms(mask):
        if not mask.any():
            return float("nan")
        return float(np.sqrt(np.mean((dV / dt - rate)[mask] ** 2)) / np.sqrt(np.mean(rate[mask] ** 2)))

    def frac(mask, x):
        return float(np.mean(x[mask] < 0)) if mask.any() else float("nan")

    n_cond = int(cond.sum())
    lo, hi = _wilson(int(np.sum(dV[cond] < 0)), n_cond)
    return {"n": int(counted.sum()), "runs": len(trs), "n_cond": n_cond,
            "cond_fraction": float(n_cond / max(counted.sum(), 1)),
            "v_fall_cond": frac(cond, dV), "v_fall_cond_lo": lo, "v_fall_cond_hi": hi,
            "vs_fall_cond": frac(cond, dVS), "v_fall_all": frac(counted, dV), "vs_fall_all": frac(counted, dVS),
            "rate_agreement": rel_rms(cond), "rate_agreement_all": rel_rms(counted),
            "em_rms": float(np.sqrt(np.mean(np.sum(P["e_m"] ** 2, 1)))),
            "alpha_median": float(np.median(np.abs(P["alpha"]))),
            "v_ratio": float(np.median(v_ratio))}
