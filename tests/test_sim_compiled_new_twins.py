"""Twins of the kernels added in issues 10/11 (super-twisting, adaptive fuzzy equivalent) and the loops of the
presets that use them: each twin equals its NumPy kernel to 1e-12; each compiled loop equals the NumPy replica of
python-control (and python-control itself) to 1e-12."""
import functools
import operator

import control
import numpy as np
import pytest

pytest.importorskip("numba")

import spherectl as sc  # noqa: E402
from spherectl.controllers.presets import HAND_GAINS  # noqa: E402  (expected values derived for the hand-set gains)
from spherectl.controllers import adaptive_fuzzy_equivalent, super_twisting  # noqa: E402
from spherectl.controllers.adaptive_fuzzy import AdaptiveFuzzyEquivalentKernel  # noqa: E402
from spherectl.experiments.scenario import Case, build_loop, initial_plant_state  # noqa: E402
from spherectl.fuzzy import paper_fis  # noqa: E402
from spherectl.motor.params import MotorParams  # noqa: E402
from spherectl.sim import FusedLoop, run_sampled, initial_state, time_grid  # noqa: E402
from spherectl.sim.batch import batched_kernels  # noqa: E402
from spherectl.sim.compiled import NotCompilable, compile_loop, evaluate_twin, simulate_compiled, twin_for  # noqa: E402
from spherectl.controllers.adaptive_fuzzy import ordered_sum  # noqa: E402

N = 6
TOL = 1e-12
DT = 1e-3
PRESETS = ["sta", "proposed-sta", "proposed", "proposed-adaptive"]
OFFSET = initial_plant_state(Case("offset", "sta", initial_offset_deg=(1.0, -0.5, 0.3)))  # {"motor": x0}
rng = np.random.default_rng(20261215)


