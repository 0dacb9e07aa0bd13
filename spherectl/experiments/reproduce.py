"""``reproduce()``: run the paper's experiments and write figures, ``results.csv`` and ``report.md``."""
from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from ..analysis.metrics import signal
from ..controllers.presets import DEFAULT_GAINS
from ..motor import MotorParams, inertia_matrix
from .paper import (FIGURES, LAMBDA_CONTROLLERS, LAMBDA_DT_MAX, LAMBDAS, SAMPLING_LAMBDAS, actuator_scenarios,
                    claim_verdicts, comparison_scenarios, lambda_limits, sampling_limit, table_csv)
from .provenance import provenance_markdown
from ._tables import md_table

__all__ = ["reproduce", "lyapunov_evidence", "MANIFEST"]

#: Written last into the output folder by a finished :func:`reproduce`: the files of that run.
MANIFEST = "manifest.json"
_STAGE_PREFIX = ".reproduce-partial-"


def _old_outputs(out):
    """Files of an earlier run in ``out``: those its manifest lists, else the two a run always writes."""
    try:
        listed = json.loads((out / MANIFEST).read_text(encoding="utf-8"))["files"]
        names = [n for n in listed if isinstance(n, str) and os.path.basename(n) == n]
    except (OSError, ValueError, KeyError, TypeError):
        names = []
    return list(dict.fromkeys(["report.md", "results.csv", *names]))


def _commit(stage, out, names):
    """Move a finished run from the staging folder ``stage`` into ``out``.

    The old manifest and ``report.md`` go first and the new ``report.md`` and
    manifest come last, so a folder holding ``report.md`` with a manifest is a
    complete run, and an interrupted move never leaves an old report beside
    new figures. Files of the earlier run that this run does not write are
    removed.
    """
    for name in [MANIFEST, *_old_outputs(out)]:
        if name not in names or name in (MANIFEST, "report.md"):
            try:
                (out / name).unlink()
            except FileNotFoundError:
                pass
    for name in sorted(names, key=lambda n: n == "report.md"):
        os.replace(stage / name, out / name)
    tmp = out / (MANIFEST + ".tmp")
    tmp.write_text(json.dumps({"complete": True, "files": sorted(names)}, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, out / MANIFEST)
    shutil.rmtree(stage, ignore_errors=True)

V_BAND = 0.02  # rad/s, see CLAIM_RULES[4]


def lyapunov_evidence(result, band=V_BAND):
    """How often ``V_S = 1/2 S^T H(q) S`` decreased while every ``|S_j| > band``.

    ``S = (qd_dot - qdot) + lambda e`` is the *true* sliding variable of the
    Lyapunov argument (the proposed controllers' own ``S`` uses the filtered
    derivative), ``H`` the plant's true inertia matrix.

    Returns
    -------
    dict
        ``v_decrease_fraction``, ``v_samples`` (samples outside the band),
        ``v_ratio`` (final over initial ``V_S``).
    """
    r = result.response
    lam = result.case.gains.get("lam", DEFAULT_GAINS[result.case.controller]["lam"])
    S = signal(r, "qd_dot") - signal(r, "qdot") + lam * signal(r, "e")
    H = inertia_matrix(signal(r, "q"), result.case.plant_params)
    V = 0.5 * np.einsum("ni,nij,nj->n", S, H, S)
    outside = np.all(np.abs(S) > band, axis=1)[:-1]
    dV = np.diff(V)[outside]
    return {"v_decrease_fraction": float(np.mean(dV < 0)) if dV.size else 0.0, "v_samples": int(dV.size),
            "v_ratio": float(V[-1] / V[0])}


_md_table = md_table  # the report's tables (experiments._tables, shared with experiments.realistic)


def reproduce(out_dir="results", *, quick=False, log=print, actuator=True, tuned=True, jobs=1, realistic="auto"):
    """Run every experiment and write the results.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created). The run writes into a hidden staging folder
        inside it and moves its files into place only when everything has
        finished, ``report.md`` and :data:`MANIFEST` (the list of the run's
        files) last; files of an earlier run there are replaced or removed. An
        interrupted run leaves the earlier results as they were (or, if it is
        interrupted while moving, no ``report.md``), never a mix that looks
        complete.
    quick : bool
        Short horizons (1 s), three lambdas and one orientation for the margins, for smoke tests;
        the numbers then are not the published ones.
    log : callable
        Progress messages (``print`` by default; pass ``lambda *a: None`` to silence).
    actuator : bool
        Include the coil-current (torque model) experiment.
    tuned : {True, False, "auto"}
        Include the tuned comparison of every preset (:func:`spherectl.tuning.compare`, not in quick mode;
        76 runs of 8 s per preset). Default ``True``: the complete job. ``"auto"``: only when the compiled
        loop step can run (numba installed and not switched off), skipped with a message and a report note
        on the NumPy engine, where it about triples the run time.
    jobs : int or "auto"
        Worker processes (:func:`~spherectl.experiments.reproduce_tasks.run_tasks`): 1 runs everything
        here, in order; ``"auto"`` one per CPU. The numbers do not depend on it.
    realistic : {"auto", True, False}
        Include the ``realistic`` condition (issue 21, :mod:`spherectl.experiments.realistic`: every preset
        with real sensing and coil drive, robustness curves, claims restated; ``realistic.csv`` and a
        report section). ``"auto"``: when the compiled loop step can run and not in quick mode (on NumPy
        the coil drive costs milliseconds per step).

    Returns
    -------
    dict
        ``{"table": [...], "claims": [...], "files": [...], "margins": {...}, "lyapunov": {...},
        "tuned": Table or None}``.
    """
    from . import reproduce_tasks as rt

    if tuned not in ("auto", True, False):
        raise ValueError(f"tuned must be 'auto', True or False, got {tuned!r}")
    jobs = rt.check_jobs(jobs)
    if tuned == "auto":
        from .._backend import use_numba

        tuned = use_numba()
        if not tuned and not quick:
            log("tuned comparison skipped: it needs the compiled loop step (pip install spherectl[fast]) to take "
                "seconds; pass tuned=True (CLI: --tuned) to run it on the NumPy engine (about a minute more on 2 cores)")
    run_tuned = bool(tuned) and not quick
    if realistic not in ("auto", True, False):
        raise ValueError(f"realistic must be 'auto', True or False, got {realistic!r}")
    if realistic == "auto":
        from .._backend import use_numba

        realistic = use_numba() and not quick
    if tuned is True and quick:
        log("tuned comparison not run in quick mode (it needs the full 8 s horizons); drop --quick to run it")
    final = Path(out_dir)
    final.mkdir(parents=True, exist_ok=True)
    for old in final.glob(_STAGE_PREFIX + "*"):  # left by an interrupted run
        shutil.rmtree(old, ignore_errors=True)
    # everything is written into a staging folder and moved into place when the run finished (_commit)
    out = Path(tempfile.mkdtemp(prefix=_STAGE_PREFIX, dir=final))
    try:
        res = _run(out, quick, log, actuator, run_tuned, jobs, realistic)
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)
        raise
    names = list(dict.fromkeys(os.path.relpath(f, out) for f in res["files"]))
    if any(os.sep in n or n.startswith(".") for n in names):  # pragma: no cover - every task writes into out
        raise RuntimeError(f"reproduce wrote files outside its output folder's top level: {names}")
    _commit(out, final, names)
    res["files"] = [str(final / n) for n in names] + [str(final / MANIFEST)]
    log(f"wrote {len(names)} files to {final}")
    return res


