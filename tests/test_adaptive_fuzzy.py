"""Adaptive parallel fuzzy equivalent (eqs. 40-42, 52) and the envelope scaling of the fuzzy compensators."""
import numpy as np
import pytest

import spherectl as sc
from spherectl.analysis import rms, signal
from spherectl.controllers import (adaptive_fuzzy_equivalent, fuzzy_scaling,
                                   reference_torque_bound, rule_strengths)
from spherectl.controllers.adaptive_fuzzy import table_consequents, triangle_params
from spherectl.fuzzy import load_table1, paper_fis
from spherectl.motor import inverse_dynamics
from spherectl.signals import band_limited_white_noise, noise_power_for_fraction

pytestmark = pytest.mark.usefixtures("hand_gains")  # expected values derived for the hand-set gains

DT = 1e-3
RADIUS, PERIOD = np.radians(20.0), 4.0


def circle_loop(name, *, plant_params=None, noise=None, **gains):
    nominal = sc.MotorParams.default()
    plant = sc.spherical_motor(plant_params or nominal, dt=DT, disturbance=noise is not None)
    ref = sc.references.circle(RADIUS, PERIOD, dt=DT)
    return sc.closed_loop(plant, ref, sc.controller(name, nominal, dt=DT, **gains), disturbance=noise)


def true_torque(t, params):
    """Inverse dynamics of the *plant* along the reference (computed here, not by the controller)."""
    y = sc.references.circle(RADIUS, PERIOD).kernel.evaluate(t)
    return inverse_dynamics(y[:, 0:3], y[:, 3:6], y[:, 6:9], params)


# ----------------------------------------------------------------------------- firing strengths

def test_rule_strengths_are_the_fis_own_min_and_firing_strengths_normalised():
    fis = paper_fis()
    e_var, d_var = fis.inputs
    # our rule order is e-term major: map each FIS rule to its (e, edot) cell
    perm = []
    for r in fis.rules:
        terms = {c.variable: c.term for c in r.antecedent}
        perm.append(e_var.index(terms["e"]) * 7 + d_var.index(terms["edot"]))
    rng = np.random.default_rng(0)
    e, d = rng.uniform(-1.2, 1.2, 400), rng.uniform(-7, 7, 400)  # beyond the universes too (clipped)
    w = fis.firing_strengths(np.clip(e, -1, 1), np.clip(d, -6, 6))
    expected = np.zeros_like(w)
    expected[:, perm] = w
    expected /= expected.sum(-1, keepdims=True)
    E, _ = triangle_params(e_var)
    D, _ = triangle_params(d_var)
    z = rule_strengths(np.clip(e, -1, 1), np.clip(d, -6, 6), E, D)
    np.testing.assert_allclose(z, expected, atol=1e-12)
    np.testing.assert_allclose(z.sum(-1), 1.0)


def test_initial_consequents_are_table1_output_peaks():
    _, _, table = load_table1()
    peaks = {lab: -85 + 170 / 6 * i for i, lab in enumerate(("LL", "ML", "SL", "Z", "SR", "MR", "LR"))}
    expected = [peaks[lab] for row in table for lab in row]
    np.testing.assert_allclose(table_consequents(paper_fis()), expected, atol=1e-9)


# ----------------------------------------------------------------------------- the adaptation law

def _block(**kw):
    kw = {"e_max": 0.01, "lam": 20.0, "tau_max": 0.002, "gamma": [1.0, 2.0, 3.0], **kw}
    return adaptive_fuzzy_equivalent(dt=kw.pop("dt", DT), **kw)


def test_sampled_update_is_forward_euler_of_gamma_S_zeta():
    blk = _block()
    k = blk.kernel
    rng = np.random.default_rng(1)
    x = k.initial_state() + rng.normal(0, 1e-4, k.nstates)
    e, edot, S = rng.normal(0, 0.005, 3), rng.normal(0, 0.1, 3), rng.normal(0, 0.05, 3)
    u = np.r_[e, edot, S]
    E, _ = triangle_params(paper_fis().inputs[0])
    D, _ = triangle_params(paper_fis().inputs[1])
    zeta = rule_strengths(np.clip(100 * e, -1, 1), np.clip(edot * 6 / 0.2, -6, 6), E, D)  # k_e = 1/0.01, k_d = 6/(20*0.01)
    theta = x.reshape(3, 49)
    np.testing.assert_allclose(blk.output(0, x, u), (theta * zeta).sum(-1), atol=1e-15)
    expected = theta + DT * np.array([1.0, 2.0, 3.0])[:, None] * S[:, None] * zeta
    np.testing.assert_allclose(k.update(0, x, u), expected.reshape(-1), atol=1e-15)


