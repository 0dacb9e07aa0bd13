import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import spherectl.fuzzy as F

FIS = F.paper_fis()
FIS_NP = F.paper_fis(backend="numpy")
LUT = FIS.compile((41, 61))
fin = dict(allow_nan=False, allow_infinity=False)
E = st.floats(-1.5, 1.5, **fin)
D = st.floats(-8, 8, **fin)


@settings(max_examples=150, deadline=None)
@given(E, D)
def test_output_inside_universe(e, d):
    for f in (FIS, FIS_NP, LUT):
        y = f(e, d)
        assert isinstance(y, float)
        assert -85 - 1e-9 <= y <= 85 + 1e-9


@settings(max_examples=100, deadline=None)
@given(E, D)
def test_firing_strengths_in_unit_interval(e, d):
    w = FIS.firing_strengths(e, d)
    assert w.shape == (49,)
    assert np.all((w >= 0) & (w <= 1))
    assert w.max() > 0  # evenly spaced triangles cover the universes


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(E, D), min_size=1, max_size=12))
def test_vectorised_equals_scalar(pts):
    e = np.array([p[0] for p in pts])
    d = np.array([p[1] for p in pts])
    for f in (FIS, FIS_NP, LUT):
        vec = f(e, d)
        assert vec.shape == e.shape
        np.testing.assert_allclose(vec, [f(float(a), float(b)) for a, b in pts], rtol=0, atol=1e-12)
    np.testing.assert_allclose(FIS(e=e.reshape(-1, 1), edot=d.reshape(1, -1)).shape, (len(e), len(d)))


def test_broadcast_and_shapes():
    assert FIS(np.zeros((2, 3)), 0.0).shape == (2, 3)
    assert FIS(np.float64(0.2), np.array(1.0)).__class__ is float
    assert FIS([0.1, 0.2], [[1.0], [2.0], [3.0]]).shape == (3, 2)


def test_lookup_max_error_is_honest():
    # max_error is measured on a grid splitting each cell edge in 4; random points
    # must not exceed it by more than the documented factor 1.5.
    rng = np.random.default_rng(11)
    e, d = rng.uniform(-1, 1, 20_000), rng.uniform(-6, 6, 20_000)
    err = np.abs(LUT(e, d) - FIS(e, d)).max()
    assert LUT.max_error > 0
    assert err <= 1.5 * LUT.max_error
    # the lookup is exact at its nodes
    E, D = np.meshgrid(LUT.axes[0], LUT.axes[1], indexing="ij")
    np.testing.assert_allclose(LUT(E, D), FIS(E, D), atol=1e-12)


def test_lookup_same_semantics_as_fis():
    assert LUT.input_ranges == FIS.input_ranges and LUT.input_names == FIS.input_names
    assert LUT(5.0, 99.0) == LUT(1.0, 6.0)  # clipped
    with pytest.raises(ValueError, match="strict"):
        LUT(5.0, 0.0, strict=True)
    with pytest.raises(ValueError, match="NaN"):
        LUT(np.nan, 0.0)


def test_finer_grids_are_more_accurate():
    assert FIS.compile((81, 121)).max_error < LUT.max_error
