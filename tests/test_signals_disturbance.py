"""Disturbance blocks: band-limited white noise (Simulink semantics), deterministic sources, sums."""
import control
import numpy as np
import pytest
from scipy import signal as sps

from spherectl import spherical_motor
from spherectl.signals import (
    DISTURBANCES, band_limited_white_noise, make_disturbance, noise_power_for_fraction, sine,
    sine_disturbance, standard_normal, step_disturbance, sum_disturbances,
)

TS = 0.01
POWER = np.array([1e-4, 4e-4, 2.5e-5])


def test_noise_is_piecewise_constant_on_sample_intervals():
    k = band_limited_white_noise(POWER, TS, seed=9).kernel
    nint, sub = 500, 10
    t = (np.arange(nint)[:, None] * TS + np.arange(sub)[None, :] * TS / sub).ravel()
    y = k.evaluate(t).reshape(nint, sub, 3)
    np.testing.assert_array_equal(y, np.broadcast_to(y[:, :1], y.shape))  # constant inside each interval
    assert np.all(np.diff(y[:, 0], axis=0) != 0)  # and changes at every sample instant
    # held values are sqrt(power / Ts) times the counter-based normals at k = 0, 1, ...
    np.testing.assert_allclose(y[:, 0], standard_normal(9, np.arange(nint)) * np.sqrt(POWER / TS), rtol=1e-15)


def test_sample_index_rule_tolerates_rounding_of_sample_instants():
    k = band_limited_white_noise(1.0, 0.1, seed=1).kernel
    times = np.arange(50) * 0.1  # e.g. 0.30000000000000004, 0.7000000000000001
    np.testing.assert_array_equal(k.sample_index(times), np.arange(50))
    np.testing.assert_array_equal(k.sample_index([0.3 - 1e-6, 0.3, 0.1 * 3]), [2, 3, 3])
    assert k.breakpoints(0.0, 0.35).tolist() == pytest.approx([0.1, 0.2, 0.3])


def test_noise_variance_and_psd_height_follow_simulink():
    n = 100_000
    w = band_limited_white_noise(POWER, TS, seed=2).kernel
    x = w.evaluate(np.arange(n) * TS)
    # sample variance = noise power / sample time (the PSD height over Ts)
    np.testing.assert_allclose(x.var(0), POWER / TS, rtol=5 * np.sqrt(2 / n))
    assert np.all(np.abs(x.mean(0)) < 5 * np.sqrt(POWER / TS / n))
    # two-sided PSD of the sample sequence is flat at sigma^2 * Ts = power
    f, P = sps.welch(x, fs=1 / TS, nperseg=256, axis=0, return_onesided=False)
    np.testing.assert_allclose(P.mean(0), POWER, rtol=0.03)
    # the held continuous-time signal (oversampled 8x): PSD(f) = power * sinc^2(f Ts) at low f
    ov = 8
    xo = w.evaluate(np.arange(20_000 * ov) * (TS / ov))
    f, P = sps.welch(xo, fs=ov / TS, nperseg=2048, axis=0, return_onesided=False)
    low = (np.abs(f) > 0) & (np.abs(f) < 0.1 / TS)
    ratio = P[low] / (POWER * np.sinc(f[low] * TS)[:, None] ** 2)
    np.testing.assert_allclose(ratio.mean(0), 1.0, atol=0.1)


def test_noise_scales_with_power_and_sample_time():
    a = band_limited_white_noise(1e-4, 0.01, seed=5).kernel.evaluate(np.arange(2000) * 0.01)
    b = band_limited_white_noise(4e-4, 0.04, seed=5).kernel.evaluate(np.arange(2000) * 0.04)
    np.testing.assert_allclose(a, b, rtol=1e-14)  # same sigma = sqrt(P/Ts), same indices
    z = band_limited_white_noise(0.0, 0.01).kernel.evaluate([0.0, 1.0])
    np.testing.assert_array_equal(z, 0.0)


def test_seeds_reproducible_distinct_and_batch_rows_equal_single_runs():
    t = np.linspace(0, 2, 401)
    a = band_limited_white_noise(POWER, TS, seed=3).kernel
    np.testing.assert_array_equal(a.evaluate(t), band_limited_white_noise(POWER, TS, seed=3).kernel.evaluate(t))
    assert not np.any(a.evaluate(t) == band_limited_white_noise(POWER, TS, seed=4).kernel.evaluate(t))
    seeds = np.array([11, 3, 99, 0])
    kb = a.batched(seed=seeds)
    yb = kb.evaluate(t)
    assert yb.shape == (4, len(t), 3)
    for i, s in enumerate(seeds):
        single = band_limited_white_noise(POWER, TS, seed=int(s)).kernel
        np.testing.assert_array_equal(yb[i], single.evaluate(t))
        np.testing.assert_array_equal(kb.output(0.537, np.zeros((4, 0)), np.zeros((4, 0)))[i],
                                      single.output(0.537, np.zeros(0), np.zeros(0)))
    # per-scenario power too
    pw = np.array([[1e-4, 0, 0], [0, 1e-4, 0], [1.0, 1.0, 1.0], [0, 0, 0]])
    kp = a.batched(seed=seeds, power=pw)
    np.testing.assert_array_equal(kp.evaluate(t)[2], band_limited_white_noise(1.0, TS, seed=99).kernel.evaluate(t))
    assert kp.output(0.1, np.zeros((4, 0)), np.zeros((4, 0))).shape == (4, 3)
    # power-only batch with a single seed
    kq = a.batched(power=pw)
    assert kq.evaluate(t).shape == (4, len(t), 3)
    np.testing.assert_array_equal(kq.evaluate(t)[0, :, 1:], 0.0)
    with pytest.raises(ValueError, match="seed"):
        a.batched(seed=np.array([1, -1]))
    with pytest.raises(TypeError, match="seed"):
        a.batched(seed=np.array([1.0, 2.0]))
    with pytest.raises(ValueError, match="power"):
        a.batched(power=-pw)
    with pytest.raises(ValueError, match="power"):
        a.batched(power=np.ones((4, 2)))


