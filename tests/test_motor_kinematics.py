"""Kinematics: rotation matrices, Euler inverse, D-H chain, rate maps and torque maps."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

from spherectl import SingularOrientationError
from spherectl.motor import (
    E_body, E_stator, body_rates, dh_forward, dh_table, euler_from_matrix, euler_from_pointing,
    generalized_from_body_torque, generalized_from_stator_torque, rotation_matrix, shaft_direction,
    stator_from_generalized_torque, stator_rates,
)

angles = st.tuples(st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5), st.floats(-np.pi, np.pi))


def test_rotation_matrix_matches_scipy_intrinsic_xyz():
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, size=(500, 3))
    ref = Rotation.from_euler("XYZ", q).as_matrix()  # capital letters: intrinsic
    np.testing.assert_allclose(rotation_matrix(q), ref, atol=1e-14)


@settings(max_examples=200, deadline=None)
@given(angles)
def test_euler_round_trip_away_from_singularity(q):
    q = np.array(q)
    back = euler_from_matrix(rotation_matrix(q))
    np.testing.assert_allclose(rotation_matrix(back), rotation_matrix(q), atol=1e-12)
    np.testing.assert_allclose(back, q, atol=1e-9)


@pytest.mark.parametrize("beta", [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9])
def test_singularity_is_reported_not_nan(beta):
    R = rotation_matrix([0.3, beta, 0.2])
    with pytest.raises(SingularOrientationError, match="beta"):
        euler_from_matrix(R)
    with pytest.raises(SingularOrientationError):
        euler_from_pointing(shaft_direction([0.3, beta, 0.0]))
    with pytest.raises(SingularOrientationError):
        stator_from_generalized_torque([0.3, beta, 0.2], [1.0, 0.0, 0.0])


def test_dh_chain_equals_rotation_matrix():
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, size=(300, 3))
    T = dh_forward(q)
    np.testing.assert_allclose(T[..., :3, :3], rotation_matrix(q), atol=1e-13)
    np.testing.assert_array_equal(T[..., :3, 3], 0.0)
    tab = dh_table(q)
    assert tab.shape == (300, 3, 4)
    np.testing.assert_array_equal(tab[..., 1:3], 0.0)  # all d_i = a_i = 0: axes meet at the centre


def test_rate_maps_match_finite_difference_of_rotation():
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = rng.uniform(-1.2, 1.2, 3)
        qd = rng.normal(size=3)
        h = 1e-6
        Rdot = (rotation_matrix(q + h * qd) - rotation_matrix(q - h * qd)) / (2 * h)
        R = rotation_matrix(q)
        Wb = R.T @ Rdot  # body-frame skew matrix
        Ws = Rdot @ R.T  # stator-frame skew matrix
        w_b = np.array([Wb[2, 1], Wb[0, 2], Wb[1, 0]])
        w_s = np.array([Ws[2, 1], Ws[0, 2], Ws[1, 0]])
        np.testing.assert_allclose(body_rates(q, qd), w_b, atol=1e-8)
        np.testing.assert_allclose(stator_rates(q, qd), w_s, atol=1e-8)
        np.testing.assert_allclose(R @ E_body(q), E_stator(q), atol=1e-14)


def test_torque_maps_preserve_power():
    rng = np.random.default_rng(3)
    q = rng.uniform(-1.2, 1.2, (100, 3))
    qd = rng.normal(size=(100, 3))
    T_s = rng.normal(size=(100, 3))
    R = rotation_matrix(q)
    T_b = np.einsum("nji,nj->ni", R, T_s)
    tau_s = generalized_from_stator_torque(q, T_s)
    tau_b = generalized_from_body_torque(q, T_b)
    np.testing.assert_allclose(tau_s, tau_b, atol=1e-13)
    power_phys = np.einsum("ni,ni->n", T_s, stator_rates(q, qd))
    np.testing.assert_allclose(np.einsum("ni,ni->n", tau_s, qd), power_phys, atol=1e-12)
    np.testing.assert_allclose(stator_from_generalized_torque(q, tau_s), T_s, atol=1e-10)


def test_pointing_inverse_and_spin():
    rng = np.random.default_rng(4)
    q = rng.uniform([-1.5, -1.4, -3], [1.5, 1.4, 3], (200, 3))
    d = shaft_direction(q)
    np.testing.assert_allclose(d, rotation_matrix(q)[..., :, 2], atol=1e-15)
    back = euler_from_pointing(3.0 * d, spin=q[:, 2])
    np.testing.assert_allclose(back, q, atol=1e-12)


@pytest.mark.parametrize("bad,exc", [([0.0, 0.0], ValueError), ([[np.nan, 0, 0]], ValueError), ("abc", TypeError)])
def test_bad_orientations_are_refused(bad, exc):
    with pytest.raises(exc, match="q"):
        rotation_matrix(bad)


def test_non_rotation_refused():
    with pytest.raises(ValueError, match="rotation"):
        euler_from_matrix(2 * np.eye(3))
    with pytest.raises(ValueError, match="non-zero"):
        euler_from_pointing([0, 0, 0])
