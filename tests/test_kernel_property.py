"""One property over every registered kernel type: compiled (its numba twin) equals NumPy (its kernel) to 1e-12.

Fields are drawn at random within their declared constraints (``param(...)``: per-axis or scalar, the rule,
``below``), stacked over a batch of rows, so the test also holds the twins to the batched fields of
``run_batch``/``sweep``. Inputs and states are random too. A kernel type that has a twin (declared laws, a
``twin = "module:name"`` reference or a registration) but no example below fails ``test_every_kernel_type_is_covered``.

The second half defines a new elementwise block in this file alone and checks that a loop with it runs
compiled and equals the NumPy path (and python-control).
"""
from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

pytest.importorskip("numba")

import spherectl as sc  # noqa: E402
from spherectl._backend import backend  # noqa: E402
from spherectl.blocks import Kernel, make_block, param, port  # noqa: E402
from spherectl.sim import FusedLoop, initial_state, time_grid  # noqa: E402
from spherectl.sim.compiled import evaluate_twin, registered_kernels, twin_for  # noqa: E402
from spherectl.sim.engine import run_engine  # noqa: E402

DT = 1e-3
N = 5
TOL = 1e-12


def _examples():
    """``[(kernel, ninputs, noutputs)]``: at least one sampled instance of every built-in kernel type."""
    blocks = []
    plant = sc.spherical_motor(dt=DT)
    ref = sc.references.circle(0.3, 4.0, dt=DT)
    for preset in sc.PRESETS:
        loop = sc.closed_loop(plant, ref, sc.controller(preset, dt=DT), actuator=sc.controllers.torque_saturation(0.5, dt=DT))
        blocks += list(loop.syslist)
    C = sc.controllers
    blocks += [C.switching_law(1.0, law="sat", phi=0.1, Kv=0.2, dt=DT), C.switching_law(1.0, law="tanh", dt=DT),
               C.tracking_error(derivative="none", dt=DT), C.zero_torque(dt=DT), C.torque_sum(("a", "b", "c"), dt=DT),
               sc.spherical_motor(dt=DT, disturbance=True),
               sc.references.step([0.2, -0.1, 0.0], t0=0.3, rise_time=0.5, dt=DT),
               sc.references.ramp(0.1, t0=0.2, smoothing=0.4, dt=DT), sc.references.sine(0.3, 0.5, dt=DT),
               sc.signals.disturbance.step_disturbance(0.01, 0.5, dt=DT),
               sc.signals.disturbance.sine_disturbance(0.01, 2.0, dt=DT),
               sc.signals.disturbance.band_limited_white_noise(1e-6, 0.01, seed=3, dt=DT),
               sc.signals.disturbance.sum_disturbances(
                   sc.signals.disturbance.band_limited_white_noise(1e-6, 0.01, seed=3, dt=DT),
                   sc.signals.disturbance.step_disturbance(0.01, 0.5, dt=DT),
                   sc.signals.disturbance.sine_disturbance(0.01, 2.0, dt=DT), dt=DT)]
    from spherectl.motor.torque_blocks import current_allocator, torque_model_block

    blocks += [current_allocator(i_max=2.0, dt=DT), torque_model_block(dt=DT)]
    from spherectl.hardware.delay import transport_delay
    from spherectl.hardware.drive import coil_drive
    from spherectl.hardware.estimators import velocity_estimator
    from spherectl.hardware.sensor import sensor

    blocks += [sensor(bits=12, noise=1e-5, latency=1, seed=3, dt=DT), transport_delay(2, dt=DT), coil_drive(dt=DT)]
    blocks += [velocity_estimator(kind, dt=DT) for kind in ("difference", "levant", "kalman")]
    out = [(b.kernel, b.ninputs, b.noutputs) for b in blocks if hasattr(b, "kernel")]
    from spherectl.sim.fused import _LTIKernel

    lti = control.ss([[0.9, 0.1], [0.0, 0.8]], [[1.0, 0, 0], [0, 1.0, 0]], np.eye(3, 2), np.zeros((3, 3)), DT)
    out.append((_LTIKernel(lti), 3, 3))
    return out


EXAMPLES = _examples()


def _builtin(cls):
    return cls.__module__.startswith("spherectl.") and not cls.__module__.startswith("spherectl_law_")


def test_every_kernel_type_is_covered():
    covered = {type(k) for k, _, _ in EXAMPLES}
    missing = [c.__qualname__ for c in registered_kernels() if _builtin(c) and c not in covered]
    assert not missing, f"kernel types with a twin but no example in this test: {missing}"


def _draw(rng, spec, shape):
    """Values within a declared rule (and bound), of the given shape."""
    mag = 10.0 ** rng.uniform(-2, 1, shape)
    if spec.rule == "positive":
        v = mag
    elif spec.rule == "nonnegative":
        v = np.where(rng.random(shape) < 0.2, 0.0, mag)
    elif spec.rule == "positive_inf":
        v = np.where(rng.random(shape) < 0.2, np.inf, mag)
    else:  # finite
        v = rng.normal(size=shape)
    if spec.below is not None:
        v = np.minimum(v, 0.99 * spec.below)
    return v


def _random_fields(kernel, rng):
    """Batched values of every field a batch may vary (declared with a rule, not static/structural)."""
    out = {}
    for f, spec in type(kernel).declared.items():
        if spec.rule is None or spec.static or spec.structural or spec.table or f in kernel.unbatchable:
            continue
        base = getattr(kernel, f)
        if spec.axis:
            val = _draw(rng, spec, (N, 3))
        elif np.ndim(base) == 0:
            val = _draw(rng, spec, (N,))
        else:
            continue
        out[f] = val
    return out


