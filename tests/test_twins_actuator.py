"""Coil actuator: numba twins of the torque model and the allocator, per-scenario ``i_max`` batches.

Truths: the NumPy kernels (to 1e-12, relative), the pseudo-inverse of ``K``
(``numpy.linalg.pinv``, an independent minimum-norm solver), the defining
properties of the allocation (``K u = T``, ``u`` in the row space of ``K``,
``max |u| = i_max`` after scaling), and the one-by-one runs of the same scenarios.
"""
import math

import numpy as np
import pytest

import spherectl as sc
from spherectl import SingularOrientationError
from spherectl.experiments.paper import actuator_scenarios
from spherectl.experiments.scenario import build_loop, run, run_many
from spherectl.motor import actuator_chain, current_allocator, torque_model_block
from spherectl.motor.allocation import RCOND, allocate_for_matrix, allocation_core
from spherectl.motor.kinematics import E_stator, rotation_matrix
from spherectl.motor.torque_model import ActuatorLayout, TorqueProfile, torque_matrix
from spherectl.sim.stack import stack_loops

numba = pytest.importorskip("numba")

from spherectl.sim.compiled import NotCompilable, evaluate_twin, twin_for  # noqa: E402
from spherectl.motor._twin_torque import (GRAM_COND_MAX, REACH_MARGIN, _gram_min_norm, _svd_min_norm,  # noqa: E402
                                         rotation_row, torque_matrix_row)

TOL = 1e-12
RNG = np.random.default_rng(20261215)
N = 40


