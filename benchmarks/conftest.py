"""pytest configuration of the benchmarks (pytest-benchmark).

``python -m pytest benchmarks --benchmark-only`` collects the ``bench_*.py``
files once (``python_files`` in ``pyproject.toml`` lists ``bench_*.py``; the hook
below collects them only where ``python_files`` does not) and
runs the quick set (a few minutes; the studies' batches at 2,000 rows). Benchmarks
marked ``full`` (the main job run five times, the tuner, the cold-start and Dask
studies, the compiled Monte Carlo) are deselected unless ``--bench-full`` is given,
which also runs the studies at 10,000 rows. Warm-up is on unless
``--benchmark-warmup`` is given explicitly, and a session fixture compiles the
numba kernels (plant step, FIS) before the first benchmark starts, so that
compilation never lands in a measured round. Numbers are only comparable as
ratios measured side by side in one session.
"""
from __future__ import annotations

import warnings

import pytest


def pytest_collect_file(file_path, parent):
    """Collect ``bench_*.py`` as test modules, unless ``python_files`` already does (then pytest collects it once).

    ``pyproject.toml`` lists ``bench_*.py`` in ``python_files``; this hook serves a copy of this conftest in a
    project that does not (e.g. the guide's example), and never collects a file twice.
    """
    import fnmatch

    if file_path.suffix != ".py" or not file_path.name.startswith("bench_"):
        return None
    if any(fnmatch.fnmatch(file_path.name, pat) for pat in parent.config.getini("python_files")):
        return None
    return pytest.Module.from_parent(parent, path=file_path)


def pytest_addoption(parser):
    parser.addoption("--bench-full", action="store_true", default=False,
                     help="also run the benchmarks marked 'full' (tens of minutes; see README 'Speed')")


def pytest_collection_modifyitems(config, items):
    """Deselect the ``full`` benchmarks unless ``--bench-full`` (reported as deselected, not skipped)."""
    if config.getoption("--bench-full"):
        return
    full = [it for it in items if it.get_closest_marker("full") is not None]
    if full:
        config.hook.pytest_deselected(items=full)
        items[:] = [it for it in items if it.get_closest_marker("full") is None]


def pytest_report_header(config):
    if not config.getoption("--bench-full"):
        return "benchmarks: quick set (the 'full' set runs with --bench-full)"
    return "benchmarks: quick and full sets"


#: Batch sizes of ``bench_studies.py`` in the quick set (the full set, and the README's tables, use 10,000 and
#: 2,000 rows); an explicit ``SPHERECTL_BENCH_N`` / ``SPHERECTL_BENCH_DASK_N`` wins either way.
QUICK_STUDY_ROWS = {"SPHERECTL_BENCH_N": "2000", "SPHERECTL_BENCH_DASK_N": "500"}


def pytest_configure(config):
    """Turn pytest-benchmark's warm-up on by default (its own default is on for PyPy only); quick-set batch sizes."""
    import os

    config.addinivalue_line("markers", "full: long benchmark, run only with --bench-full")
    if not config.getoption("--bench-full"):
        for k, v in QUICK_STUDY_ROWS.items():
            os.environ.setdefault(k, v)
    given = any(str(a).startswith("--benchmark-warmup") and not str(a).startswith("--benchmark-warmup-iter")
                for a in config.invocation_params.args)
    if not given and hasattr(config.option, "benchmark_warmup"):
        config.option.benchmark_warmup = True


def _warm_numba():
    """Compile the numba kernels once (no-op without numba)."""
    import numpy as np

    import spherectl as sc
    from spherectl.fuzzy import paper_fis

    if not sc.sim.numba_available():
        return []
    dt = 1e-3
    with sc.sim.backend("numba"):
        loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(np.radians(20), 4.0, dt=dt),
                              sc.controller("proposed", dt=dt))
        sc.simulate(loop, 5 * dt, method="fused")
        sc.run_batch(loop, 5 * dt, {"motor.params": sc.motor.MotorParams.stack([sc.MotorParams.default()] * 2)})
    fis = paper_fis(backend="numba")
    fis(0.1, 0.2), fis(np.zeros(4), np.zeros(4))
    return ["plant step", "batch step", "paper FIS"]


@pytest.fixture(scope="session", autouse=True)
def numba_warmup():
    """Session-wide warm-up of the numba kernels; returns what was compiled."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _warm_numba()