def test_projection_dead_zone_and_leakage():
    blk = _block(theta_bound=1.0, gamma=1e3)
    k = blk.kernel
    x = k.initial_state()
    u = np.r_[np.zeros(6), [10.0, -10.0, 0.0]]
    for _ in range(200):
        x = k.update(0, x, u)
    th = x.reshape(3, 49)
    assert np.all(th <= 0.002 + 1e-15) and np.all(th >= -0.002 - 1e-15)
    assert th[0, 24] == pytest.approx(0.002) and th[1, 24] == pytest.approx(-0.002)  # centre rule saturated
    # dead zone: |S| below it -> no S-driven change at all
    dz = _block(dead_zone=0.05).kernel
    x0 = dz.initial_state()
    np.testing.assert_array_equal(dz.update(0, x0, np.r_[np.zeros(6), [0.04, -0.04, 0.0]]), x0)
    # leakage alone (S = 0): theta - theta0 decays geometrically by (1 - dt sigma) per step
    lk = _block(leakage=5.0).kernel
    x = lk.initial_state() + 1e-3
    for _ in range(100):
        x = lk.update(0, x, np.zeros(9))
    np.testing.assert_allclose(x - lk.initial_state(), 1e-3 * (1 - DT * 5.0) ** 100, rtol=1e-9)
    # continuous form: a consequent at its bound is not pushed further out
    ck = _block(dt=0, theta_bound=1.0).kernel
    xc = ck.initial_state()
    xc[24] = 0.002  # axis 0's centre rule (Z/Z, the only one firing at e = edot = 0) at its upper bound
    rate = ck.update(0, xc, np.r_[np.zeros(6), [1.0, 1.0, 1.0]])
    assert rate[24] == 0.0 and rate[49 + 24] == pytest.approx(2.0) and rate[98 + 24] == pytest.approx(3.0)
    assert ck.update(0, xc, np.r_[np.zeros(6), [-1.0, 0.0, 0.0]])[24] == pytest.approx(-1.0)  # inward: free


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="e_max"):
        adaptive_fuzzy_equivalent()
    with pytest.raises(ValueError, match="gamma"):
        _block(gamma=-1.0)
    with pytest.raises(TypeError, match="scaling"):
        adaptive_fuzzy_equivalent(scaling=(1, 2, 3))
    with pytest.raises(ValueError, match="theta_bound"):
        _block(theta_bound=0.0)
    with pytest.raises(TypeError, match="lookup"):
        adaptive_fuzzy_equivalent(paper_fis().compile((11, 11)), e_max=0.01, lam=20.0)


# ----------------------------------------------------------------------------- scaling

def test_reference_torque_bound_is_the_peak_inverse_dynamics():
    t = np.linspace(0, PERIOD, 4000, endpoint=False)
    peak = np.abs(true_torque(t, sc.MotorParams.default())).max(0)
    np.testing.assert_allclose(reference_torque_bound(per_axis=True), peak, rtol=1e-3)
    np.testing.assert_allclose(reference_torque_bound(margin=2.0), 2 * peak.max(), rtol=1e-3)
    s = fuzzy_scaling(e_max=0.001, lam=20.0)
    assert s.source == "reference"
    np.testing.assert_allclose(s.k_e, 1 / 0.001)
    np.testing.assert_allclose(s.k_d, 6 / 0.02)
    np.testing.assert_allclose(s.k_u * 85, peak.max(), rtol=1e-3)
    with pytest.raises(ValueError, match="edot_max or lam"):
        fuzzy_scaling(e_max=0.001)


def test_proposed_fis_uses_its_universe_and_supplies_the_torque():
    # the defect of issue 10: the FIS lived in 0.5 % of its universe and supplied 3 % of the torque
    resp = sc.simulate(circle_loop("proposed"), PERIOD)
    c = sc.controller("proposed", dt=DT)
    k = c.block("equivalent").kernel
    t = resp.time
    m = t >= 1.0
    use_e = np.abs(signal(resp, "e")[m] * k.k_e).max()
    use_d = np.abs(signal(resp, "edot")[m] * k.k_d).max() / 6
    # the output edge covers the whole design envelope (issue 20), so on the circle the FIS uses about the
    # fraction of its universe that the circle's torque is of that edge (not the 0.5 % of issue 10)
    frac = c.envelope.path_torque(sc.references.circle(RADIUS, PERIOD)).max() / k.k_u.max() / 85
    assert use_e > 0.3 * frac and use_d > 0.02 * frac
    tau_eq, tau_id = signal(resp, "tau_eq")[m], true_torque(t[m], sc.MotorParams.default())
    assert rms(t[m], tau_eq, axis_total=True) > 0.5 * rms(t[m], tau_id, axis_total=True)


