"""Hardware blocks (issue 21) against closed forms: quantiser, differentiators, Kalman gain, R-L, power, delay."""
import math

import numpy as np
import pytest
import scipy.linalg

import spherectl as sc
from spherectl.hardware import (CoilDriveKernel, coil_drive, sensor, transport_delay,
                                velocity_estimator)
from spherectl.motor.torque_model import ActuatorLayout, torque_matrix
from spherectl.signals.noise import standard_normal

DT = 1e-3


def _E_s(q):  # written from DESIGN.md, independently of spherectl.motor.kinematics
    a, b = q[0], q[1]
    return np.array([[1, 0, np.sin(b)], [0, np.cos(a), -np.sin(a) * np.cos(b)], [0, np.sin(a), np.cos(a) * np.cos(b)]])


# ---------------------------------------------------------------- sensor

@pytest.mark.parametrize("bits", [8, 12, 20])
def test_quantiser_error_at_most_half_a_count(bits):
    rng = np.random.default_rng(bits)
    q = rng.uniform(-3, 3, (2000, 3))
    blk = sensor(bits=bits, dt=DT)
    r = 2 * np.pi / 2 ** bits
    y = blk.kernel.output(0.0, np.zeros((2000, 0)), q)
    assert np.all(np.abs(y - q) <= r / 2 * (1 + 1e-9))
    np.testing.assert_allclose(y / r, np.round(y / r), atol=1e-6)   # on the grid
    assert np.abs(y - q).max() > 0.45 * r                           # and the bound is reached, not loose


def test_quantiser_per_axis_resolution_in_rad():
    res = np.array([0.01, 0.0, 0.5])
    q = np.array([0.123, 0.123, 0.26])
    y = sensor(resolution=res, dt=DT).kernel.output(0.0, np.zeros(0), q)
    assert y.tolist() == pytest.approx([0.12, 0.123, 0.5], abs=1e-15)


def test_sensor_noise_is_the_counter_based_generator_and_latency_shifts_readings():
    sigma, seed, lat = np.array([1e-3, 2e-3, 0.0]), 11, 2
    blk = sensor(noise=sigma, seed=seed, latency=lat, dt=DT)
    k = blk.kernel
    x = np.zeros(3 * lat)
    q = lambda j: np.array([0.1, -0.2, 0.3]) + 0.01 * j  # noqa: E731
    outs = []
    for j in range(8):
        outs.append(k.output(j * DT, x, q(j)))
        x = k.update(j * DT, x, q(j))
    for j in range(lat, 8):
        expect = q(j - lat) + sigma * standard_normal(seed, j - lat)
        np.testing.assert_array_equal(outs[j], expect + 0.0)
    # statistics of the noise alone
    z = k.reading(np.arange(20000) * DT, np.zeros((20000, 3)))
    assert np.std(z[:, 0]) == pytest.approx(1e-3, rel=0.03)
    assert np.std(z[:, 2]) == 0.0


def test_sensor_bad_arguments():
    with pytest.raises(ValueError, match="not both"):
        sensor(resolution=0.01, bits=10, dt=DT)
    with pytest.raises(ValueError, match="noise"):
        sensor(noise=-1.0, dt=DT)
    with pytest.raises(ValueError, match="latency"):
        sensor(latency=-1, dt=DT)
    with pytest.raises(ValueError, match="dt > 0"):
        sensor(bits=10, dt=0)


# ---------------------------------------------------------------- delay

@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_delay_output_is_input_shifted_by_k_samples_exactly(n):
    blk = transport_delay(n, dt=DT)
    k = blk.kernel
    rng = np.random.default_rng(n)
    U = rng.normal(size=(30, 3))
    x = np.zeros(3 * n)
    Y = []
    for j in range(30):
        Y.append(k.output(j * DT, x, U[j]))
        x = k.update(j * DT, x, U[j])
    Y = np.array(Y)
    expect = np.vstack([np.zeros((n, 3)), U[:30 - n]])
    assert np.array_equal(Y, expect)


# ---------------------------------------------------------------- estimators

def _run(kern, x, f, n):
    out = []
    for j in range(n):
        t = j * DT
        out.append(kern.output(t, x, f(t)))
        x = kern.update(t, x, f(t))
    return np.array(out), x


