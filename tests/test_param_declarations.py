"""Issue 22 (and 24, items 2, 3, 8, 9): one declaration per field, one resolver for parameter names.

Every path that sets a kernel field -- the constructor, ``simulate(params=)``, python-control's own
``params`` (``input_output_response``, ``linearize``), ``run_batch`` scenario sets and ``sweep`` grids --
goes through the field's ``param(...)`` declaration and the one key resolver
(:func:`spherectl.blocks.resolve_params`), so all of them refuse the same keys and values.
"""
from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

import spherectl as sc

DT = 1e-3


def loop_for(preset, **kw):
    return sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                          sc.controller(preset, dt=DT, **kw))


def pc_run(loop, params):
    return control.input_output_response(loop, np.arange(3) * DT, 0, X0=sc.sim.initial_state(loop),
                                         params=params)


def every_path(loop, key, value):
    """The four ways of setting one (unbatched) value, as zero-argument callables."""
    return {
        "simulate": lambda: sc.simulate(loop, 0.002, params={key: value}),
        "simulate python-control": lambda: sc.simulate(loop, 0.002, params={key: value}, method="python-control"),
        "input_output_response": lambda: pc_run(loop, {key: value}),
        "run_batch": lambda: sc.run_batch(loop, 0.002, {key: [value]}),
    }


# ---------------------------------------------------------------- values: the declaration is the one check

@pytest.mark.parametrize("preset, key, value, msg", [
    ("sta", "switching.k1", -1.0, "k1 must be > 0"),                        # issue 22: batch ran with status ok
    ("proposed-adaptive", "equivalent.gamma", -16.0, "gamma must be >= 0"),
    ("proposed-adaptive", "equivalent.dead_zone", -1.0, "dead_zone must be >= 0"),
    ("smc", "reference.radius", -1.0, "radius must be > 0"),                 # issue 24 item 8
    ("smc", "reference.radius", 1.6, "radius must be < 1.48353"),           # beyond the Euler singularity
])
def test_bad_values_are_refused_on_every_path(preset, key, value, msg):
    loop = loop_for(preset)
    for path, run in every_path(loop, key, value).items():
        with pytest.raises(ValueError, match=msg):
            run()


def test_constructor_refuses_what_the_paths_refuse():
    with pytest.raises(ValueError, match="k1 must be > 0"):
        sc.controllers.super_twisting(-1.0, 1.0)
    with pytest.raises(ValueError, match="gamma must be >= 0"):
        sc.controllers.adaptive_fuzzy_equivalent(e_max=0.01, lam=20.0, tau_max=0.002, gamma=-16.0)
    with pytest.raises(ValueError, match="radius must be > 0"):
        sc.references.circle(-1.0, 4.0)


def test_motor_tol_nan_is_refused():                                          # issue 24 item 9
    loop = loop_for("smc")
    for path, run in every_path(loop, "motor.tol", np.nan).items():
        if path == "run_batch":
            continue  # tol is static: one value per batch (refused as such below)
        with pytest.raises(ValueError, match="tol must be >= 0"):
            run()
    with pytest.raises(ValueError, match="motor.tol cannot vary over a batch"):
        sc.run_batch(loop, 0.002, {"motor.tol": [1e-6, 1e-5]})


def test_sample_time_cannot_be_changed_by_params():                           # issue 24 item 2
    loop = loop_for("smc")
    for path, run in every_path(loop, "motor.dt", 2e-3).items():
        with pytest.raises(ValueError, match="motor.dt"):
            run()


def test_sweep_goes_through_the_declarations():                                # issue 24 item 8
    loop = loop_for("smc")
    with pytest.raises(ValueError, match="radius must be > 0"):
        sc.sweep(loop, 0.002, {"reference.radius": [-0.3]})
    with pytest.raises(ValueError, match="k1 must be > 0"):
        sc.sweep(loop_for("sta"), 0.002, {"switching.k1": [0.01, -1.0]})


# ---------------------------------------------------------------- names: one resolver for every path

