"""The one stepping engine: N = 1 and N scenarios, the compiled-loop contract, failure reports."""
import numpy as np
import pytest

import control
import spherectl as sc
from spherectl.sim import FusedLoop, SimulationError, initial_state, run_engine
from spherectl.sim import engine as engine_mod

pytestmark = pytest.mark.usefixtures("hand_gains")  # expected values derived for the hand-set gains

DT = 1e-3


def make_loop(name="smc-bl", dt=DT, noise=True, **gains):
    plant = sc.spherical_motor(dt=dt, disturbance=noise)
    dist = sc.signals.band_limited_white_noise(1e-9, 0.01, seed=1, dt=dt) if noise else None
    return sc.closed_loop(plant, sc.references.circle(np.radians(20), 4.0, dt=dt), sc.controller(name, dt=dt, **gains),
                          disturbance=dist)


class FakeCompiled:
    """A stand-in for CompiledLoop.run_block with the contract's semantics, written on the NumPy kernels
    row-masked (no parking): checks on x_k, outputs, failed rows frozen, Yrec NaN from their failure on."""

    def __init__(self, fl, qdot_max=1e3, cos_margin=1e-2):
        self.fl, self.qdot_max, self.cos_margin = fl, qdot_max, cos_margin

    def run_block(self, tb, x, out_cols, *, last=False, states=None):
        fl = self.fl
        N, nb = x.shape[0], tb.size
        Yrec = np.full((N, nb, out_cols.size), np.nan)
        code = np.zeros(N, np.int8)
        kf = np.zeros(N, np.int64)
        alive = np.ones(N, bool)
        Y = np.zeros((N, fl.ny))
        src = fl.source_block(tb)
        for j in range(nb):
            if states is not None:
                states[:, j] = np.where(alive[:, None], x, np.nan)
            c = np.where(np.isfinite(x).all(1), 0, 1).astype(np.int8)
            for i in fl.stateful:
                h = fl.kernels[i].health(x[:, fl.xs[i]], self.qdot_max, self.cos_margin)
                if h is not None:
                    c = np.where(c == 0, h, c)
            new = alive & (c > 0)
            code[new], kf[new], alive[new] = c[new], j, False
            with np.errstate(all="ignore"):
                us = fl.evaluate(float(tb[j]), x, Y, src, j)
            new = alive & ~np.isfinite(Y).all(1)
            code[new], kf[new], alive[new] = 4, j, False
            Yrec[alive, j] = Y[alive][:, out_cols]
            if last and j == nb - 1:
                break
            with np.errstate(all="ignore"):
                xn, bad, _ = fl.advance_checked(float(tb[j]), x, us)
            bad = np.zeros(N, bool) if bad is None else bad
            new = alive & bad
            code[new], kf[new], alive[new] = 3, j + 1, False
            x[alive] = xn[alive]
        return Yrec, code, kf


def test_engine_n1_is_python_controls_replica_bitwise():
    loop = make_loop("smc")
    t = sc.sim.time_grid(loop, 0.08)
    x0 = initial_state(loop)
    ref = control.input_output_response(loop, t, U=0, X0=x0, t_eval=t)
    res = run_engine(FusedLoop(loop, precompute=False), t, x0[None], record_states=True, compiled=False)
    np.testing.assert_array_equal(res.states[0].T, ref.states)
    np.testing.assert_array_equal(res.recorded[0].T, ref.outputs)  # the loop outputs are a selection of Y
    assert res.code.tolist() == [0]


def test_compiled_contract_slots_in_with_identical_results():
    """A run_block with the contract's semantics gives the NumPy engine's numbers, failures included."""
    loop = make_loop("smc", noise=False)
    K = np.array([0.004, 1e3, 0.004])  # row 1 diverges
    fl = FusedLoop(loop, sc.sim.batched_kernels(loop, {"switching.K": K}))
    t = sc.sim.time_grid(loop, 0.06)
    x0 = sc.sim.initial_states(fl, 0.0, 3)
    a = run_engine(fl, t, x0, record_states=False, compiled=False)
    b = run_engine(fl, t, x0, record_states=False, compiled=FakeCompiled(fl))
    assert b.compiled and not a.compiled
    assert a.code.tolist() == b.code.tolist() == [0, 2, 0]
    assert a.k_fail.tolist() == b.k_fail.tolist()
    assert a.reason.tolist() == b.reason.tolist() and a.block.tolist() == b.block.tolist()
    np.testing.assert_array_equal(a.recorded, b.recorded)


class FakeCompiledNoStates(FakeCompiled):
    """The contract's minimal run_block (no ``states=``): simulate then steps one time point per call."""

    def run_block(self, tb, x, out_cols, *, last=False):
        return FakeCompiled.run_block(self, tb, x, out_cols, last=last)


