"""The tuner: known optima, budget, determinism (locally and on Dask), infeasible candidates, validation."""
import json

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

import spherectl as sc
from spherectl.data import apply_tuned_gains, load_tuned_gains
from spherectl.tuning import (PENALTY, ITAEObjective, EvalSet, TrackingObjective, evaluate, minimise,
                              population_plan, search_space, training_set, training_sets, tune)

SMALL = training_set(2, T=1.0, t_start=0.5)


def test_minimise_finds_a_quadratic_minimum_within_budget():
    c = np.array([0.3, -1.2, 2.5])
    Hd = np.array([1.0, 10.0, 0.3])
    calls = []

    def f(X):
        calls.append(X.shape[1])
        return (Hd[:, None] * (X - c[:, None]) ** 2).sum(0) + 7.0

    r = minimise(f, [(-5, 5)] * 3, budget=1500, seed=3)
    np.testing.assert_allclose(r.x, c, atol=2e-3)
    assert r.fun == pytest.approx(7.0, abs=1e-5)
    assert sum(calls) <= 1500  # (scipy counts vectorised calls in nfev, so count points here)
    m, gens = population_plan(1500, 3)
    assert calls == [m] * (gens + 1)  # one vectorised call per generation, whole population


def test_population_plan_respects_budget():
    for budget in (10, 11, 99, 1000, 1001):
        for d in (1, 3, 4, 7):
            m, g = population_plan(budget, d)
            assert m >= 5 and g >= 1 and m * (g + 1) <= budget
    with pytest.raises(ValueError, match="budget"):
        population_plan(5, 2)


def _itae_free_response(zeta, w):
    """ITAE of e'' + 2 zeta w e' + w^2 e = 0, e(0) = 1, e'(0) = 0 (closed-form response, numerical quadrature)."""
    if zeta < 1:
        wd = w * np.sqrt(1 - zeta**2)
        e = lambda t: np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))  # noqa: E731
    else:
        s = w * np.sqrt(zeta**2 - 1)
        r1, r2 = -zeta * w + s, -zeta * w - s
        e = lambda t: (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1)  # noqa: E731
    return quad(lambda t: t * abs(e(t)), 0, 40 / w, limit=400)[0]


def test_tuner_finds_itae_optimal_damping_under_ctc(hand_gains):
    """Computed torque with an exact model makes each axis e'' + 2 zeta w e' + w^2 e = 0: tuning zeta for
    ITAE from an initial offset must find the damping that minimises the closed-form ITAE."""
    w = 20.0  # the ctc preset's default omega, kept fixed
    z_star = minimize_scalar(lambda z: _itae_free_response(z, w), bounds=(0.3, 1.5), method="bounded",
                             options={"xatol": 1e-7}).x
    train = EvalSet("itae", ("step", 0.0, 0.0, 0.0), (sc.MotorParams.default(),), (0,), None,
                        T=1.5, t_start=0.0, initial_offset_deg=(3.0, 3.0, 3.0))
    r = tune("ctc", train=train, objective=ITAEObjective(), bounds={"zeta": (0.3, 1.5)}, budget=60, seed=0)
    assert sorted(r.gains) == ["zeta"]
    assert r.gains["zeta"] == pytest.approx(z_star, abs=0.01)  # z_star = 0.752; 1 kHz sampling shifts it < 1e-3
    # the simulated ITAE agrees with the closed form at the optimum (three axes, |e0| = 3 deg)
    assert r.objective == pytest.approx(3 * np.radians(3.0) * _itae_free_response(r.gains["zeta"], w), rel=0.02)


def test_same_seed_same_gains_and_budget_respected():
    a = tune("smc-bl", train=SMALL, budget=24, seed=5)
    b = tune("smc-bl", train=SMALL, budget=24, seed=5)
    assert a.gains == b.gains and a.objective == b.objective and a.history == b.history
    assert a.n_evaluations == len(a.history) <= 24
    assert a.objective == a.history["objective"].min()
    c = tune("smc-bl", train=SMALL, budget=24, seed=6)
    assert c.gains != a.gains
    for k, bnd in a.space.items():
        assert bnd.lo <= a.gains[k] <= bnd.hi
    prov = a.provenance()
    assert prov["budget"] == 24 and prov["seed"] == 5 and prov["version"] == sc.__version__
    json.dumps(prov)


def test_same_gains_on_dask():
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        d = tune("sta", train=SMALL, budget=20, seed=2, client=client)
    local = tune("sta", train=SMALL, budget=20, seed=2)
    assert d.gains == local.gains and d.history == local.history