def test_difference_exact_on_ramps_and_closed_form_lag_on_quadratics():
    tau_f = 0.004
    k = velocity_estimator("difference", tau_f=tau_f, dt=DT).kernel
    c0, c1 = np.array([0.1, -0.2, 0.3]), np.array([0.5, -1.5, 2.0])
    y, _ = _run(k, np.r_[c0 - c1 * DT, c1], lambda t: c0 + c1 * t, 200)
    np.testing.assert_allclose(y, np.broadcast_to(c1, y.shape), rtol=0, atol=1e-11)
    c2 = np.array([1.0, -0.5, 0.25])
    y, _ = _run(k, np.r_[c0 - c1 * DT + c2 * DT ** 2, c1], lambda t: c0 + c1 * t + c2 * t ** 2, 3000)
    a = math.exp(-DT / tau_f)
    t = np.arange(3000) * DT
    lag = -c2 * DT - 2 * c2 * DT * a / (1 - a)       # steady-state error of the filtered backward difference
    np.testing.assert_allclose((y - (c1 + 2 * c2 * t[:, None]))[-100:], np.broadcast_to(lag, (100, 3)), atol=1e-9)


@pytest.mark.parametrize("L", [5.0, 200.0])
def test_levant_on_quadratics_within_its_sampled_bound(L):
    k = velocity_estimator("levant", L=L, dt=DT).kernel
    c = np.array([[0.3, -1.2, 0.5], [0.1, 2.0, -3.0], [1.0, 0.0, 0.2]])
    f = lambda t: c[:, 0] + c[:, 1] * t + c[:, 2] * t ** 2  # noqa: E731
    x = np.r_[c[:, 0], c[:, 1], 2 * c[:, 2]]
    out, states = [], []
    for j in range(3000):
        t = j * DT
        out.append(k.output(t, x, f(t)) - (c[:, 1] + 2 * c[:, 2] * t))
        states.append(x[6:] - 2 * c[:, 2])
        x = k.update(t, x, f(t))
    assert np.abs(out).max() <= 6 * L * DT ** 2
    assert np.abs(states).max() <= 3 * L * DT


def test_levant_exact_fixed_point_without_rounding():
    # integer-valued quadratic on a dyadic grid: every operation is exact, so the errors stay exactly 0
    dt = 2.0 ** -6
    k = velocity_estimator("levant", L=1.0, dt=dt).kernel
    f = lambda t: np.array([t * t, 2 * t, 3.0 + 0 * t])  # noqa: E731
    x = np.r_[f(0.0), [0.0, 2.0, 0.0], [2.0, 0.0, 0.0]]
    for j in range(50):
        t = j * dt
        assert np.array_equal(k.output(t, x, f(t)), np.array([2 * t, 2.0, 0.0]))
        x = k.update(t, x, f(t))


def test_levant_converges_on_a_cubic_within_its_bound():
    L = 200.0
    k = velocity_estimator("levant", L=L, dt=DT).kernel
    c3 = 0.5 * L / 6
    f = lambda t: np.array([0.1 + c3 * t ** 3, 0.2 * np.sin(2 * t), 0.3 * t])  # noqa: E731
    fd = lambda t: np.array([3 * c3 * t ** 2, 0.4 * np.cos(2 * t), 0.3])  # noqa: E731
    y, _ = _run(k, np.zeros(9), f, 1500)
    err = np.abs(y - np.array([fd(j * DT) for j in range(1500)]))
    assert err[1000:].max() <= 6 * L * DT ** 2
    assert err[:50].max() > 100 * L * DT ** 2    # it did start far off


def test_kalman_gain_equals_an_independent_dare_solution():
    sa, sm = np.array([50.0, 200.0, 1000.0]), np.array([1e-4, 4e-4, 1e-3])
    est = velocity_estimator("kalman", accel_noise=sa, meas_noise=sm, dt=DT)
    for i in range(3):
        A = np.array([[1.0, DT], [0.0, 1.0]])
        C = np.array([[1.0, 0.0]])
        Q = sa[i] ** 2 * np.array([[DT ** 3 / 3, DT ** 2 / 2], [DT ** 2 / 2, DT]])
        P = scipy.linalg.solve_discrete_are(A.T, C.T, Q, np.array([[sm[i] ** 2]]))
        K = P @ C.T @ np.linalg.inv(C @ P @ C.T + sm[i] ** 2)
        # the Riccati fixed point: P = A (P - K C P) A^T + Q
        np.testing.assert_allclose(A @ (P - K @ C @ P) @ A.T + Q, P, rtol=1e-9, atol=0)
        assert est.kernel.k1[i] == pytest.approx(K[0, 0], rel=1e-12)
        assert est.kernel.k2[i] == pytest.approx(K[1, 0], rel=1e-12)
    # and the filter applies it: one unit innovation from rest
    k = est.kernel
    y = k.output(0.0, np.zeros(6), np.ones(3))
    np.testing.assert_allclose(y, k.k2, rtol=1e-15)
    xn = k.update(0.0, np.zeros(6), np.ones(3))
    np.testing.assert_allclose(xn, np.r_[k.k1 + DT * k.k2, k.k2], rtol=1e-15)


