"""Hypothesis over the surfaces of issue 24: tune() arguments and bounds, study out_dir states, and loops
sampled at dt values that compare equal to booleans. The right answer, or a clear refusal from spherectl.
"""
import importlib
import itertools
import os

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

import spherectl as sc
from spherectl.controllers.presets import _NON_NUMERIC, DEFAULT_GAINS
from spherectl.sim.fused import FusedLoop
from spherectl.sim.studies import StudyChunkWarning
from spherectl.tuning.space import PRESET_BOUNDS, Bound
from spherectl.tuning.tune import tune

from _refusal import FAST, SLOW, any_floats, junk, outcome

DT = 1e-3
TRAIN = sc.tuning.training_set(2, T=0.2, t_start=0.1, noise=False)
_tune_module = importlib.import_module("spherectl.tuning.tune")


# ---------------------------------------------------------------- tune(): arguments and bounds

def _synthetic(preset, candidates, sets, **kw):
    """Metrics of the candidates without simulating: RMS error grows with the distance of log10(gain) from 0.

    Every row "finishes", so a refusal can only come from the argument checks, and the best candidate is
    known in closed form (the one nearest gain 1 in log10).
    """
    P, S = len(candidates), 2
    d = np.array([sum(abs(np.log10(abs(v) + 1e-300)) for v in c.values()) for c in candidates])
    # 0.01 deg per decade, so that no candidate "loses the reference" (RMS > 1 deg) in the robust objective
    e = np.radians(0.01 * np.repeat(d[:, None], S, 1))
    return {"e_rms_total": e, "e_max_total": e, "tau_tv": np.zeros((P, S, 3)),
            "ok": np.ones((P, S), bool), "reason": np.full((P, S), "")}


gain_names = st.one_of(st.sampled_from(sorted({k for g in DEFAULT_GAINS.values() for k in g})),
                       st.text(max_size=3))
ends = st.one_of(any_floats, st.floats(-1e3, 1e3), st.integers(-5, 5))
scales = st.one_of(st.none(), st.sampled_from(["log", "lin", "LOG", "", "ln"]), junk)
budgets = st.one_of(st.integers(-3, 40), st.booleans(), st.floats(0, 40), st.text(max_size=2), st.none())
seeds = st.one_of(st.integers(-2, 5), st.booleans(), st.floats(0, 3), st.none())


@st.composite
def bounds_dicts(draw):
    preset = draw(st.sampled_from(sorted(PRESET_BOUNDS)))
    searched = st.sampled_from(sorted(PRESET_BOUNDS[preset]))  # gains the preset uses: mostly valid bounds
    names = draw(st.lists(st.one_of(searched, searched, gain_names), min_size=0, max_size=3, unique=True))
    b = {}
    for k in names:
        lo, hi = draw(st.one_of(st.tuples(ends, ends), st.floats(1e-4, 1.0).map(lambda x: (x, 10 * x))))
        scale = draw(scales)
        b[k] = (lo, hi) if scale is None else (lo, hi, scale)
    return preset, b


def _check_tuned(preset, bounds, r):
    assert r.preset == preset and set(r.gains) == set(bounds)
    assert np.isfinite(r.objective)
    for k, v in r.gains.items():
        assert k in DEFAULT_GAINS[preset] and k not in _NON_NUMERIC
        lo, hi = r.space[k].lo, r.space[k].hi
        assert lo - 1e-9 * abs(lo) <= v <= hi + 1e-9 * abs(hi), (k, v, lo, hi)
        # the preset accepts both ends and they give different controllers (the gain is used)
        assert sc.controller(preset, dt=DT, **{k: float(lo)}).gains[k] == float(lo)


@FAST
@given(bounds_dicts(), budgets, seeds)
@example(("smc-bl", {"K": (-1.0, 1.0)}), 10, 0)
@example(("proposed-adaptive", {"n_mf": (3, 9)}), 10, 0)
@example(("proposed-sta", {"tau_f": (0.01, 1.0)}), 10, 0)
@example(("smc-bl", {"lam": (1.0, 10.0, "log")}), 10, 0)
def test_tune_arguments_and_bounds(monkeypatch, case, budget, seed):
    preset, bounds = case
    monkeypatch.setattr(_tune_module, "evaluate_pooled", _synthetic)
    r, exc = outcome(lambda: tune(preset, train=TRAIN, budget=budget, seed=seed, bounds=bounds),
                     ("bound", "budget", "seed", "gain"))
    if exc is None:
        _check_tuned(preset, bounds, r)
        assert r.n_evaluations <= int(budget)


def test_tune_valid_bounds_find_the_closed_form_optimum(monkeypatch):
    """With the synthetic metrics the best gain is the one nearest 1 in log10: inside [0.1, 10] that is 1."""
    monkeypatch.setattr(_tune_module, "evaluate_pooled", _synthetic)
    r = tune("smc-bl", train=TRAIN, budget=200, seed=3, bounds={"K": (0.1, 10.0, "log")}, rule=False)
    _check_tuned("smc-bl", {"K": None}, r)
    assert abs(np.log10(r.gains["K"])) < 0.05 and r.n_evaluations <= 200


