"""The actuator experiment's inner loop: the four ``i_max`` scenarios of one controller with the coil chain
(allocator + PM torque model) in the loop, compiled batch against the NumPy paths, side by side.

Run (one session; ``-s`` prints the ratios)::

    python -m pytest benchmarks/bench_actuator.py --benchmark-only -q -s --benchmark-columns=min,mean,rounds

Cases (``smc-bl``, uncertainty 0.3, noise 0.4, i_max 2, 0.02, 0.01, 0.005 A, a
short horizon ``T_BENCH``; reported per scenario step):

* ``compiled-batch``: the four scenarios as one batch on the compiled loop step (numba twins);
* ``numpy-batch``: the same batch on the NumPy engine (``spherectl.set_backend("numpy")``);
* ``numpy-one-by-one``: the four runs one after the other on NumPy (what
  ``spherectl reproduce`` did before coil scenarios were batched).

Every case gives the same metrics (checked). Compilation happens in a warm-up
call, never inside a timed round. Numbers are only comparable as ratios from one session.
"""
import numpy as np
import pytest

import spherectl as sc
from spherectl.experiments.paper import actuator_scenarios
from spherectl.experiments.scenario import run_many

pytest.importorskip("numba")

T_BENCH = 0.5
RESULTS = {}
CASES = {"compiled-batch": ("auto", True), "numpy-batch": ("numpy", True), "numpy-one-by-one": ("numpy", False)}


def _scenarios():
    return [s.replace(T=T_BENCH, t_start=0.1) for s in actuator_scenarios() if s.controller == "smc-bl"]


def _run(backend, batch):
    with sc.sim.backend(backend):
        return run_many(_scenarios(), batch=batch)


@pytest.fixture(scope="module")
def reference():
    res = _run("auto", True)  # warm-up: compiles the batched step
    return [r.metrics["rms_e_deg"] for r in res]


@pytest.mark.parametrize("case", list(CASES))
def test_actuator_experiment(benchmark, reference, case):
    backend, batch = CASES[case]
    res = benchmark.pedantic(_run, args=(backend, batch), rounds=3 if case == "compiled-batch" else 1,
                             warmup_rounds=0)
    assert np.allclose([r.metrics["rms_e_deg"] for r in res], reference, rtol=1e-9)
    steps = len(res) * int(round(T_BENCH / res[0].case.dt))
    RESULTS[case] = benchmark.stats.stats.min / steps * 1e6


def teardown_module(module):
    if len(RESULTS) < len(CASES):
        return
    base = RESULTS["numpy-one-by-one"]
    print("\nactuator experiment, us per scenario step (ratio to NumPy one by one):")
    for case, us in RESULTS.items():
        print(f"  {case:18s} {us:9.1f} us   x{base / us:6.1f}")
