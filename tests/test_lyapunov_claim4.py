"""Claim 4 on the paper's Lyapunov function (eq. 43): the rate of eq. (57) against a one-axis case with known Delta f."""
import numpy as np
import pytest

from spherectl.controllers import adaptive_fuzzy_equivalent
from spherectl.experiments.lyapunov import fit_theta_star, lyapunov_terms, surface_torque
from spherectl.motor import MotorParams, coriolis_matrix, inertia_matrix, inverse_dynamics


def one_axis_run(dt=1e-4, T=1.0, J=2e-3, lam=20.0, Kv=0.02, gamma=4.0):
    """Axis 0 of a decoupled plant J qdd = tau tracks A sin(w t) (axes 1, 2 at rest) with the adaptive
    equivalent + Kv S; the plant is integrated exactly under the zero-order hold. Delta f is known:
    f_r = J (qd_ddot + lam edot)."""
    blk = adaptive_fuzzy_equivalent(e_max=0.02, lam=lam, tau_max=0.005, gamma=gamma, theta_bound=1e3, dt=dt)
    k = blk.kernel
    A, w = 0.2, 2 * np.pi
    n = int(round(T / dt))
    t = np.arange(n) * dt
    qd = np.zeros((n, 3)); qd_dot = np.zeros((n, 3)); qd_ddot = np.zeros((n, 3))
    qd[:, 0], qd_dot[:, 0], qd_ddot[:, 0] = A * np.sin(w * t), A * w * np.cos(w * t), -A * w**2 * np.sin(w * t)
    q, qdot, x = np.array([0.05, 0.0, 0.0]), np.zeros(3), k.initial_state()
    out = {key: np.zeros((n, 3)) for key in ("S", "f_r", "tau_sw")}
    out["theta"], out["zeta"] = np.zeros((n, 3, 49)), np.zeros((n, 3, 49))
    for i in range(n):
        e, edot = qd[i] - q, qd_dot[i] - qdot
        S = edot + lam * e
        u = np.r_[e, edot, S]
        tau_sw = Kv * S
        tau = blk.output(0, x, u) + tau_sw
        out["S"][i], out["tau_sw"][i], out["theta"][i] = S, tau_sw, x.reshape(3, 49)
        out["zeta"][i] = k.zeta(e, edot)
        out["f_r"][i] = J * (qd_ddot[i] + lam * edot)
        x = k.update(0, x, u)
        q, qdot = q + dt * qdot + 0.5 * dt**2 * tau / J, qdot + dt * tau / J
    out.update(t=t, H=np.broadcast_to(J * np.eye(3), (n, 3, 3)), gamma=k.gamma, Kv=Kv, theta0=k.theta0)
    return out


def test_V_follows_the_analytic_rate_and_falls_where_the_condition_holds():
    r = one_axis_run()
    theta_star = r["theta0"]  # the algebra of (53)-(57) holds for any fixed theta*
    L = lyapunov_terms(r["S"], r["H"], r["theta"], theta_star, r["zeta"], r["gamma"], r["f_r"], r["tau_sw"])
    # analytic rate, written out here: Vdot = S (f_r - theta*^T zeta) - Kv S^2 on the moving axis
    S0 = r["S"][:, 0]
    e_m0 = r["f_r"][:, 0] - r["zeta"][:, 0] @ theta_star[0]
    analytic = S0 * e_m0 - r["Kv"] * S0**2
    np.testing.assert_allclose(L["rate"], analytic, rtol=1e-12, atol=1e-18)
    dV = np.diff(L["V"]) / np.diff(r["t"])
    a = analytic[:-1]
    moving = np.abs(S0[:-1]) > 1e-3
    assert np.sqrt(np.mean((dV - a)[moving] ** 2)) < 0.02 * np.sqrt(np.mean(a[moving] ** 2))
    # the paper's condition alpha |S| > |e_m| (alpha = Kv): V falls wherever it holds with a little margin
    strong = (r["Kv"] * np.abs(S0) > 1.2 * np.abs(e_m0))[:-1] & moving
    assert strong.sum() > 100
    assert np.all(dV[strong] < 0)
    # and where e_m dominates with the same sign as S, V rises: the condition is not vacuous
    rising = (S0 * e_m0 > 1.5 * r["Kv"] * S0**2)[:-1] & moving
    assert rising.sum() > 100 and np.mean(dV[rising] > 0) > 0.99


def test_least_squares_theta_star_recovers_an_exact_fuzzy_target():
    rng = np.random.default_rng(2)
    zeta = rng.dirichlet(np.ones(49), size=(500, 3))
    true = rng.normal(0, 1e-3, (3, 49))
    f = np.einsum("jr,njr->nj", true, zeta)
    np.testing.assert_allclose(fit_theta_star(zeta, f), true, atol=1e-12)


def test_surface_torque_is_inverse_dynamics_on_the_surface():
    # with e = 0 the reference velocity is the velocity: f_r = H qdd_d + C qdot + G = inverse dynamics
    p = MotorParams.default()
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.normal(0, 0.3, (20, 3)), rng.normal(0, 1, (20, 3)), rng.normal(0, 1, (20, 3))
    np.testing.assert_allclose(surface_torque(q, qd, qd, qdd, p), inverse_dynamics(q, qd, qdd, p), atol=1e-15)
    # and Hdot - 2C is skew-symmetric (the property the proof uses), Hdot by central differences
    h = 1e-6
    Hdot = (inertia_matrix(q + h * qd, p) - inertia_matrix(q - h * qd, p)) / (2 * h)
    M = Hdot - 2 * coriolis_matrix(q, qd, p)
    np.testing.assert_allclose(M, -np.swapaxes(M, -1, -2), atol=1e-9)


def test_wilson_interval_matches_scipy():
    from scipy.stats import binomtest

    from spherectl.experiments.lyapunov import _wilson

    for k, n in ((20, 21), (137, 172), (0, 10), (10, 10)):
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        np.testing.assert_allclose(_wilson(k, n), (ci.low, ci.high), rtol=1e-3, atol=1e-12)
    assert all(np.isnan(_wilson(0, 0)))


def test_pooled_evidence_counts_every_run():
    """Pooling a run with itself doubles every count and keeps every fraction; two different runs pool their
    counts exactly (theta* fitted on both fit runs together)."""
    from spherectl.experiments import lyapunov_scenario, paper_lyapunov, run_table

    scs = [lyapunov_scenario(T=0.4, offset=o) for o in ((5.0, -5.0, 5.0), (-5.0, 5.0, 5.0))]
    runs = run_table(scs)
    one = paper_lyapunov(runs[0])
    two = paper_lyapunov([runs[0], runs[0]])
    assert two["runs"] == 2 and two["n"] == 2 * one["n"] and two["n_cond"] == 2 * one["n_cond"]
    for k in ("cond_fraction", "v_fall_cond", "v_fall_all", "vs_fall_all"):
        assert two[k] == pytest.approx(one[k], rel=1e-12), k
    both = paper_lyapunov(runs, runs)
    a, b = (paper_lyapunov(r, runs) for r in runs)  # same theta* (fitted on both), one run each
    assert both["n_cond"] == a["n_cond"] + b["n_cond"] and both["n"] == a["n"] + b["n"]
    if both["n_cond"]:
        assert both["v_fall_cond"] == pytest.approx(
            (a["v_fall_cond"] * a["n_cond"] + b["v_fall_cond"] * b["n_cond"]) / both["n_cond"], rel=1e-12)
    with pytest.raises(ValueError, match="at least one run"):
        paper_lyapunov([])
