"""The realistic condition in the experiments (issue 21): metrics, restated claims, scenario and tuner hooks."""
import numpy as np
import pytest

import spherectl as sc
from spherectl.experiments import realistic as R
from spherectl.experiments.scenario import Case, build_loop

DT = 1e-3


def _row(ctrl, cond, hw, rms, tv, hf):
    return {"controller": ctrl, "condition": cond, "hardware": hw, "status": "ok", "rms_e_deg": rms, "chatter_tv": tv,
            "chatter_hf": hf, "i_peak": 0.1, "i_rms": 0.01, "v_sat_frac": 0.0}


def test_claims_restated_from_the_realistic_rows_and_changes_flagged():
    rows = [_row("smc", "nominal", "realistic", 0.7, 10.0, 0.96), _row("proposed", "nominal", "realistic", 0.1, 29.0, 0.7),
            _row("smc", "uncertain+noise", "realistic", 1.2, 9.0, 0.9),
            _row("proposed", "uncertain+noise", "realistic", 0.13, 30.0, 0.6),
            _row("proposed-adaptive", "uncertain+noise", "realistic", 2.0, 5.0, 0.2),
            _row("smc", "nominal", "ideal", 0.003, 6.0, 0.98)]
    ideal = [{"claim": 1, "verdict": "holds"}, {"claim": 2, "verdict": "holds"}, {"claim": 3, "verdict": "holds"}]
    out = {c["claim"]: c for c in R.claims_under_realistic(rows, ideal)}
    # claim 1: SMC TV 10 < 10 x 29 -> does not hold (changed); claim 2: 0.13 < 1.2 but 2.0 > 1.2 -> partially
    assert out[1]["realistic"] == "does not hold" and out[1]["changed"] is True
    assert out[2]["realistic"] == "partially holds" and out[2]["changed"] is True
    assert out[3]["realistic"] == "not re-run" and out[3]["changed"] is None
    md = R.realistic_markdown(rows, None, list(out.values()))
    assert "| 1 | holds | does not hold | **yes** |" in md


def test_hardware_metrics_use_the_true_error_and_the_coil_signals():
    s = Case("smc-bl/nominal", "smc-bl", T=0.06, t_start=0.02)
    loop = build_loop(s, disturbance=True, hardware=sc.hardware.realistic(DT))
    assert [b.name for b in loop.syslist if b.name in ("drive", "actuator")] == ["drive"]
    prev = sc.set_backend("numpy")
    try:
        r = sc.simulate(loop, s.T, method="fused")
    finally:
        sc.set_backend(prev)
    m = R.hardware_metrics(r, s.t_start)
    lab = r.output_labels
    w = r.time >= s.t_start
    e = np.array([r.outputs[lab.index(f"qd[{i}]")] - r.outputs[lab.index(f"q[{i}]")] for i in range(3)])[:, w]
    rms = np.sqrt(np.trapz(np.sum(np.degrees(e) ** 2, 0), r.time[w]) / (r.time[w][-1] - r.time[w][0]))
    assert m["rms_e_deg"] == pytest.approx(rms, rel=0.05)   # the true error, not the measured e
    cur = np.array([r.outputs[lab.index(f"i[{j}]")] for j in range(24)])[:, w]
    assert m["i_peak"] == np.abs(cur).max() and m["i_peak"] > 0
    assert m["i_rms"] == pytest.approx(np.sqrt(np.mean(cur ** 2)))
    assert 0.0 <= m["v_sat_frac"] <= 1.0
    csv = R.realistic_csv([{"controller": "smc-bl", "condition": "nominal", "hardware": "realistic",
                            "status": "ok", **m}])
    assert csv.splitlines()[0] == ",".join(R.REALISTIC_COLUMNS)


def test_build_loop_refuses_a_drive_with_the_coil_actuator():
    s = Case("x", "smc-bl", actuator="coils")
    with pytest.raises(ValueError, match="replaces the actuator"):
        build_loop(s, hardware=sc.hardware.realistic(DT))
    loop = build_loop(s, hardware=sc.hardware.realistic(DT, drive=False))   # sensing only: keeps the coils
    assert "allocator" in [b.name for b in loop.syslist]


