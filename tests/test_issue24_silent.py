"""Issue 24: no silent wrong answers, second round (the cases the first round missed).

Each test names the item of the issue it covers; every one of them failed on 2b60d18.
"""
import functools
import json
import os
import warnings

import control
import numpy as np
import pytest

import spherectl as sc
from spherectl.sim import engine as engine_mod
from spherectl.sim.engine import run_engine
from spherectl.sim.fingerprint import loop_fingerprint
from spherectl.sim.fused import FusedLoop
from spherectl.sim.simulate import initial_states, time_grid
from spherectl.sim.studies import StudyChunkWarning
from spherectl.tuning import training_set, tune

DT = 1e-3
R20 = np.radians(20)


def loop(ctrl="smc-bl", dt=DT, **gains):
    return sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(R20, 4.0, dt=dt),
                          sc.controller(ctrl, dt=dt, **gains))


@pytest.fixture(scope="module")
def L():
    return loop()


@pytest.fixture(scope="module")
def tiny():
    return training_set(2, T=0.2, t_start=0.1, noise=False)


# ---------------------------------------------------------------- item 1: dt = 1.0 is a sampled loop

@pytest.mark.parametrize("dt", [1.0, 1, np.float64(1.0), np.int64(1)], ids=repr)
def test_loop_sampled_at_one_second_steps_once_a_second(dt):
    L1 = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 40.0, dt=dt),
                        sc.controller("smc-bl", dt=dt, lam=0.1))
    r = sc.simulate(L1, 3.0, on_fail="return")
    assert r.time.tolist() == [0.0, 1.0, 2.0, 3.0]      # one sample a second, not the 1 ms continuous grid
    assert FusedLoop(L1).dt == 1.0
    # the state after one sample is the plant's ZOH step from x0 under the first torque (not an ODE solution)
    from spherectl.sim.engine import run_sampled

    fl = FusedLoop(L1)
    X, _ = run_sampled(fl, time_grid(L1, 3.0), initial_states(fl)[0])
    np.testing.assert_array_equal(r.states, X.T)
    b = sc.run_batch(L1, 3.0, n=1, cutoff=0.1, hf=False)  # was "needs a sampled loop"
    assert b.time.tolist() == [0.0, 1.0, 2.0, 3.0]
    from spherectl.loops import sample_time

    assert sample_time(L1) == 1.0


def test_python_control_dt_true_is_not_a_sample_time():
    from spherectl.loops import sample_time

    s = control.nlsys(lambda t, x, u, p: x, lambda t, x, u, p: x, states=1, inputs=1, outputs=1, dt=True)
    assert sample_time(s) == 0.0 and sample_time(control.nlsys(None, lambda t, x, u, p: u, inputs=1,
                                                               outputs=1, dt=1.0)) == 1.0


# ---------------------------------------------------------------- item 4: an output driven twice

def test_check_loop_refuses_an_input_driven_by_two_blocks():
    ctrl = sc.controller("smc-bl", dt=DT)
    sw2 = sc.controllers.switching_law(0.01, law="sat", phi=0.05, dt=DT, name="switching2")
    blocks = [sc.references.circle(0.3, 4.0, dt=DT), *ctrl.blocks, sw2, sc.controllers.torque_saturation(dt=DT),
              sc.spherical_motor(dt=DT)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = control.interconnect(blocks, inplist=[], outlist=["q[0]"], dt=DT)
    # python-control sums the two: the sum block's tau_sw input is connected to both outputs
    assert np.count_nonzero(np.asarray(raw.connect_map), axis=1).max() == 2
    with pytest.raises(ValueError, match=r"'tau_sw\[0\]' of block 'sum' is driven by several outputs "
                                         r"\['switching.tau_sw\[0\]', 'switching2.tau_sw\[0\]'\]"):
        sc.check_loop(raw)
    with pytest.raises(ValueError, match="several outputs"):
        sc.simulate(raw, 0.01)


# ---------------------------------------------------------------- item 5: fingerprint of callables

def _shape(t, a):
    return np.array([a * np.sin(t), 0.0 * t, 0.0 * t])


def _helper(t):
    return 0.1 * np.sin(t)


def _uses_helper(t):
    return np.array([_helper(t), 0.0, 0.0])


def _ref_loop(fun):
    return sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.from_callable(fun, dt=DT),
                          sc.controller("smc-bl", dt=DT))


