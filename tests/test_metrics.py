"""Known-answer tests for spherectl.analysis.metrics.

Expected values are derived analytically (noted at each test); tolerances are
either round-off (trapezoid exact for the integrand) or an explicit
discretisation bound computed in the test.
"""
import functools

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from spherectl.analysis.metrics import (
    ChatteringIndex,
    StepMetrics,
    chattering_index,
    control_energy,
    iae,
    ise,
    itae,
    max_abs,
    rms,
    signal,
    step_metrics,
)

TWO_PI = 2.0 * np.pi


def warped_grid(t0, t1, n, amp=0.12, cycles=3):
    """Strictly increasing non-uniform grid on [t0, t1] (monotone warp of a uniform one)."""
    u = np.linspace(0.0, 1.0, n)
    # dw/du = 1 + amp cos(2 pi cycles u) > 0 for amp < 1; w(0) = 0, w(1) = 1
    w = u + amp / (TWO_PI * cycles) * np.sin(TWO_PI * cycles * u)
    w[-1] = 1.0
    t = t0 + (t1 - t0) * w
    assert np.all(np.diff(t) > 0) and t[0] == t0 and np.isclose(t[-1], t1)
    return t


# ---------------------------------------------------------------- RMS

def test_rms_sine_whole_periods_and_constant():
    A, f = 2.5, 3.0
    t = np.linspace(0.0, 2.0, 1201)  # 6 whole periods
    e = np.stack([A * np.sin(TWO_PI * f * t), np.full_like(t, -0.7), np.zeros_like(t)], -1)
    # trapezoid on a uniform grid over whole periods is exact for trig polynomials
    np.testing.assert_allclose(rms(t, e), [A / np.sqrt(2), 0.7, 0.0], rtol=1e-12, atol=1e-14)
    # total: sqrt(mean of A^2 sin^2 + 0.49)
    np.testing.assert_allclose(rms(t, e, axis_total=True), np.sqrt(A**2 / 2 + 0.49), rtol=1e-12)


def test_rms_nonuniform_grid_matches_within_trapezoid_bound():
    A, f, T = 2.0, 1.0, 2.0
    t = warped_grid(0.0, T, 2001)
    e = (A * np.sin(TWO_PI * f * t))[:, None]
    got = rms(t, e)[0]
    exact = A / np.sqrt(2)
    # composite-trapezoid error on the mean of g = e^2: |err| <= max(dt)^2/12 * max|g''|,
    # g'' = 2 A^2 (2 pi f)^2 cos(...); d(sqrt) = d(mean) / (2 rms)
    dt = np.diff(t).max()
    bound = dt**2 / 12 * 2 * A**2 * (TWO_PI * f) ** 2 / (2 * exact)
    assert np.ptp(np.diff(t)) > 0.1 * dt  # the grid really is non-uniform
    assert abs(got - exact) <= bound
    # and the uniform-grid formula would be wrong here: an unweighted sample mean is far off
    assert abs(np.sqrt(np.mean(e**2)) - exact) > 10 * bound


def test_rms_t_start_drops_transient():
    t = np.linspace(0.0, 4.0, 401)
    e = np.where(t < 1.0, 100.0, 3.0)[:, None]
    np.testing.assert_allclose(rms(t, e, t_start=1.0), [3.0], rtol=1e-13)
    # t_start between samples: first kept sample is t = 1.01
    np.testing.assert_allclose(rms(t, e, t_start=1.005), [3.0], rtol=1e-13)
    assert rms(t, e)[0] > 3.0


# ---------------------------------------------------------------- max_abs

def test_max_abs_per_channel_total_and_t_start():
    t = np.arange(4.0)
    e = np.array([[0.0, 0.0], [-5.0, 1.0], [3.0, 4.0], [0.5, -2.0]])
    np.testing.assert_array_equal(max_abs(t, e), [5.0, 4.0])
    np.testing.assert_allclose(max_abs(t, e, axis_total=True), np.sqrt(26.0))
    np.testing.assert_array_equal(max_abs(t, e, t_start=2.0), [3.0, 4.0])


