"""Parameter validation, presets, the plant block and its linearisation."""
import control
import numpy as np
import pytest

from spherectl import MotorParams, SingularOrientationError, linearize_plant, spherical_motor
from spherectl.motor import forward_dynamics, inertia_matrix, inverse_dynamics, steel_rotor_inertia


def test_default_preset_is_computed_from_geometry():
    # solid steel sphere r = 40 mm: I = 2/5 m r^2 with m = 4/3 pi r^3 rho
    r, rho = 0.04, 7850.0
    m = 4 / 3 * np.pi * r**3 * rho
    i_sph = 0.4 * m * r**2
    Ia, Ip, mass = steel_rotor_inertia(shaft_length=1e-12)
    assert Ia == pytest.approx(i_sph, rel=1e-9) and Ip == pytest.approx(i_sph, rel=1e-9)
    p = MotorParams.default()
    assert p.Ip < p.Ia < 2 * p.Ip  # a sphere with a shaft: slender in z
    assert p.mgl == 0.0


@pytest.mark.parametrize(
    "kw,field",
    [({"Ia": -1.0, "Ip": 1.0}, "Ia"), ({"Ia": 1.0, "Ip": 0.0}, "Ip"), ({"Ia": 1.0, "Ip": 2.5}, "Ip"),
     ({"Ia": float("nan"), "Ip": 1.0}, "Ia"), ({"Ia": 1.0, "Ip": 1.0, "friction": [1, -1, 0]}, "friction"),
     ({"Ia": 1.0, "Ip": 1.0, "friction": [1, 2]}, "friction"), ({"Ia": 1.0, "Ip": 1.0, "mass": -2}, "mass"),
     ({"Ia": 1.0, "Ip": 1.0, "com_offset": float("inf")}, "com_offset")],
)
def test_invalid_params_name_the_field(kw, field):
    with pytest.raises(ValueError, match=field):
        MotorParams(**kw)


def test_params_type_errors_and_immutability():
    with pytest.raises(TypeError, match="Ia"):
        MotorParams(Ia="big", Ip=1.0)
    p = MotorParams.default()
    with pytest.raises(Exception):
        p.Ia = 3.0
    with pytest.raises(ValueError):
        p.friction[0] = 1.0


def test_perturbed_is_seeded_bounded_and_validated():
    p = MotorParams.default()
    a, b = p.perturbed(0.3, seed=7), p.perturbed(0.3, seed=7)
    assert a == b and a != p
    draws = [p.perturbed(0.3, seed=s) for s in range(200)]
    ratios = np.array([d.Ia / p.Ia for d in draws])
    assert ratios.min() >= 0.7 and ratios.max() <= 1.3 and ratios.std() > 0.1
    assert p.perturbed({"Ip": 0.2}, seed=1).Ia == p.Ia
    with pytest.raises(ValueError, match="rel"):
        p.perturbed(1.5)
    with pytest.raises(ValueError, match="unknown"):
        p.perturbed({"Iz": 0.1})


def test_stacked_params_broadcast_in_kernels():
    p = MotorParams.default()
    plist = [p, p.scaled(Ia=1.2), p.scaled(Ip=0.8)]
    batch = MotorParams.stack(plist)
    rng = np.random.default_rng(0)
    q, qd, tau = rng.normal(size=(3, 3, 3)) * 0.5
    qdd = forward_dynamics(q, qd, tau, batch)
    for k, pk in enumerate(plist):
        np.testing.assert_allclose(qdd[k], forward_dynamics(q[k], qd[k], tau[k], pk), rtol=1e-14)


def test_plant_signals_and_states():
    plant = spherical_motor(disturbance=True, name="rotor")
    assert plant.name == "rotor"
    assert plant.state_labels == ["alpha", "beta", "gamma", "alpha_dot", "beta_dot", "gamma_dot"]
    assert plant.input_labels == [f"tau[{i}]" for i in range(3)] + [f"d[{i}]" for i in range(3)]
    assert plant.output_labels == [f"q[{i}]" for i in range(3)] + [f"qdot[{i}]" for i in range(3)]
    x = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    u = np.array([0.01, 0.02, 0.03, -0.01, 0.0, 0.01])
    dx = plant.dynamics(0.0, x, u)
    np.testing.assert_allclose(dx[3:], forward_dynamics(x[:3], x[3:], u[:3] + u[3:], MotorParams.default()))


