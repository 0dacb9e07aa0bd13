"""Reference trajectories: geometry, analytic derivatives (vs sympy), blocks, batching, errors."""
import doctest

import control
import numpy as np
import pytest
import sympy as sp

import spherectl.signals.disturbance
import spherectl.signals.noise
import spherectl.signals.references
from spherectl.motor.kinematics import shaft_direction, stator_rates
from spherectl.signals import (
    CIRCLE_MARGIN, REFERENCES, circle, from_callable, make_reference, ramp, sine, step,
)

T_GRID = np.linspace(-0.3, 4.7, 401)


def _fd(fun, t, h=1e-3):
    """6th-order central difference of a vectorised scalar-time function (independent check)."""
    c = [(1, -3 / 4), (2, 3 / 20), (3, -1 / 60)]
    return sum(w * (fun(t - k * h) - fun(t + k * h)) for k, w in c) / h


# --- circle ----------------------------------------------------------------------------

@pytest.mark.parametrize("radius,period,phase,spin", [(0.35, 2.0, 0.0, 0.0), (1.2, 0.7, 0.9, -1.5), (0.01, 5.0, -2.0, 3.0)])
def test_circle_shaft_direction_lies_on_the_circle(radius, period, phase, spin):
    y = circle(radius, period, phase=phase, spin_rate=spin).kernel.evaluate(T_GRID)
    d = shaft_direction(y[:, :3])
    w = 2 * np.pi / period
    th = w * T_GRID + phase
    expect = np.stack([np.sin(radius) * np.cos(th), np.sin(radius) * np.sin(th), np.full_like(th, np.cos(radius))], -1)
    np.testing.assert_allclose(d, expect, atol=1e-14)
    # cone angle to the stator z axis == radius
    np.testing.assert_allclose(np.arccos(np.clip(d[:, 2], -1, 1)), radius, atol=1e-7)
    np.testing.assert_allclose(np.arctan2(np.hypot(d[:, 0], d[:, 1]), d[:, 2]), radius, atol=1e-14)
    # azimuth advances at the constant rate 2 pi / period
    az = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    np.testing.assert_allclose(np.diff(az) / np.diff(T_GRID), w, rtol=1e-9)
    # the tip speed, from qd_dot through the kinematics, is w sin(r): w_s x d
    ws = stator_rates(y[:, :3], y[:, 3:6])
    ddot = np.cross(ws, d)
    np.testing.assert_allclose(np.linalg.norm(ddot, axis=1), w * np.sin(radius), rtol=1e-12)
    np.testing.assert_allclose(ddot, np.stack([-np.sin(th), np.cos(th), 0 * th], -1) * w * np.sin(radius), atol=1e-12)
    np.testing.assert_allclose(y[:, 2], spin * T_GRID, atol=1e-15)


@pytest.mark.parametrize("radius,period,phase", [(0.35, 2.0, 0.0), (1.3, 0.9, 0.4), (0.8, 3.0, -2.5)])
def test_circle_derivatives_match_sympy(radius, period, phase):
    t = sp.symbols("t", real=True)
    r, w, ph = sp.Float(radius, 30), 2 * sp.pi / sp.Float(period, 30), sp.Float(phase, 30)
    alpha = sp.atan2(-sp.sin(r) * sp.sin(w * t + ph), sp.cos(r))
    beta = sp.asin(sp.sin(r) * sp.cos(w * t + ph))
    exprs = [alpha, beta, sp.diff(alpha, t), sp.diff(beta, t), sp.diff(alpha, t, 2), sp.diff(beta, t, 2)]
    funs = [sp.lambdify(t, e, "mpmath") for e in exprs]
    y = circle(radius, period, phase=phase, spin_rate=0.7).kernel.evaluate(T_GRID[::8])
    for i, col in enumerate([0, 1, 3, 4, 6, 7]):
        truth = np.array([float(funs[i](sp.Float(ti, 30))) for ti in T_GRID[::8]])
        scale = max(1.0, np.abs(truth).max())
        np.testing.assert_allclose(y[:, col], truth, rtol=0, atol=1e-12 * scale, err_msg=f"column {col}")
    np.testing.assert_allclose(y[:, 5], 0.7)
    np.testing.assert_allclose(y[:, 8], 0.0)


