"""Several studies one after another on one Dask client, each bit-identical to a local run (issue 26).

The bug: the loop bytes were scattered under a content-derived key; the second study on the same
client reused that key while the scheduler released the first study's copy, and its chunks failed with
``FutureCancelledError ... lost dependencies`` ("Could not find data ['bytes-...']").
"""
import numpy as np
import pytest

import spherectl as sc
from spherectl.sim import run_study, studies

distributed = pytest.importorskip("distributed")

DT = 1e-3
T = 0.04


def _equal(a, b):
    assert a.names == b.names
    for k in a.names:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        np.testing.assert_array_equal(x, y, err_msg=k)  # NaN == NaN here, bits otherwise


def test_repeated_studies_on_one_client_equal_local():
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                          sc.controller("smc-bl", dt=DT))
    scen = {"switching.K": np.linspace(0.002, 0.006, 9)}
    scen2 = {"switching.K": np.linspace(0.003, 0.005, 5)}
    local, local2 = run_study(loop, T, scen, chunk_size=4), run_study(loop, T, scen2, chunk_size=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        for _ in range(3):  # same loop, same client: as anyone re-running a notebook cell does
            _equal(run_study(loop, T, scen, chunk_size=4, client=client), local)
        _equal(run_study(loop, T, scen2, chunk_size=2, client=client), local2)


def test_a_dask_task_runs_one_compute_thread(monkeypatch):
    from spherectl.sim.compiled import threads

    seen = []
    real = studies.run_batch

    def spy(*a, **k):
        seen.append(threads())
        return real(*a, **k)

    monkeypatch.setattr(studies, "run_batch", spy)
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                          sc.controller("smc", dt=DT))
    old = sc.sim.compiled.set_threads(4)
    try:
        studies._chunk_columns(loop, 0.005, {"switching.K": np.array([0.004])}, {}, "auto", 1)  # as a Dask task
        studies._chunk_columns(loop, 0.005, {"switching.K": np.array([0.004])}, {}, "auto")  # in-process
    finally:
        sc.sim.compiled.set_threads(old)
    assert seen == [1, 4]
