"""H, B, C and the Coriolis matrix against an independent sympy Lagrangian derivation."""
import numpy as np
import pytest
import sympy as sp

from spherectl.motor import (
    MotorParams, bias_torque, coriolis_matrix, gravity_torque, inertia_matrix,
    paper_centrifugal_matrix, paper_coriolis_matrix, forward_dynamics, inverse_dynamics,
)

a, b, g, ad, bd, gd, Ia, Ip, mgl = sp.symbols("alpha beta gamma ad bd gd Ia Ip mgl", real=True)
q_s = [a, b, g]
qd_s = [ad, bd, gd]


def _lagrangian_model():
    """Equations of motion from T = 1/2 w_b^T I w_b with w_b = E_b qdot, V = mgl cos a cos b."""
    cb, sb, cg, sg = sp.cos(b), sp.sin(b), sp.cos(g), sp.sin(g)
    Eb = sp.Matrix([[cb * cg, sg, 0], [-cb * sg, cg, 0], [sb, 0, 1]])
    w = Eb * sp.Matrix(qd_s)
    T = sp.Rational(1, 2) * (Ia * (w[0] ** 2 + w[1] ** 2) + Ip * w[2] ** 2)
    V = mgl * sp.cos(a) * sp.cos(b)
    qdd_s = sp.symbols("add bdd gdd")
    t = sp.Symbol("t")  # noqa: F841  (the time symbol of the derivation, for reading)
    # d/dt dL/dqdot via the chain rule
    L = T - V
    eqs = []
    for i in range(3):
        dLdqd = sp.diff(L, qd_s[i])
        ddt = sum(sp.diff(dLdqd, q_s[j]) * qd_s[j] + sp.diff(dLdqd, qd_s[j]) * qdd_s[j] for j in range(3))
        eqs.append(sp.expand(ddt - sp.diff(L, q_s[i])))
    eqs = sp.Matrix(eqs)
    H = eqs.jacobian(qdd_s)
    rest = sp.expand(eqs - H * sp.Matrix(qdd_s))
    # Christoffel Coriolis matrix from H
    Cm = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            Cm[k, j] = sum(sp.Rational(1, 2) * (sp.diff(H[k, j], q_s[i]) + sp.diff(H[k, i], q_s[j]) - sp.diff(H[i, j], q_s[k])) * qd_s[i] for i in range(3))
    Hdot = sum((sp.diff(H, q_s[i]) * qd_s[i] for i in range(3)), sp.zeros(3, 3))
    G = sp.Matrix([sp.diff(V, qi) for qi in q_s])
    args = (a, b, g, ad, bd, gd, Ia, Ip, mgl)
    return {
        "H": sp.lambdify(args, H, "numpy"),
        "rest": sp.lambdify(args, rest, "numpy"),
        "Cm": sp.lambdify(args, Cm, "numpy"),
        "Hdot": sp.lambdify(args, Hdot, "numpy"),
        "G": sp.lambdify(args, G, "numpy"),
        "rest_expr": rest,
    }


MODEL = _lagrangian_model()


def _random_states(rng, n):
    q = rng.uniform([-1.2, -1.3, -np.pi], [1.2, 1.3, np.pi], size=(n, 3))
    qd = rng.normal(scale=3.0, size=(n, 3))
    return q, qd


@pytest.fixture
def params():
    return MotorParams(Ia=1.7e-3, Ip=1.1e-3, mass=2.0, com_offset=0.004)


def rel_err(x, ref):
    return np.max(np.abs(x - ref)) / max(np.max(np.abs(ref)), 1e-300)


def test_inertia_matrix_matches_lagrangian(params):
    rng = np.random.default_rng(1)
    q, qd = _random_states(rng, 200)
    H = inertia_matrix(q, params)
    for k in range(len(q)):
        ref = np.array(MODEL["H"](*q[k], *qd[k], params.Ia, params.Ip, params.mgl), float)
        assert rel_err(H[k], ref) < 1e-12


def test_paper_B_C_and_gravity_match_lagrangian_velocity_terms(params):
    rng = np.random.default_rng(2)
    q, qd = _random_states(rng, 200)
    B = paper_coriolis_matrix(q, params)
    C = paper_centrifugal_matrix(q, params)
    G = gravity_torque(q, params)
    w2 = np.stack([qd[:, 0] * qd[:, 1], qd[:, 0] * qd[:, 2], qd[:, 1] * qd[:, 2]], -1)
    ours = np.einsum("nij,nj->ni", B, w2) + np.einsum("nij,nj->ni", C, qd**2) + G
    for k in range(len(q)):
        ref = np.array(MODEL["rest"](*q[k], *qd[k], params.Ia, params.Ip, params.mgl), float).ravel()
        assert rel_err(ours[k], ref) < 1e-12
    assert rel_err(bias_torque(q, qd, params), ours) < 1e-13


def test_bias_contains_no_qdd_and_only_products_listed_by_the_paper():
    # The velocity terms of the Lagrangian are exactly the monomials ad*bd, ad*gd, bd*gd, ad^2 (paper form).
    rest = MODEL["rest_expr"].subs(mgl, 0)
    monomials = set()
    for r in rest:
        for term in sp.Add.make_args(sp.expand(r)):
            powers = sp.Poly(term, ad, bd, gd).monoms()[0]
            monomials.add(powers)
    allowed = {(1, 1, 0), (1, 0, 1), (0, 1, 1), (2, 0, 0), (0, 2, 0), (0, 0, 2)}
    assert monomials <= allowed


def test_christoffel_coriolis_matrix_and_skew_symmetry(params):
    rng = np.random.default_rng(3)
    q, qd = _random_states(rng, 100)
    Cm = coriolis_matrix(q, qd, params)
    for k in range(len(q)):
        args = (*q[k], *qd[k], params.Ia, params.Ip, params.mgl)
        ref = np.array(MODEL["Cm"](*args), float)
        assert rel_err(Cm[k], ref) < 1e-12
        N = np.array(MODEL["Hdot"](*args), float) - 2 * Cm[k]
        assert np.max(np.abs(N + N.T)) < 1e-15 * max(1.0, np.max(np.abs(N)))
        # x^T (Hdot - 2C) x = 0 for any x
        x = rng.normal(size=3)
        assert abs(x @ N @ x) < 1e-15


def test_forward_inverse_dynamics_consistent_with_lagrangian(params):
    rng = np.random.default_rng(4)
    q, qd = _random_states(rng, 300)
    tau = rng.normal(scale=0.05, size=(300, 3))
    qdd = forward_dynamics(q, qd, tau, params)
    for k in range(0, 300, 7):
        args = (*q[k], *qd[k], params.Ia, params.Ip, params.mgl)
        H = np.array(MODEL["H"](*args), float)
        rest = np.array(MODEL["rest"](*args), float).ravel()
        ref = np.linalg.solve(H, tau[k] - rest)
        assert rel_err(qdd[k], ref) < 1e-9
    assert rel_err(inverse_dynamics(q, qd, qdd, params), tau) < 1e-10


def test_friction_is_viscous_in_euler_coordinates():
    p = MotorParams(Ia=2.0, Ip=1.0, friction=[0.1, 0.2, 0.3])
    qd = np.array([1.0, -2.0, 3.0])
    tau = inverse_dynamics([0, 0, 0], qd, [0, 0, 0], p) - inverse_dynamics([0, 0, 0], qd, [0, 0, 0], p.replace(friction=0))
    np.testing.assert_allclose(tau, [0.1, -0.4, 0.9], rtol=1e-14)