def test_circle_derivatives_match_high_order_finite_differences():
    k = circle(1.1, 1.3, phase=0.2, spin_rate=2.0).kernel
    t = np.linspace(0, 2.6, 53)
    y = k.evaluate(t)
    np.testing.assert_allclose(_fd(lambda s: k.evaluate(s)[:, :3], t), y[:, 3:6], atol=1e-8)
    np.testing.assert_allclose(_fd(lambda s: k.evaluate(s)[:, 3:6], t), y[:, 6:9], atol=1e-7)


def test_circle_is_periodic_and_starts_on_plus_x():
    k = circle(0.4, 2.0).kernel
    y = k.evaluate([0.0, 2.0, 4.0])
    np.testing.assert_allclose(y[1], y[0], atol=1e-12)
    np.testing.assert_allclose(y[2], y[0], atol=1e-12)
    np.testing.assert_allclose(y[0, :3], [0.0, 0.4, 0.0], atol=1e-15)


@pytest.mark.parametrize(
    "kw,match",
    [({"radius": 0.0, "period": 1.0}, "radius"), ({"radius": -0.2, "period": 1.0}, "radius"),
     ({"radius": np.pi / 2 - CIRCLE_MARGIN, "period": 1.0}, "radius.*singular"),
     ({"radius": 1.6, "period": 1.0}, "radius"), ({"radius": 0.2, "period": 0.0}, "period"),
     ({"radius": 0.2, "period": -1.0}, "period"), ({"radius": float("nan"), "period": 1.0}, "radius"),
     ({"radius": 0.2, "period": 1.0, "phase": float("inf")}, "phase"),
     ({"radius": 0.2, "period": 1.0, "dt": -0.1}, "dt")],
)
def test_circle_refuses_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        circle(**kw)


def test_circle_type_errors():
    with pytest.raises(TypeError, match="radius"):
        circle("big", 1.0)
    with pytest.raises(TypeError, match="spin_rate"):
        circle(0.2, 1.0, spin_rate=[1, 2])


# --- step, ramp, sine ------------------------------------------------------------------

def _sympy_cols(expr_per_axis, t, times):
    """Values and first two derivatives of per-axis sympy expressions (piecewise allowed)."""
    out = np.zeros((len(times), 9))
    for a, e in enumerate(expr_per_axis):
        for j, ee in enumerate([e, sp.diff(e, t), sp.diff(e, t, 2)]):
            f = sp.lambdify(t, ee, "numpy")
            out[:, 3 * j + a] = np.broadcast_to(f(times), times.shape)
    return out


def test_step_matches_sympy_smoothstep():
    t = sp.symbols("t", real=True)
    amp, t0, rise, init = [0.3, -0.2, 1.0], [0.5, 1.0, 0.0], [0.5, 2.0, 0.25], [0.1, 0.0, -0.4]
    exprs = []
    for A, a0, T, q0 in zip(amp, t0, rise, init):
        s = (t - a0) / T
        exprs.append(sp.Piecewise((q0, t < a0), (q0 + A * (10 * s**3 - 15 * s**4 + 6 * s**5), t < a0 + T), (q0 + A, True)))
    y = step(amp, t0=t0, rise_time=rise, initial=init).kernel.evaluate(T_GRID)
    np.testing.assert_allclose(y, _sympy_cols(exprs, t, T_GRID), atol=1e-12)


def test_step_derivatives_are_continuous_and_hard_step_allowed():
    k = step(1.0, t0=1.0, rise_time=0.5).kernel
    eps = 1e-9
    y = k.evaluate([1.0 - eps, 1.0 + eps, 1.5 - eps, 1.5 + eps])
    assert np.all(np.abs(y[:, 3:]) < 1e-5)  # qd_dot, qd_ddot -> 0 at both ends
    hard = step([0.2, 0.0, -0.1], t0=1.0, rise_time=0.0).kernel.evaluate([0.999, 1.0, 2.0])
    np.testing.assert_array_equal(hard[:, 0], [0.0, 0.2, 0.2])
    np.testing.assert_array_equal(hard[:, 3:], 0.0)