@pytest.mark.parametrize("fake", [FakeCompiled, FakeCompiledNoStates])
def test_simulate_picks_the_compiled_step_when_it_can(monkeypatch, fake):
    pytest.importorskip("numba")
    monkeypatch.setattr(engine_mod, "compile_loop", lambda fl, **kw: fake(fl, **kw))
    loop = make_loop("smc-bl")
    with sc.sim.backend("auto"):
        fast = sc.simulate(loop, 0.05)
    with sc.sim.backend("numpy"):  # the one switch turns the compiled loop off too
        slow = sc.simulate(loop, 0.05)
    assert fast.method == "compiled" and slow.method == "fused"
    np.testing.assert_allclose(fast.states, slow.states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.outputs, slow.outputs, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- divergence reported where it arises

DIVERGING = [("smc", {"K": 1e3}), ("pid", {"kp": 1e6}), ("ctc", {"omega": 1e4}), ("smc-bl", {"lam": 1e6})]


@pytest.mark.parametrize("name,gains", DIVERGING)
def test_divergence_raises_simulation_error_naming_time_block_signal(name, gains):
    loop = make_loop(name, noise=False, **gains)
    with pytest.raises(SimulationError) as info:
        sc.simulate(loop, 0.05)
    err = info.value
    assert isinstance(err, RuntimeError) and isinstance(err, sc.SimulationError)
    assert err.block == "motor" and err.signal.startswith("motor_") and err.reason == "qdot limit"
    assert f"t = {err.t:.6g} s" in str(err) and "'motor'" in str(err) and err.signal in str(err)
    # independent truth: python-control's own simulator of the same loop passes |qdot| = 1e3 exactly there
    t = np.arange(int(round(err.t / DT)) + 1) * DT
    with np.errstate(all="ignore"):
        ref = control.input_output_response(loop, t, U=0, X0=initial_state(loop), t_eval=t)
    lab = list(loop.state_labels)
    qdot = ref.states[[lab.index(f"motor_{a}_dot") for a in ("alpha", "beta", "gamma")]]
    assert np.abs(qdot[:, -1]).max() > 1e3 and np.abs(qdot[:, :-1]).max() <= 1e3
    assert np.abs(ref.states[lab.index(err.signal), -1]) == np.abs(qdot[:, -1]).max()
    # on request: the trajectory up to the failure, with a documented status
    r = sc.simulate(loop, 0.05, on_fail="return")
    k = int(round(err.t / DT))
    assert (r.status, r.reason, r.t_fail, r.block, r.signal) == ("failed", "qdot limit", err.t, "motor", err.signal)
    assert not r.success and np.isnan(r.states[:, k:]).all() and np.isfinite(r.states[:, :k]).all()
    np.testing.assert_allclose(r.states[:, :k], ref.states[:, :k], rtol=0, atol=1e-9)
    # batches keep marking rows
    b = sc.run_batch(loop, 0.05, n=2)
    assert b.status.tolist() == ["failed", "failed"] and b.reason.tolist() == ["qdot limit"] * 2
    assert np.allclose(b.t_fail, err.t)


class _Glitch(sc.blocks.Kernel):
    """A user's actuator kernel that returns NaN after 10.5 ms (no error of its own)."""

    def output(self, t, x, u):
        return u * (np.nan if t > 0.0105 else 1.0)


def test_non_finite_block_output_is_reported_with_its_block():
    loop = make_loop("smc-bl", noise=False)
    loop = sc.replace_block(loop, sc.blocks.make_block(_Glitch(), inputs=["tau_cmd"], outputs=["tau"],
                                                       name="actuator", dt=DT))
    from spherectl.sim.engine import NoTwinWarning

    with pytest.raises(SimulationError) as info, pytest.warns(NoTwinWarning, match="block 'actuator'"):
        sc.simulate(loop, 0.03)  # _Glitch has no twin: the loop says so as it falls back to NumPy
    e = info.value
    assert (e.block, e.signal, e.reason) == ("actuator", "tau[0]", "non-finite output")
    assert e.t == pytest.approx(0.011)
    with pytest.warns(NoTwinWarning):
        b = sc.run_batch(loop, 0.03, {"switching.K": [0.004, 0.005]})
    assert b.reason.tolist() == ["non-finite output"] * 2 and b.fail_block.tolist() == ["actuator"] * 2


def test_kernel_error_is_reported_at_its_time_and_block():
    zero = np.zeros(3)
    ref = sc.references.from_callable(lambda t: np.full(3, np.nan) if t > 0.0105 else zero,
                                      df=lambda t: zero, ddf=lambda t: zero, dt=DT)
    loop = sc.replace_block(make_loop("smc-bl", noise=False), ref)
    with pytest.raises(SimulationError, match="must return 3 finite values") as info:
        sc.simulate(loop, 0.03)
    assert info.value.block == "reference" and info.value.t == pytest.approx(0.011)
    assert isinstance(info.value.__cause__, ValueError)


# ---------------------------------------------------------------- bad input refused

def test_time_array_off_the_dt_grid_is_refused():
    loop = make_loop()
    t_bad = np.arange(0, 0.2, 0.002)
    with pytest.raises(ValueError, match="off the loop's sample grid"):
        sc.simulate(loop, t_bad)
    with pytest.raises(ValueError, match="off the loop's sample grid"):
        sc.run_batch(loop, t_bad, n=2)
    t_ok = np.arange(0, 51) * DT
    np.testing.assert_array_equal(sc.simulate(loop, t_ok).states, sc.simulate(loop, 0.05).states)


@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e300])
@pytest.mark.parametrize("col", [0, 4])
def test_non_finite_or_absurd_x0_is_refused(bad, col):
    loop = make_loop()
    x = initial_state(loop)
    x[col] = bad
    with pytest.raises(ValueError, match="x0"):
        sc.simulate(loop, 0.01, x0=x)
    with pytest.raises(ValueError, match="x0"):
        sc.simulate(loop, 0.01, x0={"motor": x[:6]})