def test_tuner_training_sets_can_include_the_realistic_condition():
    from spherectl.tuning import EvalSet, training_sets
    from spherectl.tuning.scenarios import _merge_key, build_loop as tune_loop

    sets = training_sets(2, T=0.5, t_start=0.2, n_offset=0, realistic=True)
    assert list(sets) == ["train", "train-realistic"]
    real = sets["train-realistic"]
    assert real.hardware == {} and real.params == sets["train"].params
    assert _merge_key(real) != _merge_key(sets["train"])              # never merged into one batch
    names = [b.name for b in tune_loop("smc-bl", {}, real).syslist]
    assert {"sensor", "estimator", "delay", "drive"} <= set(names) and "actuator" not in names
    assert "hardware" not in sets["train"].describe()                 # ideal sets describe themselves as before
    with pytest.raises(TypeError, match="hardware must be None or a dict"):
        EvalSet("bad", ("circle", 20.0, 4.0), real.params, real.seeds, hardware="realistic")


@pytest.mark.slow
def test_judge_runs_every_row():
    rows = R.judge(["smc"], T=0.3, t_start=0.1)
    assert [(r["condition"], r["hardware"]) for r in rows] == [
        ("nominal", "ideal"), ("uncertain+noise", "ideal"), ("nominal", "realistic"), ("uncertain+noise", "realistic")]
    assert all(r["status"] == "ok" for r in rows)
    assert np.isnan(rows[0]["i_peak"]) and rows[2]["i_peak"] > 0


def test_robustness_figure_draws_the_given_numbers():
    import matplotlib

    matplotlib.use("Agg")
    row = lambda v: {"rms_e_deg": v}  # noqa: E731
    curves = {"bits": [(8, row(1.0)), (14, row(0.02))], "delay": [(0, row(0.017)), (3, row(0.027))],
              "estimator": [("difference", row(0.02)), ("levant", row(0.026)), ("kalman", row(0.018))]}
    fig = R.plot_robustness(curves)
    ax = fig.axes
    assert len(ax) == 3
    assert ax[0].lines[0].get_ydata().tolist() == [1.0, 0.02]
    assert [p.get_height() for p in ax[2].patches] == [0.02, 0.026, 0.018]
    assert ax[1].get_ylim()[0] == 0


def test_runs_off_the_reference_start_the_sensor_and_estimator_on_the_plant():
    from spherectl.experiments.paper import lambda_scenarios
    from spherectl.experiments.scenario import initial_plant_state

    cases = lambda_scenarios("smc-bl", (20.0,), T=0.05)
    x0 = initial_plant_state(cases[0])["motor"]
    resp = R.run_hardware(cases, {}, responses=True)[0]
    q_meas, v_est = R.M.signal(resp, "q_meas"), R.M.signal(resp, "qdot_est")
    # the first reading is the plant's start (within the 14-bit quantiser's half step and 4 sigma of the
    # 0.1 mrad read-out noise), the first velocity estimate its velocity, not the reference's
    assert np.max(np.abs(q_meas[0] - x0[:3])) < np.pi / 2 ** 14 + 4e-4
    assert np.max(np.abs(v_est[0] - x0[3:])) < 0.05 * np.max(np.abs(x0[3:]))
    st = R.hardware_start_states(build_loop(cases[0], disturbance=True, hardware=sc.hardware.realistic(1e-3)),
                                 x0[None, :])
    np.testing.assert_array_equal(st["x0.estimator"], np.r_[x0[:3], x0[3:]][None, :])


def test_claim3_is_restated_under_realistic_from_its_lambda_sweeps():
    from spherectl.experiments.paper import claim3_verdict
    from spherectl.experiments.scenario import CaseResult

    mk = lambda lam, t, u: CaseResult(Case(f"l/{lam}", "smc-bl", gains={"lam": lam}), None,  # noqa: E731
                                      {"t_conv": t, "unstable": u})
    lr = {"smc-bl": [mk(2.0, 1.0, False), mk(20.0, 0.1, False), mk(160.0, float("inf"), True)]}
    assert claim3_verdict(lr)[0] == "holds"
    rows = [{"controller": c, "condition": k, "hardware": "realistic", "chatter_tv": 1.0, "chatter_hf": 0.9,
             "rms_e_deg": 0.1} for c in ("smc", "proposed", "proposed-adaptive") for k in ("nominal", "uncertain+noise")]
    claims = [{"claim": k, "verdict": "does not hold"} for k in (1, 2, 3, 4)]
    out = {c["claim"]: c for c in R.claims_under_realistic(rows, claims, lr)}
    assert out[3]["realistic"] == "holds" and out[3]["changed"] is True
    assert out[4]["realistic"] == "not re-run"