def test_ramp_matches_sympy_integral_of_smoothstep():
    t, tau = sp.symbols("t tau", real=True)
    rate, t0, T, q0 = [0.4, -1.0, 2.0], [0.5, 0.0, 1.0], [1.0, 0.3, 0.0], [0.0, 0.2, 0.1]
    exprs = []
    for r, a0, w, i0 in zip(rate, t0, T, q0):
        if w == 0:
            exprs.append(sp.Piecewise((i0, t < a0), (i0 + r * (t - a0), True)))
            continue
        s = (tau - a0) / w
        inside = i0 + r * sp.integrate(10 * s**3 - 15 * s**4 + 6 * s**5, (tau, a0, t))
        end = inside.subs(t, a0 + w)
        exprs.append(sp.Piecewise((i0, t < a0), (inside, t < a0 + w), (end + r * (t - a0 - w), True)))
    y = ramp(rate, t0=t0, smoothing=T, initial=q0).kernel.evaluate(T_GRID)
    truth = _sympy_cols(exprs, t, T_GRID)
    np.testing.assert_allclose(y, truth, atol=1e-12)
    # documented lag: q = initial + rate (t - t0 - T/2) after the transition
    np.testing.assert_allclose(y[-1, 0], rate[0] * (T_GRID[-1] - t0[0] - T[0] / 2), atol=1e-12)


def test_sine_matches_sympy():
    t = sp.symbols("t", real=True)
    A, f, ph, off = [0.3, 0.1, 0.0], [0.5, 2.0, 1.0], [0.0, 1.0, -0.5], [0.0, 0.2, 0.1]
    exprs = [o + a * sp.sin(2 * sp.pi * ff * t + p) for a, ff, p, o in zip(A, f, ph, off)]
    y = sine(A, f, phase=ph, offset=off).kernel.evaluate(T_GRID)
    np.testing.assert_allclose(y, _sympy_cols(exprs, t, T_GRID), atol=1e-12)


@pytest.mark.parametrize(
    "factory,kw,exc,match",
    [(step, {"amplitude": [1, 2]}, ValueError, "amplitude"), (step, {"amplitude": 1, "rise_time": -1}, ValueError, "rise_time"),
     (step, {"amplitude": float("nan")}, ValueError, "amplitude"), (step, {"amplitude": "x"}, TypeError, "amplitude"),
     (step, {"amplitude": 1, "t0": [0, 1, 2, 3]}, ValueError, "t0"), (ramp, {"rate": 1, "smoothing": -0.1}, ValueError, "smoothing"),
     (sine, {"amplitude": 1, "frequency": -1}, ValueError, "frequency"), (sine, {"amplitude": None, "frequency": 1}, TypeError, "amplitude"),
     (sine, {"amplitude": 1, "frequency": 1, "dt": -1}, ValueError, "dt"), (sine, {"amplitude": 1, "frequency": 1, "name": 3}, TypeError, "name")],
)
def test_reference_factories_refuse_bad_arguments(factory, kw, exc, match):
    with pytest.raises(exc, match=match):
        factory(**kw)


# --- from_callable ---------------------------------------------------------------------

def _f(t):
    return np.array([np.sin(2 * t), 0.5 * np.cos(t), t**2])


def test_from_callable_central_differences_and_analytic_derivatives():
    t = np.linspace(0, 3, 31)
    truth_d = np.stack([2 * np.cos(2 * t), -0.5 * np.sin(t), 2 * t], -1)
    truth_dd = np.stack([-4 * np.sin(2 * t), -0.5 * np.cos(t), 2 + 0 * t], -1)
    y = from_callable(_f).kernel.evaluate(t)
    np.testing.assert_allclose(y[:, :3], np.array([_f(s) for s in t]), atol=0)
    np.testing.assert_allclose(y[:, 3:6], truth_d, atol=1e-7)
    np.testing.assert_allclose(y[:, 6:], truth_dd, atol=1e-5)
    exact = from_callable(_f, df=lambda s: [2 * np.cos(2 * s), -0.5 * np.sin(s), 2 * s],
                          ddf=lambda s: [-4 * np.sin(2 * s), -0.5 * np.cos(s), 2.0]).kernel.evaluate(t)
    np.testing.assert_allclose(exact[:, 3:6], truth_d, atol=1e-15)
    np.testing.assert_allclose(exact[:, 6:], truth_dd, atol=1e-14)
    half = from_callable(_f, df=lambda s: [2 * np.cos(2 * s), -0.5 * np.sin(s), 2 * s], h=1e-5).kernel.evaluate(t)
    np.testing.assert_allclose(half[:, 6:], truth_dd, atol=1e-8)


def test_from_callable_errors():
    with pytest.raises(TypeError, match="f must be callable"):
        from_callable(3.0)
    with pytest.raises(TypeError, match="df"):
        from_callable(_f, df=[1, 2, 3])
    with pytest.raises(ValueError, match="3 finite values"):
        from_callable(lambda t: [t, t])
    with pytest.raises(ValueError, match="h"):
        from_callable(_f, h=0.0)