def test_plant_fed_nan_torque_reports():
    plant = sc.spherical_motor(dt=DT)
    with pytest.raises(SimulationError, match="non-finite torque"):
        plant.kernel.update(0.0, np.zeros(6), np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(SimulationError, match="non-finite torque"):
        control.input_output_response(plant, np.arange(3) * DT, U=np.full((3, 3), np.nan), X0=np.zeros(6))


def test_horizon_too_long_for_memory_is_a_value_error():
    with pytest.raises(ValueError, match="memory"):
        sc.simulate(make_loop(), 1e13)


@pytest.mark.parametrize("n,exc", [(1.5, TypeError), (0, ValueError), (-2, ValueError), (True, TypeError)])
def test_run_batch_n_must_be_a_positive_integer(n, exc):
    with pytest.raises(exc, match="n must be a positive integer"):
        sc.run_batch(make_loop(), 0.01, n=n)


def test_simulate_checks_wiring_and_discontinuity_like_closed_loop():
    blocks = sc.loops.loop_blocks(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                                  sc.controller("smc-bl", dt=DT))
    no_actuator = [b for b in blocks if b.name != "actuator"]
    outs = [lab for b in no_actuator for lab in b.output_labels]
    raw = control.interconnect(no_actuator, inplist=[], outlist=outs, check_unused=False, dt=DT)
    with pytest.raises(ValueError, match="no block drives.*tau"):
        sc.simulate(raw, 0.01)
    with pytest.raises(ValueError, match="no block drives"):
        sc.run_batch(raw, 0.01, n=2)
    cblocks = sc.loops.loop_blocks(sc.spherical_motor(), sc.references.circle(0.3, 4.0), sc.controller("smc-bl"))
    cblocks = [sc.controllers.switching_law(0.004, law="sign") if b.name == "switching" else b for b in cblocks]
    outs = [lab for b in cblocks for lab in b.output_labels]
    raw = control.interconnect(cblocks, inplist=[], outlist=outs, check_unused=False)
    with pytest.raises(ValueError, match="discontinuous"):
        sc.simulate(raw, 0.01)
    cont = sc.closed_loop(sc.spherical_motor(), sc.references.circle(0.3, 4.0), sc.controller("smc-bl"))
    with pytest.raises(ValueError, match="discontinuous"):
        sc.replace_block(cont, sc.controllers.switching_law(0.004, law="sign"))


def test_python_control_path_failure_is_located():
    loop = make_loop("smc", noise=False, K=1e3)
    with pytest.raises(SimulationError, match="python-control's simulator failed.*qdot limit at t = 0.005") as info:
        sc.simulate(loop, 0.05, method="python-control")
    assert info.value.block == "motor" and isinstance(info.value.__cause__, Exception)


@pytest.mark.parametrize("kw,exc", [({"qdot_max": "1e3"}, TypeError), ({"qdot_max": 0.0}, ValueError),
                                    ({"cos_margin": 1.0}, ValueError), ({"cos_margin": np.nan}, ValueError),
                                    ({"on_fail": "ignore"}, ValueError), ({"method": "rk4"}, ValueError)])
def test_engine_options_are_checked(kw, exc):
    with pytest.raises(exc, match=next(iter(kw))):
        sc.simulate(make_loop(), 0.01, **kw)
    if "qdot_max" in kw or "cos_margin" in kw:
        with pytest.raises(exc, match=next(iter(kw))):
            sc.run_batch(make_loop(), 0.01, n=2, **kw)
    with pytest.raises(ValueError, match="compiled"):
        sc.run_batch(make_loop(), 0.01, n=2, compiled="yes")
