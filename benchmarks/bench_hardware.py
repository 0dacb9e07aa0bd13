"""Compiled realistic loop (spherectl.hardware) against the ideal loop, per 1 ms step.

Run (one session, side by side; ``-s`` prints the ratio table)::

    PYTHONPATH=.:benchmarks python -m pytest benchmarks/bench_hardware.py --benchmark-only -q -s \
        --benchmark-group-by=group --benchmark-columns=min,mean,rounds

Cases per preset (``smc-bl``, ``proposed``; 20 deg / 4 s circle, 1 kHz, 2 s):

* ``ideal``: the default loop (exact q, qdot, torque source);
* ``ideal-coils``: exact sensing, the coil actuator of issue 13 (allocator + torque model);
* ``sensing``: ``realistic(dt, drive=False)`` (14-bit sensor with noise, Kalman, 1-sample delay);
* ``realistic``: the full bundle (sensing + the coil drive, 10 R-L substeps per step).

The issue's target is realistic <= 2x ideal per step. The coil drive evaluates
``K(q)`` twice per step (commutation at ``q_meas``, back-EMF and torque at
``q``) and allocates by an SVD, which is also why ``ideal-coils`` costs what
it does; compare ``realistic`` with ``ideal-coils`` for the drive's own cost
and ``sensing`` with ``ideal`` for the sensing chain. Final numbers: a quiet
machine (the lead reruns this file).
"""
import numpy as np
import pytest

import spherectl as sc
from spherectl.sim import FusedLoop, initial_state
from spherectl.sim.compiled import compile_loop

pytest.importorskip("numba")

DT = 1e-3
T = 2.0
RESULTS = {}
PRESETS = ["smc-bl", "proposed"]
CASES = ["ideal", "ideal-coils", "sensing", "realistic"]


def make_loop(preset, case):
    plant = sc.spherical_motor(dt=DT)
    ref = sc.references.circle(np.radians(20), 4.0, dt=DT)
    ctrl = sc.controller(preset, dt=DT)
    if case == "ideal":
        return sc.closed_loop(plant, ref, ctrl)
    if case == "ideal-coils":
        return sc.closed_loop(plant, ref, ctrl, actuator=list(sc.actuator_chain(i_max=2.0, dt=DT)))
    hw = sc.hardware.realistic(DT, drive=(case == "realistic"))
    return sc.closed_loop(plant, ref, ctrl, **hw)


@pytest.fixture(scope="module")
def compiled():
    out = {}
    for p in PRESETS:
        for c in CASES:
            lp = make_loop(p, c)
            cl = compile_loop(FusedLoop(lp))
            x0 = initial_state(lp)[None].copy()
            cl.run_block(np.arange(10) * DT, x0.copy(), np.arange(3))  # compile outside the timed rounds
            out[p, c] = (cl, x0)
    return out


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("preset", PRESETS)
def test_step_cost(benchmark, compiled, preset, case):
    benchmark.group = f"hardware {preset}"
    cl, x0 = compiled[preset, case]
    t = np.arange(int(round(T / DT)) + 1) * DT
    cols = np.arange(3)

    def run():
        x = x0.copy()
        Y, code, _ = cl.run_block(t, x, cols, last=True)
        assert code[0] == 0
        return Y

    benchmark.pedantic(run, rounds=5, iterations=1, warmup_rounds=1)
    RESULTS[preset, case] = benchmark.stats.stats.min / t.size * 1e6


def teardown_module(module):
    if not RESULTS:
        return
    print("\nus per step (min of rounds); ratios against the ideal and the ideal-coils loop")
    for p in PRESETS:
        row = {c: RESULTS.get((p, c)) for c in CASES}
        if None in row.values():
            continue
        print(f"  {p:9s} " + "  ".join(f"{c} {v:7.2f}" for c, v in row.items())
              + f"  | sensing/ideal {row['sensing'] / row['ideal']:.2f}  realistic/ideal {row['realistic'] / row['ideal']:.1f}"
              + f"  realistic/ideal-coils {row['realistic'] / row['ideal-coils']:.2f}")
