"""Every numba twin equals its NumPy kernel to 1e-12 (random inputs, several parameter sets, batched)."""
import numpy as np
import pytest

pytest.importorskip("numba")

import spherectl as sc  # noqa: E402
from spherectl.controllers import (adaptive_switching, computed_torque, filtered_derivative, fuzzy_equivalent,  # noqa: E402
                                   model_equivalent, pid, sliding_surface, switching_law, torque_saturation,
                                   torque_sum, tracking_error, zero_torque)
from spherectl.fuzzy import paper_fis, paper_table2  # noqa: E402
from spherectl.motor.params import MotorParams  # noqa: E402
from spherectl.signals import disturbance as dist  # noqa: E402
from spherectl.signals import references as refs  # noqa: E402
from spherectl.signals.noise import standard_normal  # noqa: E402
from spherectl.sim.compiled import NotCompilable, evaluate_twin, twin_for  # noqa: E402
from spherectl.signals._twin import normal3, splitmix  # noqa: E402
from spherectl.sim.fused import _LTIKernel  # noqa: E402

N = 5
TOL = 1e-12


def _close(a, b, tol=TOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = np.maximum(1.0, np.abs(b))
    assert np.all(np.abs(a - b) <= tol * scale), np.max(np.abs(a - b) / scale)


def _check(kernel, x, u, ny, t=0.37, update=True):
    """Twin output (and update) against kernel.output / kernel.update on the rows of x, u."""
    y, xn, bad = evaluate_twin(kernel, t, x, u, ny)
    _close(y, np.broadcast_to(kernel.output(t, x, u), y.shape))  # unbatched sources give (ny,)
    if update and x.shape[1]:
        _close(xn, kernel.update(t, x, u))
        assert not bad.any()
    return y


rng = np.random.default_rng(1234)


def _u(n, scale=1.0):
    return rng.normal(scale=scale, size=(N, n))


def _x0():
    return np.zeros((N, 0))


# ---------------------------------------------------------------- signals

@pytest.mark.parametrize("kw", [dict(radius=np.deg2rad(20), period=4.0), dict(radius=0.8, period=1.3, spin_rate=2.0,
                                                                                   phase=0.4)])
def test_circle(kw):
    k = refs.circle(**kw, dt=1e-3).kernel
    for t in (0.0, 0.37, 7.91):
        _check(k, np.zeros((1, 0)), np.zeros((1, 0)), 9, t=t)
    kb = k.batched(radius=np.linspace(0.1, 1.0, N), phase=rng.normal(size=N))
    _check(kb, _x0(), np.zeros((N, 0)), 9, t=1.7)


@pytest.mark.parametrize("factory,kw", [
    (refs.step, dict(amplitude=[0.2, -0.1, 0.3], t0=[0.1, 0.4, 0.5], rise_time=[0.5, 0.0, 1.0], initial=0.1)),
    (refs.ramp, dict(rate=[0.1, -0.2, 0.3], t0=[0.1, 0.3, 0.0], smoothing=[0.4, 0.0, 1.2], initial=-0.1)),
    (refs.sine, dict(amplitude=[0.3, 0.1, 0.2], frequency=[0.5, 2.0, 0.0], phase=[0.0, 1.0, 2.0], offset=0.05)),
])
def test_step_ramp_sine(factory, kw):
    k = factory(**kw).kernel
    for t in (0.0, 0.1, 0.3, 0.45, 0.7, 2.5):
        _check(k, np.zeros((1, 0)), np.zeros((1, 0)), 9, t=t)
    field = list(kw)[0]
    kb = k.batched(**{field: rng.normal(size=(N, 3))})
    _check(kb, _x0(), np.zeros((N, 0)), 9, t=0.45)


def test_noise_words_and_samples():
    # the splitmix64 words are identical integers; samples equal standard_normal
    from spherectl.signals.noise import _mix

    z = np.array([0, 1, 2**63, 2**64 - 1, 12345678901234567], dtype=np.uint64)
    assert [int(splitmix(v)) for v in z] == [int(v) for v in _mix(z)]
    buf = np.zeros(3)
    for seed in (0, 7, 2**63 + 5):
        for k in (0, 1, 999, 10**9, -3):
            normal3(np.uint64(seed), k, buf)
            _close(buf, standard_normal(seed, k), 1e-14)
    w = dist.band_limited_white_noise([1e-4, 2e-4, 0.0], 0.002, seed=3, dt=1e-3).kernel
    for t in (0.0, 0.001, 0.002, 0.0049999, 0.123):
        _check(w, np.zeros((1, 0)), np.zeros((1, 0)), 3, t=t)
    wb = w.batched(seed=np.arange(N) * 11, power=rng.uniform(0, 1e-3, size=(N, 3)))
    _check(wb, _x0(), np.zeros((N, 0)), 3, t=0.05)


def test_step_and_sine_disturbance():
    k = dist.step_disturbance([0.01, -0.02, 0.0], t0=[0.1, 0.2, 0.3]).kernel
    for t in (0.0, 0.1, 0.25, 1.0):
        _check(k, np.zeros((1, 0)), np.zeros((1, 0)), 3, t=t)
    k = dist.sine_disturbance([0.01, 0.02, 0.03], [1.0, 2.5, 0.0], [0.0, 1.0, 2.0], offset=0.001).kernel
    for t in (0.0, 0.13, 2.2):
        _check(k, np.zeros((1, 0)), np.zeros((1, 0)), 3, t=t)
    _check(k.batched(amplitude=rng.normal(size=(N, 3))), _x0(), np.zeros((N, 0)), 3, t=0.3)


def test_sum_of_disturbances():
    k = dist.sum_disturbances(dist.step_disturbance([0.01, 0.0, -0.02], t0=0.2), dist.sine_disturbance(0.01, 1.0),
                              dist.band_limited_white_noise(1e-4, 0.002, seed=5, dt=1e-3), dt=1e-3).kernel
    for t in (0.0, 0.1, 0.2, 0.3337):
        _check(k, np.zeros((1, 0)), np.zeros((1, 0)), 3, t=t)
    noise = dist.band_limited_white_noise(1e-4, 0.002, dt=1e-3).kernel.batched(seed=np.arange(N))
    kb = dist.SumKernel(parts=(noise, dist.step_disturbance(0.01, t0=0.1).kernel))
    _check(kb, _x0(), np.zeros((N, 0)), 3, t=0.25)
    odd = dist.SumKernel(parts=(refs.CallableKernel(lambda t: [0.0, 0.0, 0.0]),))
    with pytest.raises(NotCompilable, match="CallableKernel"):
        twin_for(odd)


# ---------------------------------------------------------------- controller blocks

@pytest.mark.parametrize("measured", ["measured", "none"])
def test_error(measured):
    k = tracking_error(derivative=measured).kernel
    nu = 12 if measured == "measured" else 6
    _check(k, _x0(), _u(nu), nu // 2)


@pytest.mark.parametrize("tau_f,dt", [(0.1, 1e-3), (0.013, 1e-3), (0.05, 2e-3)])
def test_filtered_derivative(tau_f, dt):
    # (tau_f is a scalar field that the NumPy kernel cannot stack over (N,) against (N, 3) signals)
    _check(filtered_derivative(tau_f, dt=dt).kernel, _u(3), _u(3), 3)


def test_surface():
    _check(sliding_surface([5.0, 20.0, 40.0]).kernel, _x0(), _u(6), 3)
    _check(sliding_surface(20.0).kernel.batched(lam=rng.uniform(1, 50, size=(N, 3))), _x0(), _u(6), 3)


def _inverse_inputs():
    u = _u(15)
    u[:, 9:12] = rng.uniform(-1.2, 1.2, size=(N, 3))  # q
    return u


@pytest.mark.parametrize("params", [MotorParams.default(), MotorParams(Ia=2e-3, Ip=1e-3, friction=[1e-4, 2e-4, 3e-4],
                                                                        mass=0.5, com_offset=0.01)])
def test_inverse_dynamics(params):
    _check(model_equivalent(params, lam=[5.0, 10.0, 20.0]).kernel, _x0(), _inverse_inputs(), 3)
    _check(computed_torque(params, omega=15.0, zeta=0.8).kernel, _x0(), _inverse_inputs(), 3)


def test_inverse_dynamics_batched():
    pb = MotorParams.stack([MotorParams.default().perturbed(0.3, seed=s) for s in range(N)])
    k = model_equivalent(None, lam=20.0).kernel.batched(params=pb, kd=rng.uniform(1, 30, size=(N, 3)))
    _check(k, _x0(), _inverse_inputs(), 3)


@pytest.mark.parametrize("law", ["sign", "sat", "tanh"])
def test_switching(law):
    k = switching_law([0.004, 0.01, 0.002], law=law, phi=[0.05, 0.1, 0.2], Kv=[0.0, 0.1, 0.3]).kernel
    u = _u(3, 0.1)
    u[0, :] = 0.0  # sign(0) = 0
    _check(k, _x0(), u, 3)
    _check(k.batched(K=rng.uniform(0, 0.01, size=(N, 3)), phi=rng.uniform(0.01, 0.1, size=(N, 3))), _x0(), u, 3)


@pytest.mark.parametrize("n_mf,bounds", [(7, (-0.01, 0.01)), (5, (-np.inf, np.inf))])
def test_adaptive_switching(n_mf, bounds):
    k = adaptive_switching(0.0005, 0.05, n_mf=n_mf, S_max=0.05, gamma=0.2, Kv=0.1, theta_bounds=bounds,
                           dt=1e-3).kernel
    x = np.tile(k.initial_state(), (N, 1)) + rng.normal(scale=1e-3, size=(N, 3 * n_mf))
    u = _u(3, 0.05)
    u[0] = [1.0, -1.0, 0.0]  # beyond S_max on both sides
    _check(k, x, u, 3)
    _check(k.batched(gamma=rng.uniform(0, 1, size=(N, 3))), x, u, 3)


@pytest.mark.parametrize("u_max", [np.inf, 0.05])
def test_pid(u_max):
    k = pid(0.6, 2.0, 0.04, tf=0.005, u_max=u_max, dt=1e-3).kernel
    x = _u(6, 0.1)
    _check(k, x, _u(3, 0.1), 3)
    _check(k.batched(kp=rng.uniform(0, 1, size=(N, 3))), x, _u(3, 0.1), 3)


def test_junctions():
    _check(torque_sum().kernel, _x0(), _u(6), 3)
    _check(torque_sum(["a", "b", "c"]).kernel, _x0(), _u(9), 3)
    _check(torque_saturation().kernel, _x0(), _u(3), 3)
    _check(torque_saturation([0.5, 0.1, 2.0]).kernel, _x0(), _u(3), 3)
    _check(zero_torque().kernel, _x0(), np.zeros((N, 0)), 3)


# ---------------------------------------------------------------- fuzzy equivalent

def _fuzzy_inputs():
    u = _u(6, 0.1)
    u[:, 3:] *= 10
    u[0] = [0.5, -0.5, 0.0, 5.0, -5.0, 0.0]  # clipped at the universe edges
    return u


@pytest.mark.parametrize("make", [lambda: paper_fis(backend="numpy"),
                                  lambda: paper_fis(defuzz_domain="universe", ends="shoulder", backend="numpy")])
def test_fuzzy_equivalent_mamdani(make):
    k = fuzzy_equivalent(make(), e_max=0.1, edot_max=1.0, tau_max=0.01).kernel
    y = _check(k, _x0(), _fuzzy_inputs(), 3)
    assert np.all(np.abs(y) > 0)  # the FIS fired (not the default)
    kb = k.batched(k_u=rng.uniform(1e-4, 2e-4, size=(N, 3)), k_e=rng.uniform(5, 15, size=(N, 3)))
    _check(kb, _x0(), _fuzzy_inputs(), 3)


@pytest.mark.parametrize("make", [paper_table2, lambda: paper_fis(backend="numpy").compile((21, 31))])
def test_fuzzy_equivalent_lookup(make):
    k = fuzzy_equivalent(make(), e_max=0.1, edot_max=1.0, tau_max=0.01).kernel
    _check(k, _x0(), _fuzzy_inputs(), 3)


def test_lookup_nonuniform_axes():
    from spherectl.fuzzy import LookupFIS

    a0 = np.array([-1.0, -0.3, 0.0, 0.2, 1.0])
    a1 = np.array([-6.0, -1.0, 0.5, 6.0])
    lut = LookupFIS([a0, a1], rng.normal(size=(5, 4)), ["e", "edot"], "tau", output_range=(-85, 85))
    _check(fuzzy_equivalent(lut, e_max=0.1, edot_max=1.0, tau_max=0.01).kernel, _x0(), _fuzzy_inputs(), 3)


def test_strict_fis_is_refused():
    fis = paper_fis()
    fis = fis.replace(strict=True)
    with pytest.raises(NotCompilable, match="strict"):
        twin_for(fuzzy_equivalent(fis).kernel)


# ---------------------------------------------------------------- plant and LTI

def _states(n=N):
    x = np.empty((n, 6))
    x[:, :3] = rng.uniform(-0.8, 0.8, size=(n, 3))
    x[:, 3:] = rng.normal(scale=2.0, size=(n, 3))
    return x


@pytest.mark.parametrize("params,substeps", [(MotorParams.default(), 1),
                                             (MotorParams(Ia=2e-3, Ip=1e-3, friction=1e-4, mass=0.5, com_offset=0.01), 3)])
@pytest.mark.parametrize("disturbance", [False, True])
def test_motor(params, substeps, disturbance):
    k = sc.spherical_motor(params, dt=1e-3, substeps=substeps, disturbance=disturbance).kernel
    x, u = _states(), _u(6 if disturbance else 3, 0.01)
    y, xn, bad = evaluate_twin(k, 0.0, x, u, 6)
    _close(y, x)
    _close(xn, k.update_numpy(0.0, x, u))
    assert not bad.any()
    pb = MotorParams.stack([params.perturbed(0.3, seed=s) for s in range(N)])
    kb = k.batched(params=pb)
    _, xn, _ = evaluate_twin(kb, 0.0, x, u, 6)
    _close(xn, kb.update_numpy(0.0, x, u))


def test_motor_flags_singular_stage():
    k = sc.spherical_motor(dt=1e-3).kernel
    x = np.array([[0.0, np.pi / 2 - 1e-8, 0.0, 0.0, 0.0, 0.0]])
    _, _, bad = evaluate_twin(k, 0.0, x, np.zeros((1, 3)), 6)
    assert bad.tolist() == [True]


def test_continuous_plant_refused():
    with pytest.raises(NotCompilable, match="continuous"):
        twin_for(sc.spherical_motor().kernel)


def test_lti():
    import control

    sys = control.ss(rng.normal(size=(3, 3)) * 0.3, rng.normal(size=(3, 2)), rng.normal(size=(2, 3)),
                     rng.normal(size=(2, 2)), dt=1e-3)
    k = _LTIKernel(sys)
    _check(k, _u(3), _u(2), 2)
