"""The paper FIS against independent truths computed here (not by the package)."""
import csv
import pathlib

import numpy as np
import pytest

import spherectl.fuzzy as F

DATA = pathlib.Path(F.__file__).parent / "data"
H_E, H_D, H_T = 1 / 3, 2.0, 170 / 6
PE = np.linspace(-1, 1, 7)
PD = np.linspace(-6, 6, 7)
PT = np.linspace(-85, 85, 7)
TAU = ["LL", "ML", "SL", "Z", "SR", "MR", "LR"]


def _table1_index():
    rows = list(csv.reader(open(DATA / "table1_rules.csv")))
    return np.array([[TAU.index(c) for c in r[1:]] for r in rows[1:]])


def _tri(x, p, h):
    return np.maximum(0.0, 1.0 - np.abs(x - p) / h)


def reference_centroid(e, d, lo=-85 - H_T, hi=85 + H_T):
    """Independent exact centroid: enumerate every line of the max-min envelope
    (two slopes per output triangle, each clip level, zero), take ALL pairwise
    intersections plus vertices as breakpoints, evaluate the envelope there and
    integrate the (then exactly linear) pieces with the trapezoid formulas."""
    e = np.clip(np.asarray(e, float).ravel(), -1, 1)
    d = np.clip(np.asarray(d, float).ravel(), -6, 6)
    idx = _table1_index()
    me = _tri(e[:, None], PE[None], H_E)  # (N, 7)
    md = _tri(d[:, None], PD[None], H_D)
    fire = np.minimum(me[:, :, None], md[:, None, :])  # (N, 7, 7)
    c = np.zeros((len(e), 7))
    for k in range(7):
        c[:, k] = np.where(idx == k, fire, 0).reshape(len(e), -1).max(axis=1)
    # lines y = s*x + q : rising and falling edge of every term, levels c_k, zero
    s_list, q_list = [], []
    for p in PT:
        s_list += [1 / H_T, -1 / H_T]
        q_list += [1 - p / H_T, 1 + p / H_T]
    S = np.array(s_list)[None].repeat(len(e), 0)
    Q = np.array(q_list)[None].repeat(len(e), 0)
    S = np.concatenate([S, np.zeros((len(e), 8))], axis=1)
    Q = np.concatenate([Q, c, np.zeros((len(e), 1))], axis=1)
    i, j = np.triu_indices(S.shape[1], 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        X = (Q[:, j] - Q[:, i]) / (S[:, i] - S[:, j])
    X = np.where(np.isfinite(X), X, lo)
    verts = np.concatenate([PT - H_T, PT, PT + H_T])[None].repeat(len(e), 0)
    pts = np.sort(np.clip(np.concatenate([X, verts, np.full((len(e), 2), [lo, hi])], axis=1), lo, hi), axis=1)
    mu = np.max(np.minimum(c[:, None, :], _tri(pts[..., None], PT, H_T)), axis=2)
    y0, y1, m0, m1 = pts[:, :-1], pts[:, 1:], mu[:, :-1], mu[:, 1:]
    area = ((y1 - y0) * (m0 + m1) / 2).sum(1)
    mom = ((y1 - y0) * (y0 * (2 * m0 + m1) + y1 * (m0 + 2 * m1)) / 6).sum(1)
    return mom / area


def test_reference_sanity():
    # one term fully fired -> its peak (symmetric set)
    assert reference_centroid(0.0, 0.0)[0] == pytest.approx(0.0, abs=1e-12)
    assert reference_centroid(-1.0, -6.0)[0] == pytest.approx(-85.0, abs=1e-9)


def test_grid_13x13_matches_reference(paper):
    e, d, _ = F.load_table2()
    E, D = np.meshgrid(np.linspace(-1, 1, 13), np.linspace(-6, 6, 13), indexing="ij")
    assert np.abs(paper(E, D) - reference_centroid(E, D).reshape(E.shape)).max() < 1e-9
    E, D = np.meshgrid(e, d, indexing="ij")  # printed Table 2 coordinates too
    assert np.abs(paper(E, D) - reference_centroid(E, D).reshape(E.shape)).max() < 1e-9


def test_random_points_match_reference(paper, paper_np):
    rng = np.random.default_rng(1)
    e, d = rng.uniform(-1.2, 1.2, 10_000), rng.uniform(-7, 7, 10_000)
    ref = reference_centroid(e, d)
    assert np.abs(paper(e, d) - ref).max() < 1e-9
    assert np.abs(paper_np(e, d) - ref).max() < 1e-9


def test_odd_symmetry(paper):
    rng = np.random.default_rng(2)
    e, d = rng.uniform(-1, 1, 5000), rng.uniform(-6, 6, 5000)
    assert np.abs(paper(-e, -d) + paper(e, d)).max() < 1e-9


def test_output_range_attained(paper):
    assert paper(-1, -6) == pytest.approx(-85, abs=1e-9)
    assert paper(1, 6) == pytest.approx(85, abs=1e-9)
    assert paper.output_range == (-85.0, 85.0)
    assert paper.input_ranges == [(-1.0, 1.0), (-6.0, 6.0)]


def test_agrees_with_scikit_fuzzy_core(paper):
    fuzz = pytest.importorskip("skfuzzy")
    # skfuzzy's trimf evaluated at the crisp inputs (a sampled input universe
    # would add interpolation error at the peaks +-1/3, which are off any 0.01
    # grid); the output universe is sampled at 0.01 and defuzzified by skfuzzy.
    step = 0.01
    ut = np.arange(-85 - H_T, 85 + H_T + step / 2, step)
    mft = [fuzz.trimf(ut, [p - H_T, p, p + H_T]) for p in PT]
    idx = _table1_index()
    rng = np.random.default_rng(3)
    pts = rng.uniform([-1, -6], [1, 6], size=(150, 2))
    worst = 0.0
    for e, d in pts:
        ge = [fuzz.trimf(np.array([e]), [p - H_E, p, p + H_E])[0] for p in PE]
        gd = [fuzz.trimf(np.array([d]), [p - H_D, p, p + H_D])[0] for p in PD]
        agg = np.zeros_like(ut)
        for i in range(7):
            for j in range(7):
                agg = np.fmax(agg, np.fmin(min(ge[i], gd[j]), mft[idx[i, j]]))
        worst = max(worst, abs(fuzz.defuzz(ut, agg, "centroid") - paper(e, d)))
    assert worst < 1e-3  # skfuzzy's own discretisation error on a 0.01 grid


def test_agrees_with_fuzzylite(paper):
    fl = pytest.importorskip("fuzzylite")
    idx = _table1_index()
    E = ["NB", "NM", "NS", "Z", "PS", "PM", "PB"]
    D = ["FL", "ML", "SL", "Z", "SR", "MR", "FR"]
    eng = fl.Engine(
        name="paper",
        input_variables=[
            fl.InputVariable(name="e", minimum=-1, maximum=1, lock_range=True,
                             terms=[fl.Triangle(n, p - H_E, p, p + H_E) for n, p in zip(E, PE)]),
            fl.InputVariable(name="edot", minimum=-6, maximum=6, lock_range=True,
                             terms=[fl.Triangle(n, p - H_D, p, p + H_D) for n, p in zip(D, PD)])],
        output_variables=[fl.OutputVariable(
            name="tau", minimum=-85 - H_T, maximum=85 + H_T, lock_range=False, aggregation=fl.Maximum(),
            defuzzifier=fl.Centroid(40_000), default_value=0.0,
            terms=[fl.Triangle(n, p - H_T, p, p + H_T) for n, p in zip(TAU, PT)])],
        rule_blocks=[fl.RuleBlock(name="rb", conjunction=fl.Minimum(), disjunction=fl.Maximum(),
                                  implication=fl.Minimum(), activation=fl.General(), rules=[
            fl.Rule.create(f"if e is {E[i]} and edot is {D[j]} then tau is {TAU[idx[i, j]]}")
            for i in range(7) for j in range(7)])])
    rng = np.random.default_rng(4)
    pts = rng.uniform([-1, -6], [1, 6], size=(40, 2))
    for e, d in pts:
        eng.input_variables[0].value = e
        eng.input_variables[1].value = d
        eng.process()
        assert float(np.ravel(eng.output_variables[0].value)[0]) == pytest.approx(paper(e, d), abs=1e-3)


def test_universe_domain_variant_matches_truncated_reference():
    fis = F.paper_fis(defuzz_domain="universe")
    rng = np.random.default_rng(5)
    e, d = rng.uniform(-1, 1, 2000), rng.uniform(-6, 6, 2000)
    assert np.abs(fis(e, d) - reference_centroid(e, d, -85, 85)).max() < 1e-9
    # a lone LL truncated at -85: centroid of the falling half-triangle
    assert fis(-1, -6) == pytest.approx(-85 + H_T / 3, abs=1e-9)


def test_table2_discrepancy_measured(paper):
    e, d, v = F.load_table2()
    assert v.shape == (13, 13) and e[1] == -0.83 and e[2] == -0.66 and e[5] == -0.16
    E, D = np.meshgrid(e, d, indexing="ij")
    diff = v - reference_centroid(E, D).reshape(E.shape)
    rep = F.table2_discrepancy()
    assert rep["max_abs"] == pytest.approx(np.abs(diff).max(), abs=1e-9)
    assert rep["rms"] == pytest.approx(np.sqrt(np.mean(diff**2)), abs=1e-9)
    i, j = np.unravel_index(np.argmax(np.abs(diff)), diff.shape)
    assert rep["argmax"][:3] == (e[i], d[j], v[i, j])
    # Table 2 is not odd-symmetric although Table 1 is
    assert not rep["odd_symmetric"]
    assert rep["t2_at_origin"] == 6.0 and rep["t2_at_(-1,6)"] == -54.0
    assert rep["max_odd_residual"] == pytest.approx(np.abs(v + v[::-1, ::-1]).max())
    assert rep["exact_odd_residual"] < 1e-9
    lut = F.paper_table2()
    assert lut(0.0, 0.0) == 6.0 and lut(-1, 6) == -54.0 and lut(-0.83, -6) == -84.8
    assert lut.input_ranges == [(-1.0, 1.0), (-6.0, 6.0)]
