"""Metrics accumulated inside the compiled loop step (issue 26): equal to the NumPy reference, bit for bit.

Truth: the metric functions of :mod:`spherectl.analysis.metrics` on the kept trajectories (to 1e-12), and
the NumPy per-sample :meth:`StreamingMetrics.update` on the same trajectories (bit for bit: same
arithmetic, same order).
"""
import numpy as np
import pytest

pytest.importorskip("numba")

import spherectl as sc  # noqa: E402
from spherectl.analysis import metrics as M  # noqa: E402
from spherectl.sim import StreamingMetrics, run_batch  # noqa: E402
from spherectl.sim.compiled import set_threads  # noqa: E402

DT = 1e-3
N = 40


def make_loop():
    return sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                          sc.controller("smc-bl", dt=DT))


def numpy_metrics(t, e, tau, t_start, hf=True):
    acc = StreamingMetrics(t, e.shape[:1] + (3,), t_start=t_start, hf=hf)
    with sc.sim.backend("numpy"):
        for k in range(t.size):
            acc.update(k, e[:, k], tau[:, k])
        return acc.result()


@pytest.fixture(scope="module")
def scen():
    K = np.linspace(0.002, 0.006, N)
    K[7] = 1e3  # diverges: its metrics are NaN, the others unaffected
    return {"switching.K": K, "motor.params": [sc.MotorParams.default().perturbed(0.3, seed=i) for i in range(N)]}


@pytest.mark.parametrize("t_start", [None, 0.0415])
def test_in_step_metrics_equal_the_numpy_reference(scen, t_start):
    loop = make_loop()
    old = set_threads(2)  # rows split over two threads: no effect on any row
    try:
        r = run_batch(loop, 0.3, scen, keep=True, t_start=t_start)
    finally:
        set_threads(old)
    assert r.status[7] == "failed" and (r.status == "ok").sum() == N - 1
    ok = r.ok
    e, tau = r.signal("e")[ok], r.signal("tau")[ok]
    want = numpy_metrics(r.time, e, tau, t_start)
    ci = M.chattering_index(r.time, tau, t_start=t_start)
    truth = {"e_rms": M.rms(r.time, e, t_start), "e_iae": M.iae(r.time, e, t_start),
             "e_itae": M.itae(r.time, e, t_start), "tau_energy": M.control_energy(r.time, tau, t_start),
             "tau_tv": ci.total_variation_rate, "tau_hf": ci.hf_power_fraction,
             "e_max_total": M.max_abs(r.time, e, t_start, axis_total=True)}
    for k, v in want.items():
        np.testing.assert_array_equal(r.metrics[k][ok], v, err_msg=k)
        assert np.isnan(r.metrics[k][7]).all()
    for k, v in truth.items():
        np.testing.assert_allclose(r.metrics[k][ok], v, rtol=1e-12, atol=1e-13, err_msg=k)


def test_in_step_metrics_without_keep_and_hf_off(scen):
    loop = make_loop()
    sub = {k: v[:3] for k, v in scen.items()}
    full = run_batch(loop, 0.2, sub, keep=True, hf=False)
    lean = run_batch(loop, 0.2, sub, hf=False)  # nothing recorded: the step alone accumulates
    assert "tau_hf" not in lean.metrics and lean.outputs is None
    for k, v in full.metrics.items():
        np.testing.assert_array_equal(lean.metrics[k], v, err_msg=k)
    want = numpy_metrics(full.time, full.signal("e"), full.signal("tau"), None, hf=False)
    for k, v in want.items():
        np.testing.assert_array_equal(lean.metrics[k], v, err_msg=k)


def test_block_weights_from_tables_equal_direct_trigonometry():
    t = np.arange(1001) * DT
    acc = StreamingMetrics(t, (1, 3))
    W = acc.weights(300, 50)
    M_ = acc.bins.size
    ph = 2 * np.pi * np.outer(np.arange(300, 350), acc.bins) / acc.n
    np.testing.assert_allclose(W[:, :M_], np.cos(ph), rtol=0, atol=1e-12)
    np.testing.assert_allclose(W[:, M_:], np.sin(ph), rtol=0, atol=1e-12)
    with sc.sim.backend("numpy"):
        np.testing.assert_array_equal(acc.weights(300, 50), W)


def test_one_compiled_signature_serves_every_n_and_metrics_setting():
    """N = 1 and N > 1, metrics on/off, hf on/off, threads: one machine-code variant (no second compile)."""
    from spherectl.sim.compiled import compile_loop

    loop = make_loop()
    cl = compile_loop(sc.sim.FusedLoop(loop))
    for kw in ({}, {"hf": False}, {"metrics": False}):
        for n in (1, 3, 70):
            run_batch(loop, 0.02, n=n, **kw)
    old = set_threads(2)
    try:
        run_batch(loop, 0.02, n=40)
    finally:
        set_threads(old)
    sc.simulate(loop, 0.02)
    assert len(cl._step.signatures) == 1, cl._step.signatures
