"""Layering of the package (issue 22): versions from one place, no upward imports, no import cycle."""
import numpy as np

import spherectl as sc


def test_version_has_one_source():
    from spherectl._version import __version__

    assert sc.__version__ is __version__
    assert __version__.count(".") == 2 and all(p.isdigit() for p in __version__.split("."))


def test_tuning_noise_power_equals_the_experiments_reference_torque_power():
    # tuning computes its noise level without importing experiments; the two must agree bit for bit
    from spherectl.experiments.scenario import Case, reference_torque
    from spherectl.signals import noise_power_for_fraction
    from spherectl.tuning.scenarios import NOISE_FRACTION, NOISE_SAMPLE_TIME, _noise_power

    want = noise_power_for_fraction(reference_torque(Case("noise", "smc")), NOISE_FRACTION,
                                    sample_time=NOISE_SAMPLE_TIME)
    np.testing.assert_array_equal(_noise_power(), want)


def test_register_preset_shows_in_sc_presets_everywhere():
    from spherectl.controllers import presets

    before = tuple(sc.PRESETS)
    names = (sc.PRESETS, sc.controllers.PRESETS, presets.PRESETS)
    presets.register_preset("layering-test", presets.BUILDERS["smc"], presets.DEFAULT_GAINS["smc"])
    try:
        for p in names:  # the objects imported before the registration see it
            assert "layering-test" in p and tuple(p) == before + ("layering-test",) and len(p) == len(before) + 1
        assert sc.controller("layering-test").name == "layering-test"
    finally:
        presets.unregister_preset("layering-test")
    assert sc.PRESETS == before and "layering-test" not in sc.PRESETS
    assert [] not in sc.PRESETS and repr(sc.PRESETS) == repr(before)


def _kicked_loop(**plant):
    dt = 1e-3
    return sc.closed_loop(sc.spherical_motor(dt=dt, **plant), sc.references.circle(0.3, 4.0, dt=dt),
                          sc.controller("smc", dt=dt, K=1e3))


def _first_fast_step(limit):
    """Time of the first recorded state with max |qdot| > limit, from a run without limits (the truth)."""
    r = sc.simulate(_kicked_loop(qdot_max=np.inf, cos_margin=0.0), 0.05, on_fail="return", method="fused")
    qdot = r.states[[r.state_labels.index(f"motor_{a}_dot") for a in ("alpha", "beta", "gamma")]]
    k = int(np.argmax(np.abs(qdot).max(axis=0) > limit))
    assert k > 0
    return r.time[k]


def test_health_limits_are_plant_fields_on_numpy_and_compiled_paths():
    import pytest

    want = _first_fast_step(50.0)
    loop = _kicked_loop(qdot_max=50.0)
    assert {s.name: s.kernel.health_limits() for s in loop.syslist}["motor"] == (50.0, 1e-2)
    for compiled in (False, "auto"):
        r = sc.run_batch(loop, 0.05, n=1, compiled=compiled, metrics=False)
        assert (r.status[0], r.reason[0]) == ("failed", "qdot limit")
        assert r.t_fail[0] == pytest.approx(want, abs=1e-12)
    solo = sc.simulate(loop, 0.05, on_fail="return")
    assert solo.reason == "qdot limit" and solo.t_fail == pytest.approx(want, abs=1e-12)
    assert solo.method == ("compiled" if sc.sim.numba_available() else "fused")  # the compiled step got the limit
    # the same plant field through the one params resolver; a batch cannot vary it
    r = sc.simulate(_kicked_loop(), 0.05, on_fail="return", params={"motor.qdot_max": 50.0})
    assert r.t_fail == pytest.approx(want, abs=1e-12)
    with pytest.raises(ValueError, match="motor.qdot_max cannot vary over a batch"):
        sc.run_batch(_kicked_loop(), 0.05, {"motor.qdot_max": [50.0, 60.0]})
    with pytest.raises(ValueError, match="qdot_max must be > 0"):
        sc.spherical_motor(qdot_max=0.0)
    with pytest.raises(ValueError, match="cos_margin must be in"):
        sc.spherical_motor(cos_margin=1.0)


def test_old_engine_arguments_warn_and_still_override_the_plant():
    import pytest

    want = _first_fast_step(50.0)
    with pytest.warns(DeprecationWarning, match="spherical_motor"):
        r = sc.simulate(_kicked_loop(), 0.05, on_fail="return", qdot_max=50.0)
    assert r.reason == "qdot limit" and r.t_fail == pytest.approx(want, abs=1e-12)
    with pytest.warns(DeprecationWarning, match="plant fields"):
        b = sc.run_batch(_kicked_loop(qdot_max=50.0), 0.05, n=1, qdot_max=np.inf, cos_margin=0.0, metrics=False)
    assert b.reason[0] != "qdot limit"


def test_the_three_scenarios_have_distinct_names_and_the_old_ones_warn():
    import pytest

    from spherectl import experiments, tuning
    from spherectl.experiments import scenario as exp_scenario
    from spherectl.tuning import scenarios as tun_scenarios

    case = experiments.Case("x", "smc")
    for mod, old, new in ((experiments, "Scenario", experiments.Case), (exp_scenario, "Scenario", experiments.Case),
                          (experiments, "ScenarioResult", experiments.CaseResult),
                          (tuning, "ScenarioSet", tuning.EvalSet), (tun_scenarios, "ScenarioSet", tuning.EvalSet)):
        with pytest.warns(DeprecationWarning, match=f"{old} is deprecated"):
            assert getattr(mod, old) is new
    with pytest.warns(DeprecationWarning):
        from spherectl.experiments import Scenario  # from-imports of the old name still work
    assert Scenario("x", "smc") == case
    res = experiments.CaseResult(case, None, {})
    with pytest.warns(DeprecationWarning, match="use CaseResult.case"):
        assert res.scenario is case
    with pytest.raises(AttributeError):
        experiments.NoSuchName  # noqa: B018
    # the batch meaning keeps "scenario" (sim.scenarios), and none of the three names are shared any more
    assert {"Case", "CaseResult"} <= set(experiments.__all__) and "EvalSet" in tuning.__all__
    assert not {"Scenario", "ScenarioResult"} & set(experiments.__all__) and "ScenarioSet" not in tuning.__all__


def test_public_functions_are_fully_annotated():
    # every function spherectl exports (the package face): each parameter and the return value annotated
    import inspect

    missing = []
    for name in sc.__all__:
        obj = getattr(sc, name)
        if not inspect.isfunction(obj):
            continue
        sig = inspect.signature(inspect.unwrap(obj))
        missing += [f"{name}({p})" for p, v in sig.parameters.items() if v.annotation is inspect.Parameter.empty]
        if sig.return_annotation is inspect.Signature.empty:
            missing.append(f"{name} -> ?")
    assert not missing, f"unannotated: {missing}"
    assert sum(inspect.isfunction(getattr(sc, n)) for n in sc.__all__) >= 30
