"""compile_loop / run_block: the compiled fused step against python-control and the NumPy fused path."""
import copy
import dataclasses

import control
import numpy as np
import pytest

pytest.importorskip("numba")

import numba  # noqa: E402

import spherectl as sc  # noqa: E402
from spherectl.controllers.presets import HAND_GAINS  # noqa: E402  (expected values derived for the hand-set gains)
from spherectl.blocks import Kernel, make_block  # noqa: E402
from spherectl.motor.params import MotorParams  # noqa: E402
from spherectl.sim import FusedLoop, run_sampled, initial_state, time_grid  # noqa: E402
from spherectl.sim.batch import batched_kernels  # noqa: E402
from spherectl.sim.compiled import (FAILURE_CODES, NotCompilable, Param, Twin, compile_loop, loop_spec, set_threads,  # noqa: E402
                                    register_twin, simulate_compiled)

DT = 1e-3
PRESETS = ["smc", "smc-bl", "proposed", "proposed-adaptive", "pid", "ctc"]


def make_loop(name, noise=True, **gains):
    plant = sc.spherical_motor(dt=DT, disturbance=noise)
    dist = sc.signals.band_limited_white_noise(1e-9, 0.01, seed=1, dt=DT) if noise else None
    return sc.closed_loop(plant, sc.references.circle(np.radians(20), 4.0, dt=DT), sc.controller(name, dt=DT, **{**HAND_GAINS[name], **gains}),
                          disturbance=dist)


@pytest.fixture(scope="module")
def compiled():
    """One compiled loop per preset, shared by the tests of this module (compilation takes seconds)."""
    out = {}
    for name in PRESETS:
        loop = make_loop(name)
        out[name] = (loop, compile_loop(FusedLoop(loop)))
    return out


@pytest.mark.parametrize("name", ["smc-bl", "proposed"])
def test_equals_input_output_response(compiled, name):
    loop, cl = compiled[name]
    t = time_grid(loop, 0.12)
    x0 = initial_state(loop)
    ref = control.input_output_response(loop, t, U=0, X0=x0, t_eval=t)
    res = simulate_compiled(cl, t, x0)
    assert res.output_labels == ref.output_labels and res.state_labels == ref.state_labels
    assert np.max(np.abs(res.outputs - ref.outputs)) <= 1e-12
    assert np.max(np.abs(res.states - ref.states)) <= 1e-12
    assert np.ptp(ref.outputs[list(ref.output_labels).index("tau[0]")]) > 0  # the controller acted


@pytest.mark.parametrize("name", PRESETS)
def test_equals_numpy_fused_replica(compiled, name):
    # FusedLoop(precompute=False) replicates python-control bit for bit (test_sim_fused)
    loop, cl = compiled[name]
    t = time_grid(loop, 2.0)
    x0 = initial_state(loop)
    X, Y = run_sampled(FusedLoop(loop, precompute=False), t, x0)
    res = simulate_compiled(cl, t, x0)
    assert np.max(np.abs(res.outputs.T - Y)) <= 1e-12
    # the run goes somewhere: the rotor moved along the circle
    q = Y[:, FusedLoop(loop).output_index("q")]
    assert np.ptp(q[:, 1]) > 0.1


def test_blocks_and_last_semantics(compiled):
    loop, cl = compiled["proposed"]
    t = time_grid(loop, 0.5)
    x0 = initial_state(loop)
    X, Y = run_sampled(FusedLoop(loop, precompute=False), t, x0)
    cols = cl.output_columns()
    x = x0[None].copy()
    parts = []
    for k0 in range(0, t.size, 128):
        tb = t[k0:k0 + 128]
        Yb, code, kf = cl.run_block(tb, x, cols, last=k0 + 128 >= t.size)
        assert code.tolist() == [0] and kf.tolist() == [-1]
        parts.append(Yb[0])
    assert np.max(np.abs(np.concatenate(parts) - Y)) <= 1e-12
    # with last=True x is the state at the final time point
    assert np.max(np.abs(x[0] - X[-1])) <= 1e-12
    # states recorded per step
    S = np.empty((1, t.size, cl.nx))
    cl.run_block(t, x0[None].copy(), cols[:0], last=True, states=S)
    assert np.max(np.abs(S[0] - X)) <= 1e-12
    with pytest.raises(ValueError, match="states must be"):
        cl.run_block(t, x0[None].copy(), cols, states=np.empty((1, 3, cl.nx)))
    # without last, x has advanced one more step
    x = x0[None].copy()
    cl.run_block(t, x, cols[:0])
    x_next = run_sampled(FusedLoop(loop, precompute=False), np.append(t, t[-1] + DT), x0)[0][-1]
    assert np.max(np.abs(x[0] - x_next)) <= 1e-12