def test_fingerprint_sees_partial_arguments():
    a = loop_fingerprint(_ref_loop(functools.partial(_shape, a=0.1)))
    assert a == loop_fingerprint(_ref_loop(functools.partial(_shape, a=0.1)))
    assert a != loop_fingerprint(_ref_loop(functools.partial(_shape, a=0.2)))
    assert a != loop_fingerprint(_ref_loop(functools.partial(_shape, 0.1)))  # positional is another partial


def test_fingerprint_sees_a_rebound_module_level_helper(monkeypatch):
    before = loop_fingerprint(_ref_loop(_uses_helper))
    assert before == loop_fingerprint(_ref_loop(_uses_helper))
    monkeypatch.setitem(globals(), "_helper", lambda t: 0.2 * np.sin(t))
    assert loop_fingerprint(_ref_loop(_uses_helper)) != before


def test_study_recomputes_chunks_when_a_partial_argument_changes(tmp_path):
    def study(a):
        return sc.run_study(_ref_loop(functools.partial(_shape, a=a)), 0.02, n=2, out_dir=tmp_path, hf=False)

    first = study(0.1)
    with pytest.warns(StudyChunkWarning, match="different loop"):
        second = study(0.3)
    fresh = sc.run_study(_ref_loop(functools.partial(_shape, a=0.3)), 0.02, n=2, hf=False)
    assert second == fresh and not second == first


# ---------------------------------------------------------------- item 6: misspelled noise block

def test_monte_carlo_and_sweep_refuse_a_noise_block_the_loop_lacks():
    Ld = sc.closed_loop(sc.spherical_motor(dt=DT, disturbance=True), sc.references.circle(R20, 4.0, dt=DT),
                        sc.controller("smc-bl", dt=DT),
                        disturbance=sc.signals.band_limited_white_noise(1e-9, 1e-3, seed=1, dt=DT))
    with pytest.raises(ValueError, match="noise: no block named 'disturbanse'"):
        sc.monte_carlo(Ld, 0.01, 2, rel=0, noise="disturbanse")
    with pytest.raises(ValueError, match="noise: no block named 'disturbanse'"):
        sc.sweep(Ld, 0.01, {"switching.K": [0.004]}, repeat=2, seed=1, noise="disturbanse")
    t = sc.monte_carlo(Ld, 0.01, 2, rel=0)  # the default still finds the block and varies the seed
    assert t["disturbance.seed"].tolist() == [0, 1]


# ---------------------------------------------------------------- item 7: interrupted reproduce

def _old_run(folder):
    (folder / "results.csv").write_text("old results\n")
    (folder / "report.md").write_text("# old report\n")
    (folder / "fig1_proposed_nominal.png").write_bytes(b"old png")


def test_interrupted_reproduce_leaves_the_earlier_run_untouched(tmp_path, monkeypatch):
    from spherectl.experiments import reproduce
    from spherectl.experiments import reproduce_tasks as rt

    _old_run(tmp_path)

    def interrupted(tasks, jobs=1, *, done=None):  # the first task writes its figure, then the run is killed
        out = tasks[0].args[2]
        with open(os.path.join(out, "fig1_proposed_nominal.png"), "wb") as f:
            f.write(b"new png")
        raise KeyboardInterrupt

    monkeypatch.setattr(rt, "run_tasks", interrupted)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path, quick=True, log=lambda *a: None, actuator=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig1_proposed_nominal.png", "report.md", "results.csv"]
    assert (tmp_path / "fig1_proposed_nominal.png").read_bytes() == b"old png"  # no new figure beside old csv


