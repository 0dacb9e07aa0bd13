"""Hypothesis over presets, loops, simulate, run_batch and the CLI: right answer or a clear refusal.

Issue 12, "Done when". Horizons are a few samples (dt = 1 ms) so the suite stays fast.
Every listed case of issue 12 is asserted.
"""
import warnings

import control
import numpy as np
import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st

import spherectl as sc
from spherectl.cli import main
from spherectl.controllers.presets import DEFAULT_GAINS

from _refusal import FAST, SLOW, any_floats, assert_finite, junk, outcome, vec3

DT = 1e-3
T_SHORT = 0.004
PRESETS = sorted(DEFAULT_GAINS)
REF = sc.references.circle(0.3, 4.0, dt=DT)
PLANT = sc.spherical_motor(dt=DT)


def loop_of(name, **gains):
    return sc.closed_loop(PLANT, REF, sc.controller(name, dt=DT, **gains))


LOOPS = {name: loop_of(name) for name in ("pid", "smc-bl", "proposed")}


def finite_response(resp):
    assert_finite(resp.outputs, resp.states)


# ---------------------------------------------------------------- presets

SCALAR_GAINS = sorted({(n, k) for n, g in DEFAULT_GAINS.items() for k, v in g.items()
                       if isinstance(v, (int, float)) and not isinstance(v, bool)})


def check_preset_gain(name, key, value):
    c, exc = outcome(lambda: sc.controller(name, dt=DT, **{key: value}), (key,))
    if exc is None:
        assert isinstance(c, sc.Controller)


#: Refused today under another name or with a raw error, in files being rewritten by the presets engineer:
#: ctc omega/zeta reported as kd/kp (and omega=[] -> TypeError from **), proposed Ks reported as K,
#: proposed-adaptive with huge gains -> numpy overflow RuntimeWarning in adaptive.py.
KNOWN_MISNAMED = [("ctc", "omega"), ("ctc", "zeta")] + \
    [g for g in SCALAR_GAINS if g[0] == "proposed-adaptive"]


@FAST
@given(which=st.sampled_from([g for g in SCALAR_GAINS if g not in KNOWN_MISNAMED]), value=st.one_of(vec3, junk))
def test_preset_gain_valid_or_refused_naming_it(which, value):
    check_preset_gain(*which, value)


@FAST
@given(which=st.sampled_from(KNOWN_MISNAMED), value=st.one_of(vec3, junk))
@example(which=("ctc", "omega"), value=-1.0)
def test_known_misnamed_gains_valid_or_refused_naming_it(which, value):
    check_preset_gain(*which, value)


@SLOW
@given(which=st.sampled_from(SCALAR_GAINS), scale=st.floats(0.5, 2.0))
def test_preset_with_moderate_gains_simulates_finitely(which, scale):
    name, key = which
    base = DEFAULT_GAINS[name][key]
    value = type(base)(base * scale) if isinstance(base, float) else base
    c, exc = outcome(lambda: sc.controller(name, dt=DT, **{key: value}), (key,))
    if exc is None:
        finite_response(sc.simulate(sc.closed_loop(PLANT, REF, c), T_SHORT))


@FAST
@given(name=st.one_of(junk, st.lists(st.sampled_from(PRESETS), min_size=1, max_size=2)))
def test_preset_name_refused_clearly(name):
    outcome(lambda: sc.controller(name, dt=DT), ("name", "preset"))


# ---------------------------------------------------------------- loops

POOL = {"plant": PLANT, "ref": REF, "ctrl": sc.controller("pid", dt=DT), "cont_plant": sc.spherical_motor(),
        "str": "x", "none": None, "num": 1.0, "dist_plant": sc.spherical_motor(dt=DT, disturbance=True),
        "noise": sc.signals.band_limited_white_noise(1e-9, 0.01, dt=DT), "act": sc.controllers.torque_saturation(dt=DT)}


@FAST
@given(plant=st.sampled_from(sorted(POOL)), reference=st.sampled_from(sorted(POOL)),
       controller=st.sampled_from(sorted(POOL)), disturbance=st.sampled_from(["none", "noise", "str"]),
       dt=st.one_of(st.none(), st.just(DT), junk))
@example(plant="plant", reference="ref", controller="ctrl", disturbance="none", dt=None)
def test_closed_loop_valid_or_refused(plant, reference, controller, disturbance, dt):
    L, exc = outcome(lambda: sc.closed_loop(POOL[plant], POOL[reference], POOL[controller],
                                            disturbance=POOL[disturbance], dt=dt),
                     ("plant", "reference", "controller", "disturbance", "dt", "block", "input", "signal"))
    if exc is None:
        assert sc.check_loop(L) is L
        finite_response(sc.simulate(L, T_SHORT))