def test_rows_independent_of_batch_size_bitwise(compiled):
    loop, cl = compiled["smc-bl"]
    t = time_grid(loop, 0.3)
    x0 = initial_state(loop)
    X0 = np.tile(x0, (5, 1))
    X0[:, 3:6] += np.linspace(-0.2, 0.2, 5)[:, None] * [1, 1, 1]
    cols = np.arange(cl.ny)
    Yall, code, _ = cl.run_block(t, X0.copy(), cols, last=True)
    assert not code.any()
    for r in (0, 3):
        Y1, _, _ = cl.run_block(t, X0[r:r + 1].copy(), cols, last=True)
        np.testing.assert_array_equal(Y1[0], Yall[r])
    # rows split over threads (one compiled variant): the same bits for any thread count and split
    X0 = np.tile(x0, (40, 1))
    X0[:, 3:6] += np.linspace(-0.2, 0.2, 40)[:, None] * [1, 1, 1]
    want, _, _ = cl.run_block(t[:50], X0.copy(), cols, last=True)
    old = set_threads(3)
    try:
        got, _, _ = cl.run_block(t[:50], X0.copy(), cols, last=True)
    finally:
        set_threads(old)
    np.testing.assert_array_equal(got, want)


def test_batched_parameters_equal_numpy_batch():
    loop = make_loop("smc-bl")
    n = 4
    pb = MotorParams.stack([MotorParams.default().perturbed(0.3, seed=s) for s in range(n)])
    scen = {"motor.params": pb, "switching.K": np.linspace(0.002, 0.008, n), "disturbance.seed": np.arange(n),
            "reference.radius": np.radians([10.0, 15, 20, 25])}
    kernels = batched_kernels(loop, scen, n)
    fl = FusedLoop(loop, kernels, precompute=False)
    cl = compile_loop(fl)
    assert cl.n == n
    t = time_grid(loop, 0.4)
    # initial states: every row on its own reference
    x0 = np.tile(initial_state(loop), (n, 1))
    ref = fl.kernels[fl.block_index("reference")].output(0.0, np.zeros((n, 0)), np.zeros((n, 0)))
    x0[:, fl.xs[fl.block_index("motor")]] = np.concatenate([ref[:, :3], ref[:, 3:6]], -1)
    X, Y = run_sampled(fl, t, x0)
    out, code, _ = simulate_compiled(cl, t, x0)
    assert not code.any()
    assert np.max(np.abs(out - Y)) <= 1e-12
    # the scenarios differ (the batch is not n copies of one run)
    assert np.min(np.ptp(out[:, -1, :3], axis=0)) > 0 or np.ptp(out[:, -1, 0]) > 1e-6
    with pytest.raises(ValueError, match="stacked over 4 scenarios"):
        cl.run_block(t, x0[:2].copy(), np.arange(3))


# ---------------------------------------------------------------- failures and freezing

def test_failure_codes_and_frozen_rows(compiled):
    loop, cl = compiled["smc-bl"]
    fl = cl.fused
    t = time_grid(loop, 0.05)
    cols = np.arange(cl.ny)
    x0 = initial_state(loop)
    good = cl.run_block(t, x0[None].copy(), cols, last=True)[0][0]
    m = fl.xs[fl.block_index("motor")].start
    X = np.tile(x0, (5, 1))
    X[1, m + 2] = np.nan                 # non-finite state
    X[2, m + 4] = 2e3                    # above qdot_max = 1e3
    X[3, m + 1] = np.pi / 2 - 1e-3       # |cos beta| < cos_margin = 1e-2
    X[4, m + 3] = 999.0                  # diverges: the rate grows past qdot_max a few steps later
    X = np.vstack([X, x0])
    X[5, m + 2] = 2e6                    # an angle beyond Q_MAX (sin/cos lose accuracy)
    Xin = X.copy()
    S = np.empty((6, t.size, cl.nx))
    Y, code, kf = cl.run_block(t, X, cols, last=True, states=S)
    assert code.tolist()[:4] == [0, 1, 2, 3] and kf.tolist()[:4] == [-1, 0, 0, 0]
    assert code[5] == 5 and kf[5] == 0 and FAILURE_CODES[5] == "state out of range"
    assert FAILURE_CODES[int(code[1])] == "non-finite state"
    np.testing.assert_array_equal(Y[0], good)      # a good row is untouched by its failing neighbours
    assert np.isnan(Y[1:4]).all() and np.isnan(S[1:4]).all() and np.isfinite(S[0]).all()
    np.testing.assert_array_equal(X[1:4], Xin[1:4])  # frozen on the state that failed the check
    if code[4]:
        k = kf[4]
        assert code[4] == 2 and 0 < k and np.isfinite(Y[4, :k]).all() and np.isnan(Y[4, k:]).all()
        assert np.abs(X[4, m + 3:m + 6]).max() > 1e3
    # a frozen non-finite row is simply reported again on the next block
    _, code2, kf2 = cl.run_block(t, X, cols)
    assert code2[1] == 1 and kf2[1] == 0