def _run(out, quick, log, actuator, run_tuned, jobs, realistic):
    """The experiments of :func:`reproduce`, every file written into ``out``."""
    from ..analysis.linear import DEFAULT_ORIENTATIONS
    from ..plotting import plot_actuator_limits, plot_comparison, save_figure, scenario_title
    from . import reproduce_tasks as rt

    T, t0 = (1.0, 0.5) if quick else (8.0, 4.0)
    start = time.perf_counter()

    def note(msg):
        log(f"[{time.perf_counter() - start:6.1f}s] {msg}")

    note(_plan_line(quick, run_tuned, actuator, jobs, realistic))

    # --- the tasks: independent pieces, each writing its own figures ------------------------------
    tasks = []
    table_sc = comparison_scenarios(T=T, t_start=t0)
    figs = {key: sc.replace(T=T, t_start=t0) for key, sc in FIGURES.items()}
    for ctrl in dict.fromkeys(s.controller for s in table_sc):
        group = [s for s in table_sc if s.controller == ctrl]
        draw = {}
        for key, want in figs.items():  # Figs 1-3 are runs of the table (same scenario but for its name)
            i = next((i for i, s in enumerate(group) if s.replace(name=want.name) == want), None)
            if i is not None:
                draw[key] = (i, f"Fig. {key[3]}: {scenario_title(FIGURES[key])}")
                if key == "fig1_proposed_nominal":
                    draw["shaft_path"] = (i, "shaft tip on the sphere, " + scenario_title(FIGURES[key]))
        tasks.append(rt.Task(f"table/{ctrl}", rt.table_task, (group, draw, str(out)), 2.0))
    drawn = {k for t in tasks for k in t.args[1]}
    missing = [k for k in figs if k not in drawn]
    if missing:
        raise RuntimeError(f"figure scenarios {missing} are not rows of the comparison table")
    lams = (5.0, 80.0, 160.0) if quick else LAMBDAS
    slams = SAMPLING_LAMBDAS[-1:] if quick else SAMPLING_LAMBDAS
    for ctrl in LAMBDA_CONTROLLERS:
        tasks.append(rt.Task(f"lambda/{ctrl}", rt.lambda_task, (ctrl, lams, 1.0 if quick else 4.0, str(out)), 2.0))
        tasks.append(rt.Task(f"sampling/{ctrl}", rt.lambda_task, (ctrl, slams, 1.0 if quick else 4.0, str(out), True),
                             0.5))
    tasks.append(rt.Task("lyapunov", rt.lyapunov_task, (1.0 if quick else 2.0, quick), 2.0))
    orients = DEFAULT_ORIENTATIONS[:1] if quick else DEFAULT_ORIENTATIONS
    margin_ctrls = ("proposed", "proposed-adaptive", "smc-bl")
    for c in margin_ctrls:
        tasks.append(rt.Task(f"margins/{c}", rt.margins_task, (c, orients), 1.0))
    tasks.append(rt.Task("fis", rt.fis_task, (str(out),), 0.5))
    act_sc = [s.replace(T=T, t_start=t0) for s in actuator_scenarios()] if actuator else []
    if actuator:
        tasks.append(rt.Task("capability", rt.capability_task, (quick, str(out)), 0.5))
        for ctrl in dict.fromkeys(s.controller for s in act_sc):
            tasks.append(rt.Task(f"actuator/{ctrl}", rt.scenarios_task,
                                 ([s for s in act_sc if s.controller == ctrl],), 3.0))
    if run_tuned:
        from ..data import load_tuned_gains

        from ..tuning.space import FUZZY_PRESETS as _FZ

        for p in load_tuned_gains()["presets"]:
            tasks.append(rt.Task(f"tuned/{p}", rt.compare_task, (p,), 4.0))
            tasks.append(rt.Task(f"transfer/{p}", rt.transfer_task, (p,), 1.0))
            if p in _FZ:
                tasks.append(rt.Task(f"shares/{p}", rt.shares_task, (p,), 2.0))

    if realistic:  # issue 21: every preset under real sensing and actuation, robustness curves
        from ..controllers import PRESETS

        rT, rt0 = (1.0, 0.5) if quick else (4.0, 2.0)
        for p in PRESETS:
            tasks.append(rt.Task(f"realistic/{p}", rt.realistic_task, (p, rT, rt0), 2.0))
        tasks.append(rt.Task("robustness", rt.robustness_task, ("proposed", rT, rt0, str(out)), 3.0))
        tasks.append(rt.Task("realistic-lambda", rt.realistic_lambda_task, (1.0 if quick else 4.0,), 2.0))
        tasks.append(rt.Task("realistic-lyapunov", rt.realistic_lyapunov_task,
                             (1.0, 2.0) if quick else (2.0, 8.0), 2.0))

    def done(key, res):
        if key.startswith("table/"):
            for r in res["results"]:
                note(f"{r.case.name}: {r.metrics['status']}, RMS {r.metrics['rms_e_deg']:.4g} deg")
        else:
            note(f"{key} done")

    note(f"{len(tasks)} tasks on {rt.default_jobs() if jobs == 'auto' else jobs} worker process(es); "
         "a line per finished task follows")
    got = rt.run_tasks(tasks, jobs, done=done)
    files = [f for r in got.values() if isinstance(r, dict) for f in r.get("files", [])]

    # --- the comparison table and its figures --------------------------------------------------------
    table = [r for k in got if k.startswith("table/") for r in got[k]["results"]]
    (out / "results.csv").write_text(table_csv(table))
    files.append(str(out / "results.csv"))
    rows = []
    for r in table:
        ctrl, cond = r.case.name.split("/")
        rows.append({"controller": ctrl, "condition": cond, **r.metrics})
    files += save_figure(plot_comparison(rows, "rms_e_deg"), str(out / "compare_rms"))
    files += save_figure(plot_comparison(rows, "chatter_tv"), str(out / "compare_chatter"))

    lam_results = {c: got[f"lambda/{c}"]["results"] for c in LAMBDA_CONTROLLERS}
    sampling = {c: got[f"sampling/{c}"]["results"] for c in LAMBDA_CONTROLLERS}
    lyap = got["lyapunov"]
    margins = {c: got[f"margins/{c}"] for c in margin_ctrls}
    claims = claim_verdicts(table, lam_results, lyap)
    disc = got["fis"]["discrepancy"]

    act_rows, cap = [], None
    if actuator:
        cap = got["capability"]["capability"]
        act = [r for k in got if k.startswith("actuator/") for r in got[k]]
        files += save_figure(plot_actuator_limits(act), str(out / "actuator_limits"))
        act_rows = [{"controller": r.case.controller, "i_max": r.case.i_max, **r.metrics,
                     "tracking": ("yes" if r.metrics["rms_e_deg"] < 0.1 * r.case.radius_deg else "poor"
                                  if r.metrics["rms_e_deg"] < r.case.radius_deg else "lost")} for r in act]

    tuned_md, cmp = "", None
    if run_tuned:  # issue 11: every preset, hand-set vs tuned gains (equal budget), training and held-out sets
        from ..sim.studies import Table
        from ..tuning import comparison_markdown, pareto_figure

        from ..tuning.compare import family_figure, family_markdown, family_table, shares_markdown

        cmp = Table.concat([got[k] for k in got if k.startswith("tuned/")])
        cmp.to_csv(out / "comparison.csv")
        files.append(str(out / "comparison.csv"))
        files += save_figure(pareto_figure(cmp), str(out / "pareto_heldout"))
        ft = family_table(cmp)
        ft.to_csv(out / "heldout_by_family.csv")
        files.append(str(out / "heldout_by_family.csv"))
        files += save_figure(family_figure(ft), str(out / "heldout_by_family"))
        shares = [got[k] for k in got if k.startswith("shares/")]
        st = Table.concat(shares) if shares else None
        if st is not None:
            st.to_csv(out / "heldout_shares.csv")
            files.append(str(out / "heldout_shares.csv"))
        trows = [r for k in got if k.startswith("transfer/") for r in got[k]]
        tuned_md = (_tuned_section(cmp, comparison_markdown(cmp))
                    + _family_section(ft, family_markdown(ft), st, shares_markdown(st) if st else "")
                    + _transfer_section(trows))
    elif not quick:
        tuned_md = ("\n## Tuned comparison\n\nNot run (on the NumPy engine it would about triple the run time): "
                    "`spherectl reproduce --tuned`, or install the numba extra (`pip install spherectl[fast]`).\n")
    report = _report(rows, claims, lam_results, lyap, disc, act_rows, quick, T, t0, cap, margins, orients, sampling)
    real_md, real_rows = "", []
    if realistic:
        from .realistic import claims_under_realistic, realistic_csv, realistic_markdown

        real_rows = [r for k in got if k.startswith("realistic/") for r in got[k]]
        (out / "realistic.csv").write_text(realistic_csv(real_rows))
        files.append(str(out / "realistic.csv"))
        restated = claims_under_realistic(real_rows, claims, got.get("realistic-lambda"), got.get("realistic-lyapunov"))
        real_md = realistic_markdown(real_rows, got["robustness"]["curves"], restated)
    (out / "report.md").write_text(report + real_md + tuned_md + "\n"
                                   + provenance_markdown(time.perf_counter() - start))
    files.append(str(out / "report.md"))
    return {"table": rows, "claims": claims, "files": files, "margins": margins, "lyapunov": lyap, "tuned": cmp,
            "realistic": real_rows}


