import math

import numpy as np
import pytest

import spherectl.fuzzy as F


def test_right_triangle():
    assert F.centroid([0, 1], [0, 1]) == pytest.approx(2 / 3, abs=1e-14)
    assert F.bisector([0, 1], [0, 1]) == pytest.approx(1 / math.sqrt(2), abs=1e-14)
    assert F.smallest_of_maximum([0, 1], [0, 1]) == 1.0


def test_falling_triangle_bisector():
    # area to the left of t: 1/2 - (1-t)^2/2 = 1/4  ->  t = 1 - 1/sqrt(2)
    assert F.bisector([0, 1], [1, 0]) == pytest.approx(1 - 1 / math.sqrt(2), abs=1e-14)
    assert F.centroid([0, 1], [1, 0]) == pytest.approx(1 / 3, abs=1e-14)


def test_clipped_symmetric_triangle():
    xs, ys = [0, 1, 3, 4], [0, 0.5, 0.5, 0]  # triangle on [0, 4] clipped at 0.5
    assert F.centroid(xs, ys) == pytest.approx(2.0)
    assert F.bisector(xs, ys) == pytest.approx(2.0)
    assert F.mean_of_maximum(xs, ys) == pytest.approx(2.0)
    assert F.smallest_of_maximum(xs, ys) == pytest.approx(1.0)
    assert F.largest_of_maximum(xs, ys) == pytest.approx(3.0)


def test_two_plateaus_mom_is_length_weighted():
    # plateau [1, 2] and [5, 8] at height 1, lengths 1 and 3
    xs = [0, 1, 2, 3, 4, 5, 8, 9]
    ys = [0, 1, 1, 0, 0, 1, 1, 0]
    assert F.mean_of_maximum(xs, ys) == pytest.approx((1 * 1.5 + 3 * 6.5) / 4)
    assert F.smallest_of_maximum(xs, ys) == 1 and F.largest_of_maximum(xs, ys) == 8


def test_vertical_edge_set():
    # a step set: 1 on [0, 2], jump to 0.5 on [2, 4]; area 3, moment 2 + 3 = 5
    xs, ys = [0, 0, 2, 2, 4, 4], [0, 1, 1, 0.5, 0.5, 0]
    assert F.centroid(xs, ys) == pytest.approx(5 / 3)
    assert F.bisector(xs, ys) == pytest.approx(1.5)


def _one_input_fis(**kw):
    x = F.LinguisticVariable("x", (0, 1), {"a": F.Triangle(-1, 0, 1), "b": F.Triangle(0, 1, 2)})
    y = F.LinguisticVariable("y", (0, 4), {"lo": F.Triangle(0, 1, 2), "hi": F.Triangle(2, 3, 4)})
    return F.MamdaniFIS([x], y, ["if x is a then y is lo", "if x is b then y is hi"], **kw)


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_mamdani_defuzzifiers_hand_computed(backend):
    # x = 0.25: lo clipped at 0.75, hi clipped at 0.25 (disjoint symmetric sets)
    c = lambda h: h * (2 - h)  # noqa: E731  area of a unit-height base-2 triangle clipped at h
    a_lo, a_hi = c(0.75), c(0.25)
    f = _one_input_fis(backend=backend)
    assert f(0.25) == pytest.approx((a_lo * 1 + a_hi * 3) / (a_lo + a_hi), abs=1e-12)
    g = _one_input_fis(backend=backend, defuzzification="mom")
    assert g(0.25) == pytest.approx(1.0, abs=1e-12)
    g = _one_input_fis(backend=backend, defuzzification="som")
    assert g(0.25) == pytest.approx(0.75, abs=1e-12)
    g = _one_input_fis(backend=backend, defuzzification="lom")
    assert g(0.25) == pytest.approx(1.25, abs=1e-12)
    # product implication: scaled triangles, areas 0.75 and 0.25
    g = _one_input_fis(backend=backend, implication="prod")
    assert g(0.25) == pytest.approx(0.75 * 1 + 0.25 * 3, abs=1e-12)
    # bisector with prod: total area 1; 0.75 * (1 - (2 - t)^2 / 2) = 0.5 -> t = 2 - sqrt(2/3)
    g = _one_input_fis(backend=backend, implication="prod", defuzzification="bisector")
    assert g(0.25) == pytest.approx(2 - math.sqrt(2 / 3), abs=1e-12)


