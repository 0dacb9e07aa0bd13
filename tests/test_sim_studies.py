"""Studies: tidy tables, Monte Carlo / sweeps, resume from out_dir, Dask == local, quiet progress."""
import os

import numpy as np
import pytest

import spherectl as sc
from spherectl.sim import Table, monte_carlo, run_study, sweep
from spherectl.sim import studies

DT = 1e-3
T = 0.08


@pytest.fixture(scope="module")
def loop():
    return sc.closed_loop(sc.spherical_motor(dt=DT, disturbance=True), sc.references.circle(np.radians(20), 4.0, dt=DT),
                          sc.controller("smc-bl", dt=DT),
                          disturbance=sc.signals.band_limited_white_noise(1e-9, 0.01, seed=1, dt=DT))


@pytest.fixture(scope="module")
def mc_local(loop):
    return monte_carlo(loop, T, 12, seed=5, chunk_size=5)


def test_table_api(tmp_path):
    t = Table({"a": np.array([1, 2]), "b": np.array([[0.5, 1.5], [2.5, 3.5]]), "status": np.array(["ok", "failed"])})
    assert t.names == ["a", "b[0]", "b[1]", "status"] and len(t) == 2
    assert t.rows()[1] == {"a": 2, "b[0]": 2.5, "b[1]": 3.5, "status": "failed"}
    np.testing.assert_array_equal(t["b"], [[0.5, 1.5], [2.5, 3.5]])
    p = t.to_csv(tmp_path / "t.csv")
    lines = open(p).read().splitlines()
    assert lines[0] == "a,b[0],b[1],status" and lines[2] == "2,2.5,3.5,failed"
    assert t.summary()["b[0]"]["n"] == 1
    pd = pytest.importorskip("pandas")
    assert isinstance(t.to_pandas(), pd.DataFrame)


def test_monte_carlo_table(mc_local, loop):
    t = mc_local
    assert len(t) == 12 and (t["status"] == "ok").all()
    for col in ("motor.Ia", "motor.Ip", "disturbance.seed", "e_rms_total", "tau_tv[0]", "tau_hf[2]", "tau_energy[1]"):
        assert col in t
    assert len(np.unique(t["motor.Ia"])) == 12 and len(np.unique(t["disturbance.seed"])) == 12
    # independent of chunking, and reproducible from the seed
    assert monte_carlo(loop, T, 12, seed=5, chunk_size=12) == t
    other = monte_carlo(loop, T, 12, seed=6, chunk_size=12)
    assert not np.array_equal(other["e_rms_total"], t["e_rms_total"])


def test_sweep_grid(loop):
    t = sweep(loop, T, {"switching.K": [0.002, 0.004, 0.008], "surface.lam+equivalent.kd": [10.0, 20.0]},
              repeat=2, seed=3, chunk_size=4)
    assert len(t) == 12
    np.testing.assert_array_equal(t["switching.K"], np.repeat([0.002, 0.002, 0.004, 0.004, 0.008, 0.008], 2))
    assert set(t["disturbance.seed"].tolist()) == {3 * 1_000_003, 3 * 1_000_003 + 1}
    # bigger K, same lambda and seed: larger control variation
    k2, k8 = (t["switching.K"] == 0.002) & (t["disturbance.seed"] == t["disturbance.seed"][0]), \
        (t["switching.K"] == 0.008) & (t["disturbance.seed"] == t["disturbance.seed"][0])
    assert np.all(t["tau_tv[0]"][k8] > t["tau_tv[0]"][k2])


def test_resume_skips_finished_chunks(loop, tmp_path, monkeypatch, mc_local):
    calls = []
    real = studies._chunk_columns

    def counting(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(studies, "_chunk_columns", counting)
    first = monte_carlo(loop, T, 12, seed=5, chunk_size=5, out_dir=tmp_path)
    assert len(calls) == 3 and first == mc_local
    files = sorted(tmp_path.glob("chunk_*.npz"))
    assert len(files) == 3
    mtimes = [f.stat().st_mtime_ns for f in files]
    calls.clear()
    again = monte_carlo(loop, T, 12, seed=5, chunk_size=5, out_dir=tmp_path)
    assert calls == [] and again == first
    assert [f.stat().st_mtime_ns for f in files] == mtimes
    os.remove(files[1])
    again = monte_carlo(loop, T, 12, seed=5, chunk_size=5, out_dir=tmp_path)
    assert len(calls) == 1 and again == first
    # a different study in the same directory recomputes (fingerprint mismatch)
    calls.clear()
    with pytest.warns(studies.StudyChunkWarning, match="different scenarios"):
        monte_carlo(loop, T, 12, seed=7, chunk_size=5, out_dir=tmp_path)
    assert len(calls) == 3


def test_progress_quiet(loop, capsys):
    run_study(loop, 0.02, n=3, chunk_size=2)  # progress=None: only on a terminal
    run_study(loop, 0.02, n=3, chunk_size=2, progress=False)
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""


def test_dask_equals_local(loop, mc_local):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        t = monte_carlo(loop, T, 12, seed=5, chunk_size=5, client=client)
        addr = cluster.scheduler_address
        t2 = monte_carlo(loop, T, 12, seed=5, chunk_size=5, scheduler=addr)
    assert t == mc_local and t2 == mc_local


def test_progress_bar_counts_runs_not_chunks(loop, monkeypatch):
    """5 runs in chunks of 2: the bar's total is 5 and it ends at 5 (3 chunks of 2, 2 and 1 runs)."""
    from spherectl.sim import studies

    seen = {}

    class Bar:
        def __init__(self, total):
            seen["total"], seen["n"] = total, 0

        def update(self, k):
            seen["n"] += k

        def close(self):
            seen["closed"] = True

    monkeypatch.setattr(studies, "_progress", lambda progress, total, desc: Bar(total) if progress else None)
    run_study(loop, 0.02, n=5, chunk_size=2, progress=True)
    assert seen == {"total": 5, "n": 5, "closed": True}