def test_noise_block_in_input_output_response_continuous_and_sampled():
    w = band_limited_white_noise(POWER, 0.02, seed=1)
    assert w.ninputs == 0 and w.nstates == 0 and w.output_labels == ["d[0]", "d[1]", "d[2]"]
    assert w.name == "disturbance"
    t = np.linspace(0, 1, 137)
    resp = control.input_output_response(w, t)
    np.testing.assert_array_equal(resp.outputs.T, w.kernel.evaluate(t))
    wd = band_limited_white_noise(POWER, 0.02, seed=1, dt=0.005)
    td = np.arange(0, 0.5, 0.005)
    respd = control.input_output_response(wd, td)
    np.testing.assert_array_equal(respd.outputs.T, w.kernel.evaluate(td))
    y = respd.outputs.T.reshape(-1, 4, 3)  # 4 loop samples per noise sample
    np.testing.assert_array_equal(y, np.broadcast_to(y[:, :1], y.shape))


def test_noise_drives_the_plant_disturbance_input():
    plant = spherical_motor(disturbance=True)
    w = band_limited_white_noise(1e-8, 0.01, seed=7)
    sys = control.interconnect([plant, w], inputs=["tau[0]", "tau[1]", "tau[2]"], outputs=plant.output_labels,
                               connections=[[f"motor.d[{i}]", f"disturbance.d[{i}]"] for i in range(3)])
    t = np.linspace(0, 0.2, 21)
    resp = control.input_output_response(sys, t, U=0, X0=0, solve_ivp_kwargs={"max_step": 0.005})
    assert np.all(np.isfinite(resp.outputs)) and np.any(resp.outputs[3:] != 0)


def test_sampled_noise_requires_multiple_of_dt():
    band_limited_white_noise(1.0, 0.03, dt=0.01)  # 3 x dt: fine
    band_limited_white_noise(1.0, 0.01, dt=0.01)
    with pytest.raises(ValueError, match="sample_time.*multiple.*dt"):
        band_limited_white_noise(1.0, 0.025, dt=0.01)
    with pytest.raises(ValueError, match="sample_time.*multiple"):
        band_limited_white_noise(1.0, 0.005, dt=0.01)


@pytest.mark.parametrize(
    "kw,exc,match",
    [({"power": -1.0, "sample_time": 0.01}, ValueError, "power"), ({"power": [1, -1, 1], "sample_time": 0.01}, ValueError, "power"),
     ({"power": np.nan, "sample_time": 0.01}, ValueError, "power"), ({"power": [1, 1], "sample_time": 0.01}, ValueError, "power"),
     ({"power": "x", "sample_time": 0.01}, TypeError, "power"), ({"power": 1.0, "sample_time": 0.0}, ValueError, "sample_time"),
     ({"power": 1.0, "sample_time": -0.1}, ValueError, "sample_time"), ({"power": 1.0, "sample_time": np.inf}, ValueError, "sample_time"),
     ({"power": 1.0, "sample_time": "1"}, TypeError, "sample_time"), ({"power": 1.0, "sample_time": 0.1, "seed": -3}, ValueError, "seed"),
     ({"power": 1.0, "sample_time": 0.1, "seed": 2.0}, TypeError, "seed"), ({"power": 1.0, "sample_time": 0.1, "seed": [1, 2]}, ValueError, "seed"),
     ({"power": 1.0, "sample_time": 0.1, "dt": -0.1}, ValueError, "dt")],
)
def test_noise_refuses_bad_arguments(kw, exc, match):
    with pytest.raises(exc, match=match):
        band_limited_white_noise(**kw)


# --- noise_power_for_fraction ----------------------------------------------------------

