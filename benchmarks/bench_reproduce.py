"""The main job, ``spherectl reproduce`` (full horizons), in the ways a user runs it, side by side.

Run (one session; ``-s`` prints the table; about 2 minutes)::

    python -m pytest benchmarks/bench_reproduce.py --benchmark-only -q -s --benchmark-columns=min,rounds

Cases (the same ``results.csv`` in every case: checked against the first):

* ``numba-jobs-auto``: the compiled loop step, one worker process per CPU (what the CLI does);
* ``numba-jobs-1``: the compiled loop step, everything in this process;
* ``numpy-jobs-auto``: ``spherectl.set_backend("numpy")``, the README's first command without the numba
  extra (the tuned comparison is then skipped, as ``reproduce(tuned="auto")`` does);
* ``numpy-jobs-auto-tuned``: the same with the tuned comparison (``--tuned``), for the record.

A warm-up run first fills numba's caches (the first run on a machine compiles every loop step once and is
not what is measured here). The README's targets are ``<= 20 s`` with numba and ``<= 60 s`` NumPy-only.
"""
import time

import pytest

import spherectl as sc
from spherectl.experiments.reproduce import reproduce
from spherectl.experiments.reproduce_tasks import default_jobs

pytest.importorskip("numba")
pytestmark = pytest.mark.full  # five full reproduce runs

CASES = {"numba-jobs-auto": ("auto", "auto", "auto"), "numba-jobs-1": ("auto", 1, "auto"),
         "numpy-jobs-auto": ("numpy", "auto", "auto"), "numpy-jobs-auto-tuned": ("numpy", "auto", True)}
RESULTS = {}


def _run(tmp, backend, jobs, tuned):
    with sc.sim.backend(backend):
        reproduce(tmp, log=lambda *a: None, jobs=jobs, tuned=tuned)
    return (tmp / "results.csv").read_text()


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """One run to fill the compile caches; its results.csv is the reference."""
    return _run(tmp_path_factory.mktemp("warm"), "auto", "auto", "auto")


@pytest.mark.parametrize("case", list(CASES))
def test_reproduce(benchmark, case, warm, tmp_path):
    backend, jobs, tuned = CASES[case]
    t0 = time.perf_counter()
    csv = benchmark.pedantic(_run, args=(tmp_path, backend, jobs, tuned), rounds=1, iterations=1)
    RESULTS[case] = time.perf_counter() - t0
    assert csv == warm, "results.csv differs between backends or job counts"
    benchmark.extra_info.update(seconds=RESULTS[case], cpus=default_jobs())
    if len(RESULTS) == len(CASES):
        base = RESULTS["numba-jobs-auto"]
        print("\nspherectl reproduce (warm caches): " + ", ".join(
            f"{k} {v:.1f} s ({v / base:.2f}x)" for k, v in RESULTS.items()))