BLOCKS = [REF, *sc.controller("smc-bl", dt=DT).blocks, sc.controllers.torque_saturation(dt=DT), PLANT]


@FAST
@given(keep=st.lists(st.booleans(), min_size=len(BLOCKS), max_size=len(BLOCKS)))
@example(keep=[True] * len(BLOCKS))
def test_raw_interconnect_subsets_pass_check_loop_only_when_complete(keep):
    blocks = [b for b, k in zip(BLOCKS, keep) if k]
    assume(blocks)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            raw = control.interconnect(blocks, inplist=[], outlist=list(blocks[-1].output_labels), dt=DT)
        except Exception:  # python-control refusing a user's own interconnect is not spherectl's business
            assume(False)
    L, exc = outcome(lambda: sc.check_loop(raw), ("block", "input"))
    produced = {lab for b in blocks for lab in b.output_labels}  # implicit interconnection: by signal name
    assert (exc is None) == all(lab in produced for b in blocks for lab in b.input_labels)
    if exc is None:
        finite_response(sc.simulate(L, T_SHORT))


# ---------------------------------------------------------------- simulate

def long_horizon(T):
    """A valid but long horizon (too slow for the suite; 1e13 is the engine's MemoryError case)."""
    try:
        return 0.05 < float(T) <= float("inf") and not isinstance(T, (bool, str))
    except (TypeError, ValueError, OverflowError):
        return isinstance(T, int) and T > 0

@FAST
@given(T=st.one_of(st.floats(0.001, 0.01), any_floats, st.integers(-10**20, 10**20), st.text(max_size=3), st.none(),
                   st.booleans(), st.complex_numbers(max_magnitude=10)), loop=st.sampled_from(sorted(LOOPS)))
def test_simulate_horizon_right_answer_or_refusal(T, loop):
    assume(not long_horizon(T))
    resp, exc = outcome(lambda: sc.simulate(LOOPS[loop], T), ("T", "horizon"))
    if exc is None:
        finite_response(resp)
        assert abs(resp.time[-1] - float(T)) <= 1e-9 * float(T) and resp.time[0] == 0.0  # ends at T (issue 24)


@pytest.mark.parametrize("T", [1e13, 1e300])
def test_simulate_huge_horizon_is_refused(T):
    _, exc = outcome(lambda: sc.simulate(LOOPS["pid"], T), ("T", "horizon"))
    assert exc is not None


@FAST
@given(x0=st.one_of(junk, st.lists(any_floats, min_size=1, max_size=30)))
def test_simulate_x0_right_answer_or_refusal(x0):
    resp, exc = outcome(lambda: sc.simulate(LOOPS["pid"], T_SHORT, x0=x0), ("x0",))
    if exc is None:
        finite_response(resp)


@SLOW
@given(K=st.floats(1e2, 1e6))
@example(K=1e3)
def test_diverging_loop_is_reported_not_nan(K):
    resp, exc = outcome(lambda: sc.simulate(loop_of("smc", K=K), 0.05))
    if exc is None:
        finite_response(resp)
    else:
        assert isinstance(exc, getattr(sc, "SimulationError", ()))


@FAST
@given(step=st.floats(1.1e-3, 3e-3))
def test_off_grid_time_array_is_refused(step):
    _, exc = outcome(lambda: sc.simulate(LOOPS["pid"], np.arange(0, 0.01, step)), ("dt", "grid", "T"))
    assert exc is not None, "a time array off the dt grid was accepted"


# ---------------------------------------------------------------- run_batch

@SLOW
@given(K=st.lists(st.floats(1e-4, 1e-2), min_size=1, max_size=3), lam=st.floats(5.0, 40.0))
def test_run_batch_valid_values_give_finite_metrics(K, lam):
    n = len(K)
    res = sc.run_batch(LOOPS["smc-bl"], 0.01, {"switching.K": np.array(K), "surface.lam+equivalent.kd": np.full(n, lam)})
    assert list(res.status) == ["ok"] * n
    for k, v in res.metrics.items():
        assert_finite(v)


@SLOW
@given(K=st.lists(any_floats, min_size=1, max_size=3))
@example(K=[-1.0])
@example(K=[np.nan])
def test_run_batch_bad_values_refused_naming_the_key(K):
    res, exc = outcome(lambda: sc.run_batch(LOOPS["smc-bl"], 0.01, {"switching.K": np.array(K)}), ("switching.K", "K"))
    if exc is None:
        ok = res.status == "ok"
        assert np.all(np.asarray(K)[ok] >= 0) and np.all(np.isfinite(np.asarray(K)[ok]))


