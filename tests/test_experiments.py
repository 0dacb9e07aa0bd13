"""Experiments: scenario validation, reproducible tables, verdicts computed from numbers."""
import numpy as np
import pytest

from spherectl.experiments import (
    FIGURES, Case, CaseResult, claim_verdicts, comparison_scenarios, reference_torque, reproduce, run,
    run_table, table_csv,
)
from spherectl.motor import MotorParams


def test_scenario_validation():
    with pytest.raises(ValueError, match="t_start"):
        Case("x", "smc", T=1.0, t_start=2.0)
    with pytest.raises(ValueError, match="noise_fraction"):
        Case("x", "smc", noise_fraction=-0.1)
    with pytest.raises(ValueError, match="actuator"):
        Case("x", "smc", actuator="hydraulic")
    with pytest.raises(ValueError, match="unknown controller"):
        run(Case("x", "lqg", T=0.1, t_start=0.0))


def test_uncertain_scenario_scales_the_plant_not_the_model():
    s = FIGURES["fig2_smc_uncertain_noise"]
    assert s.plant_params.Ia == pytest.approx(1.3 * MotorParams.default().Ia)
    assert s.nominal == MotorParams.default()


def test_reference_torque_is_the_inverse_dynamics_of_the_circle():
    tau = reference_torque(Case("x", "ctc"))
    assert tau.shape == (4000, 3)
    # steady circle: the alpha and beta torques are periodic with zero mean over a period (to discretisation)
    assert np.all(np.abs(tau.mean(0)[:2]) < 1e-3 * np.abs(tau).max())


@pytest.mark.slow
def test_comparison_table_rerun_gives_identical_csv():
    scen = [s.replace(T=0.6, t_start=0.3) for s in comparison_scenarios()][::3]
    a = table_csv(run_table(scen))
    b = table_csv(run_table(scen))
    assert a == b
    assert a.count("\n") == len(scen) + 1 and ",ok," in a


def _fake(name, **m):
    base = {"rms_e_deg": 1.0, "chatter_tv": 1.0, "chatter_hf": 0.1, "status": "ok"}
    ctrl = name.split("/")[0]
    return CaseResult(Case(name, ctrl if ctrl != "lambda" else "proposed"), None, {**base, **m})


def _lam(lams, conv, unstable):
    out = []
    for lam, c, u in zip(lams, conv, unstable):
        r = CaseResult(Case(f"l{lam}", "proposed", gains={"lam": lam}), None,
                           {"t_conv": c, "unstable": u, "status": "ok"})
        out.append(r)
    return out


def _lyap(frac):
    m = {"n": 100, "cond_fraction": 0.5, "v_fall_cond": frac, "vs_fall_cond": frac, "v_fall_all": 0.5,
         "vs_fall_all": 0.5, "rate_agreement": 0.01, "em_rms": 1e-3, "alpha_median": 0.2, "v_ratio": 0.1}
    return {"proof": CaseResult(Case("l", "proposed-adaptive"), None, m)}


def test_verdicts_follow_the_numbers():
    table = [_fake("smc/nominal", chatter_tv=50.0, chatter_hf=0.9), _fake("proposed/nominal", chatter_tv=0.1),
             _fake("smc/uncertain+noise", rms_e_deg=0.5), _fake("proposed/uncertain+noise", rms_e_deg=0.1),
             _fake("proposed-adaptive/uncertain+noise", rms_e_deg=0.2)]
    lam_ok = {"proposed": _lam([1, 10, 100], [2.0, 1.0, np.inf], [False, False, True])}
    v = {c["claim"]: c["verdict"] for c in claim_verdicts(table, lam_ok, _lyap(0.99))}
    assert v == {1: "holds", 2: "holds", 3: "holds", 4: "holds"}
    # flip every piece of evidence
    table[1].metrics["chatter_tv"] = 20.0
    table[3].metrics["rms_e_deg"] = 0.9
    lam_partial = {"proposed": _lam([1, 10, 100, 1000], [2.0, 1.0, 1.5, np.inf], [False, False, False, True])}
    v = {c["claim"]: c["verdict"] for c in claim_verdicts(table, lam_partial, _lyap(0.5))}
    assert v == {1: "does not hold", 2: "partially holds", 3: "partially holds", 4: "does not hold"}
    table[4].metrics["rms_e_deg"] = 0.7
    assert claim_verdicts(table, lam_partial, _lyap(0.5))[1]["verdict"] == "does not hold"
    lam_bad = {"proposed": _lam([1, 10], [1.0, 2.0], [False, False])}
    assert claim_verdicts(table, lam_bad, _lyap(0.5))[2]["verdict"] == "does not hold"
    few = _lyap(0.99)
    few["proof"].metrics.update(n_cond=99, runs=8, v_fall_cond_lo=0.95, v_fall_cond_hi=1.0)
    c4 = claim_verdicts(table, lam_ok, few)[3]
    assert c4["verdict"] == "inconclusive" and "8 runs pooled" in c4["evidence"] and "(99)" in c4["evidence"]
    few["proof"].metrics["n_cond"] = 100
    assert claim_verdicts(table, lam_ok, few)[3]["verdict"] == "holds"


