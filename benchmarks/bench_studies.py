"""Studies at the C limit (issue 26): batches with in-step metrics, cold start, Dask, side by side with C.

Run (one session; ``-s`` prints the per-step summary)::

    PYTHONPATH=. python -m pytest benchmarks/bench_studies.py --benchmark-only -q -s \
        --benchmark-group-by=group --benchmark-columns=min,mean,rounds

Cases (``extra_info["us_per_step"]`` is wall time per step of one row, i.e. per row-step):

* ``batch``: ``smc-bl`` at ``N`` rows (default 10,000; ``SPHERECTL_BENCH_N``) for ``T`` s at 1 kHz
  (default 10; ``SPHERECTL_BENCH_T``), rows differing by a +-30 % inertia perturbation: default
  metrics, ``hf=False``, ``metrics=False``; the hand-written C loop of the same maths
  (``benchmarks/c/smc_bl_batch.c``, ``gcc -O2``, one core, nothing recorded) on the same rows.
  Targets: default metrics <= 2x C, ``hf=False`` <= 1x C (wall time on 2 cores against C on one).
* ``single``: ``N = 1``, default metrics (target <= 2 us per step) and ``metrics=False``.
* ``fis``: ``proposed`` with the exact Mamdani FIS and with the lookup table, ``hf=False``, ``N``
  rows (default 1000; ``SPHERECTL_BENCH_FIS_N``); targets exact <= 1 us, lookup <= 1.5x C.
* ``cold``: fresh subprocesses with an empty cache (``SPHERECTL_CACHE_DIR`` a new folder): the first
  ``run_batch`` of a new loop structure (target <= 3 s), then a second ``N`` in the same process
  (target <= 1 s more), then a new process after ``spherectl warmup`` (target <= 0.5 s).
* ``dask``: a ``smc-bl`` study (``SPHERECTL_BENCH_DASK_N`` rows, default 2000, 4 s) on a local
  cluster of 1 and of 2 worker processes (``threads_per_worker=1``); target 2 workers >= 1.8x one,
  both bit-identical to the local run.

Each batch case runs once per round (they are long); numbers on a loaded machine are noisy: compare
ratios within one session, on a quiet machine.
"""
import ctypes
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import pytest

import spherectl as sc
from spherectl.motor.params import coefficients

pytest.importorskip("numba")

DT = 1e-3
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
N = int(os.environ.get("SPHERECTL_BENCH_N", 10000))
T = float(os.environ.get("SPHERECTL_BENCH_T", 10.0))
FIS_N = int(os.environ.get("SPHERECTL_BENCH_FIS_N", 1000))
DASK_N = int(os.environ.get("SPHERECTL_BENCH_DASK_N", 2000))
RESULTS = {}


def make_loop(name="smc-bl", fis=None):
    kw = {"fis": fis} if fis is not None else {}
    return sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.35, 4.0, dt=DT),
                          sc.controller(name, dt=DT, **kw))


def perturbed(n):
    return [sc.MotorParams.default().perturbed(0.3, seed=i) for i in range(n)]


class _HandPar(ctypes.Structure):
    _fields_ = [("Ia", ctypes.c_double), ("Ip", ctypes.c_double), ("f", ctypes.c_double * 3),
                ("mgl", ctypes.c_double), ("lam", ctypes.c_double * 3), ("K", ctypes.c_double * 3),
                ("phi", ctypes.c_double * 3), ("r", ctypes.c_double), ("w", ctypes.c_double),
                ("spin", ctypes.c_double), ("ph", ctypes.c_double), ("nsub", ctypes.c_int)]


