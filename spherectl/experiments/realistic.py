"""The ``realistic`` condition (issue 21): every preset with real sensing and actuation.

Under ``realistic`` (:func:`spherectl.hardware.realistic`, its defaults in
:data:`spherectl.hardware.bundle.REALISTIC`) the controllers read a 14-bit
noisy orientation and a Kalman velocity estimate, their command reaches the
coil amplifiers one sample later, and the torque comes from R-L coils driven
against back-EMF under a 24 V supply and a 2 A current limit. This module:

* :func:`judge`: every preset under ``ideal`` and ``realistic`` on the
  nominal and the uncertain+noise conditions of the comparison table:
  tracking RMS (of the *true* error ``qd - q``), torque total variation,
  coil-current peak and RMS, fraction of time the supply voltage saturates;
* :func:`robustness`: RMS against sensor resolution (8-20 bits), transport
  delay (0-3 samples) and estimator kind, for one preset;
* :func:`claims_under_realistic`: claims 1 and 2 (which rest on the comparison
  table) restated with the realistic runs, saying whether the verdict changes.

Runs go through the batch engine (compiled where numba is available); each
loop structure is compiled once per process and cached on disk.
"""
from __future__ import annotations

import numpy as np

from ..analysis import metrics as M
from ..controllers import PRESETS
from .scenario import Case, build_loop, initial_plant_state, scenario_metrics

__all__ = ["REALISTIC_CONDITIONS", "judge", "robustness", "claims_under_realistic", "hardware_metrics", "realistic_csv",
           "realistic_markdown", "plot_robustness",
           "realistic_scenarios", "run_hardware", "hardware_start_states", "lambda_sweep_realistic", "lyapunov_realistic", "BITS", "DELAYS",
           "ESTIMATOR_KINDS"]

#: (label, inertia error, noise fraction): the comparison-table conditions the claims rest on.
REALISTIC_CONDITIONS = (("nominal", 0.0, 0.0), ("uncertain+noise", 0.3, 0.4))
BITS = (8, 10, 12, 14, 16, 18, 20)
DELAYS = (0, 1, 2, 3)
ESTIMATOR_KINDS = ("difference", "levant", "kalman")

_HW_KEYS = ("i_peak", "i_rms", "v_sat_frac")


def realistic_scenarios(presets=None, *, T=8.0, t_start=4.0):
    """Scenarios ``"<preset>/<condition>"`` for :data:`REALISTIC_CONDITIONS` (every preset by default)."""
    presets = list(PRESETS) if presets is None else list(presets)
    return [Case(f"{p}/{label}", p, uncertainty=u, noise_fraction=n, T=T, t_start=t_start)
            for p in presets for label, u, n in REALISTIC_CONDITIONS]


def hardware_metrics(resp, t_start):
    """The table's metrics of a response on the *true* error ``qd - q``, plus the coil figures.

    ``i_peak``: largest coil current (A); ``i_rms``: RMS over time of the
    coil-current vector's norm divided by sqrt(C) (A per coil); ``v_sat_frac``:
    mean of the drive's ``v_sat`` (fraction of PI updates with some coil at the
    supply limit). Without a drive the coil figures are NaN.
    """
    t = resp.time
    e = M.signal(resp, "qd") - M.signal(resp, "q")
    tau = M.signal(resp, "tau")
    if not (np.all(np.isfinite(e)) and np.all(np.isfinite(tau))):
        raise FloatingPointError("non-finite trajectory")
    out = scenario_metrics(t, e, tau, t_start)
    labels = resp.output_labels
    if "v_sat[0]" in labels:
        cur = M.signal(resp, "i")
        w = t >= t_start
        out["i_peak"] = float(np.max(np.abs(cur[w])))
        out["i_rms"] = float(np.sqrt(np.mean(cur[w] ** 2)))
        out["v_sat_frac"] = float(np.mean(resp.outputs[labels.index("v_sat[0]")][w]))
    else:
        out.update(dict.fromkeys(_HW_KEYS, float("nan")))
    return out


