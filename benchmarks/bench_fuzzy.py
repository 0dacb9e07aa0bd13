"""Benchmarks of spherectl.fuzzy against scikit-fuzzy and pyfuzzylite (pytest-benchmark).

Run:  python -m pytest benchmarks/bench_fuzzy.py --benchmark-only -q

Groups (compare within a group):
  single  -- one (e, edot) point per call, the paper FIS (Table 1)
  axes3   -- 3 points per call (one per motor axis, the controller's per-sample call)
  batch   -- 100,000 points per call (fuzzylite: 2,000 points, it is ~1 ms/point)

Peers are built with the same 7x7 rules and sets:
  * scikit-fuzzy 0.5 ``ControlSystemSimulation(cache=False)`` on universes
    sampled every 0.01 (output universe [-113.33, 113.33] so that the end
    triangles are not truncated, as in ``paper_fis()``); inputs vary per call.
  * pyfuzzylite 8 ``Engine.process()`` with ``Centroid()`` at its default
    resolution (1000 samples of the output range).
"""
import itertools

import numpy as np
import pytest

import spherectl.fuzzy as F
from spherectl.fuzzy.paper import EDOT_LABELS, E_LABELS, TAU_LABELS, load_table1

H_E, H_D, H_T = 1 / 3, 2.0, 170 / 6
PE, PD, PT = np.linspace(-1, 1, 7), np.linspace(-6, 6, 7), np.linspace(-85, 85, 7)
RNG = np.random.default_rng(0)
POINTS = RNG.uniform([-1, -6], [1, 6], size=(1000, 2))
N_BATCH = 100_000
BATCH = RNG.uniform([-1, -6], [1, 6], size=(N_BATCH, 2))
N_FL_BATCH = 2_000


@pytest.fixture(scope="module")
def fis_numba():
    f = F.paper_fis(backend="numba")
    f(0.1, 0.2), f(BATCH[:10, 0], BATCH[:10, 1])  # compile
    return f


@pytest.fixture(scope="module")
def fis_numpy():
    return F.paper_fis(backend="numpy")


@pytest.fixture(scope="module")
def lut():
    return F.paper_fis().compile((201, 201))


@pytest.fixture(scope="module")
def skf_sim():
    pytest.importorskip("networkx")
    fuzz = pytest.importorskip("skfuzzy")
    ctrl = pytest.importorskip("skfuzzy.control")
    step = 0.01
    ue, ud = np.arange(-1, 1 + step / 2, step), np.arange(-6, 6 + step / 2, step)
    ut = np.arange(-85 - H_T, 85 + H_T + step / 2, step)
    A, B, C = ctrl.Antecedent(ue, "e"), ctrl.Antecedent(ud, "edot"), ctrl.Consequent(ut, "tau")
    for lab, p in zip(E_LABELS, PE):
        A[lab] = fuzz.trimf(ue, [p - H_E, p, p + H_E])
    for lab, p in zip(EDOT_LABELS, PD):
        B[lab] = fuzz.trimf(ud, [p - H_D, p, p + H_D])
    for lab, p in zip(TAU_LABELS, PT):
        C[lab] = fuzz.trimf(ut, [p - H_T, p, p + H_T])
    _, _, table = load_table1()
    rules = [ctrl.Rule(A[E_LABELS[i]] & B[EDOT_LABELS[j]], C[table[i][j]]) for i in range(7) for j in range(7)]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)


