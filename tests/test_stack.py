"""stack_loops: candidate loops -> one loop + scenario set; equals running each loop alone."""
import dataclasses

import numpy as np
import pytest

import spherectl as sc
from spherectl.controllers.surface import FilteredDerivativeKernel
from spherectl.sim.stack import stack_loops

DT = 1e-3


def loop(name="smc-bl", plant=None, radius=20.0, **gains):
    ref = sc.references.circle(np.radians(radius), 4.0, dt=DT)
    return sc.closed_loop(sc.spherical_motor(plant, dt=DT), ref, sc.controller(name, dt=DT, **gains))


def test_stacked_batch_equals_separate_runs():
    p = sc.MotorParams.default()
    loops = [loop(K=0.002, lam=10.0), loop(K=0.006, lam=30.0, plant=p.scaled(Ia=1.2)), loop(phi=0.2)]
    base, scen = stack_loops(loops)
    assert base is loops[0]
    # lam lives in two blocks: both are stacked, consistently, because the constructors set both
    assert sorted(scen) == ["equivalent.kd", "motor.params", "surface.lam", "switching.K", "switching.phi"]
    np.testing.assert_array_equal(scen["surface.lam"], scen["equivalent.kd"])
    np.testing.assert_allclose(scen["motor.params"].Ia, [p.Ia, 1.2 * p.Ia, p.Ia])
    res = sc.run_batch(base, 1.0, scen, hf=False)
    for i, lp in enumerate(loops):
        alone = sc.run_batch(lp, 1.0, n=1, hf=False)
        for k in ("e_rms_total", "tau_tv", "e_max"):
            np.testing.assert_array_equal(res.metrics[k][i], alone.metrics[k][0])


def test_identical_loops_give_empty_set():
    base, scen = stack_loops([loop(), loop()])
    assert scen == {}


def test_fuzzy_presets_with_separately_built_fis_stack():
    base, scen = stack_loops([loop("proposed"), loop("proposed", Kv=0.2)])
    assert list(scen) == ["switching.Kv"]   # the FIS's scaling does not depend on Kv


@pytest.mark.parametrize("other, match", [
    (lambda: loop("smc"), "law"),                                   # same structure, differing string field
    (lambda: loop("pid"), "blocks"),                                # other blocks
    (lambda: sc.closed_loop(sc.spherical_motor(dt=2e-3), sc.references.circle(0.3, 4.0, dt=2e-3),
                            sc.controller("smc-bl", dt=2e-3)), "dt"),
    (lambda: sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.step(0.1, dt=DT),
                            sc.controller("smc-bl", dt=DT)), "kernel type"),
])
def test_refuses_and_names_the_difference(other, match):
    with pytest.raises(ValueError, match=match):
        stack_loops([loop(), other()])


def test_bad_arguments():
    with pytest.raises(ValueError, match="at least one"):
        stack_loops([])
    with pytest.raises(TypeError, match="sequence"):
        stack_loops(loop())
    with pytest.raises(TypeError, match="closed_loop"):
        stack_loops([loop(), "x"])


def test_derived_initial_states_are_stacked():
    """The adaptive law's initial theta derives from K0: each row must start from its own loop's theta0."""
    loops = [loop("proposed-adaptive"), loop("proposed-adaptive", K0=0.002)]
    base, scen = stack_loops(loops)
    assert "x0.switching" in scen and scen["x0.switching"].shape == (2, 21)
    res = sc.run_batch(base, 0.5, scen, hf=False)
    for i, lp in enumerate(loops):
        alone = sc.run_batch(lp, 0.5, n=1, hf=False)
        np.testing.assert_array_equal(res.metrics["e_rms_total"][i], alone.metrics["e_rms_total"][0])


@pytest.mark.parametrize("n", [2, 3])
def test_scalar_fields_stacked_over_a_batch_equal_separate_runs(n):
    """The filter's scalar tau_f, stacked as (N,), reaches its law as (N, 1): each row equals its own loop."""
    loops = [loop("proposed", tau_f=t) for t in (0.05, 0.1, 0.2)[:n]]
    base, scen = stack_loops(loops)
    assert list(scen) == ["edot_filter.tau_f"]
    res = sc.run_batch(base, 0.3, scen, hf=False)
    for i, lp in enumerate(loops):
        alone = sc.run_batch(lp, 0.3, n=1, hf=False)
        np.testing.assert_array_equal(res.metrics["e_rms_total"][i], alone.metrics["e_rms_total"][0])


@dataclasses.dataclass(frozen=True)
class _AxisBroadcastFilter(FilteredDerivativeKernel):
    """A hand-written kernel that broadcasts a stacked scalar along the axes (the bug the probe catches)."""

    def output(self, t, x, u):
        return (u - x) / np.asarray(self.tau_f)

    def update(self, t, x, u):
        a = np.exp(-self.dt / np.asarray(self.tau_f))
        return a * x + (1.0 - a) * u


@pytest.mark.parametrize("n", [2, 3])
def test_kernels_that_do_not_batch_a_field_are_refused(n):
    """A scalar tau_f stacked as (N,) that broadcasts along the axes of (N, 3) signals (silently wrong for N = 3)."""
    loops = [loop("proposed", tau_f=t) for t in (0.05, 0.1, 0.2)[:n]]
    for lp in loops:
        blk = next(s for s in lp.syslist if s.name == "edot_filter")
        blk.kernel = _AxisBroadcastFilter(blk.kernel.tau_f, blk.kernel.dt)
    with pytest.raises(ValueError, match="tau_f"):
        stack_loops(loops)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_lambda_sweep_of_the_exact_fis_stacks_on_every_backend(backend):
    """The exact-centroid FIS gives +-1e-19 instead of 0 in another summation order (batch vs one row): the
    batch probe must not mistake that for a field that does not broadcast (it did on NumPy, so the lambda
    sweeps silently ran one by one), while a real broadcasting error is still refused (test above)."""
    if backend == "numba":
        pytest.importorskip("numba")
    loops = [loop("proposed", lam=lam) for lam in (2.0, 20.0, 160.0, 2560.0)]
    from spherectl._backend import backend as use

    with use(backend):
        base, scen = stack_loops(loops)
        assert "equivalent.k_d" in scen and "surface.lam" in scen
        res = sc.run_batch(base, 0.2, scen, hf=False)
        for i, lp in enumerate(loops):
            alone = sc.run_batch(lp, 0.2, n=1, hf=False)
            np.testing.assert_allclose(res.metrics["e_rms_total"][i], alone.metrics["e_rms_total"][0],
                                       rtol=1e-9, atol=0)


def test_probe_tolerates_a_channel_that_is_zero_in_every_row():
    """Hand-set vs tuned `proposed` (k_d and k_u differ): at the probe's random inputs one FIS channel is an
    exact 0 in *both* rows, computed as +-1e-19 in one summation order and 3e-19 in the other. A floor from
    that channel's own scale (1e-19) refused this valid batch on NumPy, so the tuned comparison failed there."""
    from spherectl._backend import backend as use
    from spherectl.controllers.presets import HAND_GAINS
    from spherectl.data import load_tuned_gains

    g = {**HAND_GAINS["proposed"], **load_tuned_gains()["presets"]["proposed"]["gains"]}
    loops = [loop("proposed", **HAND_GAINS["proposed"]), loop("proposed", **g)]
    for name in ("numpy", "auto"):
        with use(name):
            base, scen = stack_loops(loops)
            assert {"equivalent.k_d", "equivalent.k_u"} <= set(scen)