def hardware_start_states(loop, motor_x0):
    """``{"x0.<block>": (N, nstates)}``: the sensor's buffer and the estimator's state on the plant's start.

    A loop that starts off the reference must start its measurement chain on the plant, not on the
    reference (the blocks' default, ``start_signals``): the sensor's latency buffer holds ``q0``; an
    estimator's first state is ``q0``, its second ``qdot0`` and any further one (Levant's ``z2``) zero.
    ``motor_x0``: ``(N, 6)`` plant states ``(q, qdot)``.
    """
    motor_x0 = np.atleast_2d(np.asarray(motor_x0, float))
    q0, v0 = motor_x0[:, 0:3], motor_x0[:, 3:6]
    out = {}
    for name in ("sensor", "estimator"):
        labels = [lab[len(name) + 1:] for lab in loop.state_labels if lab.startswith(name + "_")]
        if not labels:
            continue
        ports = list(dict.fromkeys(lab.split("[")[0] for lab in labels))
        parts = []
        for k, port_name in enumerate(ports):
            if name == "sensor":
                parts.append(q0)                  # every latency slot holds the first reading
            else:
                parts.append(q0 if k == 0 else v0 if k == 1 else np.zeros_like(q0))
        x = np.concatenate(parts, axis=1)
        if x.shape[1] != len(labels):
            raise ValueError(f"block {name!r}: {len(labels)} states, expected 3 per port ({ports})")
        out[f"x0.{name}"] = x
    return out


def run_hardware(scenarios, hardware=None, *, responses=False):
    """Run scenarios of one preset (and one hardware bundle) as one batch; ``[metrics dict]`` in order.

    ``hardware``: None (ideal loops) or ``{realistic() overrides}``; a list of
    such dicts (one per scenario) stacks per-scenario hardware parameters
    (e.g. sensor resolutions) when the structures agree. Failed rows get
    ``status = "failed: ..."`` and infinite metrics. Scenarios that start off the
    reference (all of a batch) start their sensor and estimator on the plant
    (:func:`hardware_start_states`). ``responses=True`` returns the responses (None
    for a failed row) instead of the metrics.
    """
    from ..hardware import realistic
    from ..sim.batch import run_batch
    from ..sim.stack import stack_loops

    scenarios = list(scenarios)
    hws = hardware if isinstance(hardware, list) else [hardware] * len(scenarios)
    loops = [build_loop(s, disturbance=True, hardware=None if h is None else realistic(s.dt, **h))
             for s, h in zip(scenarios, hws)]
    loop, scen = stack_loops(loops)
    if not scen:
        scen = {"motor.params": [s.plant_params for s in scenarios]}
    x0s = [initial_plant_state(s) for s in scenarios]
    if any(x is not None for x in x0s):
        if any(x is None for x in x0s):
            raise ValueError("run_hardware: scenarios of one batch start all on the reference or all off it")
        motor = np.array([x["motor"] for x in x0s])
        scen["x0.motor"] = motor
        scen.update(hardware_start_states(loop, motor))
    with np.errstate(over="raise", invalid="raise"):
        res = run_batch(loop, scenarios[0].T, scen, keep=True, metrics=False)
    if responses:
        return [res.response(i) if res.status[i] == "ok" else None for i in range(len(scenarios))]
    out = []
    for i, s in enumerate(scenarios):
        if res.status[i] != "ok":
            out.append({"status": f"failed: {res.reason[i]} at t = {res.t_fail[i]:.4g} s",
                        **dict.fromkeys(("rms_e_deg", "max_e_deg", "chatter_tv", "chatter_hf", "energy", "max_tau")
                                        + _HW_KEYS, float("inf"))})
            continue
        try:
            m = hardware_metrics(res.response(i), s.t_start)
            m["status"] = "ok"
        except FloatingPointError as exc:
            m = {"status": f"failed: {exc}", **dict.fromkeys(("rms_e_deg", "chatter_tv") + _HW_KEYS, float("inf"))}
        out.append(m)
    return out