def test_reproduce_commit_replaces_the_old_run_and_writes_the_manifest_last(tmp_path, monkeypatch):
    import importlib

    rmod = importlib.import_module("spherectl.experiments.reproduce")  # the module (the package exports the function)
    _old_run(tmp_path)
    (tmp_path / "comparison.csv").write_text("old tuned\n")
    (tmp_path / rmod.MANIFEST).write_text(json.dumps({"complete": True, "files": [
        "results.csv", "report.md", "fig1_proposed_nominal.png", "comparison.csv"]}))
    stage = tmp_path / ".reproduce-partial-x"
    stage.mkdir()
    new = {"results.csv": "new results\n", "report.md": "# new\n", "fig1_proposed_nominal.png": "new png"}
    for k, v in new.items():
        (stage / k).write_text(v)
    moved = []
    real = os.replace

    def crash_after_two(a, b):  # interrupted while moving: two files moved
        if len(moved) == 2:
            raise KeyboardInterrupt
        moved.append(os.path.basename(b))
        real(a, b)

    monkeypatch.setattr(rmod.os, "replace", crash_after_two)
    with pytest.raises(KeyboardInterrupt):
        rmod._commit(stage, tmp_path, list(new))
    assert not (tmp_path / "report.md").exists() and not (tmp_path / rmod.MANIFEST).exists()  # not "complete"
    assert not (tmp_path / "comparison.csv").exists()  # a file of the old run only
    monkeypatch.setattr(rmod.os, "replace", real)
    for k, v in new.items():  # the rerun's commit
        (stage / k).write_text(v)
    rmod._commit(stage, tmp_path, list(new))
    assert {p.name for p in tmp_path.iterdir()} == {*new, rmod.MANIFEST}
    assert all((tmp_path / k).read_text() == v for k, v in new.items())
    assert json.loads((tmp_path / rmod.MANIFEST).read_text())["files"] == sorted(new)


# ---------------------------------------------------------------- item 10: unused tau_f

@pytest.mark.parametrize("preset", ["proposed-sta", "proposed-adaptive"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -0.1, 0.0, 0.1j, [0.1, 0.1, 0.1]], ids=repr)
def test_unused_tau_f_is_still_checked(preset, value):
    with pytest.raises((ValueError, TypeError), match="tau_f"):
        sc.controller(preset, dt=DT, tau_f=value)


# ---------------------------------------------------------------- items 11, 12 and tune's errors

def test_tune_says_when_every_candidate_failed(tiny):
    with pytest.raises(ValueError, match=r"every one of the 10 candidates failed.*'qdot limit'.*bounds"):
        tune("smc-bl", train=tiny, budget=10, bounds={"lam": (1e5, 1e6, "log")}, rule=False)  # the runs' own failure


def test_tune_refuses_a_gain_the_preset_ignores(tiny):
    with pytest.raises(ValueError, match=r"bounds\['tau_f'\]: preset 'proposed-sta' does not use gain 'tau_f'"):
        tune("proposed-sta", train=tiny, budget=10, bounds={"tau_f": (0.01, 1.0)})


@pytest.mark.parametrize("bad, match", [
    (lambda m: np.full(m["ok"].shape[0], np.nan), "objective must return finite values, got nan"),
    (lambda m: np.full(m["ok"].shape[0], -np.inf), "objective must return finite values, got -inf"),
    (lambda m: np.zeros(3), r"one value per candidate, shape \(5,\), got shape \(3,\)"),
])
def test_tune_objective_errors_are_spherectls_own(tiny, bad, match):
    with pytest.raises(ValueError, match=match) as info:
        tune("smc-bl", train=tiny, budget=10, objective=bad, rule=False)   # every candidate reaches the objective
    assert not isinstance(info.value, RuntimeError) and "map-like" not in str(info.value)


@pytest.mark.parametrize("preset, bounds, match", [
    ("smc-bl", {"K": (-1.0, 1.0)}, r"bounds\['K'\] = \(-1.0, 1.0\): preset 'smc-bl' refuses K=-1.0"),
    ("smc-bl", {"lam": (0.0, 10.0)}, r"bounds\['lam'\].*refuses lam=0.0"),
    ("proposed-adaptive", {"n_mf": (3, 9)}, r"bounds\['n_mf'\]: 'n_mf' is a structural gain"),
])
def test_tune_refuses_bounds_before_searching(tiny, preset, bounds, match):
    with pytest.raises(ValueError, match=match) as info:
        tune(preset, train=tiny, budget=10, bounds=bounds)
    assert not isinstance(info.value, RuntimeError)


# ---------------------------------------------------------------- items 13-16