@pytest.fixture(scope="module")
def hand():
    """The hand-written C batch loop (gcc -O2), its parameter rows and a check against the compiled step."""
    d = tempfile.mkdtemp()
    so = os.path.join(d, "hand.so")
    try:
        subprocess.run(["gcc", "-O2", "-fPIC", "-shared", os.path.join(HERE, "c", "smc_bl_batch.c"), "-o", so, "-lm"],
                       check=True)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("no working gcc")
    lib = ctypes.CDLL(so)
    loop = make_loop()
    fl = sc.sim.FusedLoop(loop)
    eq, sw = fl.kernels[fl.block_index("equivalent")], fl.kernels[fl.block_index("switching")]
    rk, pk = fl.kernels[fl.block_index("reference")], fl.kernels[fl.block_index("motor")]
    lam = np.broadcast_to(np.asarray(eq.kd, float), (3,))

    def par(params):
        Ia, Ip, fr, mgl = coefficients(params)
        return _HandPar(float(Ia), float(Ip), (ctypes.c_double * 3)(*np.broadcast_to(fr, 3)), float(mgl),
                        (ctypes.c_double * 3)(*lam), (ctypes.c_double * 3)(*np.broadcast_to(sw.K, 3)),
                        (ctypes.c_double * 3)(*np.broadcast_to(sw.phi, 3)), float(rk.radius), float(rk.omega),
                        float(rk.spin_rate), float(rk.phase), int(pk.substeps))

    # the C loop computes the compiled loop's trajectory (its own summation order: not bit-identical)
    t = sc.sim.time_grid(loop, 1.0)
    x0 = sc.sim.initial_state(loop)
    resp = sc.simulate(loop, 1.0)
    q = np.zeros((t.size, 3))
    x = x0[:6].copy()
    dp = ctypes.POINTER(ctypes.c_double)
    p1 = par(sc.MotorParams.default())
    lib.hand_single(ctypes.byref(p1), ctypes.c_double(DT), ctypes.c_int64(t.size), x.ctypes.data_as(dp),
                    q.ctypes.data_as(dp))
    assert np.abs(q - sc.analysis.metrics.signal(resp, "q")).max() < 1e-9
    return lib, par, x0[:6]


def _per_step(benchmark, key, rows, steps):
    us = benchmark.stats.stats.min / (rows * steps) * 1e6
    benchmark.extra_info["us_per_step"] = us
    RESULTS[key] = us
    return us


def _c_batch(lib, par, x0, n, steps):
    arr = (_HandPar * n)(*[par(p) for p in perturbed(n)])
    dp = ctypes.POINTER(ctypes.c_double)

    def run():
        x = np.tile(x0, (n, 1))
        lib.hand_batch(arr, ctypes.c_double(DT), ctypes.c_int64(steps), ctypes.c_int64(n), x.ctypes.data_as(dp), None)
        return x
    return run


@pytest.mark.parametrize("case", ["default", "hf=False", "metrics=False", "C"])
def test_batch(benchmark, hand, case):
    benchmark.group = f"batch smc-bl N={N} T={T:g}"
    steps = int(round(T / DT)) + 1
    if case == "C":
        lib, par, x0 = hand
        benchmark.pedantic(_c_batch(lib, par, x0, N, steps), rounds=1, iterations=1)
    else:
        loop = make_loop()
        scen = {"motor.params": perturbed(N)}
        kw = {"default": {}, "hf=False": {"hf": False}, "metrics=False": {"metrics": False}}[case]
        sc.run_batch(loop, 0.01, {"motor.params": perturbed(2)}, **kw)  # compiled before the round
        benchmark.pedantic(lambda: sc.run_batch(loop, T, scen, progress=False, **kw), rounds=1, iterations=1)
    _per_step(benchmark, ("batch", case), N, steps)


@pytest.mark.parametrize("case", ["default", "metrics=False", "C"])
def test_single(benchmark, hand, case):
    benchmark.group = f"single smc-bl N=1 T={T:g}"
    steps = int(round(T / DT)) + 1
    if case == "C":
        lib, par, x0 = hand
        benchmark.pedantic(_c_batch(lib, par, x0, 1, steps), rounds=3, iterations=1)
    else:
        loop = make_loop()
        kw = {} if case == "default" else {"metrics": False}
        sc.run_batch(loop, 0.01, n=1, **kw)
        benchmark.pedantic(lambda: sc.run_batch(loop, T, n=1, progress=False, **kw), rounds=3, iterations=1)
    _per_step(benchmark, ("single", case), 1, steps)


