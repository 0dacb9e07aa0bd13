"""Forward dynamics against Newton-Euler rigid-body dynamics and conservation laws."""
import control
import numpy as np
import sympy as sp

from spherectl import MotorParams, spherical_motor
from spherectl.motor import (
    E_body, angular_momentum, forward_dynamics, kinetic_energy, rotation_matrix,
)

_b, _g, _bd, _gd = sp.symbols("b g bd gd", real=True)
_Eb = sp.Matrix([[sp.cos(_b) * sp.cos(_g), sp.sin(_g), 0], [-sp.cos(_b) * sp.sin(_g), sp.cos(_g), 0], [sp.sin(_b), 0, 1]])
# d/dt E_b(q) = dE/db * bd + dE/dg * gd, derived symbolically
_Ebdot = sp.lambdify((_b, _g, _bd, _gd), sp.diff(_Eb, _b) * _bd + sp.diff(_Eb, _g) * _gd, "numpy")


def test_forward_dynamics_equals_newton_euler_1000_states():
    rng = np.random.default_rng(10)
    p = MotorParams(Ia=1.6e-3, Ip=1.3e-3)
    n = 1000
    q = rng.uniform([-1.3, -1.3, -np.pi], [1.3, 1.3, np.pi], size=(n, 3))
    qd = rng.normal(scale=4.0, size=(n, 3))
    T_b = rng.normal(scale=0.02, size=(n, 3))  # physical torque in the rotor frame
    I = np.diag([p.Ia, p.Ia, p.Ip])
    Eb = E_body(q)
    w = np.einsum("nij,nj->ni", Eb, qd)
    # Euler's equations: I wdot = T_b - w x I w
    wdot = np.linalg.solve(I, (T_b - np.cross(w, w @ I))[..., None])[..., 0]
    # qdd from wdot = Eb qdd + Ebdot qd
    ref = np.empty_like(q)
    for k in range(n):
        Ebd = np.array(_Ebdot(q[k, 1], q[k, 2], qd[k, 1], qd[k, 2]), float)
        ref[k] = np.linalg.solve(Eb[k], wdot[k] - Ebd @ qd[k])
    tau = np.einsum("nji,nj->ni", Eb, T_b)  # generalised torque E_b^T T_b
    ours = forward_dynamics(q, qd, tau, p)
    assert np.max(np.abs(ours - ref) / (1 + np.abs(ref))) < 1e-9


def test_torque_free_rotor_conserves_energy_and_momentum_continuous():
    p = MotorParams.default()
    plant = spherical_motor(p)
    x0 = np.array([0.2, -0.3, 0.1, 1.5, -0.8, 4.0])
    T = np.linspace(0, 10, 201)
    resp = control.input_output_response(plant, T, U=0, X0=x0, solve_ivp_method="DOP853",
                                         solve_ivp_kwargs={"rtol": 1e-12, "atol": 1e-12})
    x = resp.states.T
    E = kinetic_energy(x[:, :3], x[:, 3:], p)
    L = angular_momentum(x[:, :3], x[:, 3:], p)
    assert np.max(np.abs(E / E[0] - 1)) < 1e-8
    assert np.max(np.linalg.norm(L - L[0], axis=1)) / np.linalg.norm(L[0]) < 1e-8
    # the motion is genuinely 3-D (the test would be weak on a trivial spin)
    assert np.ptp(x[:, 1]) > 0.1


def test_torque_free_rotor_conserves_energy_and_momentum_discretised():
    p = MotorParams.default()
    dt = 1e-3
    plant = spherical_motor(p, dt=dt)
    x0 = np.array([0.2, -0.3, 0.1, 1.5, -0.8, 4.0])
    T = np.arange(0, 10 + dt / 2, dt)
    resp = control.input_output_response(plant, T, U=0, X0=x0)
    x = resp.states.T
    E = kinetic_energy(x[:, :3], x[:, 3:], p)
    L = angular_momentum(x[:, :3], x[:, 3:], p)
    assert np.max(np.abs(E / E[0] - 1)) < 1e-8
    assert np.max(np.linalg.norm(L - L[0], axis=1)) / np.linalg.norm(L[0]) < 1e-8


def test_friction_dissipates_energy_at_the_viscous_rate():
    # dE/dt = -qdot^T D qdot for a torque-free rotor with viscous friction D
    p = MotorParams.default().replace(friction=[1e-4, 2e-4, 5e-5])
    x0 = np.array([0.1, 0.2, 0.0, 1.0, -1.0, 2.0])
    plant = spherical_motor(p)
    dx = plant.dynamics(0, x0, np.zeros(3))
    # dE/dt from the chain rule via finite differences of E along the flow
    h = 1e-7
    E = lambda x: kinetic_energy(x[:3], x[3:], p)  # noqa: E731
    dE = (E(x0 + h * dx) - E(x0 - h * dx)) / (2 * h)
    np.testing.assert_allclose(dE, -(x0[3:] ** 2 * p.friction).sum(), rtol=1e-6)


def test_gravity_potential_plus_kinetic_energy_is_conserved():
    from spherectl.motor import potential_energy

    p = MotorParams.default().replace(com_offset=0.002)
    plant = spherical_motor(p)
    x0 = np.array([0.3, 0.1, 0.0, 0.0, 0.5, 3.0])
    resp = control.input_output_response(plant, np.linspace(0, 3, 61), U=0, X0=x0, solve_ivp_method="DOP853",
                                         solve_ivp_kwargs={"rtol": 1e-12, "atol": 1e-12})
    x = resp.states.T
    Etot = kinetic_energy(x[:, :3], x[:, 3:], p) + potential_energy(x[:, :3], p)
    assert np.max(np.abs(Etot - Etot[0])) / abs(Etot[0]) < 1e-8
    assert np.ptp(potential_energy(x[:, :3], p)) > 1e-4  # gravity did work


def test_stator_angular_momentum_is_R_of_body_momentum():
    p = MotorParams(Ia=2.0, Ip=1.0)
    q = np.array([0.4, 0.2, -0.7])
    qd = np.array([0.3, 0.1, 0.5])
    w_b = E_body(q) @ qd
    np.testing.assert_allclose(angular_momentum(q, qd, p), rotation_matrix(q) @ (np.diag([2.0, 2.0, 1.0]) @ w_b), rtol=1e-14)