def test_horizon_off_the_grid_is_refused(L):
    for T in (0.0014, 0.0007, 0.0105):
        with pytest.raises(ValueError, match=rf"T={T!r} is not a whole number of steps.*0.001 s"):
            sc.simulate(L, T)
        with pytest.raises(ValueError, match="not a whole number of steps"):
            sc.run_batch(L, T, n=1)
    assert time_grid(L, 0.003).tolist() == [0.0, 0.001, 0.002, 0.003]
    assert time_grid(L, 8.0).size == 8001           # 8 / 1e-3 is 7999.999...: still on the grid
    with pytest.raises(ValueError, match="output_dt is for continuous loops"):
        sc.simulate(L, 0.01, output_dt=1e-4)


@pytest.fixture(scope="module")
def continuous():
    return sc.closed_loop(sc.spherical_motor(), sc.references.circle(R20, 4.0), sc.controller("smc-bl"))


@pytest.mark.parametrize("bad", [0, 0.0, -1e-3, np.nan, -np.inf], ids=repr)
def test_max_step_zero_or_negative_is_refused(continuous, bad):
    with pytest.raises(ValueError, match="max_step"):
        sc.simulate(continuous, 0.01, max_step=bad)
    with pytest.raises(TypeError, match="max_step"):
        sc.simulate(continuous, 0.01, max_step="0")


def test_continuous_run_equals_scipy_solve_ivp(continuous):
    from scipy.integrate import solve_ivp

    fl = FusedLoop(continuous)
    t = time_grid(continuous, 0.02)
    x0 = initial_states(fl, 0.0, 1)[0]
    ref = solve_ivp(fl.rhs, (t[0], t[-1]), x0, t_eval=t, rtol=1e-7, atol=1e-9, max_step=2e-3)
    for ms in (2e-3, 2e-3 * np.float64(1)):
        r = sc.simulate(continuous, 0.02, max_step=ms)
        np.testing.assert_array_equal(r.states, ref.y)
    # inf means no limit, like None
    np.testing.assert_array_equal(sc.simulate(continuous, 0.02, max_step=np.inf).states,
                                  sc.simulate(continuous, 0.02).states)


@pytest.mark.parametrize("flag", ["no", "False", 0, 1, None, [True]], ids=repr)
def test_plant_disturbance_flag_must_be_a_bool(flag):
    with pytest.raises(TypeError, match="disturbance must be True or False"):
        sc.spherical_motor(disturbance=flag)
    assert sc.spherical_motor(disturbance=np.bool_(True)).input_labels[3:] == ["d[0]", "d[1]", "d[2]"]


def test_run_batch_and_closed_loop_refuse_bad_keep_t_start_name(L):
    with pytest.raises(TypeError, match="keep must be True or False"):
        sc.run_batch(L, 0.01, n=1, keep="yes")
    for bad in (-1.0, -1e-9, 0.02):
        with pytest.raises(ValueError, match=r"t_start=.* must lie within the horizon"):
            sc.run_batch(L, 0.01, n=1, t_start=bad)
    with pytest.raises(TypeError, match="name must be a non-empty string"):
        sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                       sc.controller("smc-bl", dt=DT), name="")


# ---------------------------------------------------------------- unclear errors

def test_tiny_e_max_is_refused_naming_it():
    with pytest.raises(ValueError, match=r"e_max=\[5e-324.*k_e"):
        sc.controller("proposed-adaptive", dt=DT, e_max=5e-324)


class _RaisingCompiled:
    """A compiled loop step that raises like numba's ``x / 0.0`` (error_model='python')."""

    def run_block(self, tb, x, cols, *, last=False):
        raise ZeroDivisionError("division by zero")


def test_engine_redoes_a_raising_compiled_block_on_numpy(L):
    fl = FusedLoop(L)
    t = time_grid(L, 0.02)
    x0 = initial_states(fl, 0.0, 2)
    ref = run_engine(fl, t, x0.copy(), compiled=False)
    got = run_engine(fl, t, x0.copy(), compiled=_RaisingCompiled())
    np.testing.assert_array_equal(got.recorded, ref.recorded)
    assert got.code.tolist() == [0, 0]


def test_simulate_honours_on_fail_when_the_compiled_step_raises(monkeypatch):
    monkeypatch.setattr(engine_mod, "compiled_loop", lambda fl, **kw: (_RaisingCompiled(), ""))
    bad = loop(K=1e3)  # diverges: qdot limit within a few steps
    r = sc.simulate(bad, 0.05, on_fail="return")
    assert r.status == "failed" and r.reason == "qdot limit" and r.block == "motor"
    with pytest.raises(sc.SimulationError, match="qdot limit"):
        sc.simulate(bad, 0.05)