# ---------------------------------------------------------------- IAE / ITAE / ISE / energy

def test_iae_abs_sine_one_period():
    A, f = 1.5, 2.0
    t = np.linspace(0.0, 1.0 / f, 4001)  # grid contains the zero crossing (kink of |sin|)
    e = (A * np.sin(TWO_PI * f * t))[:, None]
    exact = 4.0 * A / (TWO_PI * f)  # = A * 2 / (pi f)
    dt = t[1] - t[0]
    bound = (1.0 / f) * dt**2 / 12 * A * (TWO_PI * f) ** 2  # T dt^2/12 max|f''| on smooth pieces
    assert abs(iae(t, e)[0] - exact) <= bound


def test_itae_constant_is_T_squared_over_two():
    T = 3.0
    t = np.linspace(0.0, T, 7)
    e = np.ones((7, 3))
    # (t - 0)*1 is linear -> trapezoid exact
    np.testing.assert_allclose(itae(t, e), np.full(3, T**2 / 2), rtol=1e-14)
    # origin follows t_start: on [1, 3] the weight is t - 1 -> (T-1)^2/2
    np.testing.assert_allclose(itae(t, e, t_start=1.0), np.full(3, (T - 1) ** 2 / 2), rtol=1e-14)
    # origin is t[0] when t_start is None, even if t[0] != 0
    np.testing.assert_allclose(itae(t + 10.0, e), np.full(3, T**2 / 2), rtol=1e-13)
    # axis_total uses |e|_2 = sqrt(3)
    np.testing.assert_allclose(itae(t, e, axis_total=True), np.sqrt(3) * T**2 / 2, rtol=1e-14)


def test_itae_t_start_between_samples_uses_t_start_as_origin():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    e = np.ones((4, 1))
    # kept samples 1,2,3; weight t - 0.5 = 0.5, 1.5, 2.5 -> linear -> int_1^3 (t-0.5) dt = 3
    np.testing.assert_allclose(itae(t, e, t_start=0.5), [3.0], rtol=1e-14)


def test_ise_and_control_energy():
    A, f, T = 0.8, 5.0, 2.0
    t = np.linspace(0.0, T, 2001)
    e = np.stack([A * np.sin(TWO_PI * f * t), np.full_like(t, 2.0)], -1)
    np.testing.assert_allclose(ise(t, e), [A**2 * T / 2, 4.0 * T], rtol=1e-12)
    np.testing.assert_allclose(ise(t, e, axis_total=True), A**2 * T / 2 + 4.0 * T, rtol=1e-12)
    tau = np.tile([0.3, -1.2, 0.0], (t.size, 1))
    np.testing.assert_allclose(control_energy(t, tau), np.array([0.09, 1.44, 0.0]) * T, rtol=1e-13)
    np.testing.assert_allclose(control_energy(t, tau, axis_total=True), 1.53 * T, rtol=1e-13)
    np.testing.assert_allclose(control_energy(t, tau, t_start=0.5), np.array([0.09, 1.44, 0.0]) * 1.5,
                               rtol=1e-12)


# ---------------------------------------------------------------- chattering

def test_total_variation_square_wave():
    A, T = 2.0, 1.0
    t = np.linspace(0.0, T, 1001)
    k = 7
    edges = np.linspace(0.0, T, k + 2)[1:-1] + 1e-4  # k jumps, off the sample grid
    sq = A * (-1.0) ** np.searchsorted(edges, t)
    res = chattering_index(t, sq[:, None])
    assert isinstance(res, ChatteringIndex)
    np.testing.assert_allclose(res.total_variation_rate, [2 * A * k / T], rtol=1e-13)