@FAST
@given(n=junk)
def test_run_batch_n_refused_clearly(n):
    assume(not (isinstance(n, int) and not isinstance(n, bool) and n >= 1))  # valid counts run (other tests)
    res, exc = outcome(lambda: sc.run_batch(LOOPS["pid"], T_SHORT, n=n), ("n",))
    assert exc is not None


# ---------------------------------------------------------------- CLI

NUM_TEXT = st.one_of(st.sampled_from(["0.001", "0.01", "0", "-1", "nan", "inf", "abc", "", "1e-9", "20", "True"]),
                     st.floats(-1e3, 1e3).map(repr))


@SLOW
@given(controller=st.sampled_from(["pid", "smc-bl", "proposed", "nope"]), radius=NUM_TEXT, period=NUM_TEXT,
       dt=st.sampled_from(["0.001", "0.002", "0", "-1", "nan", "x"]), T=st.sampled_from(["0.004", "0.01", "0", "nan",
                                                                                         "-2", "x"]),
       noise=NUM_TEXT, uncertainty=NUM_TEXT, gain=st.sampled_from([[], ["lam=10"], ["lam=-1"], ["nope=1"], ["lam"],
                                                                  ["lam=nan"]]))
def test_cli_simulate_exits_cleanly(capsys, controller, radius, period, dt, T, noise, uncertainty, gain):
    argv = ["simulate", "--controller", controller, "--radius", radius, "--period", period, "--dt", dt, "--T", T,
            "--noise", noise, "--uncertainty", uncertainty]
    for g in gain:
        argv += ["--gain", g]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    assert "Traceback" not in out.err + out.out
    assert code in (0, 1, 2)
    if code == 0:
        assert "nan" not in out.out.lower().split("status")[0]  # metrics printed are finite


@FAST
@given(action=st.sampled_from(["show", "export", "plot", "bad"]), table2=st.booleans())
def test_cli_fis_exits_cleanly(tmp_path_factory, capsys, action, table2):
    out_file = tmp_path_factory.mktemp("fis") / ("p.fis" if action == "export" else "p.png")
    argv = ["fis", action] + (["--table2"] if table2 else []) + (["--out", str(out_file)] if action != "show" else [])
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    assert "Traceback" not in out.err and code in (0, 1, 2)
    if code == 0 and action in ("export", "plot"):
        assert out_file.exists() and out_file.stat().st_size > 0


# ---------------------------------------------------------------- studies

STUDY_LOOP = sc.closed_loop(sc.spherical_motor(dt=DT, disturbance=True), REF, sc.controller("smc-bl", dt=DT),
                            disturbance=sc.signals.band_limited_white_noise(1e-10, 0.01, seed=1, dt=DT))


@SLOW
@given(n=st.one_of(st.integers(1, 3), junk), seed=st.one_of(st.integers(0, 10), junk),
       rel=st.one_of(st.floats(0.0, 0.5), junk), fields=st.sampled_from([("Ia", "Ip"), "Ia", ("nope",), 3]))
def test_monte_carlo_right_answer_or_refusal(n, seed, rel, fields):
    t, exc = outcome(lambda: sc.monte_carlo(STUDY_LOOP, T_SHORT, n, seed=seed, rel=rel, fields=fields, chunk_size=2),
                     ("n", "seed", "rel", "fields", "field"))
    if exc is None:
        assert len(t) == n and (t["status"] == "ok").all()
        assert_finite(t["e_rms_total"])
        if rel and "Ia" in fields:  # every run's inertia within the requested band of the nominal plant's
            Ia0 = sc.MotorParams.default().Ia
            assert np.all(np.abs(t["motor.Ia"] / Ia0 - 1) <= float(rel) + 1e-12)


@SLOW
@given(grid=st.one_of(st.just({"switching.K": [0.002, 0.004]}), st.just({"switching.K": []}), st.just({}),
                      st.just({"switching.K": 0.01}), st.just({"switching.K": ["a"]}), junk),
       mode=st.sampled_from(["product", "zip", "nope"]), repeat=st.one_of(st.integers(1, 2), junk),
       seed=st.one_of(st.none(), st.integers(0, 5), junk))
def test_sweep_right_answer_or_refusal(grid, mode, repeat, seed):
    t, exc = outcome(lambda: sc.sweep(STUDY_LOOP, T_SHORT, grid, mode=mode, repeat=repeat, seed=seed),
                     ("grid", "mode", "repeat", "seed", "switching.K"))
    if exc is None:
        assert len(t) == len(grid["switching.K"]) * repeat and (t["status"] == "ok").all()
        np.testing.assert_array_equal(t["switching.K"], np.repeat(grid["switching.K"], repeat))
