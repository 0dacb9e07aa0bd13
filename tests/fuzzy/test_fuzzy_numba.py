import numpy as np
import pytest

import spherectl.fuzzy as F
from _systems import odd_variables

pytest.importorskip("numba")

COMBOS = [
    {},
    {"implication": "prod"},
    {"aggregation": "sum"},
    {"aggregation": "bounded_sum"},
    {"implication": "prod", "aggregation": "bounded_sum"},
    {"and_method": "prod"},
    {"defuzzification": "bisector"},
    {"defuzzification": "mom"},
    {"defuzzification": "som"},
    {"defuzzification": "lom"},
    {"defuzz_domain": "universe"},
]


def _paper_like(backend, **kw):
    from spherectl.fuzzy.paper import EDOT_LABELS, E_LABELS, TAU_LABELS, load_table1

    _, _, table = load_table1()
    e = F.LinguisticVariable.evenly_spaced("e", (-1, 1), E_LABELS)
    d = F.LinguisticVariable.evenly_spaced("edot", (-6, 6), EDOT_LABELS)
    t = F.LinguisticVariable.evenly_spaced("tau", (-85, 85), TAU_LABELS)
    kw.setdefault("defuzz_domain", "support")
    return F.MamdaniFIS([e, d], t, F.rule_table([e, d], t, table), backend=backend, **kw)


@pytest.mark.parametrize("kw", COMBOS, ids=lambda k: "-".join(f"{a}={b}" for a, b in k.items()) or "paper")
def test_numba_equals_numpy(kw):
    rng = np.random.default_rng(7)
    e, d = rng.uniform(-1.1, 1.1, 3000), rng.uniform(-6.5, 6.5, 3000)
    a, b = _paper_like("numba", **kw), _paper_like("numpy", **kw)
    assert a.backend == "numba" and b.backend == "numpy"
    np.testing.assert_allclose(a(e, d), b(e, d), rtol=0, atol=1e-12)
    for x, y in [(0.3, 1.2), (0.0, 0.0), (-1.0, 6.0), (1.0, -6.0), (0.5, 2.0)]:
        assert abs(a(x, y) - b(x, y)) < 1e-12


def test_numba_general_rules_not_or_weights_shoulders_jumps():
    x, y, z = odd_variables()
    rules = ["if x is lo or y is n then z is a", "if x is drop then z is b", "if x is not mid and y is z then z is b with 0.7",
             "if x is hi then z is c", "if y is p and x is mid then z is c with 0.4"]
    rng = np.random.default_rng(8)
    X, Y = rng.uniform(-1, 11, 4000), rng.uniform(-1.2, 1.2, 4000)
    X[:10] = [0, 5, 2, 4, 6, 8, 10, 3, 3, 5]  # knots / vertical edges (0 and 3)
    for kw in COMBOS:
        a = F.MamdaniFIS([x, y], z, rules, backend="numba", **{k: v for k, v in kw.items() if k != "defuzz_domain"})
        b = F.MamdaniFIS([x, y], z, rules, backend="numpy", **{k: v for k, v in kw.items() if k != "defuzz_domain"})
        np.testing.assert_allclose(a(X, Y), b(X, Y), rtol=0, atol=1e-12, err_msg=str(kw))


def test_backend_argument():
    fis = F.paper_fis(backend="numpy")
    assert fis.backend == "numpy"
    fis2 = F.paper_fis(backend="auto")
    assert fis2.backend == "numba"
    assert fis2(0.3, 1.2, backend="numpy") == pytest.approx(fis2(0.3, 1.2), abs=1e-12)
    with pytest.raises(ValueError, match="backend"):
        F.paper_fis(backend="cuda")


def test_numba_equals_numpy_on_matlab_degenerate_pwl_terms(fixtures_dir):
    # trapmf with b > c (height < 1), spikes, vertical edges, step linsmf/linzmf: exact PWL, so numba runs
    x = F.LinguisticVariable("x", (-10, 10), {"t": F.Trapezoid(0, 3, 1, 4), "s": F.Trapezoid(1, 1, 1, 1),
                                              "v": F.Triangle(0, 0, 4), "l": F.RightShoulder(2, 2),
                                              "zs": F.LeftShoulder(3, 3),
                                              "z": F.LeftShoulder(-1, 3)})
    y = F.LinguisticVariable("y", (-10, 10), {"low": F.Trapezoid(-9, -2, -4, 1), "mid": F.Trapezoid(-3, -3, 2, 2),
                                              "hi": F.Trapezoid(0, 5, 5, 9)})
    rules = ["if x is t then y is low", "if x is s then y is mid", "if x is not v then y is hi with 0.7",
             "if x is l then y is mid with 0.4", "if x is z then y is low", "if x is not zs then y is hi"]
    X = np.unique(np.concatenate([np.linspace(-10, 10, 2001), [0, 1, 2, 3, 4, -1]]))
    for kw in COMBOS:
        kw = {k: v for k, v in kw.items() if k != "defuzz_domain"}
        a = F.MamdaniFIS([x], y, rules, backend="numba", **kw)
        b = F.MamdaniFIS([x], y, rules, backend="numpy", **kw)
        assert a.backend == "numba"
        np.testing.assert_allclose(a(X), b(X), rtol=0, atol=1e-12, err_msg=str(kw))
    m = F.read_fis(fixtures_dir / "mamdani_multi.fis", backend="numba")
    np.testing.assert_allclose(m(X[X >= 0][:50]), F.read_fis(fixtures_dir / "mamdani_multi.fis",
                                                              backend="numpy")(X[X >= 0][:50]), atol=1e-12)