def test_failed_runs_make_candidates_infeasible():
    # omega dt = 3 is beyond the sampled loop's stability limit: the run diverges and is stopped
    m = evaluate("ctc", [{"omega": 20.0}, {"omega": 3000.0}], SMALL)
    assert m["ok"][0].all() and not m["ok"][1].any()
    j = TrackingObjective()(m)
    assert np.isfinite(j).all() and j[1] == PENALTY and j[0] < 1.0


def test_progress_callback_and_validation():
    seen = []
    tune("ctc", train=SMALL, budget=12, seed=0, bounds={"zeta": (0.5, 1.0)},
         progress=lambda g, n, best: seen.append((g, n, best)))
    assert [s[0] for s in seen] == list(range(1, len(seen) + 1)) and seen[-1][1] == len(seen)
    with pytest.raises(ValueError, match="does not have"):
        tune("ctc", bounds={"K": (0, 1)}, budget=12)
    with pytest.raises(ValueError, match="unknown preset"):
        tune("nope", budget=12)
    with pytest.raises(ValueError, match="seed"):
        tune("ctc", seed=-1, budget=12)
    with pytest.raises(TypeError, match="train"):
        tune("ctc", train=[1, 2], budget=12)
    with pytest.raises(ValueError, match="lo > 0"):
        search_space("ctc", {"zeta": (0.0, 1.0, "log")})
    with pytest.raises(ValueError, match="lo < hi"):
        search_space("ctc", {"zeta": (1.0, 0.5)})


def test_default_bounds_name_existing_gains_and_are_of_equal_kind():
    """Issue 20: every preset's bounds are read off the same envelope in the same way."""
    from spherectl.tuning import PRESET_BOUNDS
    from spherectl.tuning.space import FUZZY_PRESETS, RESIDUAL_SHARE

    env = sc.Envelope.default()
    for preset, space in PRESET_BOUNDS.items():
        search_space(preset)  # every bounded gain exists
    lams = {(b.lo, b.hi, b.log) for p, sp in PRESET_BOUNDS.items() for k, b in sp.items() if k == "lam"}
    kvs = {(b.lo, b.hi, b.log) for p, sp in PRESET_BOUNDS.items() for k, b in sp.items() if k == "Kv"}
    margins = {(b.lo, b.hi) for p, sp in PRESET_BOUNDS.items() for k, b in sp.items() if k == "tau_margin"}
    assert len(lams) == 1 and len(kvs) == 1 and len(margins) == 1  # one lam / Kv / FIS-edge bound for all
    assert next(iter(lams))[1] * 1e-3 <= 0.2  # lam dt <= 0.2 at 1 kHz
    # model-based switching: the floor is the envelope's model error (brute-forced in test_envelope)
    for p in ("smc", "smc-bl"):
        assert PRESET_BOUNDS[p]["K"].lo == pytest.approx(env.uncertainty_bound().max())
    # fuzzy presets: the switching amplitude is capped, so that the fuzzy part carries the torque
    cap = RESIDUAL_SHARE * env.torque_bound().max()
    assert PRESET_BOUNDS["proposed"]["K"].hi == pytest.approx(cap)
    assert PRESET_BOUNDS["proposed-adaptive"]["K0"].hi == pytest.approx(cap)
    assert all("tau_margin" in PRESET_BOUNDS[p] for p in FUZZY_PRESETS)


def test_tuned_gains_loader(tmp_path):
    d = {"smc": {"lam": 20.0, "K": 0.004}, "ctc": {"omega": 20.0, "zeta": 1.0}}
    doc = {"provenance": {}, "presets": {"smc": {"gains": {"K": 0.002}, "status": "final"},
                                         "ctc": {"gains": {"zeta": 0.7}, "status": "provisional"}}}
    apply_tuned_gains(d, doc)
    assert d == {"smc": {"lam": 20.0, "K": 0.002}, "ctc": {"omega": 20.0, "zeta": 1.0}}
    apply_tuned_gains(d, doc, include_provisional=True)
    assert d["ctc"]["zeta"] == 0.7
    with pytest.raises(ValueError, match="unknown preset"):
        apply_tuned_gains(d, {"presets": {"xx": {"gains": {}, "status": "final"}}})
    with pytest.raises(ValueError, match="not gains"):
        apply_tuned_gains(d, {"presets": {"smc": {"gains": {"zeta": 1}, "status": "final"}}})
    p = tmp_path / "g.json"
    p.write_text(json.dumps(doc))
    assert load_tuned_gains(p) == doc
    p.write_text("{")
    with pytest.raises(ValueError, match="JSON"):
        load_tuned_gains(p)