def test_claim4_is_restated_under_realistic_by_the_ideal_rule():
    # one rule (paper.claim4_verdict) for both loops: >= 95 % of V falls where the condition holds, given
    # at least LYAPUNOV_MIN_SAMPLES of them; fewer samples are inconclusive
    from spherectl.experiments.paper import LYAPUNOV_MIN_SAMPLES, claim4_verdict
    from spherectl.experiments.scenario import CaseResult

    def lyap(fall, n_cond):
        m = {"runs": 8, "n": 16000, "n_cond": n_cond, "cond_fraction": n_cond / 16000, "v_fall_cond": fall,
             "v_fall_cond_lo": fall - 0.05, "v_fall_cond_hi": fall + 0.05, "vs_fall_cond": fall, "v_fall_all": 0.5,
             "vs_fall_all": 0.5, "rate_agreement": 0.1, "em_rms": 0.01, "alpha_median": 1.0, "v_ratio": 0.5}
        return {"proof": CaseResult(Case("lyapunov/proposed-adaptive/proof", "proposed-adaptive"), None, m)}

    assert claim4_verdict(lyap(0.96, 500))[0] == "holds"
    assert claim4_verdict(lyap(0.94, 500))[0] == "does not hold"
    assert claim4_verdict(lyap(0.99, LYAPUNOV_MIN_SAMPLES - 1))[0] == "inconclusive"
    rows = [{"controller": c, "condition": k, "hardware": "realistic", "chatter_tv": 1.0, "chatter_hf": 0.9,
             "rms_e_deg": 0.1} for c in ("smc", "proposed", "proposed-adaptive") for k in ("nominal", "uncertain+noise")]
    claims = [{"claim": k, "verdict": "does not hold"} for k in (1, 2, 3, 4)]
    out = {c["claim"]: c for c in R.claims_under_realistic(rows, claims, None, lyap(0.97, 300))}
    assert out[4]["realistic"] == "holds" and out[4]["changed"] is True
    assert "true surface" in out[4]["evidence"] and "8 runs pooled" in out[4]["evidence"]


def test_lyapunov_terms_under_realistic_use_the_plant_s_true_surface_and_received_torque():
    # the controller's S is built from the measured q and the estimated qdot; the Lyapunov argument's S is
    # the plant's: qd_dot - qdot + lam (qd - q), recomputed here from the plant's states and the reference
    from spherectl.experiments.lyapunov import _trajectory
    from spherectl.experiments.paper import lyapunov_scenario
    from spherectl.experiments.scenario import CaseResult

    case = lyapunov_scenario(T=0.05)
    resp = R.run_hardware([case], {}, responses=True)[0]
    tr = _trajectory(CaseResult(case, resp, {}))
    lam = case.gains.get("lam", sc.controllers.DEFAULT_GAINS["proposed-adaptive"]["lam"])
    q, qd, qdot = (R.M.signal(resp, k) for k in ("q", "qd", "qdot"))  # the plant's outputs, the reference
    S_true = R.M.signal(resp, "qd_dot") - qdot + lam * (qd - q)
    np.testing.assert_allclose(tr["S"], S_true, rtol=0, atol=1e-15)
    S_ctrl = R.M.signal(resp, "S")
    assert np.max(np.abs(S_ctrl - S_true)) > 1e-6  # the sensor and estimator are in the loop
    # the switching part is taken against the torque the drive delivers, not the controller's command
    np.testing.assert_allclose(tr["tau_sw"], R.M.signal(resp, "tau") - R.M.signal(resp, "tau_eq"), atol=0)
    assert np.max(np.abs(R.M.signal(resp, "tau") - R.M.signal(resp, "tau_cmd"))) > 0
