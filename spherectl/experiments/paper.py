"""The paper's experiments, the comparison table and the claim verdicts.

Every scenario is defined here as data; :func:`reproduce` runs them and writes
figures, ``results.csv`` and ``report.md`` whose verdicts are computed from
the measured numbers by the rules in :data:`CLAIM_RULES` (no hand-written
conclusions).
"""
from __future__ import annotations

import csv
import dataclasses
import io

import numpy as np

from .scenario import Case, run_many

__all__ = [
    "FIGURES", "TABLE_CONTROLLERS", "CONDITIONS", "comparison_scenarios", "lambda_scenarios", "LAMBDAS",
    "LAMBDA_CONTROLLERS", "convergence_evidence", "lambda_limits", "LAMBDA_DT_MAX", "SAMPLING_LAMBDAS",
    "sampling_limit", "claim3_verdict", "claim4_verdict", "convergence_from_error",
    "lyapunov_scenario", "lyapunov_scenarios", "LYAPUNOV_OFFSETS", "LYAPUNOV_MIN_SAMPLES", "actuator_scenarios", "run_table", "table_csv", "claim_verdicts", "CLAIM_RULES",
]

#: The three figures of the paper's results section.
FIGURES = {
    "fig1_proposed_nominal": Case("fig1_proposed_nominal", "proposed"),
    "fig2_smc_uncertain_noise": Case("fig2_smc_uncertain_noise", "smc", uncertainty=0.3, noise_fraction=0.4),
    "fig3_proposed_uncertain_noise": Case("fig3_proposed_uncertain_noise", "proposed", uncertainty=0.3,
                                              noise_fraction=0.4),
}

TABLE_CONTROLLERS = ("pid", "ctc", "smc", "smc-bl", "proposed", "proposed-adaptive")

#: (label, uncertainty, noise_fraction)
CONDITIONS = (("nominal", 0.0, 0.0), ("nominal+noise", 0.0, 0.4), ("uncertain", 0.3, 0.0),
              ("uncertain+noise", 0.3, 0.4))


def comparison_scenarios(T=8.0, t_start=4.0):
    """Six controllers under {nominal, 30 % inertia error} x {no noise, 40 % noise}."""
    return [Case(f"{c}/{label}", c, uncertainty=u, noise_fraction=n, T=T, t_start=t_start)
            for c in TABLE_CONTROLLERS for label, u, n in CONDITIONS]


#: Largest ``lambda dt`` of the claim-3 grid: the sampled loop holds a sliding motion well below 1
#: (``e[k+1] = (1 - lambda dt) e[k]``); at 1 kHz the grid stops at lambda = 200.
LAMBDA_DT_MAX = 0.2
#: The claim-3 grid (1/s), every ``lambda dt <= LAMBDA_DT_MAX`` at 1 kHz.
LAMBDAS = (2.0, 5.0, 10.0, 20.0, 40.0, 80.0, 160.0)
#: Lambdas beyond the grid, run only to report where the *sampled* loop fails (not the paper's claim).
SAMPLING_LAMBDAS = (640.0, 2560.0)
LAMBDA_CONTROLLERS = ("proposed", "proposed-adaptive", "smc-bl")
LAMBDA_OFFSET_DEG = 5.0
CONV_BAND_DEG = 0.5


def lambda_scenarios(controller="proposed", lambdas=LAMBDAS, T=4.0, *, sampling=False, dt=1e-3):
    """Sliding-surface slope sweep (claim 3), nominal plant, no noise, starting *on the surface*.

    Initial error 5 deg per axis and initial velocity error ``-lam e0``, so
    ``S(0) = 0`` for every ``lam``: an ideal sliding motion then gives
    ``e(t) = e0 exp(-lam t)`` and the time into the 0.5 deg band is
    ``ln(10) / lam``. (Starting off the surface with a fixed switching gain,
    the reaching phase from ``S(0) = lam e0`` grows with ``lam`` and confounds
    the sweep.)

    Claim 3 is judged on lambdas with ``lambda dt <= LAMBDA_DT_MAX``; larger
    ones are refused unless ``sampling=True`` (the sampling-limit runs,
    reported apart from the claim).
    """
    off = LAMBDA_OFFSET_DEG
    big = [lam for lam in lambdas if lam * dt > LAMBDA_DT_MAX * (1 + 1e-12)]
    if big and not sampling:
        raise ValueError(f"lambdas {big} have lambda dt > {LAMBDA_DT_MAX} at dt = {dt:g}: the sampled loop cannot hold "
                         "them, so they say nothing about claim 3; pass sampling=True for the sampling-limit runs")
    kind = "sampling" if sampling else "lambda"
    return [Case(f"{kind}/{controller}/{lam:g}", controller, gains={"lam": lam}, T=T, t_start=T / 2, dt=dt,
                     initial_offset_deg=(off, -off, off), on_surface=True) for lam in lambdas]