def _close(a, b, tol=TOL):
    """``|a - b| <= tol * max(|b|_max, tiny)``: relative to the size of the reference vector (per row)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = np.maximum(np.max(np.abs(b), axis=-1, keepdims=True), 1e-300)
    err = np.max(np.abs(a - b) / scale)
    assert err <= tol, err


def _orientations(n, beta_max=1.4):
    return np.c_[RNG.uniform(-math.pi, math.pi, n), RNG.uniform(-beta_max, beta_max, n),
                 RNG.uniform(-math.pi, math.pi, n)]


def _custom_layout():
    """A non-default geometry with the default profile type: 5 random poles, 9 random coils, one coil aligned
    with a pole at q = 0 (the aligned-pair rule)."""
    poles = RNG.normal(size=(5, 3))
    coils = np.vstack([poles[2], RNG.normal(size=(8, 3))])
    return ActuatorLayout(poles, [1, -1, 1, -1, 1], coils, TorqueProfile(k_t=0.12, phi_max=1.9))


LAYOUTS = [ActuatorLayout.default(), ActuatorLayout.default(k_t=0.08, phi_max=math.radians(55)), _custom_layout()]


# ---------------------------------------------------------------- K(q)

def test_rotation_row_is_the_xyz_euler_matrix():
    R = np.empty((3, 3))
    for q in _orientations(20, beta_max=3.0):
        rotation_row(q[0], q[1], q[2], R)
        _close(R, rotation_matrix(q), 1e-15)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-14)


@pytest.mark.parametrize("lay", LAYOUTS, ids=["default", "wide", "custom"])
def test_torque_matrix_row_equals_kernel(lay):
    qs = np.vstack([np.zeros(3), _orientations(N)])  # q = 0: the custom layout's aligned pair
    K = np.empty((3, lay.n_coils))
    for q in qs:
        torque_matrix_row(q[0], q[1], q[2], lay.rotor_poles, lay.polarity, lay.coils, lay.profile.k_t,
                          lay.profile.phi_max, np.empty((3, 3)), K)
        _close(K.ravel(), torque_matrix(q, lay).ravel())
    # the aligned pair contributes exactly nothing: its own column equals the sum over the other poles
    if lay.n_poles == 5:
        torque_matrix_row(0.0, 0.0, 0.0, lay.rotor_poles, lay.polarity, lay.coils, lay.profile.k_t,
                          lay.profile.phi_max, np.empty((3, 3)), K)
        others = ActuatorLayout(np.delete(lay.rotor_poles, 2, 0), np.delete(lay.polarity, 2), lay.coils[:1],
                                lay.profile)
        _close(K[:, :1].ravel(), torque_matrix(np.zeros(3), others).ravel())


@numba.njit(cache=False)
def _k_every_pair(q0, q1, q2, poles, pol, coils, k_t, phi_max, R, K):
    """``torque_matrix_row`` as it was before the reach skip: every pair through sqrt, atan2 and sin."""
    rotation_row(q0, q1, q2, R)
    K[:] = 0.0
    for p in range(poles.shape[0]):
        rx = R[0, 0] * poles[p, 0] + R[0, 1] * poles[p, 1] + R[0, 2] * poles[p, 2]
        ry = R[1, 0] * poles[p, 0] + R[1, 1] * poles[p, 1] + R[1, 2] * poles[p, 2]
        rz = R[2, 0] * poles[p, 0] + R[2, 1] * poles[p, 1] + R[2, 2] * poles[p, 2]
        for j in range(coils.shape[0]):
            sx, sy, sz = coils[j, 0], coils[j, 1], coils[j, 2]
            cx, cy, cz = ry * sz - rz * sy, rz * sx - rx * sz, rx * sy - ry * sx
            sn = np.sqrt(cx * cx + cy * cy + cz * cz)
            if not sn > 1e-12:
                continue
            phi = np.arctan2(sn, rx * sx + ry * sy + rz * sz)
            f = k_t * np.sin(np.pi * phi / phi_max) if phi >= 0.0 and phi <= phi_max else 0.0
            w = pol[p] * f / sn
            K[0, j] += w * cx
            K[1, j] += w * cy
            K[2, j] += w * cz


def _near_reach(lay, n):
    """Orientations that put pole 0 within 1e-10 rad of coil 0's reach (the skip's boundary), both sides."""
    out = []
    for k in range(n):
        d = (1e-10 if k % 2 else -1e-10) * (k % 5)
        target = np.cos(lay.profile.phi_max + d)
        # rotate about the axis normal to pole 0 and coil 0 until their angle is phi_max + d
        r, s = lay.rotor_poles[0], lay.coils[0]
        ax = np.cross(r, s)
        ax /= np.linalg.norm(ax)
        ang = np.arccos(np.clip(r @ s, -1, 1)) - np.arccos(target)
        c, sn = np.cos(ang), np.sin(ang)
        A = np.array([[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]])
        Rm = np.eye(3) + sn * A + (1 - c) * A @ A
        beta = np.arcsin(np.clip(Rm[0, 2], -1, 1))          # Rx(a) Ry(b) Rz(g) angles of Rm
        out.append([np.arctan2(-Rm[1, 2], Rm[2, 2]), beta, np.arctan2(-Rm[0, 1], Rm[0, 0])])
    return np.array(out)


@pytest.mark.parametrize("lay", LAYOUTS + [ActuatorLayout.default(phi_max=math.pi)],
                         ids=["default", "wide", "custom", "full-reach"])
def test_reach_skip_changes_no_bit_of_k(lay):
    qs = np.vstack([np.zeros(3), _orientations(300, beta_max=3.0), _near_reach(lay, 20)])
    args = (lay.rotor_poles, lay.polarity, lay.coils, lay.profile.k_t, lay.profile.phi_max, np.empty((3, 3)))
    K, ref = np.empty((3, lay.n_coils)), np.empty((3, lay.n_coils))
    for q in qs:
        torque_matrix_row(q[0], q[1], q[2], *args, K)
        _k_every_pair(q[0], q[1], q[2], *args, ref)
        assert np.array_equal(K, ref), q
    # the premise: every pair the twin skips has a profile value of exactly 0 in the NumPy kernel
    r = np.einsum("nab,pb->npa", rotation_matrix(qs), lay.rotor_poles)
    d = np.einsum("npa,ca->npc", r, lay.coils)
    cx = np.cross(r[:, :, None, :], lay.coils[None, None, :, :])
    phi = np.arctan2(np.linalg.norm(cx, axis=-1), d)
    skipped = d < np.cos(lay.profile.phi_max) - REACH_MARGIN
    assert np.all(lay.profile(phi)[skipped] == 0.0)
    if lay.profile.phi_max < math.pi / 2:
        assert skipped.mean() > 0.5   # the default layouts skip most pairs


# ---------------------------------------------------------------- torque model twin


# ---------------------------------------------------------------- allocator twin

def _alloc_inputs(n, scale):
    return np.c_[scale * RNG.normal(size=(n, 3)), _orientations(n)]


@pytest.mark.parametrize("lay", LAYOUTS, ids=["default", "wide", "custom"])
def test_min_norm_twin_equals_kernel_and_pinv(lay):
    k = current_allocator(lay, dt=1e-3).kernel
    assert k.method == "min_norm"
    u = _alloc_inputs(N, 0.05)
    y, _, _ = evaluate_twin(k, 0.0, np.zeros((N, 0)), u, lay.n_coils)
    _close(y, k.output(0.0, np.zeros((N, 0)), u))
    q = u[:, 3:]
    T = np.linalg.solve(np.swapaxes(E_stator(q), -1, -2), u[:, :3, None])[..., 0]
    K = torque_matrix(q, lay)
    _close(y, np.einsum("nca,na->nc", np.linalg.pinv(K, rcond=RCOND), T), 1e-9)
    full = np.linalg.matrix_rank(K) == 3
    _close(np.einsum("nac,nc->na", K, y)[full], T[full], 1e-9)   # the torque is produced where K has full rank


def _solve_paths(K, T, rcond=RCOND):
    y_g, y_s = np.full(K.shape[1], np.nan), np.empty(K.shape[1])
    ok = _gram_min_norm(K, T[0], T[1], T[2], rcond, y_g)
    _svd_min_norm(K, T[0], T[1], T[2], rcond, y_s)
    return ok, y_g, y_s


@pytest.mark.parametrize("lay", LAYOUTS, ids=["default", "wide", "custom"])
def test_normal_equations_give_the_svd_min_norm_currents(lay):
    # where K K^T is well conditioned (every orientation of these layouts) the allocator twin solves the
    # normal equations instead of an SVD: the same minimum-norm currents, and exact to a few ulps
    qs = _orientations(300)
    K = torque_matrix(qs, lay)
    T = 0.05 * RNG.normal(size=(qs.shape[0], 3))
    for k in range(qs.shape[0]):
        ok, y_g, y_s = _solve_paths(K[k], T[k])
        assert ok
        _close(y_g, y_s, 1e-13)
        _close(K[k] @ y_g, T[k], 1e-13)                                  # the torque is produced
        _close(y_g, np.linalg.pinv(K[k], rcond=RCOND) @ T[k], 1e-13)


def test_normal_equations_decline_rank_deficient_and_ill_conditioned_k():
    U, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    V, _ = np.linalg.qr(RNG.normal(size=(24, 3)))
    T = RNG.normal(size=3)
    for s3 in (1e-3, 1e-12, 0.0):         # cond(K) 1e3 (above the bound), 1e12, rank 2
        K = U @ np.diag([1.0, 0.5, s3]) @ V.T
        ok, y_g, y_s = _solve_paths(K, T)
        assert not ok and np.isnan(y_g).all()   # declined: y untouched, the SVD decides
    K = U @ np.diag([1.0, 0.5, 0.2]) @ V.T       # cond 5: accepted ...
    assert _solve_paths(K, T)[0]
    assert not _solve_paths(K, T, rcond=0.3)[0]  # ... unless rcond would drop a singular value
    assert not _solve_paths(RNG.normal(size=(3, 2)), T)[0]  # fewer than 3 coils: rank <= 2
    for scale in (1e-120, 1e110):                # underflow / overflow of the Gram matrix: declined
        assert not _solve_paths(scale * K, T)[0]
    # the acceptance bound: tr^3 <= GRAM_COND_MAX det keeps cond_2(K) <= sqrt(GRAM_COND_MAX / 4)
    for c in np.geomspace(1.0, 200.0, 40):
        K = U @ np.diag([1.0, 1.0, 1.0 / c]) @ V.T
        if _solve_paths(K, T)[0]:
            assert c <= math.sqrt(GRAM_COND_MAX / 4) * (1 + 1e-12)


def test_scale_twin_with_i_max_stacked_over_a_batch():
    lay = LAYOUTS[0]
    limits = np.array([2.0, 0.02, 0.01, 0.005] * 5)
    kb = current_allocator(lay, i_max=1.0, dt=1e-3).kernel.batched(i_max=limits)
    u = _alloc_inputs(limits.size, 0.02)
    y, _, _ = evaluate_twin(kb, 0.0, np.zeros((limits.size, 0)), u, lay.n_coils)
    yb = kb.output(0.0, np.zeros((limits.size, 0)), u)
    _close(y, yb)
    for r, c in enumerate(limits):  # row r of the batch is the allocator built with that limit
        own = current_allocator(lay, i_max=float(c), dt=1e-3).kernel.output(0.0, np.zeros((1, 0)), u[r:r + 1])
        assert np.array_equal(yb[r:r + 1], own)
    assert np.all(np.abs(yb).max(axis=1) <= limits * (1 + 1e-12))


def test_rank_deficient_layout_gives_the_least_squares_currents():
    # one pole, two coils: K has rank <= 2; the twin drops the same singular values as the kernel
    lay = ActuatorLayout([[1.0, 0, 0]], [1], [[0.9, 0.3, 0.1], [0.8, -0.2, 0.4]], TorqueProfile(phi_max=1.5))
    for method, i_max in (("min_norm", None), ("scale", 0.5)):
        k = current_allocator(lay, i_max=i_max, method=method, dt=1e-3).kernel
        u = _alloc_inputs(N, 0.05)
        y, _, _ = evaluate_twin(k, 0.0, np.zeros((N, 0)), u, 2)
        _close(y, k.output(0.0, np.zeros((N, 0)), u))
        assert np.all(np.isfinite(y))
    K = torque_matrix(u[:, 3:], lay)
    assert np.all(np.linalg.matrix_rank(K) < 3)


def test_singular_orientation_is_reported_not_hidden():
    k = current_allocator(i_max=0.02, dt=1e-3).kernel
    u = np.array([[0.01, 0.0, 0.0, 0.2, math.pi / 2, 0.1]])
    with pytest.raises(SingularOrientationError):
        k.output(0.0, np.zeros((1, 0)), u)
    y, _, _ = evaluate_twin(k, 0.0, np.zeros((1, 0)), u, 24)
    assert np.all(np.isnan(y))  # the engine's non-finite output check stops the row (code 4)


def test_singular_orientation_stops_the_loop_at_the_same_step_on_both_paths():
    from spherectl.sim import FusedLoop, initial_states, time_grid
    from spherectl.sim.engine import run_engine

    loop = build_loop(actuator_scenarios()[1].replace(T=0.05, t_start=0.01))
    fl = FusedLoop(loop)
    x0 = initial_states(fl, 0.0, 1)
    x0[0, fl.xs[fl.names.index("motor")].start + 1] = math.pi / 2
    comp = run_engine(fl, time_grid(loop, 0.05), x0, cos_margin=0.0, compiled=True)
    ref = run_engine(fl, time_grid(loop, 0.05), x0, cos_margin=0.0, compiled=False)
    assert comp.compiled and not ref.compiled
    assert comp.k_fail.tolist() == ref.k_fail.tolist() == [0]
    assert comp.reason[0] == "non-finite output"
    assert ref.code[0] == 9 and "SingularOrientationError" in ref.reason[0] and ref.block[0] == "allocator"


# ---------------------------------------------------------------- refusals

def test_user_profile_and_bounded_are_refused_and_run_on_numpy():
    lay = ActuatorLayout.default()
    user = ActuatorLayout(lay.rotor_poles, lay.polarity, lay.coils, profile=lambda phi: 0.05 * np.sin(phi))
    for kern in (torque_model_block(user).kernel, current_allocator(user).kernel):
        with pytest.raises(NotCompilable, match="profile"):
            twin_for(kern)
    with pytest.raises(NotCompilable, match="bounded"):
        twin_for(current_allocator(i_max=1.0, method="bounded").kernel)
    # a subclass of TorqueProfile may change f: refused too
    class Shifted(TorqueProfile):
        def __call__(self, phi):
            return super().__call__(phi) + 0.0

    with pytest.raises(NotCompilable, match="Shifted"):
        twin_for(torque_model_block(ActuatorLayout(lay.rotor_poles, lay.polarity, lay.coils, Shifted())).kernel)


def test_i_max_batch_values_are_checked():
    k = current_allocator(i_max=1.0).kernel
    with pytest.raises(ValueError, match="i_max"):
        k.batched(i_max=np.array([1.0, -0.5]))
    with pytest.raises(ValueError, match="min_norm"):
        current_allocator().kernel.batched(i_max=np.array([1.0, 2.0]))
    with pytest.raises(ValueError, match="rcond"):
        k.batched(rcond=np.array([1e-9, 1e-8]))


def test_allocation_core_bounded_takes_one_limit_per_row():
    K = torque_matrix(_orientations(4))
    T = 0.05 * RNG.normal(size=(4, 3))
    limits = np.array([2.0, 0.02, 0.01, 0.005])
    u = allocation_core(K, T, limits, "bounded", RCOND)[2]
    for r in range(4):
        own = allocate_for_matrix(K[r], T[r], i_max=float(limits[r]), method="bounded").currents
        assert np.array_equal(u[r], own)


# ---------------------------------------------------------------- whole loops

def _signals(res):
    from spherectl.analysis import metrics as M

    return M.signal(res.response, "e"), M.signal(res.response, "tau")


@pytest.mark.parametrize("controller,i_max", [("smc-bl", 0.02), ("proposed", 2.0)])
def test_actuator_scenario_compiled_equals_numpy(controller, i_max):
    from spherectl.sim import FusedLoop
    from spherectl.sim.engine import compiled_loop

    s = [x for x in actuator_scenarios() if x.controller == controller and x.i_max == i_max][0]
    s = s.replace(T=0.3, t_start=0.1)
    cl, why = compiled_loop(FusedLoop(build_loop(s)))
    assert cl is not None, why
    comp = run(s)
    with sc.sim.backend("numpy"):
        assert compiled_loop(FusedLoop(build_loop(s)))[0] is None
        ref = run(s)
    assert comp.metrics["status"] == ref.metrics["status"] == "ok"
    for a, b in zip(_signals(comp), _signals(ref)):
        _close(a.T, b.T, 1e-9)


@pytest.mark.parametrize("backend", ["auto", "numpy"])
def test_run_many_batches_coil_scenarios_with_the_one_by_one_numbers(backend):
    scen = [s.replace(T=0.3, t_start=0.1) for s in actuator_scenarios()[:2]]  # proposed, 2 A and 0.02 A
    assert [s.i_max for s in scen] == [2.0, 0.02]
    loops = [build_loop(s, disturbance=True) for s in scen]
    assert list(stack_loops(loops)[1]) == ["allocator.i_max"]   # only the limit differs: one batch
    with sc.sim.backend(backend):
        batched = run_many(scen, batch=True)
        alone = run_many(scen, batch=False)
    for b, a in zip(batched, alone):
        assert b.metrics["status"] == a.metrics["status"] == "ok"
        for key, v in a.metrics.items():
            if isinstance(v, float):
                assert b.metrics[key] == pytest.approx(v, rel=1e-9, abs=1e-300), key
    # the limit bites at 0.02 A: the two rows really differ
    assert batched[0].metrics["max_tau"] != batched[1].metrics["max_tau"]


def test_actuator_chain_batched_i_max_in_a_loop_of_python_control_blocks():
    # the batched NumPy allocator feeds the torque model row by row like the scenarios' own chains
    alloc, tm = actuator_chain(i_max=1.0, dt=1e-3)
    kb = alloc.kernel.batched(i_max=np.array([1.0, 0.003]))
    u = np.array([[0.04, -0.01, 0.02, 0.1, 0.2, -0.3]] * 2)
    cur = kb.output(0.0, np.zeros((2, 0)), u)
    tau = tm.kernel.output(0.0, np.zeros((2, 0)), np.c_[cur, u[:, 3:]])
    assert np.allclose(tau[0], u[0, :3], rtol=1e-9)          # 1 A suffices: the command is produced
    s = np.abs(cur[1]).max() / np.abs(cur[0]).max()
    assert np.allclose(tau[1], s * u[1, :3], rtol=1e-9)      # 3 mA: the same direction, scaled down
