"""One naming and one source of truth for parameters (batches, simulate(params=), python-control params),
constructor-equivalent checks of batched values, python-control conventions, one backend switch, layering."""
import ast
import pathlib
import sys

import control
import numpy as np
import pytest

import spherectl as sc
from spherectl.motor import _numba_plant
from spherectl.sim import metrics_stream

DT = 1e-3


def loop_for(name="smc-bl", **gains):
    return sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(np.radians(20), 4.0, dt=DT),
                          sc.controller(name, dt=DT, **gains))


# ---------------------------------------------------------------- one source of truth: lambda set once

def test_lambda_set_once_moves_both_blocks():
    loop = loop_for()
    lams = [5.0, 40.0]
    r = sc.run_batch(loop, 0.1, {"lam": lams}, keep=True)
    for i, lam in enumerate(lams):
        solo = sc.simulate(loop_for(lam=lam), 0.1)  # the preset built with that lambda: both blocks hold it
        np.testing.assert_allclose(r.states[i], solo.states.T, rtol=0, atol=1e-12)
    fl = sc.sim.FusedLoop(loop, sc.sim.batched_kernels(loop, {"lam": lams}))
    np.testing.assert_array_equal(fl.kernels[fl.block_index("surface")].lam[:, 0], lams)
    np.testing.assert_array_equal(fl.kernels[fl.block_index("equivalent")].kd[:, 0], lams)


def test_setting_one_holder_of_lambda_is_refused():
    loop = loop_for()
    with pytest.raises(ValueError, match="loop-wide parameter 'lam'.*equivalent.kd"):
        sc.run_batch(loop, 0.01, {"surface.lam": [5.0, 40.0]})
    with pytest.raises(ValueError, match="loop-wide parameter 'lam'"):
        sc.simulate(loop, 0.01, params={"equivalent.kd": 5.0})
    # naming every holder is explicit and allowed
    r = sc.run_batch(loop, 0.02, {"surface.lam+equivalent.kd": [5.0, 40.0]}, keep=True)
    q = sc.run_batch(loop, 0.02, {"lam": [5.0, 40.0]}, keep=True)
    np.testing.assert_array_equal(r.states, q.states)
    # in a ctc loop the surface's lam only shapes S (kd = 2 zeta omega differs): it may be set alone
    sc.run_batch(loop_for("ctc"), 0.01, {"surface.lam": [5.0, 40.0]})


def test_simulate_params_equal_the_constructor_and_python_controls_params():
    loop = loop_for()
    built = sc.simulate(loop_for(lam=30.0, K=0.006), 0.05)
    ours = sc.simulate(loop, 0.05, params={"lam": 30.0, "switching.K": 0.006})
    np.testing.assert_array_equal(ours.states, built.states)
    pc = control.input_output_response(loop, built.time, 0, X0=sc.sim.initial_state(loop),
                                       params={"lam": 30.0, "switching.K": 0.006})
    np.testing.assert_allclose(pc.states, built.states, rtol=0, atol=1e-12)
    via = sc.simulate(loop, 0.05, params={"lam": 30.0, "switching.K": 0.006}, method="python-control")
    np.testing.assert_allclose(via.states, built.states, rtol=0, atol=1e-12)


def test_ambiguous_or_unknown_params_are_refused_loudly():
    loop = loop_for()
    with pytest.raises(KeyError, match="switching.K"):
        sc.simulate(loop, 0.01, params={"K": 0.01})
    with pytest.raises(KeyError, match="switching.K"):  # the same resolver and answer on python-control's path
        control.input_output_response(loop, [0, DT], 0, X0=sc.sim.initial_state(loop), params={"K": 0.01})
    with pytest.raises(KeyError, match="no field"):
        sc.simulate(loop, 0.01, params={"switching.gain": 0.01})
    with pytest.raises(KeyError, match="no block"):
        sc.simulate(loop, 0.01, params={"nope.K": 0.01})
    with pytest.raises(ValueError, match="switching.K must be >= 0"):
        sc.simulate(loop, 0.01, params={"switching.K": -1.0})


# ---------------------------------------------------------------- batched values checked like constructors

def test_batched_values_pass_the_constructors_checks():
    loop = loop_for()
    p = sc.MotorParams.default()
    bad_pb = sc.MotorParams.stack([p, p])._replace(Ia=np.array([p.Ia, -p.Ia]))
    cases = [({"switching.K": [0.004, -0.004]}, "switching.K must be >= 0"),
             ({"lam": [20.0, 0.0]}, "lam must be > 0"),
             ({"switching.phi": [0.05, -0.05]}, "switching.phi must be > 0"),
             ({"motor.params": bad_pb}, r"motor.params.Ia must be > 0"),
             ({"motor.dt": [1e-3, 2e-3]}, "motor.dt cannot vary over a batch"),
             ({"switching.law": [1, 2]}, "switching.law cannot vary")]
    for scen, msg in cases:
        with pytest.raises(ValueError, match=msg):
            sc.run_batch(loop, 0.01, scen)
    for bad in ([-1.0], [0.0]):  # the constructors refuse the same values (the independent truth)
        with pytest.raises(ValueError):
            sc.controller("smc-bl", lam=bad[0], dt=DT)
    with pytest.raises(ValueError):
        sc.MotorParams(Ia=-p.Ia, Ip=p.Ip)


# ---------------------------------------------------------------- python-control conventions

