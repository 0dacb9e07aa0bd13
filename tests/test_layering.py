"""Layering of the package (issue 22): versions from one place, no upward imports, no import cycle."""
import numpy as np

import spherectl as sc


def test_version_has_one_source():
    from spherectl._version import __version__

    assert sc.__version__ is __version__
    assert __version__.count(".") == 2 and all(p.isdigit() for p in __version__.split("."))


def test_tuning_noise_power_equals_the_experiments_reference_torque_power():
    # tuning computes its noise level without importing experiments; the two must agree bit for bit
    from spherectl.experiments.scenario import Scenario, reference_torque
    from spherectl.signals import noise_power_for_fraction
    from spherectl.tuning.scenarios import NOISE_FRACTION, NOISE_SAMPLE_TIME, _noise_power

    want = noise_power_for_fraction(reference_torque(Scenario("noise", "smc")), NOISE_FRACTION,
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
