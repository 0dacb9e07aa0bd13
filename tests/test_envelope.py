"""Issue 20: the design envelope, families disjoint by design, the fuzzy part's share of the torque."""
import itertools
import warnings

import numpy as np
import pytest

import spherectl as sc
from spherectl.motor import inverse_dynamics


def _small_env(**kw):
    base = dict(inertia_rel=0.25, com_offset_max=2e-4, friction_max=(3e-4, 2e-4, 1e-4))
    base.update(kw)
    return sc.Envelope.from_limits(np.radians([30.0, 25.0, 20.0]), np.radians([60.0, 50.0, 40.0]),
                                   np.radians([150.0, 120.0, 90.0]), **base)


def _brute(env, delta=False, n_beta=25, n_ad=7):
    """max |tau_j| over a product grid of both boxes, every coefficient vertex taken independently (64)."""
    nom = env.nominal
    beta = np.linspace(-env.q_max[1], env.q_max[1], n_beta)
    alpha = np.array([-env.q_max[0], 0.0, env.q_max[0]])
    ad = np.linspace(-env.qdot_max[0], env.qdot_max[0], n_ad)
    grid = np.array(list(itertools.product(alpha, beta, ad, *([-1.0, 0.0, 1.0],) * 2, *([-1.0, 1.0],) * 3)))
    q = np.c_[grid[:, 0], grid[:, 1], np.zeros(len(grid))]
    qd = np.c_[grid[:, 2], grid[:, 3] * env.qdot_max[1], grid[:, 4] * env.qdot_max[2]]
    qdd = grid[:, 5:8] * env.qddot_max
    mgl = nom.mass * nom.g * env.com_offset_max
    best = np.zeros(3)
    tau0 = inverse_dynamics(q, qd, qdd, nom) if delta else 0.0
    for Ia, Ip, f0, f1, f2, s in itertools.product(env.Ia_range, env.Ip_range, *[(0.0, f) for f in env.friction_max],
                                                   (-1.0, 1.0)):
        p = nom.replace(Ia=Ia, Ip=Ip, friction=[f0, f1, f2], com_offset=s * mgl / (nom.mass * nom.g))
        best = np.maximum(best, np.abs(inverse_dynamics(q, qd, qdd, p) - tau0).max(0))
    return best


def test_torque_bound_is_the_brute_force_maximum_over_both_boxes():
    env = _small_env()
    bound, brute = env.torque_bound(), _brute(env)
    assert np.all(brute <= bound * (1 + 1e-12))          # an upper bound of every sampled point ...
    np.testing.assert_allclose(bound, brute, rtol=0.01)  # ... and attained (to the grids' resolution)


def test_uncertainty_bound_is_the_brute_force_model_error():
    env = _small_env()
    bound, brute = env.uncertainty_bound(), _brute(env, delta=True)
    assert np.all(brute <= bound * (1 + 1e-12))
    np.testing.assert_allclose(bound, brute, rtol=0.01)


def test_random_points_of_both_boxes_stay_below_the_bound():
    env = _small_env()
    rng = np.random.default_rng(3)
    n = 20000
    q = rng.uniform(-1, 1, (n, 3)) * env.q_max
    qd = rng.uniform(-1, 1, (n, 3)) * env.qdot_max
    qdd = rng.uniform(-1, 1, (n, 3)) * env.qddot_max
    bound = env.torque_bound()
    nom = env.nominal
    for _ in range(10):
        p = nom.replace(Ia=rng.uniform(*env.Ia_range), Ip=rng.uniform(*env.Ip_range),
                        friction=rng.uniform(0, 1, 3) * env.friction_max,
                        com_offset=rng.uniform(-1, 1) * env.com_offset_max)
        assert env.contains_plant(p)
        assert np.all(np.abs(inverse_dynamics(q, qd, qdd, p)).max(0) <= bound)