def test_shipped_gains_file_is_consistent_with_presets():
    from spherectl.controllers.presets import DEFAULT_GAINS, HAND_GAINS

    doc = load_tuned_gains()
    for preset, entry in doc["presets"].items():
        assert set(entry["gains"]) <= set(DEFAULT_GAINS[preset])
        expect = entry["gains"] if entry["status"] == "final" else {k: HAND_GAINS[preset][k] for k in entry["gains"]}
        assert {k: DEFAULT_GAINS[preset][k] for k in entry["gains"]} == expect
        assert {"budget", "seed", "objective", "version"} <= set(entry["provenance"])


def test_gains_source():
    from spherectl.data import gains_source

    doc = {"presets": {"smc": {"gains": {"K": 0.002}, "status": "final", "provenance": {"budget": 7}},
                       "ctc": {"gains": {"zeta": 0.7}, "status": "provisional", "provenance": {"budget": 3}}}}
    assert gains_source("smc", doc) == {"source": "tuned", "budget": 7}
    assert gains_source("ctc", doc) == {"source": "hand-set", "provisional": {"budget": 3}}
    assert gains_source("pid", doc) == {"source": "hand-set"}
    with pytest.raises(TypeError, match="budget"):
        tune("ctc", budget=100.0)


def test_at_bound_flags_gains_on_the_edge():
    from spherectl.tuning import Bound, TuneResult

    r = TuneResult("x", {"a": 1.0, "b": 0.5, "c": 99.0}, 0.0, None, SMALL,
                   {"a": Bound(1.0, 100.0, True), "b": Bound(0.0, 1.0), "c": Bound(1.0, 100.0, True)}, 10, 0, 10, "")
    assert r.at_bound() == {"a": "lower", "c": "upper"}  # log10(99) is 0.2 % of the log interval below 2


def test_heldout_sets_do_not_overlap_training():
    from spherectl.tuning import heldout_sets

    tr = training_set()
    nom = sc.MotorParams.default()
    assert len(tr) == 8 and tr.T == 8.0 and tr.reference == ("circle", 20.0, 4.0)
    ratios = np.array([[p.Ia / nom.Ia, p.Ip / nom.Ip] for p in tr.params])
    assert ((ratios >= 0.7) & (ratios <= 1.3)).all() and np.ptp(ratios) > 0.2  # +-30 %, actually spread
    held = heldout_sets()
    assert set(held) == {"seeds", "inertia-outside", "com-gravity", "circle-30deg-3s", "step", "offset"}
    sets = training_sets()
    assert list(sets) == ["train", "train-offset"] and sets["train"].describe() == tr.describe()
    off = sets["train-offset"]
    assert len(off) == 4 and off.initial_offset_deg == (10.0, -10.0, 10.0) and off.reference == tr.reference
    assert held["offset"].initial_offset_deg != off.initial_offset_deg
    assert max(abs(v) for v in held["offset"].initial_offset_deg) > max(abs(v) for v in off.initial_offset_deg)
    train_seeds = set(tr.seeds) | set(off.seeds)
    assert not set(tr.seeds) & set(off.seeds)
    assert not {p.Ia for p in off.params} & ({p.Ia for p in tr.params} | {p.Ia for s in held.values()
                                                                           for p in s.params})
    for s in held.values():
        assert not train_seeds & set(s.seeds), s.name
        assert np.allclose(s.noise_power, tr.noise_power)  # same absolute noise level
    out = np.array([p.Ia / nom.Ia for p in held["inertia-outside"].params])
    assert ((out < 0.7) | (out > 1.3)).all()
    assert all(p.mgl > 0 for p in held["com-gravity"].params) and all(p.mgl == 0 for p in tr.params)
    assert held["circle-30deg-3s"].reference == ("circle", 30.0, 3.0) and held["step"].reference[0] == "step"
    train_ia = {p.Ia for p in tr.params}
    assert not train_ia & {p.Ia for p in held["seeds"].params}


def test_tuning_on_several_sets_pools_their_scenarios():
    """tune() on {train, train-offset}: the objective of the best gains is the objective of the pooled metrics,
    computed here from one evaluate() per set (independent of the merged batch), and an offset set really
    starts off the reference (its error is larger)."""
    from spherectl.tuning import evaluate_pooled

    sets = training_sets(2, T=1.0, t_start=0.5, n_offset=1)
    r = tune("smc-bl", train=sets, budget=12, seed=0)
    parts = [evaluate("smc-bl", [r.gains], s) for s in sets.values()]
    pooled = {k: np.concatenate([p[k] for p in parts], axis=1) for k in parts[0]}
    from spherectl.tuning import RobustObjective

    assert RobustObjective()(pooled)[0] == pytest.approx(r.objective, rel=1e-12)  # the tuner's default objective
    got = evaluate_pooled("smc-bl", [r.gains], sets)
    np.testing.assert_array_equal(got["e_rms_total"], pooled["e_rms_total"])
    # the offset scenario starts 10 deg off on every axis (|e(0)| = 17.3 deg), the others on the reference
    import dataclasses

    whole = {k: dataclasses.replace(s, t_start=0.0) for k, s in sets.items()}
    e0 = [evaluate("smc-bl", [r.gains], s)["e_max_total"][0] for s in whole.values()]
    assert np.all(e0[0] < np.radians(1.0)) and np.all(e0[1] >= np.radians(np.sqrt(3) * 10.0) * (1 - 1e-9))