def test_total_variation_slow_sine():
    A, f = 1.3, 0.5
    n_per = 400  # samples per period, divisible by 4 -> extrema are sampled
    t = np.arange(2 * n_per + 1) / (n_per * f)  # two whole periods
    tau = (A * np.sin(TWO_PI * f * t))[:, None]
    # monotone between sampled extrema -> sum |dtau| = 4A per period exactly
    np.testing.assert_allclose(chattering_index(t, tau).total_variation_rate, [4 * A * f], rtol=1e-12)
    # extrema missed by < dt/2 -> shortfall <= 4A(1 - cos(pi f dt)) per period
    t2 = np.linspace(0.0, 2.0 / f, 803)
    tv = chattering_index(t2, (A * np.sin(TWO_PI * f * t2))[:, None]).total_variation_rate[0]
    dt = t2[1] - t2[0]
    assert 4 * A * f * np.cos(np.pi * f * dt) - 1e-12 <= tv <= 4 * A * f + 1e-12


def test_hf_power_fraction_two_tones():
    a, b, fs = 1.0, 0.3, 1000.0
    t = np.arange(2000) / fs  # 2 s: integer periods of 1 Hz and 100 Hz, exact bins
    tau = np.stack([
        a * np.sin(TWO_PI * 1.0 * t) + b * np.sin(TWO_PI * 100.0 * t),
        a * np.sin(TWO_PI * 1.0 * t) + 0.25,          # offset is removed, all power below cutoff
        b * np.cos(TWO_PI * 100.0 * t) - 3.0,         # all power above cutoff
    ], -1)
    res = chattering_index(t, tau, cutoff=20.0)
    np.testing.assert_allclose(res.hf_power_fraction, [b**2 / (a**2 + b**2), 0.0, 1.0], atol=1e-10)
    assert res.cutoff == 20.0 and res.fs == pytest.approx(fs) and not res.resampled
    # cutoff between the tones in any place gives the same answer
    np.testing.assert_allclose(chattering_index(t, tau, cutoff=99.0).hf_power_fraction[0],
                               b**2 / (a**2 + b**2), atol=1e-10)
    assert chattering_index(t, tau, cutoff=101.0).hf_power_fraction[0] == pytest.approx(0.0, abs=1e-10)


def test_hf_power_fraction_nonuniform_grid_is_resampled():
    a, b = 1.0, 0.5
    t = warped_grid(0.0, 1.0, 20001, amp=0.05, cycles=1)
    tau = (a * np.sin(TWO_PI * t) + b * np.sin(TWO_PI * 100.0 * t))[:, None]
    res = chattering_index(t, tau, cutoff=20.0)
    assert res.resampled
    assert res.fs == pytest.approx(20000.0)
    # window = n dt = T (1 + 1/(n-1)): leakage of order 1/n, interpolation loss ~ (2 pi 100 dt)^2
    np.testing.assert_allclose(res.hf_power_fraction, [b**2 / (a**2 + b**2)], atol=2e-3)


def test_chattering_constant_signal_and_t_start():
    t = np.linspace(0.0, 1.0, 101)
    tau = np.tile([0.0, 5.0], (101, 1))
    res = chattering_index(t, tau)
    np.testing.assert_array_equal(res.total_variation_rate, [0.0, 0.0])
    np.testing.assert_array_equal(res.hf_power_fraction, [0.0, 0.0])
    # a jump before t_start is ignored
    tau2 = np.where(t < 0.2, -1.0, 1.0)[:, None]
    assert chattering_index(t, tau2).total_variation_rate[0] == pytest.approx(2.0)
    assert chattering_index(t, tau2, t_start=0.5).total_variation_rate[0] == 0.0


def test_chattering_cutoff_checks():
    t = np.arange(100) / 100.0  # fs = 100 Hz, Nyquist 50 Hz
    tau = np.sin(TWO_PI * t)[:, None]
    with pytest.raises(ValueError, match="Nyquist"):
        chattering_index(t, tau, cutoff=50.0)
    with pytest.raises(ValueError, match="cutoff"):
        chattering_index(t, tau, cutoff=-1.0)


# ---------------------------------------------------------------- step metrics