def test_from_reference_holds_the_reference_and_path_torque_is_its_worst_plant():
    ref = sc.references.circle(np.radians(20.0), 4.0)
    env = sc.Envelope.from_reference(ref, margin=1.0, inertia_rel=0.3, com_offset_max=0.0, friction_max=0.0)
    y = ref.kernel.evaluate(np.linspace(0, 4.0, 4001))
    assert np.degrees(env.q_max[1]) == pytest.approx(20.0, rel=1e-9)
    np.testing.assert_allclose(env.qdot_max, np.abs(y[:, 3:6]).max(0))
    # the path's worst plant: inertias +30 % (tau is linear in Ia, Ip); brute force over the 4 inertia corners
    nom = env.nominal
    worst = max((np.abs(inverse_dynamics(y[:, :3], y[:, 3:6], y[:, 6:9], nom.replace(Ia=a, Ip=b))).max(0)
                 for a in env.Ia_range for b in env.Ip_range), key=lambda v: v.max())
    np.testing.assert_allclose(env.path_torque(ref, T=4.0, n=4001).max(), worst.max(), rtol=1e-12)
    assert env.check_reference(ref) == []
    assert np.all(env.path_torque(ref) <= env.torque_bound() * (1 + 1e-12))


def test_a_loop_whose_reference_leaves_the_envelope_warns_and_says_by_how_much():
    dt = 1e-3
    env = sc.Envelope.from_reference(sc.references.circle(np.radians(20.0), 4.0))
    c = sc.controller("proposed", dt=dt, envelope=env)
    wide = sc.references.circle(np.radians(30.0), 2.5, dt=dt)
    with pytest.warns(sc.EnvelopeWarning, match=r"the path needs 0\.0\d+ N m; the envelope covers 0\.00\d+ N m"):
        sc.closed_loop(sc.spherical_motor(dt=dt), wide, c)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sc.EnvelopeWarning)
        sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(np.radians(20.0), 4.0, dt=dt), c)
    need = env.path_torque(wide).max()
    msg = env.check_reference(wide)[0]
    assert f"{need:.3g}" in msg and f"{env.torque_bound().max():.3g}" in msg


def test_controller_reads_its_design_numbers_off_the_envelope():
    small = sc.Envelope.from_reference(sc.references.circle(np.radians(10.0), 6.0))
    big = sc.Envelope.default()
    for name in ("proposed", "proposed-sta", "proposed-adaptive"):
        ks = sc.controller(name, dt=1e-3, envelope=small, tau_margin=1.0).block("equivalent").kernel
        kb = sc.controller(name, dt=1e-3, envelope=big, tau_margin=1.0).block("equivalent").kernel
        if name == "proposed-adaptive":  # projection bound theta_bound * tau_max, tau_max the envelope's bound
            g = sc.controllers.DEFAULT_GAINS[name]
            assert kb.theta_max[0] == pytest.approx(g["theta_bound"] * big.torque_bound().max())
            assert ks.theta_max[0] == pytest.approx(g["theta_bound"] * small.torque_bound().max())
        else:
            assert kb.k_u[0] / ks.k_u[0] == pytest.approx(big.torque_bound().max() / small.torque_bound().max())
    sw = sc.controller("proposed-adaptive", dt=1e-3, envelope=small).block("switching").kernel
    assert sw.theta_max == pytest.approx(small.uncertainty_bound().max())
    with pytest.raises(TypeError, match="envelope must be a spherectl.Envelope"):
        sc.controller("smc", envelope={"q_max": 1})


def test_envelope_refuses_bad_input():
    with pytest.raises(ValueError, match="beta"):
        sc.Envelope.from_limits(np.radians([10, 89, 0]), 1.0, 1.0)
    with pytest.raises(ValueError, match="inertia_rel"):
        sc.Envelope.from_limits(0.1, 1.0, 1.0, inertia_rel=1.5)
    with pytest.raises(ValueError, match="margin"):
        sc.Envelope.from_reference(sc.references.circle(0.3, 4.0), margin=0.5)
    with pytest.raises(TypeError, match="reference block"):
        sc.Envelope.default().check_reference(lambda t: t)


