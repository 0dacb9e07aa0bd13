"""Simulation benchmarks (pytest-benchmark). Run:

    PYTHONPATH=. python -m pytest benchmarks/bench_sim.py --benchmark-only -q \
        --benchmark-group-by=group --benchmark-columns=min,mean,rounds

Every case sits next to its baseline in one group. Per-step numbers are
printed in ``extra_info`` (us per loop step / per plant-step).
"""
import numpy as np
import pytest

import spherectl as sc
from spherectl.fuzzy import paper_fis
from spherectl.motor import _numba_plant as nbp
from spherectl.sim import FusedLoop, initial_state, monte_carlo, run_batch, time_grid

DT = 1e-3


FIS = paper_fis()


def paper_loop(compiled_fis=False, seed=1):
    plant = sc.spherical_motor(dt=DT, disturbance=True)
    ref = sc.references.circle(np.radians(20), 4.0, dt=DT)
    dist = sc.signals.band_limited_white_noise(1e-9, 0.01, seed=seed, dt=DT)
    ctrl = sc.controller("proposed", dt=DT, fis=FIS.compile() if compiled_fis else FIS)
    return sc.closed_loop(plant, ref, ctrl, disturbance=dist)


# ---------------------------------------------------------------- single run: engine vs python-control
SINGLE = {}


def _single(case):
    """One run of the case; python-control runs a shorter horizon (it is ~100x slower), per-step cost compared."""
    loop = paper_loop()
    if case == "python-control":
        return sc.simulate(loop, 1.0, method="python-control"), 1.0
    be, compiled = {"engine numpy": ("numpy", False), "engine numba-plant": ("numba", False),
                    "engine compiled": ("numba", "auto")}[case]
    with nbp.backend(be):
        fl = FusedLoop(loop)
        t = time_grid(loop, 10.0)
        from spherectl.sim.engine import run_engine
        res = run_engine(fl, t, initial_state(loop)[None], record_states=True, compiled=compiled)
    return res, 10.0


@pytest.mark.benchmark(group="single run, paper loop (us per step), side by side")
@pytest.mark.parametrize("case", ["python-control", "engine numpy", "engine numba-plant", "engine compiled"])
def test_single_run(benchmark, case):
    if case != "engine numpy":
        pytest.importorskip("numba")
    _single(case)  # warm-up (numba compilation, caches)
    res, T = benchmark.pedantic(_single, args=(case,), rounds=1, iterations=1, warmup_rounds=0)
    per_step = benchmark.stats.stats.min / (T / DT) * 1e6
    benchmark.extra_info["us_per_step"] = per_step
    SINGLE[case] = (per_step, res)
    if "python-control" in SINGLE and case != "python-control":
        pc_us, pc = SINGLE["python-control"]
        benchmark.extra_info["speedup_vs_python_control"] = pc_us / per_step
        n = pc.time.size  # identical trajectories on the common horizon
        np.testing.assert_allclose(res.states[0, :n].T, pc.states, rtol=0, atol=1e-9)
        benchmark.extra_info["compiled"] = bool(getattr(res, "compiled", False))


# ---------------------------------------------------------------- Monte Carlo with parameter perturbation
@pytest.mark.benchmark(group="Monte Carlo, perturbed plant per run (us per plant step)")
@pytest.mark.parametrize("be", ["numpy", "numba"])
@pytest.mark.parametrize("N", [100, 1000, pytest.param(10000, marks=pytest.mark.full)])
def test_monte_carlo_perturbed(benchmark, N, be):
    if be == "numba":
        pytest.importorskip("numba")
    loop = paper_loop(compiled_fis=True)
    T = 0.5 if N <= 1000 else 0.1
    nominal = sc.MotorParams.default()
    params = sc.MotorParams.stack([nominal.perturbed(0.3, seed=i) for i in range(N)])
    scen = {"motor.params": params, "disturbance.seed": np.arange(N)}
    with nbp.backend(be):
        run_batch(loop, 0.005, sc.sim.take_scenarios(scen, [0, 1]))  # warm-up
        r = benchmark.pedantic(run_batch, args=(loop, T, scen), rounds=1, iterations=1)
    assert r.ok.all()
    benchmark.extra_info["us_per_plant_step"] = benchmark.stats.stats.min / (N * T / DT) * 1e6


# ---------------------------------------------------------------- batch engine vs N, numpy vs numba
@pytest.mark.benchmark(group="batch engine (us per plant-step)")
@pytest.mark.parametrize("be", ["numpy", "numba"])
@pytest.mark.parametrize("N", [1, 100, 1000, pytest.param(10000, marks=pytest.mark.full)])
def test_batch(benchmark, N, be):
    loop = paper_loop(compiled_fis=True)
    T = 0.2 if N <= 1000 else 0.1
    seeds = np.arange(N)
    with nbp.backend(be):
        run_batch(loop, 0.005, {"disturbance.seed": seeds[:2]})
        benchmark.pedantic(run_batch, args=(loop, T, {"disturbance.seed": seeds}), rounds=1, iterations=1)
    benchmark.extra_info["us_per_plant_step"] = benchmark.stats.stats.min / (N * T / DT) * 1e6


# ---------------------------------------------------------------- Dask: 1 vs 2 workers on a 1,000-run study
@pytest.mark.benchmark(group="dask 1000-run study")
@pytest.mark.full
@pytest.mark.parametrize("workers", [0, 1, 2])
def test_dask(benchmark, workers):
    loop = paper_loop(compiled_fis=True)
    T, n, chunk = 0.5, 1000, 125
    if workers == 0:
        benchmark.pedantic(monte_carlo, args=(loop, T, n), kwargs={"chunk_size": chunk}, rounds=1, iterations=1)
        return
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cl, distributed.Client(cl) as c:
        monte_carlo(loop, 0.01, 2 * workers, chunk_size=1, client=c)  # warm the workers (imports, numba cache)
        benchmark.pedantic(monte_carlo, args=(loop, T, n), kwargs={"chunk_size": chunk, "client": c},
                           rounds=1, iterations=1)