def test_step_first_order():
    tau = 0.5
    t = np.linspace(0.0, 5.0, 5001)  # dt = 1e-3
    y = np.stack([1.0 - np.exp(-t / tau), 3.0 * (1.0 - np.exp(-t / tau))], -1)
    m = step_metrics(t, y, target=[1.0, 3.0])
    assert isinstance(m, StepMetrics) and m.band == 0.02
    # linear interpolation of the crossing: error <= dt^2 / (8 tau) (curvature / slope of exp)
    tol = (t[1] - t[0]) ** 2 / (8 * tau) * 1.01
    np.testing.assert_allclose(m.settling_time, tau * np.log(50.0), atol=tol)
    np.testing.assert_allclose(m.rise_time, tau * np.log(9.0), atol=2 * tol)
    np.testing.assert_array_equal(m.overshoot, [0.0, 0.0])


def test_step_negative_step_and_initial():
    tau = 0.2
    t = np.linspace(0.0, 3.0, 3001)
    y0, r = 2.0, -1.0
    y = (y0 + (r - y0) * (1.0 - np.exp(-t / tau)))[:, None]
    m = step_metrics(t, y, target=r, initial=y0)
    np.testing.assert_allclose(m.settling_time, [tau * np.log(50.0)], atol=1e-6)
    np.testing.assert_allclose(m.rise_time, [tau * np.log(9.0)], atol=1e-6)
    assert m.overshoot[0] == 0.0
    # a 5 % band: exp(-t/tau) = 0.05 -> tau ln 20
    np.testing.assert_allclose(step_metrics(t, y, r, y0, band=0.05).settling_time, [tau * np.log(20.0)],
                               atol=1e-6)


def second_order(t, zeta, wn):
    wd = wn * np.sqrt(1 - zeta**2)
    return 1.0 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_step_second_order_overshoot(zeta):
    wn = 2.0
    t = np.linspace(0.0, 40.0, 400001)  # dt = 1e-4
    y = second_order(t, zeta, wn)[:, None]
    m = step_metrics(t, y, target=1.0)
    exact = 100.0 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    # sampled peak misses the true one by <= |y''| (dt/2)^2 / 2, |y''| <= wn^2 (1 + Mp)
    tol = 100.0 * wn**2 * 2 * (1e-4 / 2) ** 2 / 2
    np.testing.assert_allclose(m.overshoot, [exact], atol=tol)
    # settling: the reported instant is on the band edge and everything later is inside
    ts = m.settling_time[0]
    assert np.isfinite(ts)
    assert abs(abs(second_order(np.array([ts]), zeta, wn)[0] - 1.0) - 0.02) < 1e-6
    assert np.all(np.abs(y[t > ts + 1e-4, 0] - 1.0) <= 0.02)
    assert np.abs(y[t < ts, 0][-1] - 1.0) > 0.02
    # envelope bound: exp(-zeta wn Ts)/sqrt(1-zeta^2) >= band at the last exit
    assert ts <= np.log(1 / (0.02 * np.sqrt(1 - zeta**2))) / (zeta * wn) + 1e-9


def test_step_never_settles_or_rises_returns_inf_not_nan():
    t = np.linspace(0.0, 1.0, 101)
    y = np.stack([
        0.5 * (1 - np.exp(-t / 0.1)),   # stalls at 50 %: never settles, never reaches 90 %
        np.cos(TWO_PI * 3 * t) + 1.0,  # oscillates to the end; last sample z = 2 is outside
        np.ones_like(t),               # already at target: settled at the origin
        np.zeros_like(t),              # never moves: never reaches 10 % either
    ], -1)
    m = step_metrics(t, y, target=1.0)
    assert m.settling_time[0] == np.inf and m.rise_time[0] == np.inf
    assert m.settling_time[1] == np.inf
    assert m.settling_time[2] == 0.0 and m.rise_time[2] == 0.0
    assert m.settling_time[3] == np.inf and m.rise_time[3] == np.inf
    for arr in (m.settling_time, m.rise_time, m.overshoot):
        assert not np.any(np.isnan(arr))
    np.testing.assert_allclose(m.overshoot, [0.0, 100.0, 0.0, 0.0], atol=1e-12)


