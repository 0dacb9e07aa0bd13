"""Twin cases beyond tests/test_kernel_property.py (the one compiled-equals-NumPy property over every kernel type):
the noise words against the NumPy generator, non-uniform lookup axes, refusals, the plant's singular-stage flag."""
import numpy as np
import pytest

pytest.importorskip("numba")

import spherectl as sc  # noqa: E402
from spherectl.controllers import (fuzzy_equivalent,  # noqa: E402
                                   )
from spherectl.fuzzy import paper_fis  # noqa: E402
from spherectl.signals import disturbance as dist  # noqa: E402
from spherectl.signals.noise import standard_normal  # noqa: E402
from spherectl.sim.compiled import NotCompilable, evaluate_twin, twin_for  # noqa: E402
from spherectl.signals._twin import normal3, splitmix  # noqa: E402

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


# ---------------------------------------------------------------- controller blocks


def _inverse_inputs():
    u = _u(15)
    u[:, 9:12] = rng.uniform(-1.2, 1.2, size=(N, 3))  # q
    return u


# ---------------------------------------------------------------- fuzzy equivalent

def _fuzzy_inputs():
    u = _u(6, 0.1)
    u[:, 3:] *= 10
    u[0] = [0.5, -0.5, 0.0, 5.0, -5.0, 0.0]  # clipped at the universe edges
    return u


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


def test_motor_flags_singular_stage():
    k = sc.spherical_motor(dt=1e-3).kernel
    x = np.array([[0.0, np.pi / 2 - 1e-8, 0.0, 0.0, 0.0, 0.0]])
    _, _, bad = evaluate_twin(k, 0.0, x, np.zeros((1, 3)), 6)
    assert bad.tolist() == [True]


def test_continuous_plant_refused():
    with pytest.raises(NotCompilable, match="continuous"):
        twin_for(sc.spherical_motor().kernel)