def test_substeps_through_params_is_refused_naming_the_field(L):
    # substeps is a structural field of the plant (issue 22): params and batches refuse every value with a
    # message naming it, instead of the base's ZeroDivisionError for 0; the constructor checks the value
    for bad in (0, 2.5, 2):
        with pytest.raises(ValueError, match=r"motor.substeps is a structural field"):
            sc.simulate(L, 0.01, params={"motor.substeps": bad})
    with pytest.raises(ValueError, match="motor.substeps"):
        sc.run_batch(L, 0.01, {"motor.substeps": [0]})
    with pytest.raises((TypeError, ValueError), match="substeps"):
        sc.spherical_motor(dt=DT, substeps=0)


def test_replace_block_with_a_repeated_sum_input_says_so(L):
    with pytest.raises(ValueError, match=r"signal names must be distinct.*\['tau_eq', 'tau_eq'\].*tau_eq\[0\]"):
        sc.replace_block(L, sc.controllers.torque_sum(("tau_eq", "tau_eq"), dt=DT))


def test_study_out_dir_that_is_a_file_or_empty_is_refused_naming_it(L, tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    with pytest.raises(ValueError, match=r"out_dir .*file.txt' exists and is not a folder"):
        sc.run_study(L, 0.01, n=1, out_dir=f)
    for bad in ("", "   "):
        with pytest.raises(ValueError, match="out_dir must name a folder"):
            sc.run_study(L, 0.01, n=1, out_dir=bad)
    with pytest.raises(TypeError, match="out_dir must be a folder path"):
        sc.run_study(L, 0.01, n=1, out_dir=3)


def test_study_out_dir_deleted_mid_run_is_named(L, tmp_path, monkeypatch):
    import shutil

    from spherectl.sim import studies

    out = tmp_path / "chunks"
    real = studies._chunk_columns
    calls = []

    def deleting(*a, **kw):
        calls.append(1)
        if len(calls) == 2:
            shutil.rmtree(out)
        return real(*a, **kw)

    monkeypatch.setattr(studies, "_chunk_columns", deleting)
    with pytest.raises(FileNotFoundError, match=r"out_dir .*chunks' disappeared during the study.*chunk_00001"):
        sc.run_study(L, 0.01, n=3, chunk_size=1, out_dir=out)


# ---------------------------------------------------------------- the hang

@pytest.fixture(scope="module")
def stiff():
    return sc.closed_loop(sc.spherical_motor(), sc.references.circle(R20, 4.0),
                          sc.controller("smc-bl", K=1e6, lam=1e5))


def test_stiff_continuous_loop_stops_at_its_step_budget(stiff):
    r = sc.simulate(stiff, 0.2, on_fail="return", max_evals=2000)
    assert r.status == "failed" and r.reason.startswith("solver step limit")
    assert 0 < r.t_fail < 0.2
    reached = r.time <= r.t_fail
    assert np.isfinite(r.states[:, reached]).all() and np.isnan(r.states[:, ~reached]).all()
    with pytest.raises(sc.SimulationError, match="budget of 2000 right-hand-side evaluations"):
        sc.simulate(stiff, 0.2, max_evals=2000)
    with pytest.raises((TypeError, ValueError), match="max_evals"):
        sc.simulate(stiff, 0.2, max_evals=0)


@pytest.mark.slow
def test_stiff_continuous_loop_stops_with_the_default_budget(stiff):
    r = sc.simulate(stiff, 0.2, on_fail="return")
    assert r.status == "failed" and "budget of 20100 right-hand-side evaluations" in r.reason  # 100 x 201 points


def test_stiff_continuous_loop_on_python_controls_simulator_stops_too(stiff):
    r = sc.simulate(stiff, 0.2, method="python-control", on_fail="return", max_evals=30)
    assert r.status == "failed" and "budget of 30 right-hand-side evaluations" in r.reason
    with pytest.raises(sc.SimulationError, match="solver step limit"):
        sc.simulate(stiff, 0.2, method="python-control", max_evals=30)