# With the envelope's output edge the hand-set scaling was 4.3x too stiff for 1 kHz (a pole at z = -1.80 at
# beta = 0.9 rad); the presets now cap the FIS's stiffness and damping at what the sample time holds on the
# envelope's smallest inertia, and the tuner's design rule asks these margins of every candidate of every
# preset but sta (issue 20; before, smc-bl's boundary layer K / phi out-damped the sampled inertia: z = 2.2).
@pytest.mark.parametrize("name", ["smc", "smc-bl", "pid", "ctc", "proposed", "proposed-adaptive", "proposed-sta"])
def test_shipped_presets_smooth_parts_have_sane_margins(name):
    # every preset the tuner's design rule takes margins of (all but sta: |S|^(1/2) has no linearisation)
    from spherectl.analysis.linear import preset_margins

    m = preset_margins(name)   # the shipped (tuned) defaults
    assert m["min_pm"] > 45.0 and m["min_gm_up"] > 2.0
    assert m["max_radius"] <= 1.0 + 1e-9  # no unstable closed-loop pole at any default orientation


# Issue 20's done-when, on the shipped (tuned) gains: held-out families and plant corners training never used.
@pytest.mark.slow
@pytest.mark.parametrize("name", ["smc", "smc-bl", "pid", "ctc", "sta", "proposed", "proposed-adaptive",
                                  "proposed-sta"])
def test_shipped_gains_hold_every_heldout_and_transfer_run(name):
    from spherectl.tuning import evaluate_sets, lost_reference
    from spherectl.tuning.families import family_heldout_sets, transfer_sets

    sets = {**family_heldout_sets(), **transfer_sets()}
    res = evaluate_sets(name, [{}], sets)
    assert sum(len(s) for s in sets.values()) == 174
    lost = {k: np.flatnonzero(lost_reference(m)[0]).tolist() for k, m in res.items() if lost_reference(m).any()}
    assert lost == {}


@pytest.mark.slow
@pytest.mark.parametrize("name, lo, hi, mismatch", [("proposed-adaptive", 0.95, 1.05, 0.05),
                                                    ("proposed", 0.7, np.inf, np.inf),
                                                    ("proposed-sta", 0.7, np.inf, np.inf)])
def test_fuzzy_part_carries_the_needed_torque_on_every_clean_heldout_run(name, lo, hi, mismatch):
    """needed torque: the true plant's inverse dynamics along the trajectory it moved (Newton: on a clean run
    it is the applied torque, tests/test_envelope.py); share = RMS(tau_eq) / RMS(needed)."""
    from spherectl.tuning.compare import torque_shares_on
    from spherectl.tuning.families import HELDOUT_FAMILIES, family_heldout_sets

    clean = {k: v for k, v in family_heldout_sets().items() if "-clean-" in k}
    assert {v.family for v in clean.values()} == set(HELDOUT_FAMILIES)
    sh = torque_shares_on(name, {}, clean)
    share = np.concatenate([v["share"] for v in sh.values()])
    mm = np.concatenate([v["mismatch"] for v in sh.values()])
    assert share.size == 81 and np.all(np.isfinite(share))
    assert share.min() >= lo and share.max() <= hi and mm.max() <= mismatch, (share.min(), share.max(), mm.max())


def test_design_rule_linearises_only_the_builtin_presets(monkeypatch):
    import spherectl.analysis.linear as lin
    from spherectl.tuning.space import MARGIN_PRESETS, NO_MARGIN_PRESETS, design_rule

    calls = []
    monkeypatch.setattr(lin, "preset_margins", lambda name, **kw: calls.append(name) or
                        {"min_pm": 10.0, "min_gm_up": 1.0, "max_radius": 2.0})
    assert design_rule("my-own-preset", {"K": 1.0}) and calls == []      # a registered preset: not guessed at
    assert design_rule("sta", {}) and calls == []                        # no linearisation of |S|^(1/2)
    assert not design_rule("smc-bl", {}) and calls == ["smc-bl"]         # bad margins refuse the candidate
    assert "sta" in NO_MARGIN_PRESETS and "sta" not in MARGIN_PRESETS