@pytest.mark.parametrize("fis", ["exact", "lookup"])
def test_fis_batch(benchmark, fis):
    benchmark.group = f"fis proposed N={FIS_N} hf=False"
    Tf = min(T, 2.0)
    steps = int(round(Tf / DT)) + 1
    from spherectl.fuzzy import paper_fis

    loop = make_loop("proposed", fis=None if fis == "exact" else paper_fis().compile())
    scen = {"motor.params": perturbed(FIS_N)}
    sc.run_batch(loop, 0.01, {"motor.params": perturbed(2)}, hf=False)
    benchmark.pedantic(lambda: sc.run_batch(loop, Tf, scen, hf=False, progress=False), rounds=1, iterations=1)
    _per_step(benchmark, ("fis", fis), FIS_N, steps)


_COLD = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np, spherectl as sc
t1 = time.perf_counter()
dt = 1e-3
loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt), sc.controller("smc-bl", dt=dt))
sc.run_batch(loop, 0.1, n=1, progress=False)
t2 = time.perf_counter()
sc.run_batch(loop, 0.1, n=10, progress=False)
t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first": t2 - t1, "second_n": t3 - t2}))
"""


def _fresh(cache, *argv):
    env = dict(os.environ, SPHERECTL_CACHE_DIR=cache, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = subprocess.run([sys.executable, *argv], env=env, capture_output=True, text=True, timeout=3600)
    if res.returncode:
        raise RuntimeError(f"fresh process failed:\n{res.stderr[-3000:]}")
    return res


@pytest.mark.full
def test_cold_start(benchmark):
    """First run_batch of a new structure (empty cache), a second N, and a new process after warmup."""
    benchmark.group = "cold start"
    cache = tempfile.mkdtemp(prefix="spherectl-cold-")
    out = {}

    def run():
        cold = json.loads(_fresh(cache, "-c", _COLD).stdout.strip().splitlines()[-1])
        _fresh(cache, "-c", "from spherectl.cli import main; main(['warmup', '--preset', 'smc-bl'])")
        warm = json.loads(_fresh(cache, "-c", _COLD).stdout.strip().splitlines()[-1])
        out.update(first=cold["first"], second_n=cold["second_n"], after_warmup=warm["first"])
    benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(out)
    RESULTS[("cold", "first simulate (s)")] = out["first"]
    RESULTS[("cold", "second N (s)")] = out["second_n"]
    RESULTS[("cold", "after warmup (s)")] = out["after_warmup"]


@pytest.mark.full
@pytest.mark.parametrize("workers", [1, 2])
def test_dask(benchmark, workers):
    distributed = pytest.importorskip("distributed")
    benchmark.group = f"dask smc-bl study {DASK_N} x 4 s"
    loop = make_loop()
    scen = {"motor.params": perturbed(DASK_N)}
    local = sc.sim.run_study(loop, 0.01, {"motor.params": perturbed(4)})  # compiled here (and cached on disk)
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        # every worker loads the step (one chunk per row, so that each worker gets some) before the timed study
        client.wait_for_workers(workers)
        sc.sim.run_study(loop, 0.01, {"motor.params": perturbed(8 * workers)}, chunk_size=1, client=client)
        res = {}
        benchmark.pedantic(lambda: res.setdefault("t", sc.sim.run_study(loop, 4.0, scen, chunk_size=250,
                                                                          client=client)), rounds=1, iterations=1)
    local = sc.sim.run_study(loop, 4.0, scen, chunk_size=250)
    for k in local.names:
        np.testing.assert_array_equal(np.asarray(res["t"][k]), np.asarray(local[k]), err_msg=k)
    RESULTS[("dask", f"{workers} worker(s) (s)")] = benchmark.stats.stats.min


def teardown_module(module):
    if not RESULTS:
        return
    c = RESULTS.get(("batch", "C"))
    print("\n\nissue 26 summary (us per row-step unless marked s)")
    for (grp, case), v in RESULTS.items():
        ratio = f"  ({v / c:.2f}x C)" if c and grp in ("batch", "fis") and case != "C" else ""
        print(f"  {grp:7s} {case:22s} {v:9.4f}{ratio}")
    d1, d2 = RESULTS.get(("dask", "1 worker(s) (s)")), RESULTS.get(("dask", "2 worker(s) (s)"))
    if d1 and d2:
        print(f"  dask speed-up 2 vs 1 workers: {d1 / d2:.2f}x")