def test_noise_power_for_fraction_gives_the_requested_power_ratio():
    t = np.arange(0, 200, TS)
    ref = sine([0.3, 0.1, 0.05], [0.5, 1.0, 0.2], offset=[0.0, 0.0, 0.2]).kernel.evaluate(t)[:, :3]
    ms_sig = np.mean(ref**2, axis=0)  # includes the DC part on axis 2
    p = noise_power_for_fraction(ref, 0.4, sample_time=TS)
    np.testing.assert_allclose(p, 0.4 * ms_sig * TS, rtol=1e-14)
    noise = band_limited_white_noise(p, TS, seed=8).kernel.evaluate(t)
    np.testing.assert_allclose(np.mean(noise**2, axis=0) / ms_sig, 0.4, rtol=0.05)
    assert noise_power_for_fraction(np.zeros((5, 3)), sample_time=0.1).tolist() == [0.0, 0.0, 0.0]
    assert noise_power_for_fraction(np.ones((2, 7, 3)), 0.5, sample_time=0.2).shape == (2, 3)


@pytest.mark.parametrize(
    "args,kw,exc,match",
    [((np.ones((10, 2)),), {"sample_time": 0.1}, ValueError, "signal"), ((np.ones(10),), {"sample_time": 0.1}, ValueError, "signal"),
     ((np.full((4, 3), np.nan),), {"sample_time": 0.1}, ValueError, "signal"), ((np.ones((4, 3)), -0.4), {"sample_time": 0.1}, ValueError, "fraction"),
     ((np.ones((4, 3)),), {"sample_time": 0.0}, ValueError, "sample_time"), (("abc",), {"sample_time": 0.1}, TypeError, "signal")],
)
def test_noise_power_for_fraction_bad_arguments(args, kw, exc, match):
    with pytest.raises(exc, match=match):
        noise_power_for_fraction(*args, **kw)


def test_noise_power_for_fraction_requires_sample_time():
    with pytest.raises(TypeError):
        noise_power_for_fraction(np.ones((4, 3)), 0.4)


# --- deterministic disturbances and sums -----------------------------------------------

def test_step_and_sine_disturbances():
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    d = step_disturbance([0.1, -0.2, 0.0], t0=[1.0, 0.5, 0.0]).kernel.evaluate(t)
    np.testing.assert_array_equal(d, [[0, 0, 0], [0, -0.2, 0], [0.1, -0.2, 0], [0.1, -0.2, 0], [0.1, -0.2, 0]])
    s = sine_disturbance([0.01, 0.02, 0.03], [1.0, 0.5, 2.0], [0.0, 0.3, 0.0], offset=0.001).kernel.evaluate(t)
    truth = 0.001 + np.array([0.01, 0.02, 0.03]) * np.sin(2 * np.pi * np.array([1.0, 0.5, 2.0]) * t[:, None] + [0.0, 0.3, 0.0])
    np.testing.assert_allclose(s, truth, atol=1e-15)
    assert step_disturbance(1.0, t0=0.5).kernel.breakpoints(0.0, 1.0).tolist() == [0.5]
    with pytest.raises(ValueError, match="frequency"):
        sine_disturbance(1.0, -1.0)
    with pytest.raises(ValueError, match="amplitude"):
        step_disturbance([1.0, 2.0])


def test_sum_of_disturbances():
    parts = [band_limited_white_noise(1e-4, TS, seed=1), step_disturbance(0.1, t0=0.5), sine_disturbance(0.01, 1.0)]
    total = sum_disturbances(*parts)
    t = np.linspace(0, 1, 51)
    np.testing.assert_allclose(total.kernel.evaluate(t), sum(p.kernel.evaluate(t) for p in parts), atol=1e-15)
    resp = control.input_output_response(total, t)
    np.testing.assert_allclose(resp.outputs.T, total.kernel.evaluate(t), atol=1e-15)
    assert total.kernel.output(0.3, np.zeros(0), np.zeros(0)).shape == (3,)
    bp = total.kernel.breakpoints(0.0, 0.55)
    assert 0.5 in bp.tolist() and len(bp) == 55
    # batched part inside a sum
    kb = sum_disturbances(parts[0].kernel.batched(seed=np.array([1, 2])), parts[1].kernel).kernel
    assert kb.output(0.7, np.zeros((2, 0)), np.zeros((2, 0))).shape == (2, 3)
    assert kb.evaluate(t).shape == (2, 51, 3)
    # sampled sums check the noise sample time and the parts' dt
    sd = sum_disturbances(band_limited_white_noise(1e-4, 0.02, dt=0.01), step_disturbance(0.1, dt=0.01))
    assert sd.dt == 0.01
    with pytest.raises(ValueError, match="different sample times"):
        sum_disturbances(band_limited_white_noise(1e-4, 0.02, dt=0.01), step_disturbance(0.1))
    with pytest.raises(ValueError, match="multiple"):
        sum_disturbances(parts[0].kernel, dt=0.003)
    with pytest.raises(TypeError, match="parts\\[1\\]"):
        sum_disturbances(parts[0], sine(0.1, 1.0))
    with pytest.raises(ValueError, match="at least one"):
        sum_disturbances()


def test_disturbance_registry():
    assert set(DISTURBANCES) == {"noise", "step", "sine"}
    d = make_disturbance("step", amplitude=0.2, t0=1.0, name="load")
    assert d.name == "load"
    with pytest.raises(ValueError, match="unknown disturbance"):
        make_disturbance("impulse")