def test_discrete_plant_converges_to_continuous_at_fourth_order():
    p = MotorParams.default()
    x0 = np.array([0.1, 0.2, 0.0, 1.0, -0.5, 3.0])
    u = np.array([1e-3, -2e-3, 5e-4])
    cont = control.input_output_response(spherical_motor(p), [0, 0.2], U=np.tile(u, (2, 1)).T, X0=x0,
                                         solve_ivp_method="DOP853", solve_ivp_kwargs={"rtol": 1e-13, "atol": 1e-13})
    errs = []
    for sub in (1, 2):
        plant = spherical_motor(p, dt=0.2, substeps=sub * 10)
        errs.append(np.max(np.abs(plant.dynamics(0, x0, u) - cont.states[:, -1])))
    assert errs[0] / errs[1] == pytest.approx(16, rel=0.2)


def test_plant_bad_configuration():
    with pytest.raises(ValueError, match="dt"):
        spherical_motor(dt=-1e-3)
    with pytest.raises(ValueError, match="substeps"):
        spherical_motor(dt=1e-3, substeps=0)
    with pytest.raises(TypeError, match="params"):
        spherical_motor(params={"Ia": 1})


def test_plant_reports_singularity_instead_of_nan():
    plant = spherical_motor()
    with pytest.raises(SingularOrientationError):
        plant.dynamics(0, [0, np.pi / 2, 0, 0, 0, 0], [0, 0, 0])


def test_linearisation_input_matrix_is_inverse_inertia_and_keeps_names():
    p = MotorParams.default()
    plant = spherical_motor(p)
    q0 = np.array([0.3, -0.2, 0.1])
    lin = linearize_plant(plant, q0)
    assert lin.input_labels == plant.input_labels and lin.state_labels == plant.state_labels
    np.testing.assert_allclose(lin.B[3:], np.linalg.inv(inertia_matrix(q0, p)), rtol=1e-5)
    np.testing.assert_allclose(lin.B[:3], 0, atol=1e-12)
    np.testing.assert_allclose(lin.A[:3, 3:], np.eye(3), atol=1e-8)
    # at rest and without gravity the rotor is a pure double integrator
    np.testing.assert_allclose(lin.A[3:], 0, atol=1e-6)
    # with a spinning rotor the linearisation picks up gyroscopic coupling
    lin2 = linearize_plant(plant, q0, qdot0=[0.0, 0.0, 20.0])
    qd0 = np.array([0.0, 0.0, 20.0])
    h = 1e-6
    J = np.column_stack([
        (forward_dynamics(q0, qd0 + h * e, inverse_dynamics(q0, qd0, 0 * qd0, p), p)
         - forward_dynamics(q0, qd0 - h * e, inverse_dynamics(q0, qd0, 0 * qd0, p), p)) / (2 * h)
        for e in np.eye(3)
    ])
    np.testing.assert_allclose(lin2.A[3:, 3:], J, rtol=1e-4, atol=1e-6)
    assert np.max(np.abs(lin2.A[3:, 3:])) > 1.0


@pytest.mark.parametrize("kw, exc, match", [
    ({"q0": 10**400}, TypeError, "q0 must be a real number"),          # was an OverflowError from float()
    ({"q0": [0.0, 0.0, float("nan")]}, ValueError, "q0 must be finite"),
    ({"q0": [0.0, 0.0]}, ValueError, r"3 entries each, got shapes \(2,\)"),
    ({"q0": [0.0, 0.0, 0.0], "qdot0": "fast"}, TypeError, "qdot0 must be a real number"),
    ({"q0": [0.0, 0.0, 0.0], "tau0": [1.0, 2.0]}, ValueError, "tau0 must have 3 entries"),
])
def test_linearize_plant_refuses_bad_operating_points(kw, exc, match):
    with pytest.raises(exc, match=match):
        linearize_plant(spherical_motor(), **kw)