@pytest.mark.parametrize("preset, params, exc, msg", [
    ("smc", {"swtching.K": 0.05}, KeyError, "no block 'swtching'"),
    ("smc", {"lamda": 30.0}, KeyError, "'lamda' must be 'block.field' or a loop-wide name"),
    ("smc", {"surface.lam": 30.0}, ValueError, "only part of the loop-wide parameter 'lam'"),
    ("smc", {"switching.gain": 1.0}, KeyError, "no field 'gain'"),
    ("proposed", {"lam": 30.0}, ValueError, "cannot re-derive"),
])
def test_python_control_params_refuse_what_simulate_refuses(preset, params, exc, msg):
    loop = loop_for(preset)
    with pytest.raises(exc, match=msg):
        pc_run(loop, params)
    with pytest.raises(exc, match=msg):
        control.linearize(loop, sc.sim.initial_state(loop), 0, params=params)
    with pytest.raises(exc, match=msg):
        sc.simulate(loop, 0.002, params=params)


def test_python_control_params_still_reach_the_kernels():
    """A good key changes the response exactly as building the loop with that value does."""
    loop = loop_for("smc")
    built = loop_for("smc", K=0.006)
    t = np.arange(30) * DT
    x0 = sc.sim.initial_state(loop)
    a = control.input_output_response(loop, t, 0, X0=x0, params={"switching.K": 0.006})
    b = control.input_output_response(built, t, 0, X0=x0)
    np.testing.assert_array_equal(a.states, b.states)
    assert not np.array_equal(a.states, control.input_output_response(loop, t, 0, X0=x0).states)


def test_one_resolver_for_every_path():
    """The python-control path and simulate resolve keys through the same function (blocks.resolve_params)."""
    from spherectl.blocks import resolve_params

    loop = loop_for("smc")
    fl = sc.sim.FusedLoop(loop)
    names = [s.name for s in loop.syslist]
    kernels = [s.kernel for s in loop.syslist]
    for params in ({"lam": 5.0}, {"switching.K+switching.Kv": 0.1}, {"surface.lam+equivalent.kd": 7.0}):
        a = resolve_params(names, kernels, params)
        b = resolve_params(list(fl.names), list(fl.kernels), params)
        assert {names[i]: sorted(f) for i, f in a.items()} == {fl.names[i]: sorted(f) for i, f in b.items()}


# ---------------------------------------------------------------- property: every path accepts exactly what the constructor accepts

from hypothesis import given, settings, strategies as st  # noqa: E402

_LOOPS = {p: loop_for(p) for p in ("sta", "smc", "pid")}
_KEYS = [("sta", "switching.k1"), ("sta", "switching.Kv"), ("smc", "switching.K"), ("smc", "switching.phi"),
         ("smc", "reference.radius"), ("smc", "reference.omega"), ("smc", "equivalent.kp"), ("pid", "pid.tf"),
         ("pid", "pid.u_max"), ("smc", "motor.tol")]
_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-300, 1.4, 1.6]))


def _accepts(fn):
    try:
        fn()
        return True
    except (ValueError, TypeError, KeyError):
        return False


@settings(max_examples=60, deadline=None)
@given(which=st.sampled_from(_KEYS), value=_VALUES)
def test_every_path_accepts_what_the_constructor_accepts(which, value):
    from spherectl.blocks import resolve_params
    from spherectl.sim.scenarios import batched_kernels

    preset, key = which
    loop = _LOOPS[preset]
    block, field = key.split(".")
    sysb = next(s for s in loop.syslist if s.name == block)
    k = sysb.kernel
    fields = {f.name: getattr(k, f.name) for f in dataclasses.fields(k)}
    fields[field] = value
    ctor = _accepts(lambda: type(k)(**fields))                      # the kernel's constructor, one scenario
    names, kernels = [s.name for s in loop.syslist], [s.kernel for s in loop.syslist]
    assert _accepts(lambda: resolve_params(names, kernels, {key: value})) == ctor          # simulate(params=)
    assert _accepts(lambda: loop._update_params({key: value})) == ctor                    # python-control params
    if not type(k).declared[field].static:
        assert _accepts(lambda: batched_kernels(loop, {key: [value, value]})) == ctor     # batches and sweeps