def sampling_limit(results):
    """One sentence: where the sampled loop fails beyond the claim-3 grid (``results`` of the
    :data:`SAMPLING_LAMBDAS` runs with :func:`convergence_evidence` metrics)."""
    if not results:
        return "not run"
    dt = results[0].scenario.dt
    parts = [f"lambda = {r.scenario.gains['lam']:g} (lambda dt = {r.scenario.gains['lam'] * dt:.3g}): "
             + ("fails" if r.metrics["unstable"] else f"converges in {r.metrics['t_conv']:.3g} s") for r in results]
    return "; ".join(parts)


def convergence_evidence(result):
    """``t_conv`` (time until ``max_j |e_j|`` stays below 0.5 deg), ``t_ideal`` (``ln(e0/band)/lam``),
    ``final_e_deg`` and ``unstable``.

    A run is *unstable* (a failure) if it failed (diverged, singular
    orientation), ends with an error larger than its initial one, or has not
    converged into the band by the horizon.
    """
    from ..analysis.metrics import signal

    lam = float(np.max(result.case.gains.get("lam", 0.0)))
    if result.response is None:
        return convergence_from_error(None, None, lam)
    return convergence_from_error(result.response.time, np.degrees(signal(result.response, "e")), lam)


def convergence_from_error(t, e_deg, lam):
    """:func:`convergence_evidence` of an error history ``e_deg`` (deg, ``(n, 3)``) over ``t`` on a sweep
    with slope ``lam``; ``t`` None: a failed run."""
    from ..analysis.metrics import time_to_band

    t_ideal = float(np.log(LAMBDA_OFFSET_DEG / CONV_BAND_DEG) / lam) if lam > 0 else float("nan")
    if t is None:
        return {"t_conv": float("inf"), "t_ideal": t_ideal, "final_e_deg": float("inf"), "unstable": True}
    final = float(np.max(np.abs(e_deg[-1])))
    t_conv = float(time_to_band(t, e_deg, CONV_BAND_DEG))
    return {"t_conv": t_conv, "t_ideal": t_ideal, "final_e_deg": final,
            "unstable": bool(final > np.max(np.abs(e_deg[0])) or not np.isfinite(t_conv))}


def lambda_limits(results, *, follow=0.25):
    """What limits lambda in one controller's sweep (numbers for the report).

    Returns
    -------
    dict
        ``lam_follow``: the largest lambda up to which every run converges within
        ``follow`` (25 %) of the ideal sliding time ``ln(10)/lambda``;
        ``lam_fastest``; ``lam_fail``: the smallest failing lambda (NaN if none)
        and ``lam_fail_dt`` (``lambda * dt`` there: sampling is the limit near 1);
        ``hold_torque``: ``Ia lambda^2 |e0|`` at ``lam_follow`` and at the next
        lambda, the torque needed to hold the surface from 5 deg (N m).
    """
    from ..motor import MotorParams

    lams = [float(r.case.gains["lam"]) for r in results]
    conv = [r.metrics["t_conv"] for r in results]
    fail = [r.metrics["unstable"] for r in results]
    lam_follow = float("nan")
    for lam, t, f in zip(lams, conv, fail):
        if f or abs(t - np.log(LAMBDA_OFFSET_DEG / CONV_BAND_DEG) / lam) > follow * np.log(10) / lam:
            break
        lam_follow = lam
    failing = [lam for lam, f in zip(lams, fail) if f]
    Ia, e0 = MotorParams.default().Ia, np.radians(LAMBDA_OFFSET_DEG)
    dt = results[0].case.dt
    nxt = [lam for lam in lams if lam > lam_follow] if np.isfinite(lam_follow) else lams
    return {"lam_follow": lam_follow, "lam_fastest": lams[int(np.argmin(conv))],
            "lam_fail": failing[0] if failing else float("nan"),
            "lam_fail_dt": failing[0] * dt if failing else float("nan"),
            "hold_torque_follow": Ia * lam_follow**2 * e0 if np.isfinite(lam_follow) else float("nan"),
            "hold_torque_next": Ia * nxt[0] ** 2 * e0 if nxt else float("nan")}


