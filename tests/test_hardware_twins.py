"""Compiled twins of the hardware blocks equal their NumPy kernels (1e-12), batched and unbatched,
and a compiled realistic loop equals the NumPy one."""
import numpy as np
import pytest

import spherectl as sc
from spherectl.hardware import (coil_drive, realistic, sensor, transport_delay,
                                velocity_estimator)

numba = pytest.importorskip("numba")

from spherectl.sim.compiled import evaluate_twin, simulate_compiled  # noqa: E402

DT = 1e-3
RNG = np.random.default_rng(2112)
N = 12


def _close(a, b, tol=1e-12):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = np.maximum(np.max(np.abs(b), axis=-1, keepdims=True), 1.0)
    assert np.max(np.abs(a - b) / scale) <= tol


def _check(kern, nu, ny, t=0.0137, x=None):
    nx = kern.nstates
    x = RNG.normal(size=(N, nx)) * 0.3 if x is None else x
    u = RNG.normal(size=(N, nu)) * 0.5
    y, xn, bad = evaluate_twin(kern, t, x, u, ny)
    _close(y, kern.output(t, x, u))
    if nx:
        _close(xn, kern.update(t, x, u))
    assert not bad.any()


@pytest.mark.parametrize("latency", [0, 1, 3])
def test_sensor_twin(latency):
    k = sensor(bits=11, noise=[1e-3, 0.0, 2e-3], latency=latency, seed=5, dt=DT).kernel
    _check(k, 3, 3)
    kb = k.batched(seed=np.arange(N), resolution=RNG.uniform(0, 0.01, (N, 3)), noise=RNG.uniform(0, 1e-3, (N, 3)))
    for t in (0.0, 0.5, 12.345):
        _check(kb, 3, 3, t=t)


@pytest.mark.parametrize("n", [0, 1, 3])
def test_delay_twin(n):
    _check(transport_delay(n, dt=DT).kernel, 3, 3)


@pytest.mark.parametrize("kind", ["difference", "levant", "kalman"])
def test_estimator_twins(kind):
    k = velocity_estimator(kind, dt=DT).kernel
    _check(k, 3, 3)
    field = {"difference": "tau_f", "levant": "L", "kalman": "k2"}[kind]
    kb = k.batched(**{field: RNG.uniform(0.001, 0.5, (N, 3))})
    _check(kb, 3, 3)


@pytest.mark.parametrize("pi", ["substep", "loop"])
def test_coil_drive_twin(pi):
    k = coil_drive(dt=DT, pi=pi, bandwidth=300.0 if pi == "loop" else None).kernel
    C = k.n_coils
    x = np.c_[RNG.normal(size=(N, C)), RNG.normal(size=(N, C)) * 5, RNG.normal(size=(N, C)), RNG.uniform(size=N)]
    _check(k, 12, 3 + 2 * C + 1, x=x)
    # saturating rows and batched scalar parameters
    kb = k.batched(V_supply=RNG.uniform(0.5, 30, N), R=RNG.uniform(1, 6, N), i_max=RNG.uniform(0.05, 3, N),
                   Kp=RNG.uniform(0.5, 6, N))
    _check(kb, 12, 3 + 2 * C + 1, x=x * 4)


def test_coil_drive_twin_reports_the_singular_orientation_as_non_finite():
    k = coil_drive(dt=DT).kernel
    x = np.zeros((1, k.nstates))
    u = np.r_[[0.01, 0.0, 0.0], [0.0, np.pi / 2, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.0]][None]
    _, xn, _ = evaluate_twin(k, 0.0, x, u, 52)
    assert np.isnan(xn[0, :24]).all()          # the NumPy kernel raises SingularOrientationError here
    with pytest.raises(sc.SingularOrientationError):
        k.update(0.0, x, u)


@pytest.mark.parametrize("preset,kind", [("smc-bl", "kalman"), ("proposed", "levant"), ("smc", "difference")])
def test_compiled_realistic_loop_equals_numpy(preset, kind):
    hw = realistic(DT, estimator=kind, latency=1)
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.35, 4.0, dt=DT),
                          sc.controller(preset, dt=DT), **hw)
    t = np.arange(150) * DT
    rc = simulate_compiled(loop, t, sc.sim.initial_state(loop))
    prev = sc.set_backend("numpy")
    try:
        r = sc.simulate(loop, t[-1], method="fused")
    finally:
        sc.set_backend(prev)
    assert np.abs(rc.outputs - r.outputs).max() <= 1e-9
    assert np.abs(rc.outputs[r.output_labels.index("i[3]")]).max() > 1e-3   # currents flowed