@pytest.mark.slow
def test_reproduce_quick_writes_everything_and_its_csv_reruns_identically(tmp_path):
    res = reproduce(tmp_path, quick=True, log=lambda *a: None, actuator=False)
    for name in ("results.csv", "report.md", "fig1_proposed_nominal.png", "fig2_smc_uncertain_noise.svg",
                 "shaft_path.png", "lambda_sweep_proposed.png", "fis_surface.png", "compare_rms.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    report = (tmp_path / "report.md").read_text()
    for c in res["claims"]:
        assert f"Verdict: {c['verdict']}" in report
    assert "## Provenance" in report and "| largest abs(Table 2 - Table 1) |" in report  # issue 14
    for section in ("## What the fuzzy part does", "## Linearised margins", "### What limits lambda",
                    "on eq. (43)", "assumes the unfiltered surface"):
        assert section in report, section
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    assert {"rms_tau_eq", "rms_tau_ideal", "rms_tau_diff"} <= set(header)
    for c in ("proposed", "proposed-adaptive"):
        row = next(r for r in res["table"] if r["controller"] == c and r["condition"] == "nominal")
        assert np.isfinite(row["rms_tau_eq"]) and row["rms_tau_ideal"] > 0
        assert f"| {c} |" in report[report.index("## Linearised margins"):]
    rerun = table_csv(run_table([s.replace(T=1.0, t_start=0.5) for s in comparison_scenarios()]))
    assert rerun == (tmp_path / "results.csv").read_text()
    # two worker processes: the same files and the same numbers (every task is deterministic)
    par = tmp_path / "jobs2"
    res2 = reproduce(par, quick=True, log=lambda *a: None, actuator=False, jobs=2)
    assert (par / "results.csv").read_text() == (tmp_path / "results.csv").read_text()
    assert sorted(p.name for p in par.iterdir()) == sorted(p.name for p in tmp_path.iterdir() if p.is_file())
    assert [c["verdict"] for c in res2["claims"]] == [c["verdict"] for c in res["claims"]]
    for c, m in res["margins"].items():
        assert (m["min_pm"], m["max_radius"]) == (res2["margins"][c]["min_pm"], res2["margins"][c]["max_radius"])
    assert res2["tuned"] is None


def test_reproduce_and_run_tasks_refuse_bad_arguments(tmp_path):
    from spherectl.experiments.reproduce_tasks import Task, run_tasks

    with pytest.raises(ValueError, match="tuned must be"):
        reproduce(tmp_path, tuned="yes")
    with pytest.raises(ValueError, match="jobs must be a positive int or 'auto'"):
        reproduce(tmp_path, jobs=0)
    with pytest.raises(ValueError, match="jobs must be a positive int"):
        run_tasks([Task("a", abs, (1,))], jobs=1.5)
    with pytest.raises(ValueError, match="task keys must be unique"):
        run_tasks([Task("a", abs, (1,)), Task("a", abs, (2,))])
    assert run_tasks([Task("a", abs, (-1,)), Task("b", abs, (-2,))], jobs=2) == {"a": 1, "b": 2}


def test_on_surface_lambda_sweep_follows_the_ideal_sliding_time(hand_gains):
    """Started on the surface, a sliding controller converges in the ideal time ln(10)/lambda (within 12 %)
    up to lambda = 20. Checked with the hand-set gains: with the tuned ones `proposed-adaptive` reaches the
    band 16 % sooner than pure sliding at lambda = 20 (a faster, not a slower, run)."""
    from spherectl.analysis import signal
    from spherectl.experiments import convergence_evidence, lambda_limits, lambda_scenarios

    for ctrl in ("smc-bl", "proposed-adaptive"):
        res = run_table(lambda_scenarios(ctrl, (5.0, 10.0, 20.0, 40.0), T=0.8))
        for r in res:
            r.metrics.update(convergence_evidence(r))
        S0 = signal(res[0].response, "S")[0]
        assert np.all(np.abs(S0) < 1e-9)  # started on the surface: edot(0) = -lambda e(0)
        conv = [r.metrics["t_conv"] for r in res]
        assert all(a > b for a, b in zip(conv, conv[1:])), (ctrl, conv)  # falls with lambda
        for r in res[:3]:  # ideal sliding e0 exp(-lambda t): ln(10)/lambda into the 0.5 deg band
            lam = r.case.gains["lam"]
            assert r.metrics["t_conv"] == pytest.approx(np.log(10) / lam, rel=0.12), (ctrl, lam)
        assert lambda_limits(res)["lam_follow"] >= 20.0
    # a run still outside the band at the horizon is a failure, not "stable"
    slow = run_table(lambda_scenarios("smc-bl", (2.0,), T=0.5))[0]
    ev = convergence_evidence(slow)
    assert ev["t_conv"] == np.inf and ev["unstable"]


def test_batched_conditions_give_the_same_numbers_as_solo_runs():
    from spherectl.experiments import run_batched

    scen = [s.replace(T=0.5, t_start=0.2) for s in comparison_scenarios() if s.controller == "proposed-adaptive"]
    scen[0] = scen[0].replace(initial_offset_deg=(1.0, 0.0, -1.0))
    scen = [s.replace(initial_offset_deg=(1.0, 0.0, -1.0)) for s in scen]
    solo = run_table(scen, batch=False)
    both = run_table(scen)
    assert table_csv(solo) == table_csv(both)
    from spherectl.analysis import signal

    for a, b in zip(solo, both):  # the batch loop also carries a (zero) disturbance output: compare by name
        for name in ("q", "qdot", "tau", "tau_eq", "S"):
            np.testing.assert_array_equal(signal(a.response, name), signal(b.response, name))
    with pytest.raises(ValueError, match="differ only"):  # another controller
        run_batched([scen[0], scen[1].replace(controller="smc-bl")])
    # numeric gains may differ (each loop is built with its own; stack_loops stacks what they move) ...
    kv = [scen[0], scen[1].replace(gains={"Kv": 0.1})]
    assert table_csv(run_table(kv, batch=False)) == table_csv(run_batched(kv))
    # ... a non-numeric gain (here a structural choice) may not
    p = [s.replace(controller="proposed", T=0.2, t_start=0.1) for s in scen[:2]]
    with pytest.raises(ValueError, match="differ only"):
        run_batched([p[0], p[1].replace(gains={"fis_edot": "filtered"})])
    # a lambda sweep batches too (lam moves surface.lam, surface_f.lam and the FIS scaling k_d together)
    from spherectl.experiments import convergence_evidence, lambda_scenarios

    lam = lambda_scenarios("proposed", (5.0, 40.0, 2560.0), T=0.5, sampling=True)  # 2560: a failing run
    for a, b in zip(run_table(lam, batch=False), run_table(lam)):
        assert convergence_evidence(a) == convergence_evidence(b)
        if a.response is not None:
            np.testing.assert_allclose(signal(a.response, "q"), signal(b.response, "q"), rtol=0, atol=1e-15)


def test_report_text_helpers_leak_no_markup_and_round_gains():
    """report.md (issue 25): builder docstrings without reST, gains at 4 digits, sweep rows that agree."""
    from spherectl.controllers.presets import BUILDERS
    from spherectl.experiments.reproduce import FIGURE_CAPTIONS, _gain_text, _plain_doc, _sweep_outcome

    for name, builder in BUILDERS.items():
        text = _plain_doc(builder.__doc__)
        assert "``" not in text and ":func:" not in text and ":class:" not in text, name
        if "ERRATA" in (builder.__doc__ or ""):
            assert "[ERRATA](../docs/errata.md)" in text, name
    assert _gain_text(52.02890043136) == "52.03" and _gain_text([8.62530961e-05] * 3) == "8.625e-05"
    assert _gain_text([1.0, 2.5, 3.0]) == "[1, 2.5, 3]" and _gain_text("sign") == "sign" and _gain_text(7) == "7"
    # a run that finished but ended 111.5 deg off is 'finished' + 'unstable', never 'ok' beside 'unstable'
    assert _sweep_outcome({"status": "ok", "unstable": True}) == {"simulation": "finished", "outcome": "unstable"}
    assert _sweep_outcome({"status": "ok", "unstable": False})["outcome"] == "converged"
    assert _sweep_outcome({"status": "failed: diverged", "unstable": True})["simulation"].startswith("failed")
    assert all(c.strip().endswith(".") for c in FIGURE_CAPTIONS.values())