#: Initial orientation errors of the claim-4 runs (deg): 5 deg on every axis, in the 8 sign combinations.
LYAPUNOV_OFFSETS = tuple((a, b, c) for a in (5.0, -5.0) for b in (-5.0, 5.0) for c in (5.0, -5.0))

#: Fewest samples where the paper's condition holds (pooled) for a claim-4 verdict.
LYAPUNOV_MIN_SAMPLES = 100


def lyapunov_scenario(T=2.0, *, projection=False, offset=LYAPUNOV_OFFSETS[0]):
    """Adaptive proposed controller from a 5 deg error, uncertain plant, no noise (claim 4).

    ``projection=False`` is the proof's law (43)-(58): the consequent bounds widened
    (``theta_bound=100``) so that the projection never acts, and no leakage on either
    adaptive part (``leakage=0``, ``leakage_s=0``): the proof has neither, and both break
    the cancellation it relies on. ``True``: the preset as shipped (bounds and leakage).
    ``offset``: the initial orientation error (deg).
    """
    gains = {} if projection else {"theta_bound": 100.0, "leakage": 0.0, "leakage_s": 0.0}
    tag = "preset" if projection else "proof"
    name = f"lyapunov/proposed-adaptive/{tag}" + ("" if tuple(offset) == LYAPUNOV_OFFSETS[0] else
                                                  "/" + ",".join(f"{v:g}" for v in offset))
    return Case(name, "proposed-adaptive", gains=gains, uncertainty=0.3, T=T, t_start=T / 2,
                    initial_offset_deg=tuple(float(v) for v in offset))


def lyapunov_scenarios(T=2.0, *, projection=False, offsets=LYAPUNOV_OFFSETS):
    """:func:`lyapunov_scenario` from each initial error in ``offsets`` (claim 4 pools their samples)."""
    return [lyapunov_scenario(T, projection=projection, offset=o) for o in offsets]


def actuator_scenarios(i_max_values=(2.0, 0.02, 0.01, 0.005), T=8.0):
    """Proposed and SMC with the coil allocator + PM torque model in the loop, at decreasing current limits."""
    return [Case(f"coils/{c}/{i:g}A", c, actuator="coils", i_max=i, uncertainty=0.3, noise_fraction=0.4, T=T)
            for c in ("proposed", "smc-bl") for i in i_max_values]


def run_table(scenarios, *, progress=None, batch=True):
    """Run scenarios; returns the list of :class:`~spherectl.experiments.scenario.CaseResult`.

    Consecutive scenarios that differ only in plant uncertainty, noise level
    and seed (the four conditions of one controller) run as one batch
    (:func:`~spherectl.experiments.scenario.run_many`; same numbers as one by
    one); ``batch=False`` runs each alone.
    """
    return run_many(scenarios, batch=batch, progress=progress)


TABLE_COLUMNS = ("name", "controller", "uncertainty", "noise_fraction", "status", "rms_e_deg", "rms_e0_deg",
                 "rms_e1_deg", "rms_e2_deg", "max_e_deg", "chatter_tv", "chatter_hf", "energy", "max_tau",
                 "rms_tau_eq", "rms_tau_ideal", "rms_tau_diff")