@FAST
@given(st.sampled_from(["nan", "-inf", "shape", "str", "none", "2d"]))
def test_tune_objective_returning_junk_is_spherectls_refusal(monkeypatch, kind):
    monkeypatch.setattr(_tune_module, "evaluate_pooled", _synthetic)

    def objective(m):
        n = m["ok"].shape[0]
        return {"nan": np.full(n, np.nan), "-inf": np.full(n, -np.inf), "shape": np.zeros(n + 1),
                "str": "abc", "none": None, "2d": np.zeros((n, 2))}[kind]

    _, exc = outcome(lambda: tune("smc-bl", train=TRAIN, budget=10, objective=objective, rule=False), ("objective",))
    assert exc is not None and not isinstance(exc, RuntimeError)


def test_tune_bounds_refusals_happen_before_any_simulation(monkeypatch):
    calls = []
    monkeypatch.setattr(_tune_module, "evaluate_pooled", lambda *a, **k: calls.append(1))
    for preset, b in (("smc-bl", {"K": (-1.0, 1.0)}), ("proposed-adaptive", {"n_mf": (3, 9)}),
                      ("proposed-sta", {"tau_f": (0.01, 1.0)}), ("pid", {"u_max": (-1.0, 1.0)}),
                      ("pid", {"lam": (2.0, 200.0)}), ("ctc", {"lam": (2.0, 200.0, "log")})):
        with pytest.raises(ValueError, match="bounds"):
            tune(preset, train=TRAIN, budget=10, bounds=b)
    assert not calls
    assert Bound(1e-3, 1.0, True).search == (-3.0, 0.0)


# ---------------------------------------------------------------- study out_dir states

LOOP = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                      sc.controller("smc-bl", dt=DT))
T_STUDY = 0.005
_counter = itertools.count()

STATES = ["missing-nested", "empty-folder", "file", "empty-string", "blank", "garbage-chunk", "foreign-npz",
          "bytes", "int", "none", "pathlib", "read-only"]


def _make_out_dir(base, state):
    d = base / f"case{next(_counter)}"
    if state == "missing-nested":
        return str(d / "a" / "b")
    if state == "empty-folder":
        d.mkdir()
        return str(d)
    if state == "file":
        d.write_text("not a folder")
        return str(d)
    if state == "empty-string":
        return ""
    if state == "blank":
        return "  "
    if state == "garbage-chunk":
        d.mkdir()
        (d / "chunk_00000.npz").write_bytes(b"\x00garbage")
        return str(d)
    if state == "foreign-npz":
        d.mkdir()
        np.savez(d / "chunk_00000.npz", x=np.zeros(3))
        return str(d)
    if state == "bytes":
        return os.fsencode(str(d))
    if state == "int":
        return 7
    if state == "none":
        return None
    if state == "pathlib":
        return d
    if state == "read-only":
        d.mkdir()
        d.chmod(0o500)
        return str(d)
    raise AssertionError(state)


@pytest.fixture(scope="module")
def reference_table():
    return {cs: sc.run_study(LOOP, T_STUDY, n=3, chunk_size=cs, hf=False) for cs in (1, 2, 3)}


@SLOW
@given(st.sampled_from(STATES), st.sampled_from([1, 2, 3]))
def test_study_out_dir_states(tmp_path_factory, reference_table, state, chunk_size):
    base = tmp_path_factory.mktemp("out")
    out = _make_out_dir(base, state)
    if state == "read-only" and os.access(out, os.W_OK):  # running as root: writable anyway
        state = "empty-folder"
    with pytest.warns(StudyChunkWarning) if state in ("garbage-chunk", "foreign-npz") else _no_warning():
        table, exc = outcome(lambda: sc.run_study(LOOP, T_STUDY, n=3, chunk_size=chunk_size, out_dir=out, hf=False),
                             ("out_dir",))
    if exc is not None:
        assert state in ("file", "empty-string", "blank", "bytes", "int", "read-only"), (state, exc)
        return
    assert table == reference_table[chunk_size]  # the same numbers as a study kept in memory
    if out is not None:
        files = sorted(os.listdir(out))
        assert files == [f"chunk_{c:05d}.npz" for c in range(-(-3 // chunk_size))]
        again = sc.run_study(LOOP, T_STUDY, n=3, chunk_size=chunk_size, out_dir=out, hf=False)  # resumed
        assert again == table


class _no_warning:
    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("error", StudyChunkWarning)

    def __exit__(self, *exc):
        return self._w.__exit__(*exc)


# ---------------------------------------------------------------- loops sampled at dt == True

BOOLEAN_LIKE = [1.0, 1, np.float64(1.0), np.int64(1), np.float32(1.0), True, np.bool_(True), False, 0, 0.0,
                0.5, 2.0]


@FAST
@given(st.sampled_from(BOOLEAN_LIKE))
def test_loop_sampled_at_a_boolean_like_dt(dt):
    plant, exc = outcome(lambda: sc.spherical_motor(dt=dt), ("dt",))
    if exc is not None:  # python-control's dt=True ("unspecified") is no sample time for spherectl
        assert isinstance(dt, (bool, np.bool_)) and isinstance(exc, TypeError)
        return
    assert not isinstance(dt, (bool, np.bool_))
    if dt:
        L = sc.closed_loop(plant, sc.references.circle(0.3, 40.0, dt=dt), sc.controller("smc-bl", dt=dt, lam=0.1))
        r = sc.simulate(L, 2 * float(dt), on_fail="return")
        np.testing.assert_array_equal(r.time, np.arange(3) * float(dt))  # sampled: one point per dt
        b = sc.run_batch(L, 2 * float(dt), n=1, hf=False, cutoff=0.1 / float(dt))
        np.testing.assert_array_equal(b.time, r.time)
        assert FusedLoop(L).dt == float(dt)
    from spherectl.loops import sample_time

    assert sample_time(plant) == float(dt)