@pytest.mark.filterwarnings("ignore:Tight layout not applied")
def test_results_plot_and_python_control_spellings(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    loop = loop_for()
    r = sc.simulate(loop, 0.02)
    fig = r.plot()  # a loop: the tracking figure (issue 25)
    assert len(fig.axes) >= 9
    cplt = r.plot(kind="control")  # python-control's plot; loops have no inputs: outputs only
    assert len(cplt.lines) > 0
    x0 = sc.sim.initial_state(loop)
    x0[0] += 0.01
    np.testing.assert_array_equal(sc.simulate(loop, 0.02, X0=x0).states, sc.simulate(loop, 0.02, x0=x0).states)
    with pytest.raises(TypeError, match="once"):
        sc.simulate(loop, 0.02, x0=x0, X0=x0)
    with pytest.raises(ValueError, match="no external inputs"):
        sc.simulate(loop, 0.02, U=1.0)


def test_external_inputs_are_taken_from_U_not_zeroed():
    plant = sc.spherical_motor(dt=DT)
    t = np.arange(11) * DT
    with pytest.raises(ValueError, match="pass U"):
        sc.simulate(plant, t)
    U = np.tile([[1e-3], [0.0], [0.0]], (1, t.size))
    with pytest.warns(UserWarning, match="falls back to python-control"):
        r = sc.simulate(plant, t, U=U)
    ref = control.input_output_response(plant, t, U=U, X0=np.zeros(6))
    np.testing.assert_array_equal(r.states, ref.states)
    assert r.states[3, -1] > 0  # the torque moved the rotor: U was not zeroed


def test_progress_bar_is_tqdm_auto_and_on_in_jupyter(monkeypatch):
    tqdm_auto = pytest.importorskip("tqdm.auto")
    import types

    shell = types.SimpleNamespace(config={"IPKernelApp": {}})  # as if running in a Jupyter kernel
    monkeypatch.setitem(sys.modules, "IPython", types.SimpleNamespace(get_ipython=lambda: shell))
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    bar = sc.sim.progress_bar(None, 10, "x")
    assert isinstance(bar, tqdm_auto.tqdm)
    bar.close()
    monkeypatch.setitem(sys.modules, "IPython", types.SimpleNamespace(get_ipython=lambda: None))
    assert sc.sim.progress_bar(None, 10, "x") is None  # IPython imported but no kernel running: quiet
    assert sc.sim.progress_bar(False, 10, "x") is None


# ---------------------------------------------------------------- one backend switch

def test_one_switch_moves_every_compiled_path_of_the_engine(monkeypatch):
    pytest.importorskip("numba")
    calls = {"plant": 0, "metrics": 0}
    rk4, acc = _numba_plant.rk4_zoh, metrics_stream._numba_kernels

    def spy_rk4(*a, **k):
        calls["plant"] += 1
        return rk4(*a, **k)

    def spy_acc():
        calls["metrics"] += 1
        return acc()

    monkeypatch.setattr(_numba_plant, "rk4_zoh", spy_rk4)
    monkeypatch.setattr(metrics_stream, "_numba_kernels", spy_acc)
    loop = loop_for()
    out = {}
    for be in ("numpy", "numba"):
        calls.update(plant=0, metrics=0)
        with sc.sim.backend(be):
            r = sc.run_batch(loop, 0.3, n=2, compiled=False)
            s = sc.simulate(loop, 0.05)
        out[be] = (dict(calls), r.metrics["tau_hf"], s.states)
    assert out["numpy"][0] == {"plant": 0, "metrics": 0}
    assert out["numba"][0]["plant"] > 0 and out["numba"][0]["metrics"] > 0
    np.testing.assert_allclose(out["numpy"][1], out["numba"][1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out["numpy"][2], out["numba"][2], rtol=0, atol=1e-12)


# ---------------------------------------------------------------- layering

PKG = pathlib.Path(sc.__file__).parent


def _imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            yield node.level, node.module or "", [a.name for a in node.names]


def test_sim_does_not_import_analysis_and_no_private_names_cross_sim_modules():
    for path in sorted((PKG / "sim").glob("*.py")):
        for level, mod, names in _imports(path):
            target = ("spherectl." * (level == 0)) + mod
            assert not (level == 2 and mod.startswith("analysis")) and "spherectl.analysis" not in target, \
                f"{path.name} imports {mod}: sim must not depend on analysis (analysis sits above sim)"
            if path.name != "studies.py":  # owned elsewhere; its private imports are kept as aliases
                private = [n for n in names if n.startswith("_") and not n.startswith("__")]
                assert not private, f"{path.name} imports private {private} from {mod}"


def test_engine_has_no_plant_special_cases():
    for path in sorted((PKG / "sim").glob("*.py")):
        src = path.read_text()
        assert "MotorKernel" not in src, f"{path.name} special-cases the plant kernel"


def test_loop_wide_lam_is_refused_where_a_fuzzy_scaling_was_derived_from_it():
    """``edot_max = lam e_max`` sets the fuzzy equivalents' k_d at construction: a batch setting only
    "lam" would leave it stale, so it is refused; stacking constructor-built loops gives the solo numbers."""
    dt = 1e-3
    ref = sc.references.circle(0.3, 4.0, dt=dt)

    def loop(name, lam):
        return sc.closed_loop(sc.spherical_motor(dt=dt), ref, sc.controller(name, dt=dt, lam=lam))

    for name in ("proposed", "proposed-adaptive", "proposed-sta"):
        with pytest.raises(ValueError, match="'lam' also set fields of block"):
            sc.run_batch(loop(name, 20.0), 0.05, {"lam": [5.0, 20.0]})
    base, scen = sc.stack_loops([loop("proposed", 5.0), loop("proposed", 20.0)])
    both = sc.run_batch(base, 0.1, scen).metrics["e_rms_total"]
    solo = [sc.run_batch(loop("proposed", lam), 0.1, n=1).metrics["e_rms_total"][0] for lam in (5.0, 20.0)]
    np.testing.assert_array_equal(both, solo)
