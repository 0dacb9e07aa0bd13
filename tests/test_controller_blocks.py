"""Each controller block's output at hand-computed inputs, and its configuration errors."""
import control
import numpy as np
import pytest

import spherectl as sc
from spherectl import MotorParams
from spherectl.controllers import (
    adaptive_switching, computed_torque, filtered_derivative, model_equivalent, pid, sliding_surface,
    switching_law, torque_saturation, torque_sum, tracking_error, zero_torque,
)
from spherectl.motor import inverse_dynamics

pytestmark = pytest.mark.usefixtures("hand_gains")  # expected values derived for the hand-set gains


def test_tracking_error_sign_convention_desired_minus_actual():
    blk = tracking_error()
    qd, qd_dot, q, qdot = [0.3, -0.1, 0.0], [1.0, 0.0, -1.0], [0.1, 0.1, 0.2], [0.5, 0.5, 0.5]
    y = blk.output(0, [], np.r_[qd, qd_dot, q, qdot])
    np.testing.assert_allclose(y, [0.2, -0.2, -0.2, 0.5, -0.5, -1.5])
    assert tracking_error(derivative="none").output_labels == ["e[0]", "e[1]", "e[2]"]


def test_sliding_surface_per_axis_lambda():
    blk = sliding_surface([1.0, 2.0, 3.0])
    np.testing.assert_allclose(blk.output(0, [], [1, 1, 1, 0.5, 0, -1]), [1.5, 2.0, 2.0])


def test_filtered_derivative_frequency_response_matches_s_over_0p1s_plus_1():
    blk = filtered_derivative(0.1)
    lin = control.linearize(blk, np.zeros(3), np.zeros(3))
    w = np.logspace(-2, 3, 40)
    for j in range(3):
        resp = lin[j, j](1j * w)
        np.testing.assert_allclose(resp, 1j * w / (0.1 * 1j * w + 1), rtol=1e-10)
        assert np.max(np.abs(lin[j, (j + 1) % 3](1j * w))) == 0.0


def test_sampled_filtered_derivative_is_exact_zoh_discretisation():
    dt = 0.01
    blk = filtered_derivative(0.1, dt=dt)
    lin = control.linearize(blk, np.zeros(3), np.zeros(3))
    ref = control.sample_system(control.tf([1, 0], [0.1, 1]), dt, method="zoh")
    w = np.logspace(-1, np.log10(np.pi / dt) - 0.01, 30)
    np.testing.assert_allclose(lin[0, 0](np.exp(1j * w * dt)), ref(np.exp(1j * w * dt)), rtol=1e-9)


def test_model_equivalent_is_nominal_inverse_dynamics():
    p = MotorParams(Ia=2e-3, Ip=1e-3, friction=1e-4)
    blk = model_equivalent(p, lam=[5.0, 6.0, 7.0])
    rng = np.random.default_rng(0)
    qdd_d, e, edot, q, qdot = rng.normal(size=(5, 3))
    ref = inverse_dynamics(q, qdot, qdd_d + np.array([5.0, 6.0, 7.0]) * edot, p)
    np.testing.assert_allclose(blk.output(0, [], np.r_[qdd_d, e, edot, q, qdot]), ref, rtol=1e-14)


def test_computed_torque_gains_give_critically_damped_outer_loop():
    p = MotorParams(Ia=2.0, Ip=1.0)
    blk = computed_torque(p, omega=10.0, zeta=1.0)
    u = np.r_[[0, 0, 0], [0.01, 0, 0], [0, 0.1, 0], [0, 0, 0], [0, 0, 0]]
    # H(0) = diag(2, 2, 1): tau = H (kp e + kd edot) = [2 * 100 * 0.01, 2 * 20 * 0.1, 0]
    np.testing.assert_allclose(blk.output(0, [], u), [2.0, 4.0, 0.0], atol=1e-14)


@pytest.mark.parametrize("law,expected", [("sign", [0.5, -0.5, 0.0]), ("sat", [0.25, -0.5, 0.0]),
                                          ("tanh", 0.5 * np.tanh(np.array([0.05, -1.0, 0.0]) / 0.1))])
def test_switching_laws(law, expected):
    blk = switching_law(0.5, law=law, phi=0.1, Kv=0.0)
    np.testing.assert_allclose(blk.output(0, [], [0.05, -1.0, 0.0]), expected, rtol=1e-14)
    assert blk.kernel.discontinuous == (law == "sign")


def test_modified_pd_adds_linear_term():
    blk = switching_law(0.5, law="sign", Kv=2.0)
    np.testing.assert_allclose(blk.output(0, [], [0.1, -0.2, 0.0]), [0.7, -0.9, 0.0])


def test_pid_output_integrator_and_antiwindup():
    blk = pid(2.0, 10.0, 0.5, tf=0.1, u_max=1.0)
    x = np.r_[[0.01, 0.0, 0.0], [0.0, 0.0, 0.0]]
    # D = (e - x_f)/tf = e / 0.1 ; u = 2 e + 10 I + 0.5 * 10 e
    y = blk.output(0, x, [0.1, 0.0, -0.5])
    np.testing.assert_allclose(y, [np.clip(0.2 + 0.1 + 0.5, -1, 1), 0.0, -1.0])
    dx = blk.dynamics(0, x, [0.1, 0.0, -0.5])
    np.testing.assert_allclose(dx[:3], [0.1, 0.0, 0.0])  # axis 2 saturated and winding up: frozen
    np.testing.assert_allclose(dx[3:], [1.0, 0.0, -5.0])  # filter state (e - x)/tf