@pytest.fixture(scope="module")
def fl_engine():
    fl = pytest.importorskip("fuzzylite")
    _, _, table = load_table1()
    return fl.Engine(
        name="paper",
        input_variables=[
            fl.InputVariable(name="e", minimum=-1, maximum=1, lock_range=True,
                             terms=[fl.Triangle(n, p - H_E, p, p + H_E) for n, p in zip(E_LABELS, PE)]),
            fl.InputVariable(name="edot", minimum=-6, maximum=6, lock_range=True,
                             terms=[fl.Triangle(n, p - H_D, p, p + H_D) for n, p in zip(EDOT_LABELS, PD)])],
        output_variables=[fl.OutputVariable(
            name="tau", minimum=-85 - H_T, maximum=85 + H_T, lock_range=False, aggregation=fl.Maximum(),
            defuzzifier=fl.Centroid(), default_value=0.0,
            terms=[fl.Triangle(n, p - H_T, p, p + H_T) for n, p in zip(TAU_LABELS, PT)])],
        rule_blocks=[fl.RuleBlock(name="rb", conjunction=fl.Minimum(), disjunction=fl.Maximum(),
                                  implication=fl.Minimum(), activation=fl.General(), rules=[
            fl.Rule.create(f"if e is {E_LABELS[i]} and edot is {EDOT_LABELS[j]} then tau is {table[i][j]}")
            for i in range(7) for j in range(7)])])


def _cycler():
    it = itertools.cycle(POINTS.tolist())
    return lambda: next(it)


# ------------------------------------------------------------------ single point
@pytest.mark.benchmark(group="single")
def test_single_ours_numba(benchmark, fis_numba):
    nxt = _cycler()
    benchmark(lambda: fis_numba(*nxt()))


@pytest.mark.benchmark(group="single")
def test_single_ours_numpy(benchmark, fis_numpy):
    nxt = _cycler()
    benchmark(lambda: fis_numpy(*nxt()))


@pytest.mark.benchmark(group="single")
def test_single_ours_lookup(benchmark, lut):
    nxt = _cycler()
    benchmark(lambda: lut(*nxt()))


@pytest.mark.benchmark(group="single")
def test_single_skfuzzy(benchmark, skf_sim):
    nxt = _cycler()

    def run():
        e, d = nxt()
        skf_sim.input["e"], skf_sim.input["edot"] = e, d
        skf_sim.compute()
        return skf_sim.output["tau"]

    benchmark.pedantic(run, rounds=30, iterations=1, warmup_rounds=2)


@pytest.mark.benchmark(group="single")
def test_single_fuzzylite(benchmark, fl_engine):
    nxt = _cycler()
    ie, idot = fl_engine.input_variables

    def run():
        ie.value, idot.value = nxt()
        fl_engine.process()
        return fl_engine.output_variables[0].value

    benchmark.pedantic(run, rounds=50, iterations=1, warmup_rounds=2)


# ------------------------------------------------------------------ 3 axes per call
@pytest.mark.benchmark(group="axes3")
@pytest.mark.parametrize("which", ["numba", "numpy", "lookup"])
def test_axes3_ours(benchmark, which, fis_numba, fis_numpy, lut):
    f = {"numba": fis_numba, "numpy": fis_numpy, "lookup": lut}[which]
    e, d = POINTS[:3, 0].copy(), POINTS[:3, 1].copy()
    benchmark(f, e, d)


# ------------------------------------------------------------------ batch
@pytest.mark.benchmark(group="batch")
@pytest.mark.parametrize("which", ["numba", "numpy", "lookup"])
def test_batch_ours(benchmark, which, fis_numba, fis_numpy, lut):
    f = {"numba": fis_numba, "numpy": fis_numpy, "lookup": lut}[which]
    e, d = BATCH[:, 0].copy(), BATCH[:, 1].copy()
    benchmark.extra_info["points"] = N_BATCH
    rounds = 3 if which == "numpy" else 10
    out = benchmark.pedantic(f, args=(e, d), rounds=rounds, iterations=1, warmup_rounds=1)
    assert out.shape == (N_BATCH,)


@pytest.mark.benchmark(group="batch")
def test_batch_fuzzylite_vectorised(benchmark, fl_engine):
    e, d = BATCH[:N_FL_BATCH, 0].copy(), BATCH[:N_FL_BATCH, 1].copy()
    ie, idot = fl_engine.input_variables
    benchmark.extra_info["points"] = N_FL_BATCH

    def run():
        ie.value, idot.value = e, d
        fl_engine.process()
        return fl_engine.output_variables[0].value

    out = benchmark.pedantic(run, rounds=1, iterations=1)
    assert np.shape(out) == (N_FL_BATCH,)