def test_aggregate_returns_exact_set():
    f = _one_input_fis()
    s = f.aggregate(0.25)
    assert s.exact
    assert s.area == pytest.approx(0.75 * 1.25 + 0.25 * 1.75)
    assert s.centroid() == pytest.approx(f(0.25), abs=1e-12)
    assert float(s(1.0)) == pytest.approx(0.75) and float(s(3.0)) == pytest.approx(0.25)


def test_sugeno_zero_and_first_order():
    x = F.LinguisticVariable("x", (0, 1), {"lo": F.Triangle(-1, 0, 1), "hi": F.Triangle(0, 1, 2)})
    z0 = F.SugenoOutput("z", (0, 15), {"a": F.Constant(0.0), "b": F.Constant(10.0)})
    f0 = F.SugenoFIS([x], z0, ["if x is lo then z is a", "if x is hi then z is b"])
    assert f0(0.25) == pytest.approx(0.75 * 0 + 0.25 * 10)
    z1 = F.SugenoOutput("z", (0, 15), {"a": F.Constant(0.0), "b": F.Linear([10.0], 5.0)})
    f1 = F.SugenoFIS([x], z1, ["if x is lo then z is a", "if x is hi then z is b with 0.5"])
    # weights 0.75 and 0.5*0.25; z_hi = 10*0.25 + 5
    w1, w2 = 0.75, 0.125
    assert f1(0.25) == pytest.approx(w2 * 7.5 / (w1 + w2))
    np.testing.assert_allclose(f1([0.25, 1.0]), [w2 * 7.5 / (w1 + w2), 15.0])
    fs = F.SugenoFIS([x], z1, ["if x is lo then z is a", "if x is hi then z is b"], defuzzification="wtsum")
    assert fs(0.5) == pytest.approx(0.5 * 0 + 0.5 * 10.0)


def test_quadrature_path_gaussian_outputs():
    from scipy.integrate import quad

    x = F.LinguisticVariable("x", (0, 1), {"a": F.Triangle(-1, 0, 1), "b": F.Triangle(0, 1, 2)})
    y = F.LinguisticVariable("y", (0, 10), {"lo": F.Gaussian(3, 1), "hi": F.Gaussian(7, 1.5)})
    f = F.MamdaniFIS([x], y, ["if x is a then y is lo", "if x is b then y is hi"])
    assert not f.exact and f.backend == "numpy"
    mu = lambda t: max(min(0.7, np.exp(-(t - 3) ** 2 / 2)), min(0.3, np.exp(-(t - 7) ** 2 / 4.5)))  # noqa: E731
    edges = np.linspace(0, 10, 1001)  # brute force: adaptive quad on 1000 panels
    num = sum(quad(lambda t: t * mu(t), a, b, epsabs=1e-14)[0] for a, b in zip(edges[:-1], edges[1:]))
    den = sum(quad(mu, a, b, epsabs=1e-14)[0] for a, b in zip(edges[:-1], edges[1:]))
    assert f(0.3) == pytest.approx(num / den, abs=1e-9)


def test_no_rule_fires_gives_default():
    x = F.LinguisticVariable("x", (0, 2), {"a": F.Triangle(0, 0.5, 1), "b": F.Triangle(1.5, 2, 2.5)})
    y = F.LinguisticVariable("y", (-4, 8), {"lo": F.Triangle(0, 1, 2)})
    f = F.MamdaniFIS([x], y, ["if x is a then y is lo"])
    assert f(1.25) == 2.0  # centre of the output universe
    g = F.MamdaniFIS([x], y, ["if x is a then y is lo"], default=-1.0, backend="numpy")
    assert g(1.25) == -1.0
    assert np.isfinite(g(np.linspace(0, 2, 9))).all()