def test_kalman_exact_on_ramps():
    k = velocity_estimator("kalman", dt=DT, meas_noise=1e-4).kernel
    c0, c1 = np.array([0.1, -0.2, 0.3]), np.array([0.5, -1.5, 2.0])
    y, _ = _run(k, np.r_[c0, c1], lambda t: c0 + c1 * t, 500)
    np.testing.assert_allclose(y, np.broadcast_to(c1, y.shape), rtol=0, atol=1e-10)


def test_estimator_bad_kind():
    with pytest.raises(ValueError, match="kind must be one of"):
        velocity_estimator("magic", dt=DT)
    with pytest.raises(ValueError, match="dt > 0"):
        velocity_estimator("kalman", dt=0)


# ---------------------------------------------------------------- coil drive

def _kernel(**kw):
    base = dict(layout=ActuatorLayout.default(), R=4.0, L=2e-3, V_supply=24.0, Kp=0.0, Ki=0.0, i_max=2.0,
                substeps=10, pi="substep", dt=DT)
    base.update(kw)
    return CoilDriveKernel(**base)


def test_rl_step_response_is_the_analytic_exponential_with_back_emf_from_K():
    k = _kernel()
    C = 24
    q, qdot = np.array([0.2, -0.1, 0.4]), np.array([0.5, -0.3, 2.0])
    V0 = np.linspace(-6.0, 6.0, C)
    x = np.r_[np.zeros(C), V0, np.zeros(C + 1)]     # Kp = Ki = 0: v = xi, held
    u = np.r_[np.zeros(3), q, q, qdot]
    eb = torque_matrix(q).T @ (_E_s(q) @ qdot)      # back-EMF e = K^T w_s, independently
    assert np.abs(eb).max() > 0.05
    tau_e = 2e-3 / 4.0
    for j in range(1, 6):
        x = k.update(0.0, x, u)
        expect = (V0 - eb) / 4.0 * (1 - np.exp(-j * DT / tau_e))
        np.testing.assert_allclose(x[:C], expect, rtol=1e-12, atol=1e-15)


def test_supply_voltage_saturates():
    k = _kernel()
    C = 24
    q = np.zeros(3)
    x = np.r_[np.zeros(C), np.full(C, 100.0), np.zeros(C + 1)]
    u = np.r_[np.zeros(3), q, q, np.zeros(3)]
    for _ in range(20):
        x = k.update(0.0, x, u)
    np.testing.assert_allclose(x[:C], 24.0 / 4.0, rtol=1e-12)
    assert x[-1] == 1.0 and np.all(x[2 * C:3 * C] == 24.0)


def _energy_residuals(kern, xs, us):
    """Per substep: int v.i - int R i^2 - d(L i^2/2) - int tau.qdot, with tau from the torque model."""
    R, L = kern.R, kern.L
    h = kern.dt / kern.substeps
    tau_e = L / R
    res, scale = [], []
    for x, u in zip(xs, us):
        _, V, I = kern.step(x, u)
        q, qdot = u[6:9], u[9:12]
        for s in range(kern.substeps):
            i0, i1, v = I[s], I[s + 1], V[s]
            # i(t) = i_inf + c exp(-t/tau_e) on the substep; c from the two ends
            a = math.exp(-h / tau_e)
            c = (i1 - i0) / (a - 1.0)
            i_inf = i0 - c
            int_i = i_inf * h + c * tau_e * (1 - a)
            int_i2 = i_inf ** 2 * h + 2 * i_inf * c * tau_e * (1 - a) + c ** 2 * tau_e / 2 * (1 - a * a)
            e_in = np.dot(v, int_i)
            copper = R * int_i2.sum()
            magnetic = L / 2 * (np.dot(i1, i1) - np.dot(i0, i0))
            mech = np.dot(sc.motor.torque_model.generalized_torque(q, int_i), qdot)
            res.append(e_in - copper - magnetic - mech)
            scale.append(abs(e_in) + copper + abs(magnetic) + abs(mech))
    return np.array(res), np.array(scale)