def judge(presets=None, *, T=8.0, t_start=4.0):
    """Every preset under ``ideal`` and ``realistic`` (:data:`REALISTIC_CONDITIONS`).

    Returns
    -------
    list of dict
        One row per (preset, condition, hardware) with the metrics of
        :func:`hardware_metrics` and ``status``.
    """
    rows = []
    scen = realistic_scenarios(presets, T=T, t_start=t_start)
    for p in dict.fromkeys(s.controller for s in scen):
        group = [s for s in scen if s.controller == p]
        for hw_label, hw in (("ideal", None), ("realistic", {})):
            for s, m in zip(group, run_hardware(group, hw)):
                rows.append({"controller": p, "condition": s.name.split("/")[1], "hardware": hw_label, **m})
    return rows


def robustness(preset="proposed", *, T=4.0, t_start=2.0, condition="nominal"):
    """RMS tracking error against sensor bits, transport delay and estimator kind (the rest at the defaults).

    Returns
    -------
    dict
        ``{"bits": [(bits, row)], "delay": [(samples, row)], "estimator": [(kind, row)]}``, rows as
        :func:`hardware_metrics`.
    """
    label, u, n = next(c for c in REALISTIC_CONDITIONS if c[0] == condition)
    base = Case(f"{preset}/{label}", preset, uncertainty=u, noise_fraction=n, T=T, t_start=t_start)
    out = {}
    ms = run_hardware([base] * len(BITS), [{"bits": b} for b in BITS])
    out["bits"] = list(zip(BITS, ms))
    out["delay"] = [(d, run_hardware([base], {"delay": d})[0]) for d in DELAYS]
    out["estimator"] = [(k, run_hardware([base], {"estimator": k})[0]) for k in ESTIMATOR_KINDS]
    return out


def lyapunov_realistic(T=2.0, *, fit_T=8.0):
    """Claim 4's evidence under ``realistic``: the proof's law from the 8 initial errors, pooled.

    The runs of :func:`~spherectl.experiments.reproduce_tasks.lyapunov_task` (the proof's setting: no projection, no
    leakage, uncertain plant) with the sensor, estimator, delay and coil drive of
    :func:`spherectl.hardware.realistic` in the loop, the chain started on the plant
    (:func:`hardware_start_states`); ``theta*`` is fitted on realistic runs of ``fit_T`` s from the same
    starts. :func:`~spherectl.experiments.lyapunov.paper_lyapunov` then works on the *true* surface
    ``S = (qd_dot - qdot) + lam (qd - q)`` and the torque the plant receives (the drive's), with the
    firing strengths of what the controller measured. Returns ``{"proof": CaseResult}`` (metrics pooled),
    as :func:`~spherectl.experiments.paper.claim4_verdict` takes it.
    """
    from .lyapunov import paper_lyapunov
    from .paper import lyapunov_scenarios
    from .scenario import CaseResult

    cases = lyapunov_scenarios(T=T)
    fits = [c.replace(T=fit_T, t_start=T) for c in cases]
    runs = [CaseResult(c, r, {}) for c, r in zip(cases, run_hardware(cases, {}, responses=True))]
    fit_runs = [CaseResult(c, r, {}) for c, r in zip(fits, run_hardware(fits, {}, responses=True))]
    failed = [r.case.name for r in runs + fit_runs if r.response is None]
    if failed:
        raise RuntimeError(f"lyapunov_realistic: runs failed under realistic: {failed}")
    first = runs[0]
    first.metrics.update(paper_lyapunov(runs, fit_runs))
    return {"proof": CaseResult(first.case, None, first.metrics)}