FUZZY_PRESETS = ("proposed", "proposed-adaptive")


def _plan_line(quick, run_tuned, actuator, jobs, realistic=False):
    """The first progress line: what runs, on which engine, and whether loop steps are compiled first."""
    from .._backend import use_numba

    parts = ["comparison table (6 presets x 4 conditions)", "lambda sweeps", "claim 4 (Lyapunov)", "margins",
             "FIS"] + (["coil-current limits"] if actuator else []) + (["tuned comparison"] if run_tuned else []) + (["realistic sensing and drive"] if realistic else [])
    what = ("quick smoke run (1 s horizons): " if quick else "") + ", ".join(parts)
    if use_numba():
        engine = "engine: compiled loop step (numba); " + _compile_note()
    else:
        engine = "engine: NumPy (install the 'fast' extra for the compiled loop step)"
    return f"running {what}; {engine}"


#: Caption of each figure ``reproduce`` writes (report.md lists them in this order).
FIGURE_CAPTIONS = {
    "fig1_proposed_nominal": "Fig. 1: `proposed` on the nominal plant, 20 deg circle: desired vs actual angles, "
                             "tracking error and torque per axis.",
    "fig2_smc_uncertain_noise": "Fig. 2: `smc` with plant inertias +30 % and 40 % noise torque.",
    "fig3_proposed_uncertain_noise": "Fig. 3: `proposed` with plant inertias +30 % and 40 % noise torque.",
    "shaft_path": "The shaft tip on the sphere (3-D) for Fig. 1's run: reference circle and the path from the "
                  "start marker.",
    "compare_rms": "RMS tracking error (deg) of every preset in the four conditions (log scale).",
    "compare_chatter": "Torque total variation per second (N m/s, chattering) of every preset in the four "
                       "conditions.",
    "lambda_sweep_proposed": "Lambda sweep of `proposed` from the surface: convergence time into 0.5 deg against "
                             "lambda, with the ideal sliding time ln(10)/lambda.",
    "lambda_sweep_proposed-adaptive": "Lambda sweep of `proposed-adaptive`, with the ideal ln(10)/lambda.",
    "lambda_sweep_smc-bl": "Lambda sweep of `smc-bl`, with the ideal ln(10)/lambda.",
    "fis_surface": "Control surface of the paper's FIS (Table 1) on its normalised universes.",
    "torque_capability": "Torque capability radius (N m) of the default PM layout over shaft orientations.",
    "actuator_limits": "Tracking with the coil-current limit i_max: RMS error against the limit.",
}
ACTUATOR_FIGURES = ("torque_capability", "actuator_limits")


