"""simulate(): the fused kernel path against python-control's input_output_response."""

import control
import numpy as np
import pytest

import spherectl as sc
from spherectl.sim import FusedLoop, run_sampled, UnsupportedBlock, initial_state, time_grid

DT = 1e-3


def _fuzzy_ready():
    try:
        from spherectl.fuzzy import paper_fis

        paper_fis()
        return True
    except Exception:
        return False


def make_loop(name, dt=DT, noise=True, **gains):
    plant = sc.spherical_motor(dt=dt, disturbance=noise)
    dist = sc.signals.band_limited_white_noise(1e-9, 0.01, seed=1, dt=dt) if noise else None
    return sc.closed_loop(plant, sc.references.circle(np.radians(20), 4.0, dt=dt), sc.controller(name, dt=dt, **gains),
                          disturbance=dist)


PRESETS = ["smc", "smc-bl", "ctc", "pid",
           pytest.param("proposed", marks=pytest.mark.skipif(not _fuzzy_ready(), reason="spherectl.fuzzy not ready")),
           pytest.param("proposed-adaptive",
                        marks=pytest.mark.skipif(not _fuzzy_ready(), reason="spherectl.fuzzy not ready"))]


@pytest.mark.parametrize("name", PRESETS)
def test_fused_equals_python_control_sampled(name):
    loop = make_loop(name)
    ref = sc.simulate(loop, 0.15, method="python-control")
    fused = sc.simulate(loop, 0.15, method="fused")
    assert isinstance(fused, control.TimeResponseData)
    assert fused.output_labels == ref.output_labels and fused.state_labels == ref.state_labels
    np.testing.assert_array_equal(fused.time, ref.time)
    assert np.max(np.abs(fused.states - ref.states)) <= 1e-9
    assert np.max(np.abs(fused.outputs - ref.outputs)) <= 1e-9
    # the tracking did something (the loop is not trivially at rest)
    beta = list(ref.state_labels).index("motor_beta")
    assert np.ptp(ref.states[beta]) > 1e-3


def test_fused_without_precompute_replicates_python_control_bitwise():
    loop = make_loop("smc-bl")
    t = time_grid(loop, 0.1)
    x0 = initial_state(loop)
    ref = control.input_output_response(loop, t, U=0, X0=x0, t_eval=t)
    X, Y = run_sampled(FusedLoop(loop, precompute=False), t, x0)
    np.testing.assert_array_equal(X.T, ref.states)
    np.testing.assert_array_equal(Y.T, ref.outputs)


def test_fused_continuous_smooth_loop_close():
    loop = make_loop("smc-bl", dt=0, noise=False)
    ref = sc.simulate(loop, 0.1, method="python-control", output_dt=1e-3)
    fused = sc.simulate(loop, 0.1, method="fused", output_dt=1e-3)
    assert np.max(np.abs(fused.states - ref.states)) < 1e-6


def test_auto_is_fused_and_equal():
    loop = make_loop("ctc")
    a = sc.simulate(loop, 0.05)
    f = sc.simulate(loop, 0.05, method="fused")
    np.testing.assert_array_equal(a.states, f.states)


def test_unknown_block_falls_back_with_warning():
    base = make_loop("smc-bl", noise=False)
    blocks = list(base.syslist)
    i = [b.name for b in blocks].index("actuator")
    blocks[i] = control.nlsys(None, lambda t, x, u, params: np.asarray(u), inputs=blocks[i].input_labels,
                              outputs=blocks[i].output_labels, name="actuator", dt=DT)
    loop = sc.replace_block(base, blocks[i])
    with pytest.raises(UnsupportedBlock):
        FusedLoop(loop)
    with pytest.warns(UserWarning, match="falls back to python-control"):
        r = sc.simulate(loop, 0.03, method="fused")
    ref = sc.simulate(loop, 0.03, method="python-control")
    np.testing.assert_array_equal(r.states, ref.states)
    with pytest.warns(UserWarning, match="falls back to python-control"):
        sc.simulate(loop, 0.03, method="auto")  # issue 14: auto says so too (a comparison would compare engines)


def test_bad_method():
    with pytest.raises(ValueError, match="method"):
        sc.simulate(make_loop("smc-bl"), 0.01, method="rk4")