def claims_under_realistic(rows, claims, lam_results=None, lyap=None):
    """Claims 1 and 2 restated on the realistic rows of :func:`judge`, claim 3 on ``lam_results``
    (:func:`lambda_sweep_realistic`) and claim 4 on ``lyap`` (:func:`lyapunov_realistic`) when given;
    the others carried over, marked.

    Parameters
    ----------
    rows : list of dict
        :func:`judge`'s rows (must include ``smc``, ``proposed``, ``proposed-adaptive``).
    claims : list of dict
        The ideal verdicts (:func:`spherectl.experiments.paper.claim_verdicts`).

    Returns
    -------
    list of dict
        ``claim``, ``ideal``, ``realistic`` (verdict or ``"not re-run"``), ``changed`` (bool or None),
        ``evidence``.
    """
    def get(ctrl, cond, hw="realistic"):
        return next(r for r in rows if r["controller"] == ctrl and r["condition"] == cond and r["hardware"] == hw)

    ideal = {c["claim"]: c["verdict"] for c in claims}
    smc, prop = get("smc", "nominal"), get("proposed", "nominal")
    ok1 = (smc["chatter_tv"] >= 10 * prop["chatter_tv"] and smc["chatter_hf"] > 0.5 and prop["chatter_hf"] < 0.5)
    v1 = "holds" if ok1 else "does not hold"
    ev1 = (f"torque TV: SMC {smc['chatter_tv']:.4g} vs proposed {prop['chatter_tv']:.4g} N m/s; HF fraction: SMC "
           f"{smc['chatter_hf']:.3f} vs proposed {prop['chatter_hf']:.3f}")
    smc2 = get("smc", "uncertain+noise")
    ps = [(c, get(c, "uncertain+noise")) for c in ("proposed", "proposed-adaptive")]
    oks = [p["rms_e_deg"] < smc2["rms_e_deg"] for _, p in ps]
    v2 = "holds" if all(oks) else ("partially holds" if any(oks) else "does not hold")
    ev2 = f"RMS error: SMC {smc2['rms_e_deg']:.4g} deg vs " + ", ".join(f"{c} {p['rms_e_deg']:.4g} deg" for c, p in ps)
    out = [{"claim": 1, "ideal": ideal.get(1), "realistic": v1, "changed": ideal.get(1) != v1, "evidence": ev1},
           {"claim": 2, "ideal": ideal.get(2), "realistic": v2, "changed": ideal.get(2) != v2, "evidence": ev2}]
    done = {1, 2}
    if lam_results is not None and 3 in ideal:
        from .paper import claim3_verdict

        v3, ev3 = claim3_verdict(lam_results)
        out.append({"claim": 3, "ideal": ideal[3], "realistic": v3, "changed": ideal[3] != v3,
                    "evidence": "true error, sensor and estimator started on the plant; " + ev3.replace(" | ", "; ")})
        done.add(3)
    if lyap is not None and 4 in ideal:
        from .paper import claim4_verdict

        v4, ev4 = claim4_verdict(lyap)
        out.append({"claim": 4, "ideal": ideal[4], "realistic": v4, "changed": ideal[4] != v4,
                    "evidence": "true surface, the drive's torque, sensor and estimator started on the plant; " + ev4})
        done.add(4)
    for k in sorted(set(ideal) - done):
        out.append({"claim": k, "ideal": ideal[k], "realistic": "not re-run", "changed": None,
                    "evidence": ("the Lyapunov check needs the true surface and the proof's exact equivalent; not "
                                 "repeated under realistic sensing" if k == 4 else
                                 "its runs start off the reference (lambda sweep) and measure the true surface; "
                                 "not repeated under realistic sensing here")})
    return out


def lambda_sweep_realistic(controllers=None, lambdas=None, *, T=4.0):
    """Claim 3's lambda sweeps under ``realistic`` (:func:`~spherectl.experiments.paper.lambda_scenarios`,
    5 deg off and on the true surface, nominal plant), judged on the *true* error ``qd - q``.

    The sensor's buffer and the estimator start on the plant (:func:`hardware_start_states`), so the
    controller sees the start it would on a bench. Returns ``{controller: [CaseResult]}`` whose
    ``metrics`` hold ``t_conv``, ``t_ideal``, ``final_e_deg`` and ``unstable`` as
    :func:`~spherectl.experiments.paper.convergence_evidence` defines them.
    """
    from .paper import LAMBDA_CONTROLLERS, LAMBDAS, convergence_from_error, lambda_scenarios
    from .scenario import CaseResult

    controllers = LAMBDA_CONTROLLERS if controllers is None else controllers
    lambdas = LAMBDAS if lambdas is None else lambdas
    out = {}
    for ctrl in controllers:
        cases = lambda_scenarios(ctrl, lambdas, T=T)
        res = []
        for case, resp in zip(cases, run_hardware(cases, {}, responses=True)):
            lam = float(case.gains["lam"])
            e = None if resp is None else np.degrees(M.signal(resp, "qd") - M.signal(resp, "q"))  # the true error
            res.append(CaseResult(case, None, convergence_from_error(None if resp is None else resp.time, e, lam)))
        out[ctrl] = res
    return out


