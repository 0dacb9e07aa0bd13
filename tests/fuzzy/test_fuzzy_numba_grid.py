"""The numba kernel's grid fast path (``spherectl.fuzzy._numba.grid_point``): taken for grid rule bases with
min AND, min implication, max aggregation and centroid (the paper's Table 1), bit-identical to the general
numba path and equal to the NumPy kernel to 1e-12; the general path for everything else."""
import numpy as np
import pytest

import spherectl.fuzzy as F

pytest.importorskip("numba")

from _systems import odd_variables  # noqa: E402
from spherectl.fuzzy import _numba as N  # noqa: E402


def _weird_grid(**kw):
    """Shoulders, a vertical edge, plateaus, weights and empty cells, rules in no particular order."""
    x, y, z = odd_variables()
    rules = ["if y is p and x is mid then z is c with 0.4", "if x is lo and y is n then z is a",
             "if x is drop and y is z then z is b with 0.7", "if x is hi and y is p then z is c",
             "if x is hi and y is n then z is b", "if x is mid and y is z then z is a with 0.25",
             "if x is lo and y is p then z is b"]
    return F.MamdaniFIS([x, y], z, rules, backend="numba", **kw)


def _uneven(**kw):
    e = F.LinguisticVariable("e", (-2, 3), {"n": F.Triangle(-2, -2, 0.3), "z": F.Triangle(-1, 0.3, 1.1),
                                            "p": F.Triangle(0.3, 3, 3)})
    d = F.LinguisticVariable("d", (0, 1), {"s": F.Trapezoid(0, 0, 0.2, 0.5), "l": F.Trapezoid(0.2, 0.6, 1, 1)})
    u = F.LinguisticVariable("u", (-5, 5), F.evenly_spaced_triangles((-5, 5), ["a", "b", "c", "d"]))
    table = [["a", "b"], ["b", "c"], ["d", "c"]]
    return F.MamdaniFIS([e, d], u, F.rule_table([e, d], u, table), backend="numba", **kw)


def _complement():
    x, y, z = odd_variables()  # a complemented consequent is one more output set
    rules = ["if x is lo and y is n then z is not a", "if x is mid and y is z then z is c",
             "if x is hi and y is p then z is not b with 0.5"]
    return F.MamdaniFIS([x, y], z, rules, backend="numba")


SYSTEMS = {
    "paper": lambda: F.paper_fis(),
    "paper-universe": lambda: F.paper_fis(defuzz_domain="universe"),
    "paper-shoulder": lambda: F.paper_fis(defuzz_domain="universe", ends="shoulder"),
    "weird-grid": _weird_grid,
    "uneven": _uneven,
    "complement": _complement,
}


def _points(fis, n=4000, seed=3):
    """Random points, every pair of input knots (only one rule fires at a pair of peaks), range edges and
    points just beside the knots."""
    rng = np.random.default_rng(seed)
    (l0, h0), (l1, h1) = fis.input_ranges
    X = np.column_stack([rng.uniform(l0, h0, n), rng.uniform(l1, h1, n)])
    tin = fis._tin
    k0, k1 = (np.unique(np.concatenate([tin.XS[t, : int(tin.NK[t])] for t in range(len(tin.NK))
                                        if tin.term_var[t] == i] + [[lo, hi]]))
              for i, (lo, hi) in enumerate(fis.input_ranges))
    k0, k1 = k0[(k0 >= l0) & (k0 <= h0)], k1[(k1 >= l1) & (k1 <= h1)]
    near0 = np.concatenate([k0, np.nextafter(k0, -np.inf), np.nextafter(k0, np.inf), k0 + 1e-9 * (h0 - l0)])
    near1 = np.concatenate([k1, np.nextafter(k1, -np.inf), np.nextafter(k1, np.inf), k1 - 1e-9 * (h1 - l1)])
    G = np.array(np.meshgrid(np.clip(near0, l0, h0), np.clip(near1, l1, h1))).reshape(2, -1).T
    return np.vstack([X, G])


def _general(kern):
    IN, OUT, RUL, ST, P = kern.tables
    Pg = P.copy()
    Pg[N._P_FAST] = 0  # the same tables on the general path
    return IN, OUT, RUL, ST, Pg


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_grid_path_taken_and_bit_identical_to_general(name):
    fis = SYSTEMS[name]()
    assert fis.backend == "numba"
    kern = N.NumbaKernel(fis)
    assert kern.fast and kern.tables[4][N._P_FAST] == 1
    assert kern.tables[4][N._P_CMAX] == N.NumbaKernel(fis).tables[4][N._P_CMAX]
    X = _points(fis)
    fast = kern.batch(X)
    gen = N.batch(X, *_general(kern), np.empty(len(X)))
    np.testing.assert_array_equal(fast, gen)
    ref = fis(X[:, 0], X[:, 1], backend="numpy")
    np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-12 * max(1.0, np.abs(ref).max()))
    for x0, x1 in X[::97]:  # the scalar entry point
        assert kern.scalar((x0, x1)) == N.scalar2(x0, x1, *_general(kern))


def test_grid_path_single_rule_and_no_rule():
    fis = F.paper_fis()
    kern = N.NumbaKernel(fis)
    X = np.array(np.meshgrid(np.linspace(-1, 1, 7), np.linspace(-6, 6, 7))).reshape(2, -1).T  # one rule each
    np.testing.assert_array_equal(kern.batch(X), N.batch(X, *_general(kern), np.empty(len(X))))
    assert kern.scalar((-1.0, -6.0)) == pytest.approx(-85.0, abs=1e-12)
    assert kern.scalar((1.0, 6.0)) == pytest.approx(85.0, abs=1e-12)
    g = _weird_grid()  # x = 9 (hi only) with y = 0 (z only): cell (hi, z) has no rule -> the default
    kg = N.NumbaKernel(g)
    assert kg.fast
    assert kg.scalar((9.0, 0.0)) == g.default == N.scalar2(9.0, 0.0, *_general(kg))