def test_adaptive_switching_initial_map_and_update_law():
    blk = adaptive_switching(K0=0.2, phi0=0.5, n_mf=5, S_max=1.0, gamma=3.0)
    x0 = blk.kernel.initial_state()
    # peaks at -1, -0.5, 0, 0.5, 1 with theta = 0.2 sat(c / 0.5): output interpolates between peaks
    y = blk.output(0, x0, [0.25, -0.75, 2.0])
    np.testing.assert_allclose(y, [0.1, -0.2, 0.2], atol=1e-14)
    dx = blk.dynamics(0, x0, [0.25, -0.75, 2.0])
    theta_dot = dx.reshape(3, 5)
    np.testing.assert_allclose(theta_dot[0], 3.0 * 0.25 * np.array([0, 0, 0.5, 0.5, 0]), atol=1e-14)
    np.testing.assert_allclose(theta_dot[2], 3.0 * 2.0 * np.array([0, 0, 0, 0, 1.0]), atol=1e-14)


def test_adaptive_projection_stops_at_bounds():
    blk = adaptive_switching(K0=0.1, phi0=0.5, n_mf=3, gamma=1.0, theta_bounds=(-0.1, 0.1))
    x0 = blk.kernel.initial_state()  # theta = [-0.1, 0, 0.1]: the ends sit on the bounds
    dx = blk.dynamics(0, x0, [1.0, 1.0, 1.0]).reshape(3, 3)
    assert np.all(dx[:, 2] == 0.0)


def test_junctions():
    np.testing.assert_allclose(torque_sum().output(0, [], [1, 2, 3, 10, 20, 30]), [11, 22, 33])
    np.testing.assert_allclose(torque_saturation([1, 2, 3]).output(0, [], [5, -5, 1]), [1, -2, 1])
    np.testing.assert_array_equal(torque_saturation().output(0, [], [5e9, -5, 1]), [5e9, -5, 1])
    np.testing.assert_array_equal(zero_torque().output(0, [], []), [0, 0, 0])


@pytest.mark.parametrize("make,match", [
    (lambda: sliding_surface(-1.0), "lam"),
    (lambda: switching_law(-0.1), "K"),
    (lambda: switching_law(0.1, law="bang"), "law"),
    (lambda: switching_law(0.1, law="sat", phi=0.0), "phi"),
    (lambda: pid(-1.0), "kp"),
    (lambda: pid(1.0, tf=0), "tf"),
    (lambda: filtered_derivative(0.0), "tau_f"),
    (lambda: adaptive_switching(n_mf=4), "n_mf"),
    (lambda: computed_torque(kd=0.0), "kd"),
    (lambda: model_equivalent(lam=[1, 2]), "lam"),
    (lambda: tracking_error(derivative="magic"), "derivative"),
    (lambda: torque_sum([]), "input"),
])
def test_bad_configuration_is_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_type_errors():
    with pytest.raises(TypeError, match="nominal_params"):
        model_equivalent({"Ia": 1.0})
    with pytest.raises(TypeError, match="K"):
        switching_law("big")


# ----------------------------------------------------------------------------- presets vs factories (issues 12-14)

def test_block_factory_defaults_equal_preset_defaults():
    import inspect

    from spherectl.controllers import DEFAULT_GAINS, fuzzy_equivalent, model_equivalent, sliding_surface

    for f in (sliding_surface, model_equivalent, fuzzy_equivalent):
        assert inspect.signature(f).parameters["lam"].default == DEFAULT_GAINS["smc"]["lam"]
    for name in ("proposed", "proposed-adaptive", "proposed-sta"):
        assert DEFAULT_GAINS[name]["e_max"] is None  # from the envelope
        assert inspect.signature(fuzzy_equivalent).parameters["e_max"].default == sc.Envelope.default().e_max[0]
    for name, g in DEFAULT_GAINS.items():
        assert g["lam"] == DEFAULT_GAINS["smc"]["lam"], name


def test_replace_drops_the_preset_name_and_gains():
    from spherectl.controllers import zero_torque

    c = sc.controller("smc-bl", dt=1e-3)
    r = c.replace(zero_torque(dt=1e-3))
    assert r.name != "smc-bl" and r.gains == {}
    assert c.replace(zero_torque(dt=1e-3), label="no-eq").name == "no-eq"
    assert c.name == "smc-bl" and c.gains["K"] == 0.004  # the original is unchanged


def test_preset_arguments_are_checked_with_clear_errors():
    with pytest.raises(TypeError, match="preset name must be a str"):
        sc.controller(["smc"])
    with pytest.raises(TypeError, match="'K'"):
        sc.controller("smc", K=True)
    with pytest.raises(TypeError, match="'lam'"):
        sc.controller("smc-bl", lam="20")
    with pytest.raises(ValueError, match="zeta"):
        sc.controller("ctc", zeta=-1.0)
    with pytest.raises(ValueError, match="omega"):
        sc.controller("ctc", omega=0.0)


def test_preset_gain_names_are_block_argument_names_old_names_warn():
    import inspect

    from spherectl.controllers import DEFAULT_GAINS, switching_law

    args = set(inspect.signature(switching_law).parameters)
    assert {"K", "law", "phi", "Kv"} <= set(DEFAULT_GAINS["proposed"]) and {"K", "law", "phi", "Kv"} <= args
    with pytest.warns(DeprecationWarning, match="deprecated"):
        old = sc.controller("proposed", Ks=0.001, switch="sat", dt=1e-3)
    k = old.block("switching").kernel
    assert k.law == "sat" and np.all(k.K == 0.001)
    with pytest.raises(TypeError, match="not both"):
        sc.controller("proposed", Ks=0.001, K=0.002)