# --- blocks in python-control, batching, registry --------------------------------------

REFS = [lambda **k: circle(0.5, 2.0, spin_rate=0.3, **k), lambda **k: step([0.2, 0.1, -0.3], t0=0.2, **k),
        lambda **k: ramp(0.1, smoothing=0.2, **k), lambda **k: sine(0.2, 1.0, **k), lambda **k: from_callable(_f, **k)]


@pytest.mark.parametrize("make", REFS)
def test_reference_blocks_in_input_output_response(make):
    ref = make()
    assert ref.ninputs == 0 and ref.nstates == 0 and ref.noutputs == 9
    assert ref.output_labels == [f"{b}[{i}]" for b in ("qd", "qd_dot", "qd_ddot") for i in range(3)]
    assert ref.name == "reference"
    t = np.linspace(0, 1, 21)
    resp = control.input_output_response(ref, t)
    np.testing.assert_allclose(resp.outputs.T, ref.kernel.evaluate(t), atol=1e-15)
    np.testing.assert_allclose(ref.kernel.output(0.37, np.zeros(0), np.zeros(0)), ref.kernel.evaluate([0.37])[0], atol=1e-15)
    refd = make(dt=0.05, name="r2")
    assert refd.dt == 0.05 and refd.name == "r2"
    td = np.arange(0, 1.0, 0.05)
    respd = control.input_output_response(refd, td)
    np.testing.assert_allclose(respd.outputs.T, refd.kernel.evaluate(td), atol=1e-15)


def test_reference_feeds_an_interconnected_system():
    ref = circle(0.3, 1.0)
    err = control.nlsys(None, lambda t, x, u, p: u[:3] - 0.0, inputs=[f"qd[{i}]" for i in range(3)],
                        outputs=[f"e[{i}]" for i in range(3)], name="err")
    loop = control.interconnect([ref, err], inputs=[], outputs=[f"e[{i}]" for i in range(3)], check_unused=False)
    t = np.linspace(0, 1, 11)
    resp = control.input_output_response(loop, t)
    np.testing.assert_allclose(resp.outputs.T, ref.kernel.evaluate(t)[:, :3], atol=1e-15)


def test_batched_fields_give_stacked_outputs():
    k = circle(0.3, 2.0).kernel
    radii = np.array([0.1, 0.3, 0.9])
    kb = k.batched(radius=radii)
    t = np.linspace(0, 2, 7)
    yb = kb.evaluate(t)
    assert yb.shape == (3, 7, 9)
    for i, r in enumerate(radii):
        np.testing.assert_array_equal(yb[i], circle(r, 2.0).kernel.evaluate(t))
    out = kb.output(0.4, np.zeros((3, 0)), np.zeros((3, 0)))
    assert out.shape == (3, 9)
    np.testing.assert_allclose(out, kb.evaluate([0.4])[:, 0], atol=1e-15)
    amps = np.array([[0.1, 0.2, 0.3], [1.0, 0.0, -1.0]])
    sb = step(0.0, t0=0.1).kernel.batched(amplitude=amps)
    ys = sb.evaluate(t)
    assert ys.shape == (2, 7, 9)
    np.testing.assert_array_equal(ys[1], step(amps[1], t0=0.1).kernel.evaluate(t))
    assert sb.output(1.0, np.zeros((2, 0)), np.zeros((2, 0))).shape == (2, 9)
    # unbatched kernel called with a batch of states: time-only output (ny,)
    assert step(0.1).kernel.output(0.3, np.zeros((5, 0)), np.zeros((5, 0))).shape == (9,)


def test_registry_and_evaluate_checks():
    assert set(REFERENCES) >= {"circle", "step", "sine"}
    ref = make_reference("circle", radius=0.2, period=1.0, name="r")
    assert ref.name == "r" and ref.kernel.radius == 0.2
    with pytest.raises(ValueError, match="unknown reference 'spiral'"):
        make_reference("spiral")
    with pytest.raises(ValueError, match="1-D"):
        ref.kernel.evaluate(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="t must be finite"):
        ref.kernel.evaluate([0.0, np.nan])
    assert ref.kernel.evaluate(0.5).shape == (1, 9)


@pytest.mark.parametrize("mod", [spherectl.signals.references, spherectl.signals.disturbance, spherectl.signals.noise])
def test_docstring_examples_run(mod):
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0 and res.attempted > 0