def test_rk4_stage_singularity_reported_at_next_step():
    loop = make_loop("smc-bl")
    cl = compile_loop(FusedLoop(loop), cos_margin=1e-12)
    fl = cl.fused
    m = fl.xs[fl.block_index("motor")].start
    x = initial_state(loop)[None].copy()
    x[0, m + 1] = np.pi / 2 - 1e-7      # passes the cos_margin check, but the RK4 stages meet |cos| < 1e-6
    x[0, m + 3:m + 6] = 0.0
    xin = x.copy()
    Y, code, kf = cl.run_block(np.arange(5) * DT, x, np.arange(cl.ny))
    assert code.tolist() == [3] and kf.tolist() == [1]
    assert np.isfinite(Y[0, 0]).all() and np.isnan(Y[0, 1:]).all()
    np.testing.assert_array_equal(x, xin)


def test_non_finite_output_code():
    loop = make_loop("smc-bl")
    fl = FusedLoop(loop)
    i = fl.block_index("reference")
    bad = copy.copy(fl.kernels[i])
    object.__setattr__(bad, "omega", np.inf)  # past the declaration's check: the step's own check must catch it
    cl = compile_loop(FusedLoop(loop, {"reference": bad}))
    Y, code, kf = cl.run_block(np.arange(3) * DT, initial_state(loop)[None].copy(), np.arange(cl.ny))
    assert code.tolist() == [4] and kf.tolist() == [0] and np.isnan(Y).all()


def test_simulate_compiled_single_run_raises_on_failure(compiled):
    loop, cl = compiled["smc-bl"]
    x0 = initial_state(loop)
    x0[cl.fused.xs[cl.fused.block_index("motor")].start] = np.nan
    with pytest.raises(RuntimeError, match="non-finite state"):
        simulate_compiled(cl, time_grid(loop, 0.01), x0)


# ---------------------------------------------------------------- refusal, backend, arguments

def test_not_compilable_cases():
    with sc.sim.backend("numpy"), pytest.raises(NotCompilable, match="numpy"):
        compile_loop(FusedLoop(make_loop("smc-bl")))
    cont = sc.closed_loop(sc.spherical_motor(), sc.references.circle(0.3, 4.0), sc.controller("smc-bl"))
    with pytest.raises(NotCompilable, match="continuous"):
        compile_loop(FusedLoop(cont))
    ref = sc.references.from_callable(lambda t: [0.1 * t, 0.0, 0.0], df=lambda t: [0.1, 0.0, 0.0],
                                      ddf=lambda t: [0.0, 0.0, 0.0], dt=DT)
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), ref, sc.controller("smc-bl", dt=DT))
    with pytest.raises(NotCompilable, match="CallableKernel"):
        compile_loop(FusedLoop(loop))
    assert issubclass(NotCompilable, TypeError)


def test_bad_arguments(compiled):
    loop, cl = compiled["smc"]
    t = np.arange(3) * DT
    with pytest.raises(TypeError, match="C-contiguous float64"):
        cl.run_block(t, initial_state(loop)[None].astype(np.float32), np.arange(2))
    with pytest.raises(ValueError, match="columns"):
        cl.run_block(t, np.zeros((1, cl.nx + 1)), np.arange(2))
    with pytest.raises(ValueError, match="out_cols"):
        cl.run_block(t, initial_state(loop)[None].copy(), np.array([cl.ny]))


def test_structure_cache_shares_the_compiled_step(compiled):
    loop, cl = compiled["smc-bl"]
    loop2 = make_loop("smc-bl", K=0.01, lam=10.0)
    cl2 = compile_loop(FusedLoop(loop2))
    assert cl2._step is cl._step          # same structure: no recompilation
    assert cl2.source() == cl.source() and "def run(" in cl.source() and "prange" in cl.source(parallel=True)
    assert loop_spec(cl.fused).structure() == loop_spec(cl2.fused).structure()
    t = time_grid(loop, 0.3)
    a = simulate_compiled(cl, t, initial_state(loop)).outputs
    b = simulate_compiled(cl2, t, initial_state(loop2)).outputs
    ref = run_sampled(FusedLoop(loop2, precompute=False), t, initial_state(loop2))[1]
    assert np.max(np.abs(b.T - ref)) <= 1e-12 and np.max(np.abs(a - b)) > 1e-6  # the new gains are used


# ---------------------------------------------------------------- a block author's twin

@dataclasses.dataclass(frozen=True)
class GainKernel(Kernel):
    """y = g * u (per axis): a new block kernel written outside spherectl."""

    g: np.ndarray

    def output(self, t, x, u):
        return self.g * u