def test_step_t_start_is_the_time_origin():
    tau, t0 = 0.3, 1.0
    t = np.linspace(0.0, 5.0, 5001)
    y = np.where(t < t0, 0.0, 1.0 - np.exp(-(t - t0) / tau))[:, None]
    m = step_metrics(t, y, 1.0, t_start=t0)
    np.testing.assert_allclose(m.settling_time, [tau * np.log(50.0)], atol=1e-6)
    np.testing.assert_allclose(m.rise_time, [tau * np.log(9.0)], atol=1e-6)
    # without t_start the origin is t[0] = 0: settling delayed by t0, rise time unchanged
    m0 = step_metrics(t, y, 1.0)
    np.testing.assert_allclose(m0.settling_time, [t0 + tau * np.log(50.0)], atol=1e-6)
    np.testing.assert_allclose(m0.rise_time, [tau * np.log(9.0)], atol=1e-6)


def test_step_bad_arguments():
    t = np.linspace(0.0, 1.0, 11)
    y = np.zeros((11, 3))
    with pytest.raises(ValueError, match="target must differ"):
        step_metrics(t, y, target=[1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="broadcast"):
        step_metrics(t, y, target=[1.0, 2.0])
    with pytest.raises(ValueError, match="broadcast"):
        step_metrics(t, y, target=1.0, initial=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="band"):
        step_metrics(t, y, 1.0, band=1.5)
    with pytest.raises(ValueError, match="rise_limits"):
        step_metrics(t, y, 1.0, rise_limits=(0.9, 0.1))
    with pytest.raises(ValueError, match="target"):
        step_metrics(t, y, target=np.nan)


# ---------------------------------------------------------------- batches

def test_batch_equals_per_run():
    rng = np.random.default_rng(0)
    N, n_t = 4, 257
    t = np.cumsum(rng.uniform(0.5, 1.5, n_t)) * 1e-3
    e = rng.normal(size=(N, n_t, 3))
    for fn in (rms, max_abs, iae, itae, ise, control_energy):
        for total in (False, True):
            got = fn(t, e, t_start=t[10], axis_total=total)
            assert got.shape == ((N, 3) if not total else (N,))
            want = np.stack([fn(t, e[i], t_start=t[10], axis_total=total) for i in range(N)])
            np.testing.assert_allclose(got, want, rtol=1e-13, err_msg=fn.__name__)
    ci = chattering_index(t, e, cutoff=50.0)
    assert ci.hf_power_fraction.shape == (N, 3)
    for i in range(N):
        ci_i = chattering_index(t, e[i], cutoff=50.0)
        np.testing.assert_allclose(ci.total_variation_rate[i], ci_i.total_variation_rate, rtol=1e-13)
        np.testing.assert_allclose(ci.hf_power_fraction[i], ci_i.hf_power_fraction, rtol=1e-12)
    # step metrics with per-run, per-channel targets (N, 3); 2-D batch too
    tt = np.linspace(0.0, 3.0, 601)
    taus = rng.uniform(0.1, 0.5, (N, 1, 3))
    zeta = rng.uniform(0.2, 0.9, (N, 1, 3))
    r = rng.uniform(0.5, 2.0, (N, 3))
    y = r[:, None, :] * np.where(np.arange(3) == 2, second_order(tt[:, None], zeta, 4.0),
                                  1 - np.exp(-tt[:, None] / taus))
    y[1, :, 0] *= 0.5  # one run never settles
    m = step_metrics(tt, y, r)
    for i in range(N):
        mi = step_metrics(tt, y[i], r[i])
        for name in ("settling_time", "overshoot", "rise_time"):
            np.testing.assert_allclose(getattr(m, name)[i], getattr(mi, name), rtol=1e-13)
    assert m.settling_time[1, 0] == np.inf
    y2 = np.broadcast_to(y, (2, N, tt.size, 3))
    assert step_metrics(tt, y2, r).settling_time.shape == (2, N, 3)


@settings(max_examples=40, deadline=None)
@given(
    e=hnp.arrays(float, (12, 3), elements=st.floats(-1e3, 1e3)),
    c=st.floats(-10, 10),
)
def test_properties_scaling_and_totals(e, c):
    t = np.linspace(0.0, 1.1, 12) ** 2 + 0.1 * np.arange(12)  # non-uniform, increasing
    np.testing.assert_allclose(rms(t, c * e), abs(c) * rms(t, e), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(iae(t, c * e), abs(c) * iae(t, e), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rms(t, e, axis_total=True) ** 2, np.sum(rms(t, e) ** 2), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ise(t, e, axis_total=True), np.sum(ise(t, e)), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rms(t, e[..., ::-1]), rms(t, e)[::-1], rtol=1e-12, atol=0)
    assert np.all(iae(t, e, axis_total=True) <= np.sum(iae(t, e)) * (1 + 1e-12) + 1e-12)
    assert np.all(rms(t, e) <= max_abs(t, e) * (1 + 1e-12) + 1e-12)


# ---------------------------------------------------------------- bad input

@pytest.mark.parametrize("fn, name, kw", [
    (rms, "e", {}), (max_abs, "e", {}), (iae, "e", {}), (itae, "e", {}), (ise, "e", {}),
    (control_energy, "tau", {}),
    (chattering_index, "tau", {"cutoff": 1.0}),  # 10 samples over 1 s: fs = 9 Hz
])
def test_bad_inputs_name_the_argument(fn, name, kw):
    fn = functools.partial(fn, **kw)
    t = np.linspace(0.0, 1.0, 10)
    x = np.ones((10, 3))
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        fn(t[::-1], x)
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        fn(np.r_[t[:5], t[4:9]], x)
    with pytest.raises(ValueError, match="t must be one-dimensional"):
        fn(t[None, :], x)
    with pytest.raises(ValueError, match="t must be finite"):
        fn(np.r_[t[:9], np.nan], x)
    with pytest.raises(ValueError, match=f"{name} must be finite"):
        fn(t, np.r_[x[:9], [[0.0, np.nan, 0.0]]])
    with pytest.raises(ValueError, match=f"{name} must have n_t"):
        fn(t, np.ones((9, 3)))
    with pytest.raises(ValueError, match=f"{name} must have shape"):
        fn(t, np.ones(10))
    with pytest.raises(ValueError, match=f"{name} must have n_t"):
        fn(t, np.ones((3, 10)))  # channels-first by mistake
    with pytest.raises(ValueError, match="t_start"):
        fn(t, x, t_start=t[-1])  # leaves a single sample
    with pytest.raises(ValueError, match="t_start"):
        fn(t, x, t_start=np.nan)
    with pytest.raises(TypeError, match="t_start"):
        fn(t, x, t_start="0.5")
    # exactly two samples left is fine
    fn(t, x, t_start=t[-2])


# ---------------------------------------------------------------- python-control glue

def make_response():
    labels = ["e[2]", "y", "e[0]", "tau[0]", "e[1]"]
    sys = ct.ss(-np.eye(5), np.eye(5), np.eye(5), 0, outputs=labels, inputs=5, name="p")
    t = np.linspace(0.0, 1.0, 21)
    u = np.arange(1.0, 6.0)[:, None] * np.ones((5, t.size))  # steady state x_i = i+1
    return ct.forced_response(sys, t, u, X0=np.arange(1.0, 6.0)), t


def test_signal_extracts_in_index_order():
    resp, t = make_response()
    e = signal(resp, "e")
    assert e.shape == (t.size, 3)
    # outputs hold constants 1..5 in label order: e[0] -> 3, e[1] -> 5, e[2] -> 1
    np.testing.assert_allclose(e, np.tile([3.0, 5.0, 1.0], (t.size, 1)), atol=1e-12)
    np.testing.assert_allclose(signal(resp, "y"), np.full((t.size, 1), 2.0), atol=1e-12)
    np.testing.assert_allclose(signal(resp, "tau"), np.full((t.size, 1), 4.0), atol=1e-12)
    assert signal(resp, "x", kind="states").shape == (t.size, 5)
    assert signal(resp, "u", kind="inputs").shape == (t.size, 5)
    # ready for the metrics
    np.testing.assert_allclose(rms(resp.time, e), [3.0, 5.0, 1.0], rtol=1e-12)


def test_signal_missing_and_bad():
    resp, _ = make_response()
    with pytest.raises(KeyError) as exc:
        signal(resp, "q")
    msg = str(exc.value)
    for b in ("'e'", "'y'", "'tau'"):
        assert b in msg
    with pytest.raises(ValueError, match="kind"):
        signal(resp, "e", kind="outs")
    with pytest.raises(TypeError, match="TimeResponseData"):
        signal(np.zeros((3, 10)), "e")
    sys = ct.ss(-np.eye(2), np.eye(2), np.eye(2), 0, outputs=["e[0]", "e[2]"])
    r = ct.forced_response(sys, np.linspace(0, 1, 5), np.ones((2, 5)))
    with pytest.raises(ValueError, match="without gaps"):
        signal(r, "e")


def test_signal_multi_trace_gives_batch_axis():
    sys = ct.ss(-np.eye(3), np.eye(3), np.eye(3), 0, outputs=["e[0]", "e[1]", "e[2]"])
    t = np.linspace(0.0, 2.0, 41)
    resp = ct.step_response(sys, t)  # 3 traces, one per input
    e = signal(resp, "e")
    assert e.shape == (3, t.size, 3)
    # trace j: step on input j only -> output j = 1 - exp(-t)
    np.testing.assert_allclose(e[1, :, 1], 1 - np.exp(-t), atol=1e-9)
    np.testing.assert_allclose(e[1, :, 0], 0.0, atol=1e-12)
    assert max_abs(t, e).shape == (3, 3)


def test_docstring_examples_run():
    import doctest

    import spherectl.analysis.metrics as metrics

    res = doctest.testmod(metrics, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 20 and res.failed == 0


def test_time_to_band_of_an_exponential_and_edge_cases():
    from spherectl.analysis import time_to_band

    t = np.linspace(0.0, 2.0, 2001)
    e = np.c_[0.5 * np.exp(-3 * t), -np.exp(-3 * t)]  # inf-norm exp(-3t) < 0.05 from t = ln(20)/3
    assert time_to_band(t, e, 0.05) == pytest.approx(np.log(20) / 3, abs=1e-3)
    assert time_to_band(t, 0.01 * np.ones((t.size, 1)), 0.05) == 0.0
    assert time_to_band(t, np.ones((t.size, 1)), 0.05) == np.inf
    bounce = np.exp(-3 * t)[:, None]
    bounce[1500] = 1.0  # leaves the band once more at t = 1.5
    assert time_to_band(t, bounce, 0.05) == pytest.approx(1.501, abs=1e-9)  # first sample after the exit


@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.2])
def test_step_metrics_agree_with_control_step_info_to_one_sample(zeta):
    """Peer check: python-control's step_info (sample resolution, no interpolation) on the same response."""
    import control

    sys = control.tf([4.0], [1.0, 4.0 * zeta, 4.0])
    t = np.linspace(0, 12, 2401)
    dt = t[1] - t[0]
    _, y = control.step_response(sys, t)
    info = control.step_info(y, T=t, yfinal=1.0)
    m = step_metrics(t, y[:, None], target=1.0)
    assert m.overshoot[0] == pytest.approx(info["Overshoot"], abs=1e-9)
    assert abs(m.settling_time[0] - info["SettlingTime"]) <= dt
    assert abs(m.rise_time[0] - info["RiseTime"]) <= 2 * dt