def _gain_text(v):
    """A gain for the report: 4 significant digits (per entry of a list or array)."""
    if isinstance(v, (list, tuple, np.ndarray)):
        vals = np.asarray(v, dtype=object).ravel().tolist()
        if len(vals) and all(x == vals[0] for x in vals):
            return _gain_text(vals[0])
        return "[" + ", ".join(_gain_text(x) for x in vals) + "]"
    if isinstance(v, (bool, np.bool_, str)) or v is None:
        return str(v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    return str(v)


def _plain_doc(doc):
    """A builder's docstring as report text: its first paragraph, reST roles and literals as Markdown code."""
    import re

    text = (doc or "").strip().split("\n\n")[0]
    text = re.sub(r":\w+:`~?([^`]+)`", lambda m: "`" + m.group(1).split(".")[-1] + "`", text)  # :func:`~a.b` -> `b`
    text = text.replace("``", "`")
    # ERRATA: the documentation page of the paper's misprints (results/ beside docs/ in a source checkout)
    text = re.sub(r"\bERRATA\b", "[ERRATA](../docs/errata.md)", text)
    return " ".join(text.split())


def _sweep_outcome(m):
    """``simulation`` (finished / failed) and ``outcome`` (converged / unstable) of a lambda-sweep row."""
    finished = m.get("status") == "ok"
    return {"simulation": "finished" if finished else str(m.get("status", "failed")),
            "outcome": "unstable" if (m.get("unstable") or not finished) else "converged"}


def _compile_note():
    """Whether this run compiles its loop steps (an empty step cache: the first run on a machine) or reuses them."""
    import glob
    import os

    try:
        from ..sim.compiled.codegen import cache_dir

        d = cache_dir()
        cached = glob.glob(os.path.join(d, "spherectl_loop_*.py"))
    except (ImportError, OSError):
        d, cached = None, []
    if not cached:
        return ("compiling the loop steps (first run only: the main job's 23 steps and their kernels took 2 min on a quiet "
                "2-core machine, then cached"
                + (f" in {d}" if d else "") + ")")
    return (f"reusing the {len(cached)} compiled loop steps cached in {d} (a loop structure not among them: "
            "compiling the loop steps (first run only))")


def _tuned_section(table, markdown):
    """Report section of the tuned comparison (:func:`spherectl.tuning.compare`)."""
    from ..data import load_tuned_gains

    prov = load_tuned_gains().get("provenance", {})
    return ("\n## Tuned comparison: one tuner, equal budget, held-out scenarios (issues 11, 20)\n\n"
            "Every preset tuned by `spherectl tune` (vectorised differential evolution on the batch engine) with the "
            f"same budget, seed and training set ({prov.get('budget', '?')} candidates, seed {prov.get('seed', '?')}): "
            "`family_training_sets`, 16 scenarios of 6 s over four reference families (circles, Lissajous paths, "
            "smoothed steps, random per-axis sines) and plants drawn inside the default envelope's box (inertias "
            "+-30 %, viscous friction, centre-of-mass offset with gravity), half with the 40 % noise, half "
            "starting 10 or 25 deg off. `default`: the hand-set gains of 0.1 (`HAND_GAINS`); held-out (`family_heldout_sets`): "
            "three reference families training never uses (figure-eight, circle with spin, nodding), on the 8 "
            "full-friction corners of the box and the nominal plant, clean and noisy, from the reference and from 8 and 20 deg "
            "off. Objective: mean + CVaR_0.8 over scenarios of RMS tracking error (deg) + 0.01 x torque total "
            "variation (N m/s); a failed run or one that loses the reference counts 1e6.\n\n"
            + markdown + "\n")


def _transfer_section(rows):
    """Report section: the transfer check (a plant and paths never used in design or training)."""
    if not rows:
        return ""
    s = ["\n## Transfer check: a plant and paths never used in design or training (issue 20)\n\n",
         "Plant: Ia +25 %, Ip -20 %, centre of mass 0.1 mm off (gravity), viscous friction 2e-4 N m s/rad. Paths: "
         "a 25 deg / 6 s figure-eight and a 30 deg / 3 s circle; clean and with the 40 % noise; from rest at the "
         "reference's start and from 8 and 20 deg off. Shipped gains; metrics from t = 3 s of 8 s.\n\n",
         "| preset | worst RMS (deg) | worst max error (deg) | runs lost / failed |\n|---|---|---|---|\n"]
    for p in dict.fromkeys(r["preset"] for r in rows):
        rs = [r for r in rows if r["preset"] == p]
        s.append(f"| {p} | {max(r['rms_deg'] for r in rs):.3g} | {max(r['max_deg'] for r in rs):.3g} | "
                 f"{sum(r['lost'] for r in rs)} / {sum(not r['ok'] for r in rs)} of {len(rs)} |\n")
    return "".join(s)


def _family_section(ft, fmd, st, smd):
    """Report sections: held-out RMS by reference family (mean and worst case) and the fuzzy parts' shares."""
    s = ("\n## Held-out comparison by reference family (issue 20)\n\n"
         "Tuned gains; every family has 6 sets (clean and noisy, from 0, 8 and 20 deg off) of 9 plants (nominal and the 8 full-friction corners of the box). A run "
         "*loses the reference* if its RMS error over the metric window (from 2 s) exceeds 1 deg, or its max error "
         "there exceeds the larger of 2 deg and its initial error.\n\n"
         + fmd + "\n\n![held-out RMS by family](heldout_by_family.png)\n")
    if st is not None:
        s += ("\n## The fuzzy part's share of the needed torque, clean held-out runs (issue 20)\n\n"
              "needed = the true plant's inverse dynamics along the trajectory it actually moved; share = "
              "RMS(tau_eq) / RMS(needed), mismatch = RMS(tau_eq - needed) / RMS(needed), t >= 2 s.\n\n" + smd + "\n")
    return s


def _report(rows, claims, lam_results, lyap, disc, act_rows, quick, T, t0, cap, margins, orientations, sampling=None):
    p = MotorParams.default()
    s = ["# spherectl: reproduction of Siahbazi et al. (IJISA 2014)\n",
         "Generated by `spherectl reproduce`; every number below is computed by the run that wrote this file "
         "and every verdict by the rule stated next to it.\n"]
    if quick:
        s.append("\n**Quick mode: short horizons, numbers are smoke-test values, not the published ones.**\n")
    s.append("\n## Setup\n\n")
    s.append(f"- Rotor (assumed, from geometry): Ia = {p.Ia:.6g} kg m^2, Ip = {p.Ip:.6g} kg m^2 "
             "(40 mm steel sphere + two 60 mm shaft stubs), no friction, centred.\n")
    s.append(f"- Reference: shaft tip on a 20 deg circle about the stator z axis, period 4 s; horizon {T:g} s, "
             f"metrics over t >= {t0:g} s; sampled-data loop at 1 kHz (plant: ZOH + RK4).\n")
    s.append("- Uncertainty: plant inertias 30 % above the controllers' nominal model. Noise: band-limited white "
             "noise torque, sample time 10 ms, variance 40 % of the mean-square ideal input torque per axis, seed 1.\n")
    s.append("- Gains (presets, SI, 4 significant digits): " + "; ".join(
        f"`{k}`: " + ", ".join(f"{g}={_gain_text(v)}" for g, v in vals.items() if v is not None and g != "fis")
        for k, vals in DEFAULT_GAINS.items()) + ".\n")
    from ..controllers import Envelope
    from ..controllers.presets import BUILDERS, _scaling

    env = Envelope.default()
    for k in FUZZY_PRESETS:
        g = DEFAULT_GAINS[k]
        doc = _plain_doc(BUILDERS[k].__doc__)
        e_env = float(env.e_max[0]) if g["e_max"] is None else float(np.max(g["e_max"]))
        sc_ = _scaling({**g, "envelope": env}, None, 1e-3)   # as built at 1 kHz (sampled-loop caps applied)
        e_max, edot_max = float(sc_.e_max[0]), float(sc_.edot_max[0])
        s.append(f"- `{k}`: {doc} FIS scaled from the design envelope (`Envelope.default()`, `fuzzy_scaling`): "
                 f"output edge tau_max = {g['tau_margin']:.3g} x the envelope's needed-torque bound = "
                 f"{float(sc_.tau_max[0]):.3g} N m; e_max = {e_max:.4g} rad (the envelope's {e_env:g}"
                 + (", widened to the 1 kHz stiffness limit" if e_max > e_env * (1 + 1e-12) else "")
                 + f"), edot_max = {edot_max:.4g} rad/s (lam e_max = {g['lam'] * e_max:.4g}"
                 + (", widened to the 1 kHz damping limit" if edot_max > g["lam"] * e_max * (1 + 1e-12) else "")
                 + ").\n")
    s.append("\n## Claims\n\n")
    for c in claims:
        s.append(f"### Claim {c['claim']}: {c['text']}\n\n- Rule: {c['rule']}.\n- Evidence: {c['evidence']}.\n"
                 f"- **Verdict: {c['verdict']}.**\n\n")
    s.append("## Comparison table\n\n")
    s.append(_md_table(rows, ["controller", "condition", "status", "rms_e_deg", "max_e_deg", "chatter_tv",
                              "chatter_hf", "energy"],
                       {"rms_e_deg": "{:.4g}", "max_e_deg": "{:.4g}", "chatter_tv": "{:.4g}", "chatter_hf": "{:.3f}",
                        "energy": "{:.3g}"}))
    s.append("\nrms_e/max_e: tracking error norm (deg); chatter_tv: total variation of the torque per second summed "
             "over axes (N m/s); chatter_hf: largest per-axis fraction of torque power above 20 Hz; energy: "
             "integral of |tau|^2 (N^2 m^2 s).\n")
    s.append("\n## What the fuzzy part does\n\n")
    s.append("RMS over the metric window of the fuzzy equivalent's torque `tau_eq`, of the ideal torque (the true "
             "plant's inverse dynamics along the reference) and of their difference (N m, norm over axes). "
             "`share` = RMS(tau_eq) / RMS(ideal); `mismatch` = RMS(difference) / RMS(ideal). Under noise the "
             "compensator also works against the disturbance, so it departs from the ideal torque.\n\n")
    frows = [{**r, "share": r["rms_tau_eq"] / r["rms_tau_ideal"], "mismatch": r["rms_tau_diff"] / r["rms_tau_ideal"]}
             for r in rows if r["controller"] in FUZZY_PRESETS + ("smc",) and np.isfinite(r["rms_tau_eq"])]
    s.append(_md_table(frows, ["controller", "condition", "rms_tau_eq", "rms_tau_ideal", "rms_tau_diff", "share",
                               "mismatch"],
                       {"rms_tau_eq": "{:.3g}", "rms_tau_ideal": "{:.3g}", "rms_tau_diff": "{:.3g}",
                        "share": "{:.3f}", "mismatch": "{:.3f}"}))
    s.append("\n(`smc`: its model-based equivalent part, for reference.)\n")
    s.append("\n## Linearised margins of the smooth parts\n\n")
    s.append("Broken at the plant input, one axis at a time (the other two closed), sampled loop at 1 kHz, set "
             "points " + ", ".join(f"({', '.join(f'{v:g}' for v in q)})" for q in orientations) + " rad. Smooth "
             "part: `sign` replaced by `sat` with the same K and phi; the FIS by its least-squares plane over 10 % "
             "of its universes (a min/max FIS has no Jacobian at its rule peaks); the adaptive equivalent "
             "additionally by its centre-rule integrator theta_c' = gamma S. `gm_down` > 0: the loop is only "
             "conditionally stable (integral action on a double integrator) and destabilises if its gain drops by "
             "that factor.\n\n")
    mrows = [{"controller": c, **{k: v for k, v in m.items() if k != "rows"}} for c, m in margins.items()]
    s.append(_md_table(mrows, ["controller", "min_pm", "min_gm_up", "max_gm_down", "max_radius"],
                       {"min_pm": "{:.1f}", "min_gm_up": "{:.3g}", "max_gm_down": "{:.3g}", "max_radius": "{:.5f}"}))
    s.append("\nmin_pm: smallest phase margin (deg) over orientations and axes; max_radius: largest closed-loop "
             "pole modulus (z-plane; uncontrollable adaptive states sit at 1).\n")
    for ctrl, res in lam_results.items():
        s.append(f"\n## Lambda sweep ({ctrl}, starting on the surface: 5 deg error, velocity error -lambda e0, "
                 "nominal plant)\n\n")
        s.append(_md_table([{"lambda": r.case.gains["lam"], **r.metrics, **_sweep_outcome(r.metrics)}
                            for r in res],
                           ["lambda", "simulation", "outcome", "t_conv", "t_ideal", "final_e_deg"],
                           {"t_conv": "{:.4g}", "t_ideal": "{:.4g}", "final_e_deg": "{:.4g}"}))
    s.append("\nt_ideal = ln(10)/lambda: the ideal sliding motion e0 exp(-lambda t) from 5 deg into 0.5 deg. "
             "`simulation`: whether the simulation ran to its end (*finished*) or stopped on a numerical failure. "
             "`outcome`: *converged* (entered the 0.5 deg band and stayed below its initial error) or *unstable* "
             "(diverged, ended above its initial error or never entered the band; `final_e_deg` then says how "
             "far off it ended).\n")
    s.append("\n### What limits lambda\n\n")
    from ..controllers import Envelope

    tau_fis = float(Envelope.default().tau_max(DEFAULT_GAINS["proposed"]["tau_margin"])[0])
    for ctrl, res in lam_results.items():
        lim = lambda_limits(res)
        r0 = res[0]
        if np.isfinite(lim["lam_follow"]):
            follow = (f"follows the ideal sliding time (within 25 %) up to lambda = {lim['lam_follow']:g} "
                      f"(holding the surface from 5 deg there needs Ia lambda^2 e0 = {lim['hold_torque_follow']:.3g} N m)")
        else:
            follow = (f"does not follow the ideal sliding time at any lambda (lambda = {r0.case.gains['lam']:g}: "
                      f"{r0.metrics['t_conv']:.3g} s vs {r0.metrics['t_ideal']:.3g} s ideal)")
        fail = (f"first failure at lambda = {lim['lam_fail']:g} (lambda dt = {lim['lam_fail_dt']:.3g})"
                if np.isfinite(lim["lam_fail"]) else "no failure on the grid")
        s.append(f"- `{ctrl}`: {follow}; fastest at lambda = {lim['lam_fastest']:g}; {fail}.\n")
    s.append(f"\nThe grid stops at lambda dt = {LAMBDA_DT_MAX:g} (lambda = {LAMBDA_DT_MAX / 1e-3:g} at 1 kHz): beyond, "
             "the sampled sliding motion e[k+1] = (1 - lambda dt) e[k] is lost as lambda dt approaches 1-2, which "
             "is the sampling, not the paper's claim. The fixed FIS saturates at tau_max = "
             f"{tau_fis:.3g} N m, so `proposed` cannot hold the surface once Ia lambda^2 e0 exceeds it.\n")
    if sampling:
        s.append("\n**Sampling limit (not the paper's claim; lambda beyond the grid, same runs otherwise):** "
                 + " | ".join(f"`{c}`: {sampling_limit(r)}" for c, r in sampling.items()) + ".\n")
    s.append("\n## Lyapunov check (claim 4) on eq. (43)\n\n")
    s.append("The proof assumes the unfiltered surface S = (qd_dot - qdot) + lambda e, no projection and no "
             "leakage; `proposed-adaptive` uses that S in every block. `proof`: consequent bounds widened so the "
             "projection never acts, runs from 5 deg errors in the 8 sign combinations, samples pooled (a "
             "sliding-mode run is discontinuous: a last-bit difference flips a switching decision, so one run's "
             "sample counts vary with the backend; pooled, they do not decide the verdict); `preset`: the "
             "preset's bounds, one run. `n_cond`: samples where the condition holds; `ci`: 95 % Wilson interval "
             "of `v_fall_cond`.\n\n")
    lrows = [{"run": k, **r.metrics, "ci": f"{r.metrics['v_fall_cond_lo']:.3f}-{r.metrics['v_fall_cond_hi']:.3f}"}
             for k, r in lyap.items()]
    s.append(_md_table(lrows, ["run", "runs", "n", "n_cond", "v_fall_cond", "ci", "vs_fall_cond", "v_fall_all",
                               "vs_fall_all", "rate_agreement", "em_rms", "alpha_median", "v_ratio"],
                       {c: "{:.4g}" for c in ("v_fall_cond", "vs_fall_cond", "v_fall_all",
                                              "vs_fall_all", "rate_agreement", "em_rms", "alpha_median",
                                              "v_ratio")}))
    s.append("\n## Table 2 vs Table 1\n\nThe paper's printed 13x13 lookup (Table 2) against the exact centroid "
             "surface of its own Table 1 rule base:\n\n")
    ea, da, t2a, exa = disc["argmax"]
    s.append(_md_table([
        {"quantity": "largest abs(Table 2 - Table 1)", "value": f"{disc['max_abs']:.4g}",
         "where": f"e = {ea:g}, edot = {da:g} (Table 2: {t2a:g}, Table 1: {exa:.4g})"},
        {"quantity": "RMS difference", "value": f"{disc['rms']:.4g}", "where": "169 printed grid points"},
        {"quantity": "mean abs difference", "value": f"{disc['mean_abs']:.4g}", "where": "169 printed grid points"},
        {"quantity": "Table 2 odd-symmetric", "value": "yes" if disc["odd_symmetric"] else "no",
         "where": f"max abs(T(e, edot) + T(-e, -edot)) = {disc['max_odd_residual']:.4g} "
                  f"(Table 1: {disc['exact_odd_residual']:.2g})"},
        {"quantity": "Table 2 at (0, 0) and at (-1, 6)", "value": f"{disc['t2_at_origin']:g}, {disc['t2_at_(-1,6)']:g}",
         "where": "Table 1 gives Z (0) at both"}], ["quantity", "value", "where"]))
    s.append("\nOutput scale: -85 .. 85.\n")
    if cap is not None:
        s.append("\n## Torque capability and current limits\n\n")
        s.append(f"Default PM layout (assumed), i_max = {cap.i_max} A: capability radius "
                 f"{np.min(cap.radius):.3g} to {np.max(cap.radius):.3g} N m, condition number "
                 f"{np.min(cap.condition):.3g} to {np.max(cap.condition):.3g} over tilts up to "
                 f"{np.degrees(np.max(cap.tilt)):.0f} deg.\n\n")
        s.append("`status` says whether the simulation finished. `tracking` compares the RMS error with the "
                 "circle's radius: *yes* below 10 % of it, *poor* below the radius, *lost* above it.\n\n")
        s.append(_md_table(act_rows, ["controller", "i_max", "status", "tracking", "rms_e_deg", "max_tau"],
                           {"rms_e_deg": "{:.4g}", "max_tau": "{:.3g}"}))
    figs = [(n, c) for n, c in FIGURE_CAPTIONS.items() if cap is not None or n not in ACTUATOR_FIGURES]
    s.append("\n## Figures\n\n" + "".join(f"**{n}** ([png]({n}.png), [svg]({n}.svg)): {c}\n\n![{c}]({n}.png)\n\n"
                                            for n, c in figs))
    return "".join(s)