def _close(a, b, tol=TOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = np.maximum(1.0, np.abs(b))
    assert np.all(np.abs(a - b) <= tol * scale), np.max(np.abs(a - b) / scale)


def _check(kernel, x, u, ny, t=0.37):
    """Twin output and update against kernel.output / kernel.update, row by row."""
    y, xn, bad = evaluate_twin(kernel, t, x, u, ny)
    _close(y, kernel.output(t, x, u))
    _close(xn, kernel.update(t, x, u))
    assert not bad.any()
    return y, xn


# ---------------------------------------------------------------- super-twisting


def test_super_twisting_twin_batched_and_closed_form():
    k = super_twisting(1.0, 1.0, dt=1e-3).kernel
    kb = k.batched(k1=rng.uniform(0.1, 3, (N, 3)), k2=rng.uniform(0.1, 3, (N, 3)), Kv=rng.uniform(0, 1, (N, 3)))
    x = rng.normal(size=(N, 3))
    u = rng.normal(size=(N, 3))
    y, xn = _check(kb, x, u, 3)
    # closed form of the law, written independently of both implementations
    _close(y, kb.k1 * np.abs(u) ** 0.5 * np.where(u > 0, 1.0, -1.0) + x + kb.Kv * u, 1e-14)
    _close(xn, x + 1e-3 * kb.k2 * np.where(u > 0, 1.0, -1.0), 1e-14)


def test_super_twisting_continuous_not_compilable():
    with pytest.raises(NotCompilable, match="sampled only"):
        twin_for(super_twisting(1.0, 1.0).kernel)


# ---------------------------------------------------------------- adaptive fuzzy equivalent

@pytest.mark.parametrize("n", [1, 5, 8, 49, 129])
def test_ordered_sum_adds_left_to_right(n):
    """The adaptive FIS's one summation order (NumPy kernel and twin): ((0 + a0) + a1) + ..., per row."""
    a = rng.random((4, n)) * rng.random((4, n)) ** 6
    want = [functools.reduce(operator.add, row.tolist(), 0.0) for row in a]
    assert ordered_sum(a).tolist() == want


def _inputs(k, scale_e, scale_d):
    """Errors, error rates (both inside and beyond the FIS universes) and surfaces, (N, 9)."""
    e = rng.normal(size=(N, 3)) * scale_e * 10.0 ** rng.uniform(-2, 0.3, (N, 3))
    ed = rng.normal(size=(N, 3)) * scale_d * 10.0 ** rng.uniform(-2, 0.3, (N, 3))
    S = rng.normal(size=(N, 3)) * 10.0 ** rng.uniform(-3, 0, (N, 3))
    e[0, 0], ed[0, 1] = 0.0, 0.0  # on a rule peak
    return np.hstack([e, ed, S])


def _random_grid(R, lo, hi):
    """R uneven triangles covering [lo, hi] (neighbours overlap), shape (R, 3)."""
    peaks = np.sort(np.r_[lo, hi, rng.uniform(lo, hi, R - 2)])
    peaks += np.arange(R) * 1e-9  # strictly increasing
    a = np.r_[peaks[0] - 1.0, peaks[:-1]]
    c = np.r_[peaks[1:], peaks[-1] + 1.0]
    return np.stack([a, peaks, c], 1)


@pytest.mark.parametrize("Re,Rd", [(3, 2), (5, 7), (12, 12)])  # 6, 35, 144 rules (> 128: the recursive sum)
def test_adaptive_fuzzy_twin_other_grids_batched(Re, Rd):
    R = Re * Rd
    k = AdaptiveFuzzyEquivalentKernel(
        e_terms=_random_grid(Re, -1.0, 1.0), d_terms=_random_grid(Rd, -6.0, 6.0), e_range=(-1.0, 1.0),
        d_range=(-6.0, 6.0), k_e=np.array([10.0, 20.0, 5.0]), k_d=np.array([6.0, 3.0, 12.0]),
        gamma=np.array([1.0, 2.0, 3.0]), theta0=rng.normal(size=(3, R)), theta_min=-np.full(3, 2.0),
        theta_max=np.full(3, 2.0), sigma=np.array([0.0, 1.0, 5.0]), dead_zone=np.array([0.0, 0.01, 0.1]), dt=1e-3)
    x = rng.normal(size=(N, 3 * R))
    u = _inputs(k, 0.1, 2.0)
    _check(k, x, u, 3)
    kb = k.batched(k_e=rng.uniform(1, 30, (N, 3)), k_d=rng.uniform(1, 10, (N, 3)), gamma=rng.uniform(0, 5, (N, 3)),
                   theta0=rng.normal(size=(N, 3, R)), theta_min=-rng.uniform(0.5, 2, (N, 3)),
                   theta_max=rng.uniform(0.5, 2, (N, 3)), sigma=rng.uniform(0, 3, (N, 3)),
                   dead_zone=rng.uniform(0, 0.3, (N, 3)))
    _check(kb, x, u, 3)


def test_adaptive_fuzzy_twin_zeta_is_the_fis_grid():
    # independent truth: with theta = one-hot consequents the output is that rule's normalised strength, which
    # for the paper's FIS (adjacent triangles, min-AND) at a point between two e peaks and on an edot peak is the
    # linear interpolation weight between the two e rules
    k = adaptive_fuzzy_equivalent(paper_fis(), e_max=1.0, edot_max=6.0, tau_max=0.85, dt=1e-3).kernel
    R = k.nrules
    peaks = k.e_terms[:, 1]
    f = 0.3
    e = peaks[3] + f * (peaks[4] - peaks[3])           # between rules (3, .) and (4, .)
    u = np.array([[e, 0, 0, k.d_terms[3, 1], 0, 0, 0, 0, 0]])
    for r, want in [(3 * 7 + 3, 1 - f), (4 * 7 + 3, f), (2 * 7 + 3, 0.0)]:
        x = np.zeros((1, 3 * R))
        x[0, r] = 1.0
        y, _, _ = evaluate_twin(k, 0.0, x, u, 3)
        assert abs(y[0, 0] - want) <= 1e-14


def test_adaptive_fuzzy_continuous_not_compilable():
    k = adaptive_fuzzy_equivalent(paper_fis(), e_max=0.01, lam=20.0, tau_max=0.002).kernel
    with pytest.raises(NotCompilable, match="sampled only"):
        twin_for(k)


# ---------------------------------------------------------------- whole loops of the presets

# The twins call libm; NumPy (python-control's replica) its own arctan2/arcsin in the circle reference:
# they differ in the last bit (1e-17 in q_d at the first steps, not a twin defect). A super-twisting loop
# amplifies that, and once S enters the sampled O(dt^2) band (about 0.35-0.4 s into these runs) sign(S)
# flips on such a difference and v jumps by dt k2: the two runs then differ by ~1e-4 (the difference
# passes 1e-13 at 0.2 s and 1e-11 at 0.35 s; from the noisy start on the reference it passes 1e-12
# before 0.2 s). The super-twisting loops are therefore compared with NumPy over the reaching phase
# only (STA_COMPARE_T s from the offset start, half of it from the reference); the rotor-followed
# check still uses the whole run.
STA_PRESETS = ("sta", "proposed-sta")
STA_COMPARE_T = 0.2


def make_loop(name, noise):
    plant = sc.spherical_motor(dt=DT, disturbance=noise)
    dist = sc.signals.band_limited_white_noise(1e-9, 0.01, seed=3, dt=DT) if noise else None
    return sc.closed_loop(plant, sc.references.circle(np.radians(20), 4.0, dt=DT), sc.controller(name, dt=DT, **HAND_GAINS[name]),
                          disturbance=dist)


@pytest.fixture(scope="module")
def compiled():
    """Compiled loops of the four presets, with and without the noise disturbance (shared by the tests)."""
    out = {}
    for name in PRESETS:
        for noise in (False, True):
            loop = make_loop(name, noise)
            out[name, noise] = (loop, compile_loop(FusedLoop(loop)))
    return out


@pytest.mark.parametrize("noise", [False, True])
@pytest.mark.parametrize("name", PRESETS)
def test_preset_loop_equals_numpy_replica(compiled, name, noise):
    loop, cl = compiled[name, noise]
    t = time_grid(loop, 0.5)
    x0 = initial_state(loop, OFFSET)  # start off the reference: the equivalent and switching parts act
    # FusedLoop(precompute=False) replicates python-control bit for bit (test_sim_fused)
    _, Y = run_sampled(FusedLoop(loop, precompute=False), t, x0)
    res = simulate_compiled(cl, t, x0)
    n = len(t) if name not in STA_PRESETS else int(round(STA_COMPARE_T / DT)) + 1  # see STA_COMPARE_T
    assert np.max(np.abs(res.outputs.T[:n] - Y[:n])) <= TOL
    q = Y[:, FusedLoop(loop).output_index("q")]
    assert np.ptp(q[:, 1]) > 0.05 and np.all(np.isfinite(Y))  # the rotor followed the circle


@pytest.mark.parametrize("name", ["proposed-sta", "proposed-adaptive"])
def test_preset_loop_equals_input_output_response(compiled, name):
    loop, cl = compiled[name, True]
    t = time_grid(loop, 0.2 if name not in STA_PRESETS else STA_COMPARE_T / 2)  # see STA_COMPARE_T
    x0 = initial_state(loop)
    ref = control.input_output_response(loop, t, U=0, X0=x0, t_eval=t)
    res = simulate_compiled(cl, t, x0)
    assert res.output_labels == ref.output_labels
    assert np.max(np.abs(res.outputs - ref.outputs)) <= TOL
    assert np.max(np.abs(res.states - ref.states)) <= TOL


@pytest.mark.parametrize("name", ["proposed-sta", "proposed-adaptive"])
def test_experiment_loop_compiles(name):
    # the experiments' loop: noise at 40 % of the reference-torque power, saturating actuator, uncertain plant
    s = Case(name, name, noise_fraction=0.4, uncertainty=0.3, torque_limit=0.05, T=0.3, t_start=0.1,
                 initial_offset_deg=(2.0, 1.0, -1.0))
    loop = build_loop(s)
    cl = compile_loop(FusedLoop(loop))
    t = time_grid(loop, 0.3)
    x0 = initial_state(loop, initial_plant_state(s))
    _, Y = run_sampled(FusedLoop(loop, precompute=False), t, x0)
    assert np.max(np.abs(simulate_compiled(cl, t, x0).outputs.T - Y)) <= TOL


@pytest.mark.parametrize("name,scen", [
    ("proposed-adaptive", lambda n: {"equivalent.gamma": np.linspace(0.0, 40.0, n)[:, None] * np.ones(3),
                                     "equivalent.sigma": np.linspace(0.0, 5.0, n)[:, None] * np.ones(3),
                                     "equivalent.dead_zone": np.linspace(0.0, 0.02, n)[:, None] * np.ones(3)}),
    ("proposed-sta", lambda n: {"switching.k1": np.linspace(0.005, 0.03, n)[:, None] * np.ones(3),
                                "switching.k2": np.linspace(0.01, 0.2, n)[:, None] * np.ones(3),
                                "switching.Kv": np.linspace(0.0, 0.2, n)[:, None] * np.ones(3)}),
], ids=["proposed-adaptive", "proposed-sta"])
def test_batched_gains_equal_numpy_batch(compiled, name, scen):
    # one compiled step for N scenarios: every row equals the NumPy batch (rows differ in the new twins' gains
    # and in the rotor's inertia)
    loop, _ = compiled[name, True]
    n = 4
    pb = MotorParams.stack([MotorParams.default().perturbed(0.3, seed=s) for s in range(n)])
    fl = FusedLoop(loop, batched_kernels(loop, {"motor.params": pb, "disturbance.seed": np.arange(n), **scen(n)}, n),
                   precompute=False)
    cl = compile_loop(fl)
    assert cl.n == n
    t = time_grid(loop, 0.3)
    x0 = np.tile(initial_state(loop, OFFSET), (n, 1))
    _, Y = run_sampled(fl, t, x0)
    out, code, _ = simulate_compiled(cl, t, x0)
    assert not code.any()
    assert np.max(np.abs(out - Y)) <= TOL
    tau = fl.output_index("tau")
    assert np.min(np.ptp(out[:, -1, tau], axis=0)) > 0  # the scenarios differ
