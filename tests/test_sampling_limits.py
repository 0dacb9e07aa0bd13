"""Issue 20: the fuzzy presets' sampled-loop limits (stiffness and damping caps from the envelope's smallest
inertia), checked against python-control's ZOH discretisation and the rotor's kinetic energy."""
import itertools
import sys

import control
import numpy as np
import pytest

import spherectl as sc
from spherectl.motor import kinetic_energy

fs = sys.modules["spherectl.controllers.fuzzy_scaling"]


def _H_from_energy(q, p):
    """H(q) by polarisation of the kinetic energy T = qdot^T H qdot / 2 (independent of the closed form)."""
    E = np.eye(3)
    T = lambda v: float(kinetic_energy(q, v, p))  # noqa: E731
    return np.array([[T(E[i] + E[j]) - T(E[i]) - T(E[j]) if i != j else 2 * T(E[i]) for j in range(3)]
                     for i in range(3)])


def test_inertia_floor_is_the_brute_force_smallest_eigenvalue_over_the_envelope():
    env = sc.Envelope.from_limits(np.radians([30.0, 40.0, 20.0]), 1.0, 1.0, inertia_rel=0.25)
    rng = np.random.default_rng(3)
    best = np.inf
    corners = list(itertools.product(env.Ia_range, env.Ip_range))
    inside = [(rng.uniform(*env.Ia_range), rng.uniform(*env.Ip_range)) for _ in range(20)]
    for Ia, Ip in corners + inside:
        p = env.nominal.replace(Ia=Ia, Ip=Ip)
        for beta in np.linspace(-env.q_max[1], env.q_max[1], 41):
            best = min(best, np.linalg.eigvalsh(_H_from_energy(np.array([0.2, beta, -0.4]), p)).min())
    assert env.inertia_floor() == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("fraction, stable", [(0.99, True), (1.01, False)])
def test_damping_limit_is_where_python_controls_sampled_damper_loses_stability(fraction, stable):
    """Plant qddot = H^-1 tau at the envelope's worst orientation and inertia corner, ZOH at 1 kHz
    (control.c2d), tau = -D qdot: stable below D = 2 lambda_min / dt, unstable above."""
    env = sc.Envelope.default()
    dt = 1e-3
    p = env.nominal.replace(Ia=env.Ia_range[0], Ip=env.Ip_range[0])
    Hinv = np.linalg.inv(_H_from_energy(np.array([0.0, env.q_max[1], 0.0]), p))
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [np.zeros((3, 6))]])
    B = np.vstack([np.zeros((3, 3)), Hinv])
    plant = control.c2d(control.ss(A, B, np.eye(6), 0), dt, method="zoh")
    D = fraction * fs.sampling_damping_limit(env, dt, fraction=1.0)
    Kfb = np.hstack([np.zeros((3, 3)), D * np.eye(3)])
    poles = np.linalg.eigvals(plant.A - plant.B @ Kfb)
    velocity = poles[np.abs(poles - 1.0) > 1e-9]       # the three position poles sit at z = 1 (block triangular)
    assert velocity.size == 3
    assert (np.abs(velocity).max() < 1.0) == stable


def _slopes(block, e_scale, d_scale, h=1e-7):
    """Stiffness and damping of the equivalent block at the origin, by central differences of its output."""
    def out(e, ed):
        u = np.r_[e * np.ones(3), ed * np.ones(3), np.zeros(block.ninputs - 6)]
        return np.asarray(block.output(0.0, np.zeros(block.nstates), u), float)[0]
    return ((out(h * e_scale, 0) - out(-h * e_scale, 0)) / (2 * h * e_scale),
            (out(0, h * d_scale) - out(0, -h * d_scale)) / (2 * h * d_scale))


@pytest.mark.parametrize("name", ["proposed", "proposed-sta"])
@pytest.mark.parametrize("tau_margin, lam", [(1.0, 50.0), (8.0, 120.0), (3.0, 5.0)])
def test_fuzzy_presets_stay_within_the_sampled_loops_stiffness_and_damping(name, tau_margin, lam):
    env = sc.Envelope.default()
    dt = 1e-3
    ctrl = sc.controller(name, dt=dt, tau_margin=tau_margin, lam=lam)
    eq = ctrl.block("equivalent")
    sc_ = eq.kernel
    k, d = _slopes(eq, 1.0 / sc_.k_e[0], 1.0 / sc_.k_d[0])
    kv = ctrl.gains["Kv"]
    assert k <= 1.001 * fs.sampling_stiffness_limit(env, dt)
    assert d <= 1.001 * fs.sampling_damping_limit(env, dt)
    assert d + kv < 2.0 * fs.sampling_damping_limit(env, dt)   # together below the sampled limit 2 lambda / dt
    assert k > 0 and d > 0
    # unconstrained the old way (edot_max = lam e_max, e_max the envelope's) the FIS would be stiffer or more damped
    free = fs.fuzzy_scaling(sc.fuzzy.paper_fis(), e_max=env.e_max, lam=lam, envelope=env, margin=tau_margin)
    assert free.k_e[0] >= sc_.k_e[0] and free.k_d[0] >= sc_.k_d[0]


def test_continuous_loops_and_explicit_envelopes_are_left_alone():
    env = sc.Envelope.default()
    assert fs.sampling_damping_limit(env, 0.0) == np.inf and fs.sampling_stiffness_limit(env, 0.0) == np.inf
    s = sc.controller("proposed", dt=1e-3, e_max=0.0005, edot_max=0.05).block("equivalent").kernel
    assert s.k_e[0] == pytest.approx(1.0 / 0.0005) and s.k_d[0] == pytest.approx(6.0 / 0.05)


def test_kv_past_the_damping_limit_is_refused_by_name():
    with pytest.raises(ValueError, match="Kv=.*damping limit"):
        sc.controller("proposed", dt=1e-3, Kv=0.5)


def test_lost_reference_allows_the_initial_error_and_evaluate_sets_records_it():
    from spherectl.tuning import EvalSet, evaluate_sets, lost_reference

    s = EvalSet("x", ("circle", 20.0, 4.0), (sc.MotorParams.default(),), (1,), None, T=0.3, t_start=0.0,
                initial_offset_deg=(20.0, -20.0, 20.0))
    m = evaluate_sets("smc-bl", [{}], {"x": s})["x"]
    assert m["e0_deg"][0, 0] == pytest.approx(np.sqrt(3) * 20.0)
    # over [0, 0.3] s the error starts at ||e(0)|| = 34.6 deg: not lost by the max rule, lost by the RMS rule
    assert np.degrees(m["e_max_total"][0, 0]) == pytest.approx(np.sqrt(3) * 20.0, rel=1e-6)
    assert bool(lost_reference(m)[0, 0])
    assert not bool(lost_reference({**m, "e_rms_total": np.radians([[0.5]])})[0, 0])