def test_power_balances_along_a_closed_loop_run():
    dt = DT
    hw = sc.hardware.realistic(dt)
    loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
                          sc.controller("smc-bl", dt=dt), **hw)
    r = sc.simulate(loop, 0.06, method="fused")
    lab, st = r.output_labels, r.state_labels
    sig = lambda b, n=3: np.array([r.outputs[lab.index(f"{b}[{i}]")] for i in range(n)]).T  # noqa: E731
    us = np.hstack([sig("tau_delayed"), sig("q_meas"), sig("q"), sig("qdot")])
    i0 = st.index("drive_i[0]")
    xs = r.states[i0:i0 + 73].T
    kern = next(s for s in loop.syslist if s.name == "drive").kernel
    res, scale = _energy_residuals(kern, xs, us)
    assert np.abs(res).max() <= 1e-9 * max(scale.max(), 1e-12)
    assert scale.max() > 1e-4                          # energy actually flowed
    # and the back-EMF power is the mechanical power, pointwise
    for x, u in zip(xs[::10], us[::10]):
        eb = kern.back_emf(u[6:9], u[9:12])
        tau = sc.motor.torque_model.generalized_torque(u[6:9], x[:24])
        assert np.dot(eb, x[:24]) == pytest.approx(np.dot(tau, u[9:12]), rel=1e-12, abs=1e-15)


def test_drive_tracks_the_commanded_torque_and_refuses_unstable_gains():
    drv = coil_drive(dt=DT)
    q = np.array([0.1, -0.05, 0.2])
    u = np.r_[[0.01, -0.02, 0.005], q, q, np.zeros(3)]
    x = np.zeros(drv.nstates)
    for _ in range(30):
        x = drv.kernel.update(0.0, x, u)
    np.testing.assert_allclose(drv.kernel.output(0.0, x, u)[:3], u[:3], atol=1e-7)
    with pytest.raises(ValueError, match="unstable"):
        coil_drive(dt=DT, pi="loop", bandwidth=5000.0)
    with pytest.raises(ValueError, match="pi must be"):
        coil_drive(dt=DT, pi="fast")


# ---------------------------------------------------------------- wiring

def test_closed_loop_feeds_controllers_measured_signals():
    dt = DT
    hw = sc.hardware.realistic(dt, drive=False)
    loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
                          sc.controller("proposed", dt=dt), **hw)
    err = next(s for s in loop.syslist if s.name == "error")
    assert "q_meas[0]" in err.input_labels and "qdot_est[2]" in err.input_labels
    assert "q[0]" not in err.input_labels
    r = sc.simulate(loop, 0.05, method="fused")
    y = lambda b: np.array([r.outputs[r.output_labels.index(f"{b}[{i}]")] for i in range(3)])  # noqa: E731
    np.testing.assert_allclose(y("e"), y("qd") - y("q_meas"), atol=1e-15)
    np.testing.assert_allclose(y("edot"), y("qd_dot") - y("qdot_est"), atol=1e-15)
    assert np.abs(y("q_meas") - y("q")).max() > 0        # measured, not the truth
    assert np.array_equal(y("tau")[:, 0], np.zeros(3))    # the one-sample delay starts from zero


def test_closed_loop_hardware_errors_and_default_unchanged():
    dt = DT
    args = (sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt), sc.controller("smc-bl", dt=dt))
    with pytest.raises(ValueError, match="not both"):
        sc.closed_loop(*args, actuator=sc.controllers.torque_saturation(dt=dt), drive=coil_drive(dt=dt))
    with pytest.raises(TypeError, match="sensor must be"):
        sc.closed_loop(*args, sensor="encoder")
    a = sc.closed_loop(*args)
    b = sc.closed_loop(*args, sensor=None, estimator=None, delay=None, drive=None)
    assert [s.name for s in a.syslist] == [s.name for s in b.syslist]
    assert a.output_labels == b.output_labels
    # a drive without a sensor: an ideal sensor feeds its commutation
    c = sc.closed_loop(*args, drive=coil_drive(dt=dt))
    assert [s.name for s in c.syslist][:2] == ["reference", "sensor"]
    err = next(s for s in c.syslist if s.name == "error")
    assert "q[0]" in err.input_labels
