"""Current allocation: exact reproduction, bounded optimality (KKT, independent solvers), rank loss."""
import warnings

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from spherectl.motor.kinematics import E_stator
from spherectl.motor.torque import (
    ActuatorLayout, AllocationResult, RankDeficientWarning, allocate_currents, allocate_for_matrix,
    capability_radius, condition_number, torque_matrix, torque_rank,
)

RNG = np.random.default_rng(7)
I_MAX = 2.0


def rand_unit(n):
    d = RNG.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_min_norm_reproduces_torque_and_is_minimum_norm():
    q = RNG.uniform(-0.7, 0.7, size=(50, 3))
    T = RNG.normal(scale=0.5, size=(50, 3))
    res = allocate_currents(q, T)
    assert isinstance(res, AllocationResult)
    assert res.currents.shape == (50, 24)
    K = torque_matrix(q)
    assert np.max(np.abs(np.einsum("nac,nc->na", K, res.currents) - T)) < 1e-9
    assert np.all(res.feasible) and np.all(res.rank == 3)
    # independent: explicit normal equations u = K^T (K K^T)^-1 T
    for k in range(5):
        u_ref = K[k].T @ np.linalg.solve(K[k] @ K[k].T, T[k])
        assert np.allclose(res.currents[k], u_ref, atol=1e-10)
    # generalised torque reported consistently
    assert np.allclose(res.tau, np.einsum("nji,nj->ni", E_stator(q), T), atol=1e-9)


def test_generalized_frame_request():
    q = np.array([0.3, -0.2, 0.5])
    tau = np.array([0.05, -0.1, 0.02])
    res = allocate_currents(q, tau, frame="generalized")
    assert np.allclose(E_stator(q).T @ torque_matrix(q) @ res.currents, tau, atol=1e-12)
    assert np.allclose(res.tau, tau, atol=1e-12)


def test_condition_number_and_rank_match_numpy():
    q = RNG.uniform(-0.8, 0.8, size=(20, 3))
    K = torque_matrix(q)
    assert np.allclose(condition_number(q), np.linalg.cond(K), rtol=1e-10)
    assert np.all(torque_rank(q) == np.linalg.matrix_rank(K))


def test_bounded_feasible_reproduces_and_is_min_norm_vs_slsqp():
    for k in range(6):
        q = RNG.uniform(-0.5, 0.5, size=3)
        K = torque_matrix(q)
        r = capability_radius(q, i_max=I_MAX)
        T = rand_unit(1)[0] * r * RNG.uniform(0.3, 0.999)   # inside the inscribed ball: feasible
        res = allocate_currents(q, T, i_max=I_MAX, method="bounded")
        assert res.feasible
        assert np.linalg.norm(K @ res.currents - T) < 1e-9
        assert np.max(np.abs(res.currents)) <= I_MAX + 1e-12
        # independent: minimum-norm feasible currents by SLSQP
        x0 = np.clip(np.linalg.pinv(K) @ T, -I_MAX, I_MAX)
        opt = minimize(lambda u: 0.5 * u @ u, x0, jac=lambda u: u, method="SLSQP",
                       bounds=[(-I_MAX, I_MAX)] * 24,
                       constraints=[{"type": "eq", "fun": lambda u: K @ u - T, "jac": lambda u: K}],
                       options={"ftol": 1e-14, "maxiter": 500})
        assert opt.success
        assert np.linalg.norm(res.currents) <= np.linalg.norm(opt.x) + 1e-8


def test_bounded_beyond_min_norm_but_reachable():
    # torques whose min-norm currents exceed i_max although the zonotope contains them
    hits = 0
    for _ in range(40):
        q = RNG.uniform(-0.5, 0.5, size=3)
        K = torque_matrix(q)
        T = rand_unit(1)[0] * capability_radius(q, i_max=I_MAX) * 0.98
        u_mn = np.linalg.pinv(K) @ T
        if np.max(np.abs(u_mn)) <= I_MAX:
            continue
        hits += 1
        res = allocate_currents(q, T, i_max=I_MAX)
        assert res.feasible and res.residual < 1e-9 and np.max(np.abs(res.currents)) <= I_MAX + 1e-12
        # scale method keeps the direction, reduces the magnitude
        sc = allocate_currents(q, T, i_max=I_MAX, method="scale")
        assert not sc.feasible and np.isclose(np.max(np.abs(sc.currents)), I_MAX)
        assert np.allclose(np.cross(sc.torque, T), 0, atol=1e-12) and sc.torque @ T > 0
    assert hits >= 3


def kkt_violation(K, T, u, c):
    """Bounded least-squares optimality: gradient g = K^T (K u - T) must satisfy
    g_j = 0 inside, g_j <= 0 at +c, g_j >= 0 at -c."""
    g = K.T @ (K @ u - T)
    at_up, at_lo = u >= c - 1e-9, u <= -c + 1e-9
    free = ~(at_up | at_lo)
    return max(np.max(np.abs(g[free]), initial=0), np.max(g[at_up], initial=0), np.max(-g[at_lo], initial=0))