def test_heldout_families_are_disjoint_from_training_by_family():
    from spherectl.tuning import (HELDOUT_FAMILIES, TRAINING_FAMILIES, check_disjoint, family_heldout_sets,
                                  family_training_sets)

    tr, ho = family_training_sets(), family_heldout_sets()
    assert {s.family for s in tr.values()} == set(TRAINING_FAMILIES)
    assert {s.family for s in ho.values()} == set(HELDOUT_FAMILIES)
    assert not set(TRAINING_FAMILIES) & set(HELDOUT_FAMILIES)
    assert check_disjoint(tr, ho)
    assert 16 <= sum(len(s) for s in tr.values()) <= 24 and all(6.0 <= s.T <= 8.0 for s in tr.values())
    # the held-out plants are the corners of the envelope's box; training draws never reach a corner
    env = sc.Envelope.default()
    lo, hi = env.coefficient_box()
    for s in tr.values():
        for p in s.params:
            c = np.r_[p.Ia, p.Ip, p.friction, p.mass * p.g * p.com_offset]
            assert env.contains_plant(p) and not np.any(np.isclose(c[hi > lo], lo[hi > lo]) | np.isclose(c[hi > lo], hi[hi > lo]))
    # every training and held-out reference stays inside the default envelope (no EnvelopeWarning in tuning)
    from spherectl.tuning.scenarios import reference_block

    for s in [*tr.values(), *ho.values()]:
        assert env.check_reference(reference_block(s.reference, 1e-3), T=s.T) == [], s.name
    # sharing a family is caught
    import dataclasses

    bad = {**ho, "x": dataclasses.replace(next(iter(ho.values())), name="x", family="circle")}
    with pytest.raises(ValueError, match="families"):
        check_disjoint(tr, bad)


def test_needed_torque_along_the_trajectory_is_the_applied_torque_on_a_clean_run():
    """Newton: on a noise-free run with an ideal actuator the plant's inverse dynamics along its own
    trajectory give back the torque that was applied (to the sampling's O(dt^2))."""
    from spherectl.analysis.torque_share import needed_torque, share_of

    dt = 1e-3
    p = sc.MotorParams.default().replace(friction=[2e-4, 1e-4, 1e-4], com_offset=5e-5)
    loop = sc.closed_loop(sc.spherical_motor(p, dt=dt), sc.references.circle(np.radians(20.0), 4.0, dt=dt),
                          sc.controller("smc-bl", dt=dt))
    r = sc.simulate(loop, 1.0)
    from spherectl.analysis.metrics import signal

    need = needed_torque(r.time, signal(r, "q"), signal(r, "qdot"), p)
    tau = signal(r, "tau")[:-1]
    assert np.abs(need - tau).max() <= 2e-3 * np.abs(tau).max()
    share, mism = share_of(r.time[:-1], tau, need, 0.2)
    assert share == pytest.approx(1.0, abs=2e-3) and mism < 2e-3


def test_claim3_grid_is_one_the_sampled_loop_holds_and_the_sampling_runs_are_apart():
    from spherectl.experiments.paper import LAMBDA_DT_MAX, LAMBDAS, SAMPLING_LAMBDAS, lambda_scenarios

    dt = 1e-3
    assert max(LAMBDAS) * dt <= LAMBDA_DT_MAX < 1 and min(SAMPLING_LAMBDAS) * dt > LAMBDA_DT_MAX
    assert [s.gains["lam"] for s in lambda_scenarios("smc-bl")] == list(LAMBDAS)
    with pytest.raises(ValueError, match="lambda dt"):
        lambda_scenarios("smc-bl", (2560.0,))
    names = [s.name for s in lambda_scenarios("smc-bl", SAMPLING_LAMBDAS, sampling=True)]
    assert names == ["sampling/smc-bl/640", "sampling/smc-bl/2560"]