@numba.njit(cache=True)
def gain_output(t, x, u, y, g):
    for i in range(3):
        y[i] = g[i] * u[i]


def test_register_a_twin_for_a_new_kernel():
    blk = make_block(GainKernel(np.array([1.0, 0.5, 2.0])), inputs=["tau_cmd"], outputs=["tau"], name="actuator",
                     dt=DT)
    # hand-set gains as in make_loop: the retuned defaults (issue 20; lam 116, K/phi 1.2) with the 2x actuator
    # axis amplify the last-bit difference of NumPy's and libm's arctan2/arcsin (circle reference) to ~5e-12
    # within 0.2 s; this test is about the registered twin (g * u, the same arithmetic), not that sensitivity
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                          sc.controller("smc-bl", dt=DT, **HAND_GAINS["smc-bl"]), actuator=blk)
    with pytest.raises(NotCompilable, match="GainKernel"):
        compile_loop(FusedLoop(loop))
    register_twin(GainKernel, Twin(functions=lambda k: (gain_output, None),
                                   params=lambda k, n: [Param(k.g, tail=(3,))]))
    try:
        cl = compile_loop(FusedLoop(loop))
        t = time_grid(loop, 0.2)
        res = simulate_compiled(cl, t, initial_state(loop))
        ref = run_sampled(FusedLoop(loop, precompute=False), t, initial_state(loop))[1]
        assert np.max(np.abs(res.outputs.T - ref)) <= 1e-12
    finally:
        register_twin(GainKernel, None)


def test_shared_source_equals_per_row_source(compiled):
    # an unbatched reference is evaluated once per time point for all rows; stacking it over the rows
    # (same values) makes every row evaluate it itself: the numbers must not change
    loop, cl = compiled["smc-bl"]
    n = 3
    fl = FusedLoop(loop, batched_kernels(loop, {"reference.radius": np.full(n, np.radians(20))}, n))
    cl_rows = compile_loop(fl)
    assert [b.shared for b in cl.spec.blocks if b.name == "reference"] == [True]
    assert [b.shared for b in cl_rows.spec.blocks if b.name == "reference"] == [False]
    assert cl_rows._step is cl._step  # sharing is a run-time argument: one compiled step serves both
    t = time_grid(loop, 0.2)
    X0 = np.tile(initial_state(loop), (n, 1))
    a = cl.run_block(t, X0.copy(), np.arange(cl.ny), last=True)[0]
    b = cl_rows.run_block(t, X0.copy(), np.arange(cl.ny), last=True)[0]
    np.testing.assert_array_equal(a, b)


def test_without_numba_not_compilable(monkeypatch):
    import spherectl.sim.compiled.loop as cloop

    monkeypatch.setattr(cloop, "numba_available", lambda: False)
    with pytest.raises(NotCompilable, match="numba is not installed"):
        compile_loop(FusedLoop(make_loop("smc")))


@pytest.mark.filterwarnings("ignore:Unused output")
def test_lti_block_and_weighted_wiring():
    # a discrete LTI PD law fed by e = qd - q through weighted connections (a matrix gather, not an index)
    plant = sc.spherical_motor(dt=DT)
    ref = sc.references.circle(np.radians(10), 4.0, dt=DT)
    A = 0.9 * np.eye(3)
    B = 0.1 * np.eye(3)
    C = -0.05 * np.eye(3)
    D = 0.08 * np.eye(3)
    ctrl = control.ss(A, B, C, D, dt=DT, inputs=[f"e[{i}]" for i in range(3)],
                      outputs=[f"tau[{i}]" for i in range(3)], name="pd")
    conns = [[f"pd.e[{i}]", f"reference.qd[{i}]", f"-motor.q[{i}]"] for i in range(3)]
    conns += [[f"motor.tau[{i}]", f"pd.tau[{i}]"] for i in range(3)]
    loop = control.interconnect([ref, ctrl, plant], connections=conns, inplist=[],
                                outlist=[f"motor.q[{i}]" for i in range(3)] + [f"pd.tau[{i}]" for i in range(3)])
    fl = FusedLoop(loop, precompute=False)
    assert [g[0] for g in fl.gather][fl.block_index("pd")] == "matrix"
    cl = compile_loop(fl)
    t = time_grid(loop, 0.5)
    x0 = np.zeros(loop.nstates)
    x0[fl.xs[fl.block_index("motor")]] = [0.02, -0.01, 0.0, 0.1, 0.0, 0.0]
    X, Y = run_sampled(fl, t, x0)
    out, code, _ = simulate_compiled(cl, t, x0[None])
    assert not code.any()
    assert np.max(np.abs(out[0] - Y)) <= 1e-12
    assert np.ptp(Y[:, 3]) > 1e-4  # the controller acted