def realistic_markdown(rows, curves, restated):
    """Report section: the realistic table, the robustness figures and the restated claims."""
    from ._tables import md_table as _md_table

    s = ["\n## Realistic sensing and actuation (issue 21)\n\n",
         "`realistic` = `spherectl.hardware.realistic()`: 14-bit orientation per axis (0.38 mrad) with 0.1 mrad "
         "read-out noise, steady-state Kalman velocity estimate, one-sample transport delay, coil drive (24 R-L "
         "coils, R = 4 ohm, L = 2 mH, back-EMF from K(q), 24 V supply, current PI on 10 substeps, 2 A limit). "
         "Assumptions for a small PM spherical motor, not a measured machine. RMS is of the true error qd - q; "
         "i_peak / i_rms: coil currents (A); v_sat: fraction of time some coil's voltage is at the supply limit.\n\n"]
    fmt = {"rms_e_deg": "{:.4g}", "chatter_tv": "{:.4g}", "i_peak": "{:.3g}", "i_rms": "{:.3g}", "v_sat_frac": "{:.3f}"}
    s.append(_md_table(rows, ["controller", "condition", "hardware", "status", "rms_e_deg", "chatter_tv", "i_peak",
                              "i_rms", "v_sat_frac"], fmt))
    s.append("\n### Claims under realistic\n\n")
    s.append(_md_table([{**c, "changed": {True: "**yes**", False: "no", None: "-"}[c["changed"]]} for c in restated],
                       ["claim", "ideal", "realistic", "changed", "evidence"]))
    if curves:
        pre = curves.get("preset", "proposed")
        s.append(f"\n### Robustness of `{pre}` ({curves.get('condition', 'nominal')})\n\n")
        for key, title in (("bits", "sensor bits"), ("delay", "delay (samples)"), ("estimator", "estimator")):
            s.append(f"- RMS vs {title}: " + ", ".join(f"{k}: {m['rms_e_deg']:.4g} deg" for k, m in curves[key])
                     + "\n")
        s.append("\n![realistic_robustness](realistic_robustness.png)\n")
    return "".join(s)


def plot_robustness(curves):
    """Three panels: RMS vs bits, vs delay, vs estimator kind."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(11, 3.4), constrained_layout=True)
    b = curves["bits"]
    ax[0].semilogy([k for k, _ in b], [m["rms_e_deg"] for _, m in b], "o-")
    ax[0].set(xlabel="sensor resolution (bits per turn)", ylabel="RMS tracking error (deg)", xticks=[k for k, _ in b])
    d = curves["delay"]
    ax[1].plot([k for k, _ in d], [m["rms_e_deg"] for _, m in d], "o-")
    ax[1].set(xlabel="transport delay (samples)", xticks=[k for k, _ in d], ylim=(0, None))
    e = curves["estimator"]
    ax[2].bar(range(len(e)), [m["rms_e_deg"] for _, m in e])   # bars from 0: a linear axis
    ax[2].set(xticks=range(len(e)), xticklabels=[k for k, _ in e], xlabel="velocity estimator")
    fig.suptitle(f"{curves.get('preset', 'proposed')} under realistic sensing and actuation "
                 "(others at the realistic defaults)")
    return fig


REALISTIC_COLUMNS = ("controller", "condition", "hardware", "status", "rms_e_deg", "max_e_deg", "chatter_tv",
                     "chatter_hf", "i_peak", "i_rms", "v_sat_frac")


def realistic_csv(rows):
    """CSV text of :func:`judge`'s rows (:data:`REALISTIC_COLUMNS`, 6 significant digits)."""
    def fmt(v):
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    lines = [",".join(REALISTIC_COLUMNS)]
    lines += [",".join(fmt(r.get(c, "")) for c in REALISTIC_COLUMNS) for r in rows]
    return "\n".join(lines) + "\n"
