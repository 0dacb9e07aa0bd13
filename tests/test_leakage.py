"""Issue 20: leakage (sigma-modification) of the switching parts' integral states, against closed forms."""
import numpy as np
import pytest

import spherectl as sc
from spherectl.controllers import adaptive_switching, super_twisting


@pytest.mark.parametrize("sigma", [0.0, 10.0])
def test_super_twisting_integral_with_leakage_is_the_geometric_sum(sigma):
    """S held > 0: v[k+1] = (1 - dt sigma) v[k] + dt k2, so v[k] = k2 dt sum_i (1 - dt sigma)^i."""
    dt, k2, n = 1e-3, 0.5, 400
    blk = super_twisting(0.1, k2, leakage=sigma, dt=dt)
    v = np.zeros(3)
    S = np.array([0.3, -0.2, 0.1])
    for _ in range(n):
        v = blk.kernel.update(0.0, v, S)
    a = 1.0 - dt * sigma
    exact = k2 * dt * (n if sigma == 0 else (1 - a ** n) / (1 - a)) * np.sign(S)
    np.testing.assert_allclose(v, exact, rtol=1e-12)
    if sigma:
        assert np.all(np.abs(v) < k2 / sigma)   # the integral holds at most k2 / sigma


def test_adaptive_switching_charge_decays_at_the_leakage_rate_when_the_surface_rests():
    """S = 0: only the centre membership fires and theta' = -sigma (theta - theta0) there."""
    dt, sigma, n = 1e-3, 2.0, 500
    blk = adaptive_switching(1e-3, 0.05, n_mf=7, S_max=0.05, gamma=0.5, leakage=sigma, dt=dt)
    k = blk.kernel
    x0 = k.initial_state()
    charge = np.linspace(-1e-4, 1e-4, x0.size)
    x = x0 + charge
    for _ in range(n):
        x = k.update(0.0, x, np.zeros(3))
    np.testing.assert_allclose(x - x0, (1 - dt * sigma) ** n * charge, rtol=1e-9, atol=1e-18)


def test_presets_use_the_leakage_and_it_reaches_the_compiled_loop():
    ctrl = sc.controller("proposed-adaptive", dt=1e-3)
    assert ctrl.block("switching").kernel.sigma.tolist() == [1.0] * 3
    assert ctrl.block("equivalent").kernel.sigma.tolist() == [0.1] * 3
    assert sc.controller("proposed-sta", dt=1e-3).block("switching").kernel.sigma.tolist() == [10.0] * 3
    assert sc.controller("sta", dt=1e-3).block("switching").kernel.sigma.tolist() == [0.0] * 3
    with pytest.raises(ValueError, match="leakage"):
        adaptive_switching(leakage=-1.0, dt=1e-3)
