"""Whole loops in C (simulate(method="c"), run_batch(method="c")) against the NumPy engine."""
import numpy as np
import pytest

import spherectl as sc
from spherectl._backend import backend
from spherectl.codegen import CompilerNotFound, export_c, find_compiler
from spherectl.sim.batch import run_batch

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine (cc/gcc/clang)")
DT = 1e-3


def loop_for(preset, disturbance=None, reference=None, **gains):
    plant = sc.spherical_motor(dt=DT, disturbance=disturbance is not None)
    ref = reference or sc.references.circle(0.35, 4.0, dt=DT)
    return sc.closed_loop(plant, ref, sc.controller(preset, dt=DT, **gains), disturbance=disturbance)


# The C and numba steps call libm, NumPy its own arctan2/arcsin (the circle reference): those differ in the
# last bit. A super-twisting loop at its retuned default gains (issue 20) enters the sampled O(dt^2) band
# within 0.2 s, where sign(S) flips on such a last-bit difference and v jumps by dt k2: C and NumPy then
# differ by ~1e-4 with no defect (C equals the numba step exactly). Comparisons with NumPy therefore use
# the pre-retune gains, under which S stays outside the band over the window (no flip, agreement to 1e-14);
# the default gains are checked against the compiled (numba) step, which C must equal to rounding.
STA_NO_FLIP = {"lam": 20.0, "k1": 0.01, "k2": 0.05, "Kv": 0.0}


@needs_cc
@pytest.mark.parametrize("preset", ["smc-bl", "proposed", "proposed-adaptive", "pid", "sta"])
def test_simulate_c_equals_numpy(preset):
    loop = loop_for(preset, **(STA_NO_FLIP if preset == "sta" else {}))
    with backend("numpy"):
        a = sc.simulate(loop, 1.0, method="fused")
    assert a.method == "fused"
    b = sc.simulate(loop, 1.0, method="c")
    assert b.method == "c" and b.status == "ok"
    np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-12)


@needs_cc
def test_noise_disturbance_and_step_reference_in_c():
    d = sc.signals.sum_disturbances(
        sc.signals.band_limited_white_noise([1e-9, 2e-9, 1e-9], 0.005, seed=7, dt=DT),
        sc.signals.step_disturbance([1e-4, 0.0, -1e-4], 0.3, dt=DT),
        sc.signals.sine_disturbance([5e-5, 5e-5, 0.0], 3.0, dt=DT), dt=DT)
    loop = loop_for("smc-bl", disturbance=d, reference=sc.references.step([0.1, -0.05, 0.2], t0=0.1, rise_time=0.2, dt=DT))
    with backend("numpy"):
        a = sc.simulate(loop, 0.6, method="fused")
    b = sc.simulate(loop, 0.6, method="c")
    dcols = [i for i, lab in enumerate(loop.output_labels) if lab.startswith("d[")]
    assert dcols and np.abs(a.outputs[dcols]).max() > 1e-5    # the disturbance is there
    np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=1e-12)


@needs_cc
def test_run_batch_c_n_scenarios_equal_numpy():
    loop = loop_for("smc-bl")
    scen = {"switching.K": [0.002, 0.004, 0.008, 1e3], "lam": [10.0, 20.0, 30.0, 20.0]}
    a = run_batch(loop, 0.5, scen, keep=True, compiled=False)
    b = run_batch(loop, 0.5, scen, keep=True, method="c")
    assert a.status.tolist() == b.status.tolist() == ["ok", "ok", "ok", "failed"]
    assert a.reason[3] == b.reason[3] == "qdot limit"
    ok = a.status == "ok"
    np.testing.assert_allclose(b.outputs[ok], a.outputs[ok], rtol=0, atol=1e-12)
    for k in a.metrics:
        np.testing.assert_allclose(b.metrics[k][ok], a.metrics[k][ok], rtol=1e-9, atol=1e-15)


def test_method_c_refused_without_compiler(monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    monkeypatch.setenv("PATH", "")
    loop = loop_for("smc-bl")
    with pytest.raises(CompilerNotFound, match="no C compiler"):
        sc.simulate(loop, 0.01, method="c")
    with pytest.raises(CompilerNotFound, match="no C compiler"):
        run_batch(loop, 0.01, n=2, method="c")


def test_export_loop_writes_runner(tmp_path):
    files = export_c(loop_for("proposed"), tmp_path, name="lp")
    h = (tmp_path / "lp.h").read_text()
    assert "int lp_run(" in h and "x[3] = motor" in h
    assert len(files) == 4
    if find_compiler() is not None:
        from spherectl.codegen import compile_check

        compile_check(str(tmp_path / "lp.c"), include_dir=str(tmp_path))


def test_run_batch_bad_method():
    with pytest.raises(ValueError, match="method must be None or 'c'"):
        run_batch(loop_for("smc-bl"), 0.01, n=1, method="numba")


@needs_cc
def test_block_without_c_is_named():
    from spherectl.codegen import CodegenError
    from spherectl.motor.torque_blocks import actuator_chain

    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.35, 4.0, dt=DT),
                          sc.controller("smc-bl", dt=DT), actuator=actuator_chain(dt=DT))
    with pytest.raises(CodegenError, match="block 'allocator'.*no C implementation"):
        sc.simulate(loop, 0.01, method="c")


def test_method_c_refuses_continuous_loops():
    loop = sc.closed_loop(sc.spherical_motor(), sc.references.circle(0.35, 4.0), sc.controller("smc-bl"))
    with pytest.raises(ValueError, match="method='c' needs a sampled loop"):
        sc.simulate(loop, 0.01, method="c")


@needs_cc
def test_run_batch_c_per_row_noise_seeds():
    d = sc.signals.band_limited_white_noise([1e-8, 1e-8, 1e-8], 0.002, seed=0, dt=DT)
    loop = loop_for("proposed", disturbance=d)
    scen = {"disturbance.seed": [1, 2, 3]}
    a = run_batch(loop, 0.3, scen, keep=True, compiled=False)
    b = run_batch(loop, 0.3, scen, keep=True, method="c")
    dcols = [i for i, lab in enumerate(loop.output_labels) if lab.startswith("d[")]
    assert not np.allclose(a.outputs[0][:, dcols], a.outputs[1][:, dcols])   # the seeds differ per row
    np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=1e-12)


@needs_cc
def test_simulate_c_equals_compiled_sta_default_gains():
    # the retuned super-twisting loop chatters in its O(dt^2) band: C must still equal the numba step
    loop = loop_for("sta")
    a = sc.simulate(loop, 1.0, method="fused")
    b = sc.simulate(loop, 1.0, method="c")
    assert a.method == "compiled" and b.method == "c" and b.status == "ok"
    np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-12)


@needs_cc
def test_run_batch_c_identical_rows_of_an_unbatched_loop():
    loop = loop_for("sta", **STA_NO_FLIP)  # see STA_NO_FLIP
    a = run_batch(loop, 0.2, n=3, keep=True, compiled=False)
    b = run_batch(loop, 0.2, n=3, keep=True, method="c")
    np.testing.assert_array_equal(b.outputs[0], b.outputs[2])
    np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=1e-12)