@pytest.mark.parametrize("kw", [{"and_method": "prod"}, {"implication": "prod"}, {"aggregation": "sum"},
                                {"aggregation": "bounded_sum"}, {"defuzzification": "bisector"},
                                {"defuzzification": "mom"}])
def test_general_path_for_other_operators(kw):
    fis = _paper(**kw)
    kern = N.NumbaKernel(fis)
    assert not kern.fast and kern.tables[4].size == N._P_FAST
    assert N.NumbaKernel(_paper()).fast


def _paper(**kw):
    from spherectl.fuzzy.paper import EDOT_LABELS, E_LABELS, TAU_LABELS, load_table1

    _, _, table = load_table1()
    e = F.LinguisticVariable.evenly_spaced("e", (-1, 1), E_LABELS)
    d = F.LinguisticVariable.evenly_spaced("edot", (-6, 6), EDOT_LABELS)
    t = F.LinguisticVariable.evenly_spaced("tau", (-85, 85), TAU_LABELS)
    return F.MamdaniFIS([e, d], t, F.rule_table([e, d], t, table), defuzz_domain="support", **kw)


@pytest.mark.parametrize("rules", [
    ["if x is lo or y is n then z is a"],                                  # OR
    ["if x is not lo and y is n then z is a"],                             # NOT
    ["if x is lo then z is a", "if x is hi and y is p then z is c"],       # a missing antecedent
    ["if x is lo and y is n then z is a", "if x is lo and y is n then z is b"],  # two rules on a cell
])
def test_general_path_for_other_rule_bases(rules):
    x, y, z = odd_variables()
    fis = F.MamdaniFIS([x, y], z, rules, backend="numba")
    kern = N.NumbaKernel(fis)
    assert not kern.fast and kern.tables[4].size == N._P_FAST
    X = _points(fis, 500)
    np.testing.assert_allclose(kern.batch(X), fis(X[:, 0], X[:, 1], backend="numpy"), rtol=0, atol=1e-12)


def test_general_path_for_three_inputs():
    x, y, z = odd_variables()
    w = F.LinguisticVariable("w", (0, 1), F.evenly_spaced_triangles((0, 1), ["s", "l"]))
    fis = F.MamdaniFIS([x, y, w], z, ["if x is lo and y is n and w is s then z is a",
                                      "if x is hi and y is p and w is l then z is c"], backend="numba")
    assert not N.NumbaKernel(fis).fast


def _twin_args(fis):
    from spherectl.controllers import _twin_fuzzy as T

    IN, OUT, RUL, ST, P = T._mamdani_tables(fis)
    lo, hi = T._ranges(fis)
    Ti, nsets, C = int(P[1]), int(P[17]), int(P[18])
    bufs = [np.empty((1, 2)), np.empty(Ti), np.empty(nsets), np.empty(nsets), np.empty(nsets, np.int64)] + \
        [np.empty(C) for _ in range(6)]
    return lo, hi, (IN, OUT, RUL, ST, P), bufs


def test_twin_takes_grid_path_bit_identical():
    """The compiled step's grid twin (and the general twin on grid tables) equal the general twin on the
    general path, bit for bit; the twin picks the grid variant for the paper FIS only, and the C export
    finds the same C function for it."""
    from spherectl.codegen._sources import c_function
    from spherectl.controllers import _twin_fuzzy as T
    from spherectl.controllers import _twin_fuzzy_grid as TG
    from spherectl.controllers.fuzzy_equivalent import FuzzyEquivalentKernel

    fis = F.paper_fis()
    lo, hi, (IN, OUT, RUL, ST, P), bufs = _twin_args(fis)
    assert P[N._P_FAST] == 1
    Pg = P.copy()
    Pg[N._P_FAST] = 0
    k_e, k_d, k_u = np.array([2.0, 3.0, 0.5]), np.array([0.5, 1.0, 4.0]), np.array([1.0, 0.1, 2.0])
    rng = np.random.default_rng(5)
    for _ in range(300):
        u = rng.uniform(-2, 2, 6) * rng.choice([1e-3, 0.1, 1.0, 10.0])
        ys = [np.empty(3) for _ in range(3)]
        for fn, PP, yy in [(TG.fuzzy_mamdani_output, P, ys[0]), (T.fuzzy_mamdani_output, P, ys[1]),
                           (T.fuzzy_mamdani_output, Pg, ys[2])]:
            fn(0.0, np.empty(0), u, yy, k_e, k_d, k_u, lo, hi, IN, OUT, RUL, ST, PP, *bufs)
        np.testing.assert_array_equal(ys[0], ys[2])
        np.testing.assert_array_equal(ys[1], ys[2])
        e = np.clip(k_e * u[:3], lo[0], hi[0])
        d = np.clip(k_d * u[3:], lo[1], hi[1])
        np.testing.assert_allclose(ys[0], k_u * fis(e, d, backend="numpy"), rtol=0, atol=1e-10)

    def picked(f):
        k = FuzzyEquivalentKernel(fis=f, k_e=np.ones(3), k_d=np.ones(3), k_u=np.ones(3))
        return T._functions(k)[0]

    assert picked(fis) is TG.fuzzy_mamdani_output
    assert picked(_paper(implication="prod", backend="numba")) is T.fuzzy_mamdani_output
    ref = f"{TG.__name__}:{TG.fuzzy_mamdani_output.py_func.__name__}"
    assert c_function(ref) == c_function(f"{T.__name__}:fuzzy_mamdani_output") is not None