def _fmt(v):
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def table_csv(results):
    """CSV text of the results (fixed column order, 6 significant digits)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(TABLE_COLUMNS)
    for r in results:
        row = {**dataclasses.asdict(r.case), **r.metrics}
        w.writerow([_fmt(row[c]) for c in TABLE_COLUMNS])
    return buf.getvalue()


def _get(results, name):
    for r in results:
        if r.case.name == name:
            return r.metrics
    raise KeyError(name)


#: The rules that turn numbers into verdicts (stated in the report next to each verdict).
CLAIM_RULES = {
    1: "holds if, on the nominal plant, sign-SMC's torque total variation is >= 10x the proposed "
       "controller's and sign-SMC's high-frequency (>20 Hz) power fraction exceeds 0.5 while the proposed "
       "controller's stays below 0.5",
    2: "holds if, with 30 % inertia error and 40 % noise, the RMS tracking error of both readings of the "
       "proposed controller (fixed FIS `proposed`, adaptive `proposed-adaptive`) is below sign-SMC's; partially "
       "holds if one of them is",
    3: f"evaluated per controller over the lambda sweep on the grid the sampled loop can hold (lambda dt <= "
       f"{LAMBDA_DT_MAX}: lambda <= {LAMBDA_DT_MAX / 1e-3:g} at 1 kHz), starting on the surface (5 deg error, "
       "velocity error -lambda e0): (a) the smallest lambda converges and is slower than the fastest lambda, (b) the largest "
       "lambda fails (diverges, ends with a larger error than it started with, or is not within 0.5 deg by the "
       "horizon), (c) over the converging range the time to bring the error within 0.5 deg never grows with "
       "lambda (5 % tolerance); holds if (a), (b), (c) all hold, partially holds if (a) and one of (b), (c) hold",
    4: "evaluated on the paper's Lyapunov function V = 1/2 S^T H S + sum_j |theta*_j - theta_j|^2 / (2 gamma_j) "
       "(eq. 43; measured S = edot + lambda e, true H; theta* by least squares of the surface torque f_r on zeta "
       "along noise-free 8 s runs) along the adaptive controller's runs from 5 deg errors in the 8 sign "
       "combinations on the uncertain plant with the projection inactive (the proof has none), their samples "
       "pooled: holds if V falls over the next sample at >= 95 % of the samples where the paper's condition "
       "alpha_j |S_j| > |e_mj| holds on every axis (alpha_j S_j = the non-fuzzy torque, e_m = f_r - theta*^T zeta); "
       f"inconclusive with fewer than {LYAPUNOV_MIN_SAMPLES} such samples",
}


def _verdict(ok):
    return "holds" if ok else "does not hold"


def claim3_verdict(lam_results):
    """Claim 3's ``(verdict, evidence)`` from lambda sweeps ``{controller: [results]}`` (each result's
    ``case.gains["lam"]`` and ``metrics["t_conv"]``, ``metrics["unstable"]``; the rule of
    :func:`claim_verdicts`)."""
    parts, ev3 = {}, []
    for ctrl, res in lam_results.items():
        lams = [r.case.gains["lam"] for r in res]
        conv = [r.metrics["t_conv"] for r in res]
        unst = [r.metrics["unstable"] for r in res]
        stable = [i for i, u in enumerate(unst) if not u]
        best = min(conv)
        a = not unst[0] and conv[0] > best
        b = unst[-1]
        c = all(conv[i] * 1.05 >= conv[j] for i, j in zip(stable, stable[1:]))
        parts[ctrl] = (a, b, c)
        fastest = lams[int(np.argmin(conv))]
        ev3.append(f"{ctrl}: " + ", ".join(f"lambda={lam:g} " + ("unstable" if u else f"{t:.3g} s")
                                           for lam, t, u in zip(lams, conv, unst))
                   + f"; fastest at lambda={fastest:g}; (a)={a}, (b)={b}, (c)={c}")
    if all(all(p) for p in parts.values()):
        v3 = "holds"
    elif all(p[0] and (p[1] or p[2]) for p in parts.values()):
        v3 = "partially holds"
    else:
        v3 = "does not hold"
    return v3, " | ".join(ev3)


def claim4_verdict(lyap):
    """Claim 4's verdict and evidence from :func:`~spherectl.experiments.lyapunov.paper_lyapunov` metrics.

    ``lyap``: ``{"proof": CaseResult, "preset": CaseResult (optional)}`` whose ``metrics`` hold the pooled
    evidence. The rule (:data:`CLAIM_RULES` [4]): holds when V fell at >= 95 % of the samples where the
    paper's condition held, given at least :data:`LYAPUNOV_MIN_SAMPLES` of them; else inconclusive. One
    rule for the ideal loop and the realistic one (:func:`spherectl.experiments.realistic.lyapunov_realistic`).
    """
    la = lyap["proof"].metrics
    pooled = (f"{la['runs']} runs pooled, " if la.get("runs", 1) > 1 else "")
    ci = (f" (95 % interval {100 * la['v_fall_cond_lo']:.1f}-{100 * la['v_fall_cond_hi']:.1f} %)"
          if "v_fall_cond_lo" in la else "")
    ev = (f"{pooled}condition held at {100 * la['cond_fraction']:.1f} % of {la['n']} samples"
          f"{' (' + str(la['n_cond']) + ')' if 'n_cond' in la else ''}; there V fell at "
          f"{100 * la['v_fall_cond']:.1f} %{ci} (V_S alone at {100 * la['vs_fall_cond']:.1f} %); over all samples V fell "
          f"at {100 * la['v_fall_all']:.1f} % (V_S {100 * la['vs_fall_all']:.1f} %); measured dV/dt vs eq. (57): "
          f"RMS relative difference {la['rate_agreement']:.3g}; RMS approximation error e_m {la['em_rms']:.3g} N m, "
          f"median alpha {la['alpha_median']:.3g} N m s/rad; V end/start {la['v_ratio']:.3g}")
    if "preset" in lyap:
        lp = lyap["preset"].metrics
        ev += (f". With the preset's projection bounds: condition at {100 * lp['cond_fraction']:.1f} %, V fell "
               f"there at {100 * lp['v_fall_cond']:.1f} %, dV/dt vs eq. (57) {lp['rate_agreement']:.3g}")
    v4 = (_verdict(la["v_fall_cond"] >= 0.95) if la.get("n_cond", LYAPUNOV_MIN_SAMPLES) >= LYAPUNOV_MIN_SAMPLES
          else "inconclusive")
    return v4, ev


def claim_verdicts(table, lam_results, lyap):
    """Compute each paper claim's verdict from the measured numbers.

    Parameters
    ----------
    table : list of CaseResult
        The comparison table.
    lam_results : dict
        ``{controller: [CaseResult with convergence_evidence metrics]}``.
    lyap : dict
        ``{"proof": CaseResult[, "preset": CaseResult]}`` with
        :func:`~spherectl.experiments.lyapunov.paper_lyapunov` metrics.

    Returns
    -------
    list of dict
        ``claim``, ``text``, ``rule``, ``evidence`` (numbers), ``verdict``.
    """
    out = []
    smc, prop = _get(table, "smc/nominal"), _get(table, "proposed/nominal")
    ok1 = (smc["chatter_tv"] >= 10 * prop["chatter_tv"] and smc["chatter_hf"] > 0.5 and prop["chatter_hf"] < 0.5)
    out.append({"claim": 1, "text": "Pure SMC with sign switching chatters; the proposed controller does not.",
                "evidence": (f"torque TV: SMC {smc['chatter_tv']:.4g} N m/s vs proposed {prop['chatter_tv']:.4g} "
                             f"N m/s; HF fraction: SMC {smc['chatter_hf']:.3f} vs proposed {prop['chatter_hf']:.3f}"),
                "verdict": _verdict(ok1)})
    smc2 = _get(table, "smc/uncertain+noise")
    props = [(c, _get(table, f"{c}/uncertain+noise")) for c in ("proposed", "proposed-adaptive")
             if any(r.case.name == f"{c}/uncertain+noise" for r in table)]
    oks = [p["rms_e_deg"] < smc2["rms_e_deg"] for _, p in props]
    v2 = "holds" if all(oks) else ("partially holds" if any(oks) else "does not hold")
    out.append({"claim": 2, "text": "Under parametric uncertainty and 40 % band-limited white noise, SMC "
                                    "trajectories fluctuate noticeably; the proposed controller's less.",
                "evidence": (f"RMS error: SMC {smc2['rms_e_deg']:.4g} deg vs "
                             + ", ".join(f"{c} {p['rms_e_deg']:.4g} deg" for c, p in props)
                             + f" (torque TV SMC {smc2['chatter_tv']:.4g} vs "
                             + ", ".join(f"{c} {p['chatter_tv']:.4g}" for c, p in props) + " N m/s)"),
                "verdict": v2})
    v3, ev3 = claim3_verdict(lam_results)
    out.append({"claim": 3, "text": "Large lambda gives a fast but eventually unstable response; small lambda "
                                    "a slow but stable one.", "evidence": ev3, "verdict": v3})
    v4, ev = claim4_verdict(lyap)
    out.append({"claim": 4, "text": "The adaptive law (50)-(55) makes V non-increasing when alpha|S_j| > e_mj.",
                "evidence": ev, "verdict": v4})
    for c in out:
        c["rule"] = CLAIM_RULES[c["claim"]]
    return out
