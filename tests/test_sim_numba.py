"""The numba plant step against the NumPy reference."""
import numpy as np
import pytest

import spherectl as sc
from spherectl import MotorParams, SingularOrientationError
from spherectl.motor import _numba_plant as nbp

pytest.importorskip("numba")


def _batch(n, seed=0):
    rng = np.random.default_rng(seed)
    plist = [MotorParams.default().perturbed(0.3, seed=i).replace(friction=rng.uniform(0, 1e-4, 3), mass=1.0,
                                                                 com_offset=rng.uniform(-1e-3, 1e-3))
             for i in range(n)]
    x = np.c_[rng.uniform(-1.2, 1.2, (n, 3)), rng.uniform(-5, 5, (n, 3))]
    u = rng.uniform(-0.01, 0.01, (n, 6))
    return MotorParams.stack(plist), x, u


@pytest.mark.parametrize("substeps", [1, 3])
def test_numba_step_equals_numpy_batch(substeps):
    pb, x, u = _batch(200)
    k = sc.spherical_motor(pb, dt=2e-3, substeps=substeps, disturbance=True).kernel
    with nbp.backend("numpy"):
        a = k.update(0.0, x, u)
    with nbp.backend("numba"):
        b = k.update(0.0, x, u)
    assert b.shape == a.shape == (200, 6)
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)


def test_numba_step_single_and_broadcast_params():
    _, x, u = _batch(50, seed=1)
    k = sc.spherical_motor(dt=1e-3).kernel  # one parameter set, batch of states
    with nbp.backend("numpy"):
        a, a1 = k.update(0, x, u[:, :3]), k.update(0, x[0], u[0, :3])
    with nbp.backend("numba"):
        b, b1 = k.update(0, x, u[:, :3]), k.update(0, x[0], u[0, :3])
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
    assert b1.shape == (6,)
    np.testing.assert_allclose(b1, a1, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b1, b[0], rtol=0, atol=0)


def test_numba_raises_like_numpy_at_singularity():
    k = sc.spherical_motor(dt=1e-3).kernel
    x = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0])
    for be in ("numpy", "numba"):
        with nbp.backend(be), pytest.raises(SingularOrientationError):
            k.update(0, x, np.zeros(3))
    xn, bad = k.step_masked(np.stack([x, np.zeros(6)]), np.zeros((2, 3)))
    assert bad.tolist() == [True, False]


def test_closed_loop_numba_equals_numpy():
    dt = 1e-3
    loop = sc.closed_loop(sc.spherical_motor(dt=dt, disturbance=True), sc.references.circle(np.radians(20), 4.0, dt=dt),
                          sc.controller("smc-bl", dt=dt),
                          disturbance=sc.signals.band_limited_white_noise(1e-9, 0.01, seed=1, dt=dt))
    with nbp.backend("numpy"):
        a = sc.simulate(loop, 0.2, method="fused")
    with nbp.backend("numba"):
        b = sc.simulate(loop, 0.2, method="fused")
    np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-12)


def test_backend_selection():
    old = nbp.get_backend()
    with pytest.raises(ValueError, match="backend"):
        nbp.set_backend("cuda")
    with nbp.backend("numpy"):
        assert not nbp.use_numba()
    assert nbp.get_backend() == old
    with nbp.backend("numba"):
        assert nbp.use_numba()
    assert sc.sim.numba_available()
