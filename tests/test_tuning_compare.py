"""compare(): old-default vs tuned rows on train and held-out sets, checked against single simulations."""
import json

import numpy as np
import pytest

import spherectl as sc
from spherectl.analysis import metrics as M
from spherectl.controllers import torque_saturation
from spherectl.signals import band_limited_white_noise
from spherectl.tuning import EvalSet, compare, heldout_verdicts, pareto_figure, training_set
from spherectl.tuning.scenarios import NOISE_SAMPLE_TIME, reference_block

TRAIN = training_set(1, T=1.0, t_start=0.5)
HELD = {"circle": EvalSet("circle", ("circle", 30.0, 3.0), (sc.MotorParams.default().scaled(Ia=1.5, Ip=1.5),),
                              (77,), TRAIN.noise_power, T=1.0, t_start=0.5),
        "step": EvalSet("step", ("step", 15.0, 0.2, 0.5), (sc.MotorParams.default().replace(com_offset=1e-4),),
                            (78,), TRAIN.noise_power, T=1.0, t_start=0.5)}


def single_run(preset, gains, s):
    """One scenario simulated on its own (sc.simulate), metrics from spherectl.analysis.metrics."""
    dt = s.dt
    loop = sc.closed_loop(sc.spherical_motor(s.params[0], dt=dt, disturbance=True), reference_block(s.reference, dt),
                          sc.controller(preset, sc.MotorParams.default(), dt=dt, **gains),
                          disturbance=band_limited_white_noise(s.noise_power, NOISE_SAMPLE_TIME, seed=s.seeds[0], dt=dt),
                          actuator=torque_saturation(np.inf, dt=dt))
    r = sc.simulate(loop, s.T)
    e, tau = M.signal(r, "e"), M.signal(r, "tau")
    rms = float(M.rms(r.time, np.degrees(e), s.t_start, axis_total=True))
    ci = M.chattering_index(r.time, tau, t_start=s.t_start)
    return rms, float(ci.total_variation_rate.sum()), float(ci.hf_power_fraction.max())


@pytest.fixture(scope="module")
def table():
    return compare({"sta": {"k1": 0.02, "lam": 30.0}}, train=TRAIN, heldout=HELD)


def test_rows_match_single_simulations(table):
    rows = table.rows()
    assert [(r["preset"], r["variant"]) for r in rows] == [("sta", "default"), ("sta", "tuned")]
    assert json.loads(rows[1]["gains"]) == {"k1": 0.02, "lam": 30.0}
    assert json.loads(rows[0]["gains"]) == {"k1": 0.01, "lam": 20.0}
    for row, gains in zip(rows, ({}, {"k1": 0.02, "lam": 30.0})):
        g = {**sc.controllers.presets.HAND_GAINS["sta"], **gains}
        rms, tv, hf = single_run("sta", g, TRAIN)
        assert row["train_rms_deg"] == pytest.approx(rms, rel=1e-9)
        assert row["train_tv"] == pytest.approx(tv, rel=1e-9)
        assert row["train_hf"] == pytest.approx(hf, rel=1e-6)
        held = [single_run("sta", g, s) for s in HELD.values()]
        assert row["rms_deg.circle"] == pytest.approx(held[0][0], rel=1e-9)
        assert row["heldout_rms_deg"] == pytest.approx(np.mean([h[0] for h in held]), rel=1e-9)
        assert row["heldout_objective"] == pytest.approx(np.mean([h[0] + 0.01 * h[1] for h in held]), rel=1e-9)
        assert row["train_failed"] == 0 and row["heldout_failed"] == 0


def test_verdicts_and_figure(table):
    v = heldout_verdicts(table)
    d, t, ok = v["sta"]
    assert ok == (t <= d)
    fig = pareto_figure(table)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and len(ax.collections) == 2


def test_unknown_preset_is_refused():
    with pytest.raises(ValueError, match="no tuned gains"):
        compare({"sta": {}}, presets=["ctc"], train=TRAIN, heldout=HELD)


def test_markdown(table):
    from spherectl.tuning import comparison_markdown

    md = comparison_markdown(table).splitlines()
    assert md[0].startswith("| preset | variant |") and len(md) == 2 + 2 + 1 + 1
    assert md[-1].startswith("- sta: held-out objective")


def test_merged_sets_equal_one_batch_per_set():
    """evaluate_sets stacks the circle sets (different radius and period) into one batch: same numbers, bit
    for bit, as one evaluate() per set, and so does a set that starts off the reference (its rows get their
    own initial state); the step set (another reference kind) runs in its own batch."""
    import dataclasses

    from spherectl.tuning import evaluate, evaluate_sets
    from spherectl.tuning.scenarios import _merge_key

    off = dataclasses.replace(TRAIN, name="off", seeds=(91,), initial_offset_deg=(6.0, -6.0, 3.0))
    sets = {"train": TRAIN, **HELD, "off": off}
    assert _merge_key(off) == _merge_key(TRAIN)  # a set starting off the reference joins the circle batch
    cands = [{}, {"k1": 0.02}]
    merged = evaluate_sets("sta", cands, sets)
    assert list(merged) == ["train", "circle", "step", "off"]
    for name, s in sets.items():
        alone = evaluate("sta", cands, s)
        assert set(alone) == set(merged[name])
        for k, v in alone.items():
            assert np.array_equal(v, merged[name][k]), (name, k)
    # the 30 deg circle really differs from the 20 deg one (its own reference went into the batch)
    assert not np.allclose(merged["circle"]["e_rms_total"], merged["train"]["e_rms_total"])


def test_evaluate_sets_refuses_bad_input():
    from spherectl.tuning import evaluate_sets

    with pytest.raises(TypeError, match=r"sets\['x'\] must be an EvalSet"):
        evaluate_sets("sta", [{}], {"x": 3})
    with pytest.raises(ValueError, match="candidates must hold"):
        evaluate_sets("sta", [], {"train": TRAIN})
