"""Compiled realistic loop (spherectl.hardware) against the ideal loop, per step and row.

Run (one session, side by side; ``-s`` prints the ratio table)::

    PYTHONPATH=.:benchmarks python -m pytest benchmarks/bench_hardware.py --benchmark-only -q -s \
        --benchmark-group-by=group --benchmark-columns=min,mean,rounds

Cases per preset (``smc-bl``, ``proposed``; 20 deg / 4 s circle, 1 kHz):

* ``ideal``: the default loop (exact q, qdot, torque source);
* ``ideal-coils``: exact sensing, the coil actuator of issue 13 (allocator + torque model);
* ``sensing``: ``realistic(dt, drive=False)`` (14-bit sensor with noise, Kalman, 1-sample delay);
* ``realistic``: the full bundle (sensing + the coil drive, 10 R-L substeps per step).

Two ways to run each, at ``N = 1`` and ``N = 200`` rows (identical scenarios):

* ``step``: the compiled whole-loop step alone (``compile_loop(...).run_block``), 2 s
  (``N = 1``) or 0.5 s (``N = 200``);
* ``run_batch``: :func:`spherectl.run_batch` as a user calls it (streaming metrics on, its
  Python set-up included: at ``N = 1`` that set-up is most of the ideal loop's time).

The table printed at the end gives us per row-step (min of rounds) and the ratios
realistic/ideal (the issue's target is at most 2), sensing/ideal and
realistic/ideal-coils. What the coil drive costs: two ``K(q)`` per step (the torque
at ``q``, reused for the back-EMF, and the commutation at ``q_meas``), each
~35 pole-coil pairs within the coils' reach through ``sqrt``, ``atan2`` and ``sin``
(the other ~160 of 192 pairs are skipped), a 3 x 3 normal-equation allocation and
24 coils x 10 PI/R-L substeps; ``ideal-coils`` pays the same two ``K(q)``. Final
numbers: a quiet machine (the lead reruns this file).
"""
import numpy as np
import pytest

import spherectl as sc
from spherectl.sim import FusedLoop, initial_state
from spherectl.sim.compiled import compile_loop

pytest.importorskip("numba")

DT = 1e-3
HORIZON = {1: 2.0, 200: 0.5}
RESULTS = {}
PRESETS = ["smc-bl", "proposed"]
CASES = ["ideal", "ideal-coils", "sensing", "realistic"]
APIS = ["step", "run_batch"]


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
            for n in HORIZON:
                sc.run_batch(lp, 10 * DT, n=n, progress=False)
            out[p, c] = (lp, cl, x0)
    return out


@pytest.mark.parametrize("api", APIS)
@pytest.mark.parametrize("n", list(HORIZON))
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("preset", PRESETS)
def test_step_cost(benchmark, compiled, preset, case, n, api):
    benchmark.group = f"hardware {preset} {api} N={n}"
    lp, cl, x0 = compiled[preset, case]
    T = HORIZON[n]
    t = np.arange(int(round(T / DT)) + 1) * DT
    cols = np.arange(3)
    X0 = np.ascontiguousarray(np.tile(x0, (n, 1)))

    if api == "step":
        def run():
            x = X0.copy()
            Y, code, _ = cl.run_block(t, x, cols, last=True)
            assert (code == 0).all()
            return Y
    else:
        def run():
            r = sc.run_batch(lp, T, n=n, progress=False)
            assert (r.status == "ok").all()
            return r

    benchmark.pedantic(run, rounds=5 if n == 1 else 3, iterations=1, warmup_rounds=1)
    RESULTS[preset, case, n, api] = benchmark.stats.stats.min / ((t.size - 1) * n) * 1e6


def teardown_module(module):
    if not RESULTS:
        return
    print("\nus per row-step (min of rounds); ratios against the ideal and the ideal-coils loop")
    for p in PRESETS:
        for api in APIS:
            for n in HORIZON:
                row = {c: RESULTS.get((p, c, n, api)) for c in CASES}
                if None in row.values():
                    continue
                print(f"  {p:9s} {api:9s} N={n:<4d} " + "  ".join(f"{c} {v:6.3f}" for c, v in row.items())
                      + f"  | realistic/ideal {row['realistic'] / row['ideal']:5.1f}"
                      + f"  sensing/ideal {row['sensing'] / row['ideal']:4.2f}"
                      + f"  realistic/ideal-coils {row['realistic'] / row['ideal-coils']:4.2f}")