def test_bounded_infeasible_is_least_squares_optimum():
    for _ in range(5):
        q = RNG.uniform(-0.6, 0.6, size=3)
        K = torque_matrix(q)
        T = rand_unit(1)[0] * 20.0                       # far outside the zonotope
        res = allocate_currents(q, T, i_max=I_MAX)
        assert not res.feasible and res.residual > 1.0
        assert np.max(np.abs(res.currents)) <= I_MAX + 1e-12
        assert kkt_violation(K, T, res.currents, I_MAX) < 1e-8
        # independent optimum of the residual (unique achieved torque) by L-BFGS-B
        opt = minimize(lambda u: 0.5 * np.sum((K @ u - T) ** 2), np.zeros(24),
                       jac=lambda u: K.T @ (K @ u - T), method="L-BFGS-B", bounds=[(-I_MAX, I_MAX)] * 24,
                       options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 10000})
        assert res.residual <= np.linalg.norm(K @ opt.x - T) + 1e-7
        assert np.allclose(res.torque, K @ opt.x, atol=1e-4)


def test_small_example_brute_force():
    # K = [e1 e2 e3 (1,1,1)/sqrt3]: the zonotope's vertices are sums of +-c columns
    K = np.hstack([np.eye(3), np.ones((3, 1)) / np.sqrt(3)])
    c = 1.0
    T = np.array([2.5, 0.3, -2.0])
    res = allocate_for_matrix(K, T, i_max=c)
    # brute force: best over a fine grid of the 4th current (others are then clipped optimally)
    u4 = np.linspace(-c, c, 400001)[:, None]
    u = np.clip(T - K[:, 3] * u4, -c, c)
    best = np.min(np.linalg.norm(u + K[:, 3] * u4 - T, axis=1))
    assert not res.feasible
    assert abs(res.residual - best) < 1e-6


def test_min_norm_vs_lp_feasibility_agree():
    # feasible flag of the bounded solver agrees with an LP feasibility test
    q = np.array([0.2, 0.3, -0.1])
    K = torque_matrix(q)
    r = capability_radius(q, i_max=I_MAX)
    for scale in (0.5, 1.5, 3.0, 6.0):
        T = rand_unit(1)[0] * r * scale
        lp = linprog(np.zeros(24), A_eq=K, b_eq=T, bounds=[(-I_MAX, I_MAX)] * 24, method="highs")
        res = allocate_currents(q, T, i_max=I_MAX)
        assert bool(res.feasible) == (lp.status == 0)


def degenerate_layout():
    """Poles and coils all on the equator: at q = 0 every r x s is along z (rank 1)."""
    poles = [[np.cos(a), np.sin(a), 0.0] for a in np.arange(4) * np.pi / 2]
    coils = [[np.cos(a), np.sin(a), 0.0] for a in np.arange(6) * np.pi / 3 + 0.2]
    return ActuatorLayout(poles, [1, -1, 1, -1], coils)


def test_degenerate_orientation_reports_rank_loss_without_nan():
    lay = degenerate_layout()
    q = np.zeros(3)
    assert int(torque_rank(q, lay)) == 1 == np.linalg.matrix_rank(torque_matrix(q, lay))
    T = np.array([0.1, 0.2, 0.05])
    for kw in (dict(), dict(i_max=1.0), dict(i_max=1.0, method="scale")):
        with pytest.warns(RankDeficientWarning, match="rank"):
            res = allocate_currents(q, T, layout=lay, **kw)
        assert np.all(np.isfinite(res.currents)) and np.all(np.isfinite(res.torque))
        assert int(res.rank) == 1 and not res.feasible and not res.full_rank
        # only the z component is producible
        assert np.allclose(res.torque[:2], 0, atol=1e-15)
    with pytest.warns(RankDeficientWarning):
        res = allocate_currents(q, T, layout=lay)
    assert np.isclose(res.torque[2], 0.05) and np.isclose(res.residual, np.hypot(0.1, 0.2))
    assert np.isinf(condition_number(q, lay)) or condition_number(q, lay) > 1e12
    assert not np.isnan(condition_number(q, lay))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        allocate_currents(q, T, layout=lay, warn=False)


def test_zero_matrix_no_nan():
    res = allocate_for_matrix(np.zeros((3, 4)), [1.0, 0.0, 0.0], i_max=1.0)
    assert np.all(res.currents == 0) and int(res.rank) == 0 and np.isinf(res.condition)


@pytest.mark.parametrize(
    "kwargs, exc, word",
    [
        (dict(i_max=-1.0), ValueError, "i_max"),
        (dict(i_max="2"), TypeError, "i_max"),
        (dict(method="fast"), ValueError, "method"),
        (dict(method="scale"), ValueError, "i_max"),
        (dict(method="min_norm", i_max=1.0), ValueError, "i_max"),
        (dict(frame="rotor"), ValueError, "frame"),
        (dict(rcond=0.0), ValueError, "rcond"),
    ],
)
def test_allocation_validation(kwargs, exc, word):
    with pytest.raises(exc, match=word):
        allocate_currents([0.0, 0.0, 0.0], [0.1, 0.0, 0.0], **kwargs)


def test_shape_validation():
    with pytest.raises(ValueError, match="torque"):
        allocate_currents([0.0, 0.0, 0.0], [0.1, 0.0])
    with pytest.raises(ValueError, match="K"):
        allocate_for_matrix(np.ones((2, 4)), [0.1, 0.0, 0.0])
