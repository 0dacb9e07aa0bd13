"""Torque capability radius against an independent LP estimate, and the capability map/plot."""
import math

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from spherectl.motor.torque import (
    CapabilityMap, capability_radius, condition_number, torque_capability, torque_matrix,
    zonotope_inradius,
)

I_MAX = 2.0


def lp_reach(K, d, c):
    """Independent: max t such that t d = K u with |u_j| <= c (an LP in (u, t))."""
    n = K.shape[1]
    A_eq = np.hstack([K, -d[:, None]])
    res = linprog(np.r_[np.zeros(n), -1.0], A_eq=A_eq, b_eq=np.zeros(3),
                  bounds=[(-c, c)] * n + [(0, None)], method="highs")
    assert res.status == 0
    return res.x[-1]


def fibonacci_sphere(n):
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    a = math.pi * (1 + 5 ** 0.5) * k
    rho = np.sqrt(1 - z * z)
    return np.stack([rho * np.cos(a), rho * np.sin(a), z], -1)


def reach_of_angles(K, c):
    def f(x):
        th, ph = x
        return lp_reach(K, np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)]), c)
    return f


@pytest.mark.parametrize("q", [[0.0, 0.0, 0.0], [0.3, -0.4, 0.2], [-0.6, 0.5, 1.0]])
def test_radius_matches_lp_over_directions(q):
    K = torque_matrix(q)
    r = float(capability_radius(q, i_max=I_MAX))
    dirs = fibonacci_sphere(200)
    reach = np.array([lp_reach(K, d, I_MAX) for d in dirs])
    # every direction reaches at least the radius (the ball is inside the zonotope) ...
    assert reach.min() >= r * (1 - 1e-9)
    # ... and the sampled minimum, refined locally, comes down to it (the radius is tight)
    f = reach_of_angles(K, I_MAX)
    best = np.inf
    for d in dirs[np.argsort(reach)[:2]]:
        x0 = [math.acos(np.clip(d[2], -1, 1)), math.atan2(d[1], d[0])]
        best = min(best, minimize(f, x0, method="Nelder-Mead",
                                  options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 400}).fun)
    assert best >= r * (1 - 1e-9)
    assert best <= r * (1 + 1e-5)
    assert reach.min() <= r * 1.1


def test_cube_and_flat_zonotopes():
    assert np.isclose(zonotope_inradius(np.eye(3), 1.5), 1.5)
    # rotated cube: radius invariant
    Q = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    assert np.isclose(zonotope_inradius(Q, 1.0), 1.0)
    # a sheared parallelepiped (columns e1, e2, e1 + e3): the LP over directions agrees
    K = np.array([[1.0, 0, 1], [0, 1, 0], [0, 0, 1]])
    r = zonotope_inradius(K, 1.0)
    reach = min(lp_reach(K, d, 1.0) for d in fibonacci_sphere(400))
    assert r <= reach * (1 + 1e-9) and reach <= r * 1.05
    # rank 2 and rank 1: flat, radius 0; the LP agrees in the normal direction
    flat = np.array([[1.0, 0, 1], [0, 1, 1], [0, 0, 0]])
    assert zonotope_inradius(flat, 1.0) == 0.0
    assert lp_reach(flat, np.array([0, 0, 1.0]), 1.0) == 0.0
    assert zonotope_inradius(np.array([[1.0, 2.0], [0, 0], [0, 0]]), 1.0) == 0.0
    assert zonotope_inradius(np.zeros((3, 5)), 1.0) == 0.0


def test_radius_scales_with_i_max_and_vectorises():
    q = np.random.default_rng(3).uniform(-0.5, 0.5, size=(4, 5, 3))
    r1 = capability_radius(q, i_max=1.0)
    assert r1.shape == (4, 5)
    assert np.allclose(capability_radius(q, i_max=3.0), 3.0 * r1)
    assert np.allclose(r1[2, 3], capability_radius(q[2, 3], i_max=1.0))


def test_capability_map_structure():
    cap = torque_capability(n_tilt=4, n_azimuth=6, spins=3, tilt_max=math.radians(45))
    assert isinstance(cap, CapabilityMap)
    assert cap.radius.shape == cap.condition.shape == (4, 6, 3) and cap.q.shape == (4, 6, 3, 3)
    assert np.isclose(cap.tilt[-1], math.radians(45)) and cap.azimuth.size == 6
    assert np.allclose(np.degrees(cap.spin), [0, 120, 240])
    # the shaft of each orientation is the grid direction
    from spherectl.motor.kinematics import shaft_direction
    assert np.allclose(shaft_direction(cap.q), cap.shaft[:, :, None, :], atol=1e-12)
    # radius and condition agree with the pointwise functions
    assert np.allclose(cap.radius, capability_radius(cap.q, i_max=cap.i_max))
    assert np.allclose(cap.condition, condition_number(cap.q))
    assert cap.radius_worst.shape == (4, 6) and np.all(cap.radius_worst <= cap.radius[..., 0])
    mask = cap.workspace(0.5)
    assert mask.dtype == bool and mask.shape == (4, 6)
    assert 0.0 <= cap.max_tilt(0.5) <= math.radians(45)
    assert np.all(np.isfinite(cap.radius)) and np.all(cap.condition >= 1)


def test_default_workspace_numbers():
    cap = torque_capability()
    assert cap.radius.shape == (13, 36, 9)
    # full rank everywhere on the default workspace, capability bounded away from 0
    assert np.all(cap.condition < 10) and cap.radius.min() > 0.1
    # upright capability is the largest tilt-row on average
    assert cap.radius_worst[0].mean() > cap.radius_worst[-1].mean()


def test_capability_validation():
    with pytest.raises(ValueError, match="tilt_max"):
        torque_capability(tilt_max=math.radians(95))
    with pytest.raises(ValueError, match="n_tilt"):
        torque_capability(n_tilt=0)
    with pytest.raises(ValueError, match="spins"):
        torque_capability(spins=0)
    with pytest.raises(ValueError, match="i_max"):
        capability_radius([0, 0, 0], i_max=0.0)
    with pytest.raises(ValueError, match="K"):
        zonotope_inradius(np.ones((2, 3)))


def test_plot_capability_returns_figure():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    from spherectl.plotting.capability import plot_capability

    cap = torque_capability(n_tilt=7, n_azimuth=12, spins=2)
    fig = plot_capability(cap, threshold=float(np.median(cap.radius_worst)))
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.name == "polar"
    # the threshold contour is drawn
    from matplotlib.contour import ContourSet
    assert any(isinstance(c, ContourSet) for c in ax.collections)
    fig2 = plot_capability(cap, quantity="condition")
    assert isinstance(fig2, Figure)
    with pytest.raises(ValueError, match="quantity"):
        plot_capability(cap, quantity="power")
    with pytest.raises(TypeError, match="cap"):
        plot_capability({"radius": 1})
    with pytest.raises(ValueError, match="ax"):
        plot_capability(cap, ax=fig.add_subplot(2, 2, 4))
    plt.close("all")