def test_fuzzy_inputs_are_the_measured_error_rate_by_default():
    c = sc.controller("proposed", dt=DT)
    assert c.block("equivalent").input_labels[3:] == ["edot[0]", "edot[1]", "edot[2]"]
    assert c.block("switching").input_labels == ["S_f[0]", "S_f[1]", "S_f[2]"]
    f = sc.controller("proposed", dt=DT, fis_edot="filtered")
    assert f.block("equivalent").input_labels[3:] == ["edot_f[0]", "edot_f[1]", "edot_f[2]"]
    a = sc.controller("proposed-adaptive", dt=DT)
    assert a.block("equivalent").input_labels == [f"{s}[{i}]" for s in ("e", "edot", "S") for i in range(3)]
    assert "edot_filter" not in a.block_names  # the proof's unfiltered S everywhere
    with pytest.raises(ValueError, match="fis_edot"):
        sc.controller("proposed", fis_edot="raw")


def test_adaptive_equivalent_swaps_in_for_the_fixed_one_by_name():
    c = sc.controller("proposed", dt=DT)
    swapped = c.replace(adaptive_fuzzy_equivalent(e_max=0.0005, lam=20.0, gamma=16.0, dt=DT))
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(RADIUS, PERIOD, dt=DT), swapped)
    resp = sc.simulate(loop, 0.5)
    assert np.all(np.isfinite(signal(resp, "tau_eq")))
    assert swapped.name != "proposed" and swapped.gains == {}


# ----------------------------------------------------------------------------- done-when (issue 10)

@pytest.mark.slow
@pytest.mark.parametrize("scale", [1.0, 1.3])
def test_adaptive_compensator_learns_the_true_inverse_dynamics(scale):
    plant = sc.MotorParams.default().scaled(Ia=scale, Ip=scale)
    resp = sc.simulate(circle_loop("proposed-adaptive", plant_params=plant), 2 * PERIOD)
    t = resp.time
    last = t >= PERIOD
    tau_id = true_torque(t[last], plant)
    diff = signal(resp, "tau_eq")[last] - tau_id
    assert rms(t[last], diff, axis_total=True) <= 0.3 * rms(t[last], tau_id, axis_total=True)
    assert np.degrees(rms(t[last], signal(resp, "e")[last], axis_total=True)) <= 0.005


# Inside the envelope's projection bound (3 x 0.012 N m) the 147 consequents random-walked under noise without
# leakage (RMS per 10 s: 1.5e-5 ... 1.5e-4); the default leakage 0.1 1/s (round 3 of issue 20) holds them.
@pytest.mark.slow
def test_adaptive_theta_stays_in_bounds_and_tracking_bounded_under_noise_for_60_s():
    t = np.arange(0, PERIOD, DT)
    power = noise_power_for_fraction(true_torque(t, sc.MotorParams.default()), 0.4, sample_time=0.01)
    noise = band_limited_white_noise(power, 0.01, seed=5, dt=DT)
    plant = sc.MotorParams.default().scaled(Ia=1.3, Ip=1.3)
    loop = circle_loop("proposed-adaptive", plant_params=plant, noise=noise)
    resp = sc.simulate(loop, 60.0)
    k = sc.controller("proposed-adaptive", dt=DT).block("equivalent").kernel
    theta = resp.states[[i for i, lab in enumerate(loop.state_labels) if lab.startswith("equivalent_theta")]]
    assert theta.shape[0] == 147
    assert np.all(theta <= k.theta_max[0] + 1e-15) and np.all(theta >= k.theta_min[0] - 1e-15)
    e = signal(resp, "e")
    first, last = resp.time < 10.0, resp.time >= 50.0
    assert np.degrees(np.abs(e).max()) < 0.1
    # no drift: the last 10 s track no worse than the first 10 s (within 50 %)
    assert rms(resp.time[last], e[last], axis_total=True) < 1.5 * rms(resp.time[first], e[first], axis_total=True)


def test_batched_adaptive_kernel_rows_equal_solo_runs():
    from spherectl.sim.batch import run_batch

    r = run_batch(circle_loop("proposed-adaptive"), 0.3, {"equivalent.gamma": [4.0, 16.0],
                                                           "equivalent.sigma": [0.0, 1.0]}, keep=True)
    for i, (g, s) in enumerate([(4.0, 0.0), (16.0, 1.0)]):
        solo = sc.simulate(circle_loop("proposed-adaptive", gamma=g, leakage=s), 0.3)
        np.testing.assert_array_equal(r.states[i], solo.states.T)