def _close(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    both_nan = np.isnan(a) & np.isnan(b)
    scale = np.maximum(1.0, np.abs(np.where(np.isfinite(b), b, 0.0)))
    ok = both_nan | (a == b) | (np.abs(a - b) <= TOL * scale)
    assert ok.all(), float(np.max(np.abs(a - b)[~ok] / scale[~ok]))


@pytest.mark.parametrize("case", range(len(EXAMPLES)), ids=[f"{type(k).__name__}-{i}" for i, (k, _, _) in
                                                            enumerate(EXAMPLES)])
@pytest.mark.parametrize("seed", [1, 2])
def test_compiled_equals_numpy(case, seed):
    kernel, nu, ny = EXAMPLES[case]
    rng = np.random.default_rng(1000 * case + seed)
    fields = _random_fields(kernel, rng) if hasattr(type(kernel), "declared") else {}
    k = kernel.batched(**fields) if fields else kernel
    x = np.stack([kernel.initial_state() for _ in range(N)]) if kernel.nstates else np.zeros((N, 0))
    x = x + 0.05 * rng.normal(size=x.shape) if kernel.nstates else x
    u = 0.3 * rng.normal(size=(N, nu))
    t = float(rng.uniform(0.0, 2.0))
    tw = twin_for(k)
    assert tw is not None
    y, xn, bad = evaluate_twin(k, t, x, u, ny)
    with np.errstate(all="ignore"), backend("numpy"):  # the NumPy kernel, not the numba batch kernels
        want_y = np.broadcast_to(k.output(t, x, u), (N, ny))
        want_x = getattr(k, "update_numpy", k.update)(t, x, u) if xn is not None else None
    _close(y, want_y)
    if xn is not None:
        _close(xn[~bad], np.broadcast_to(want_x, x.shape)[~bad])


# ---------------------------------------------------------------- a new elementwise block, in this file alone

@dataclasses.dataclass(frozen=True)
class LeakyIntegralKernel(Kernel):
    """Per axis: ``z[k+1] = z + dt (S - a z)``, ``tau = kz z + kp tanh(S / phi)``: a made-up switching term."""

    kz: np.ndarray = param(axis=True, rule="nonnegative")
    kp: np.ndarray = param(axis=True, rule="nonnegative")
    phi: np.ndarray = param(axis=True, rule="positive")
    a: float = param(rule="nonnegative", default=1.0)
    dt: float = param(rule="dt", static=True, default=0.0)

    inputs, outputs, states = (port("S"),), (port("tau_sw"),), (port("z"),)

    @staticmethod
    def law_output(S, z, kz, kp, phi):
        return kz * z + kp * np.tanh(S / phi)

    @staticmethod
    def law_update(S, z, a, dt):
        return z + dt * (S - a * z)


def leaky_switching(kz, kp, phi, *, a=1.0, dt):
    return make_block(LeakyIntegralKernel(kz, kp, phi, a, dt), inputs=["S"], outputs=["tau_sw"],
                      states=[f"z[{i}]" for i in range(3)], name="switching", dt=dt)


def test_a_block_defined_in_a_test_runs_compiled_and_equals_numpy():
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                          sc.controller("smc", dt=DT))
    loop = sc.replace_block(loop, leaky_switching(0.05, 0.01, 0.05, a=2.0, dt=DT))
    fl = FusedLoop(loop)
    t = time_grid(loop, 0.2)
    x0 = initial_state(loop)[None].copy()
    fast = run_engine(fl, t, x0.copy(), record=True, record_states=True, compiled="auto")
    slow = run_engine(fl, t, x0.copy(), record=True, record_states=True, compiled=False)
    assert fast.compiled and not slow.compiled
    assert fast.code.tolist() == [0]
    np.testing.assert_allclose(fast.states, slow.states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.recorded, slow.recorded, rtol=0, atol=1e-12)
    # and python-control itself, through the same kernel
    pc = control.input_output_response(loop, t, 0, X0=x0[0])
    np.testing.assert_allclose(pc.states.T, slow.states[0], rtol=0, atol=1e-12)
    # batched fields reach the generated twin: two gains, rows equal their own runs
    res = sc.run_batch(loop, 0.05, {"switching.kz": [0.05, 0.5]}, hf=False)
    one = sc.run_batch(sc.replace_block(loop, leaky_switching(0.5, 0.01, 0.05, a=2.0, dt=DT)), 0.05, n=1, hf=False)
    np.testing.assert_array_equal(res.metrics["e_rms_total"][1], one.metrics["e_rms_total"][0])
    # its declaration is its validation, on every path
    with pytest.raises(ValueError, match="phi must be > 0"):
        sc.run_batch(loop, 0.01, {"switching.phi": [0.1, -1.0]})
    with pytest.raises(ValueError, match="kz must be >= 0"):
        control.input_output_response(loop, t[:3], 0, X0=x0[0], params={"switching.kz": -1.0})


def test_a_law_outside_the_subset_is_refused():
    from spherectl._law import LawError, parse_law

    def uses_if(S, k):
        return S if S > 0 else k

    def calls_other(S):
        return float(S)

    for bad in (uses_if, calls_other):
        with pytest.raises(LawError, match="not allowed"):
            parse_law(bad)
