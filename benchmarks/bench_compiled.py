"""Compiled loop step (spherectl.sim.compiled) against the NumPy fused path, python-control and peer tools.

Run (one session, every case side by side; ``-s`` prints the summary table)::

    PYTHONPATH=.:benchmarks python -m pytest benchmarks/bench_compiled.py --benchmark-only -q -s \
        --benchmark-group-by=group --benchmark-columns=min,mean,rounds

Single runs: the ``smc-bl`` and ``proposed`` loops on the default rotor
(20 deg / 4 s circle, 1 kHz), 10 s (shorter horizons for the slow cases,
reported per 1 ms step), built with spherectl and rebuilt in Drake (discrete
Python LeafSystems) and bdsim (discrete diagram) from the same float math
(``benchmarks/peers``); each peer's trajectory is checked against the compiled
one (<= 1e-12 rad, rad/s). Peers that are not installed are skipped.

Monte Carlo: 10,000 runs of the ``smc-bl`` and ``proposed`` (compiled-lookup
FIS) loops with band-limited noise (per-run seeds) and +-30 % rotor inertia
perturbation, 1 s by default; ``SPHERECTL_BENCH_MC_T=10`` runs the full 10 s.
Reported per plant step (one RK4 rotor step of one run).

numba compilation happens in warm-up calls, never inside a timed round.

Peers: ``pip install drake`` (or the ``peers`` extra) and, since bdsim declares
``numpy>=2`` while the test extra's pyfuzzylite declares ``numpy<2``,
``pip install --no-deps bdsim spatialmath-python ansitable colored progress`` (bdsim 1.4
runs on numpy 1.26); or the ``sim-peers`` extra in an environment of its own.
"""
import os
import time

import control
import numpy as np
import pytest

import spherectl as sc
from spherectl.fuzzy import paper_fis
from spherectl.sim import FusedLoop, initial_state, run_sampled, time_grid
from spherectl.sim.batch import batched_kernels
from spherectl.sim.compiled import compile_loop

pytest.importorskip("numba")

DT = 1e-3
C_US_PER_STEP = 0.25  # the same loop step in C, gcc -O2 (issue 16)
RESULTS = {}
LOOPS = ["smc-bl", "proposed"]
#: horizon (s) per case: the slow cases run shorter and are compared per step
HORIZON = {"compiled": 10.0, "fused-numpy": 10.0, "python-loop": 2.0, "drake": 2.0, "bdsim": 2.0,
           "input_output_response": 0.5}
ROUNDS = {"compiled": 15, "fused-numpy": 2}


def make_loop(name, noise=False, fis=None):
    plant = sc.spherical_motor(dt=DT, disturbance=noise)
    ref = sc.references.circle(np.radians(20), 4.0, dt=DT)
    dist = sc.signals.band_limited_white_noise(1e-9, 0.01, seed=1, dt=DT) if noise else None
    kw = {"fis": fis} if fis is not None else {}
    return sc.closed_loop(plant, ref, sc.controller(name, dt=DT, **kw), disturbance=dist)


@pytest.fixture(scope="module")
def loops():
    out = {}
    for name in LOOPS:
        loop = make_loop(name)
        cl = compile_loop(FusedLoop(loop))
        x0 = initial_state(loop)
        t = time_grid(loop, 10.0)
        Y, code, _ = cl.run_block(t, x0[None].copy(), cl.output_columns(), last=True)  # warm-up (compiles)
        assert not code.any()
        out[name] = (loop, cl, x0, t, Y[0])
    return out


def _plant_cols(fl):
    return fl.output_index("q") + fl.output_index("qdot")


def _record(benchmark, name, case, nsteps):
    us = benchmark.stats.stats.min / nsteps * 1e6
    RESULTS[(name, case)] = us
    benchmark.extra_info["us_per_step"] = us


@pytest.mark.parametrize("case", list(HORIZON))
@pytest.mark.parametrize("name", LOOPS)
def test_single_run(benchmark, loops, name, case):
    benchmark.group = f"single run {name} (per 1 ms step)"
    loop, cl, x0, t_full, Y_ref = loops[name]
    T = HORIZON[case]
    t = time_grid(loop, T)
    nt = t.size
    ref_x = Y_ref[:nt][:, _plant_cols(cl.fused)]   # compiled trajectory: q, qdot
    if case == "compiled":
        cols = cl.output_columns()

        def run():
            return cl.run_block(t, x0[None].copy(), cols, last=True)[0][0]
        out = benchmark.pedantic(run, rounds=ROUNDS[case], iterations=1, warmup_rounds=1)
        states = out[:, _plant_cols(cl.fused)]
    elif case == "fused-numpy":
        fl = FusedLoop(loop)
        run_sampled(fl, t[:10], x0)  # warm-up
        _, Y = benchmark.pedantic(run_sampled, args=(fl, t, x0), kwargs=dict(record_states=False),
                                  rounds=ROUNDS[case], iterations=1)
        states = Y[:, _plant_cols(fl)]
    elif case == "input_output_response":
        res = benchmark.pedantic(control.input_output_response, args=(loop, t), kwargs=dict(U=0, X0=x0, t_eval=t),
                                 rounds=1, iterations=1)
        states = res.outputs.T[:, _plant_cols(cl.fused)]
    else:
        from peers.pyloop import LoopMath, run_python

        lm = LoopMath(loop)
        if case == "python-loop":
            fn = run_python
        elif case == "drake":
            pytest.importorskip("pydrake")
            from peers.drake_peer import run as fn
        else:
            pytest.importorskip("bdsim")
            from peers.bdsim_peer import run as fn
        fn(lm, 5, x0)  # warm-up (imports)
        states = benchmark.pedantic(fn, args=(lm, nt, x0), rounds=1, iterations=1)
    err = float(np.max(np.abs(states - ref_x)))
    benchmark.extra_info["max_abs_diff_vs_compiled"] = err
    assert err <= 1e-12, f"{case}: trajectory differs from the compiled run by {err:g}"
    _record(benchmark, name, case, nt - 1)


# ---------------------------------------------------------------- Monte Carlo with parameter perturbation

MC_N = int(os.environ.get("SPHERECTL_BENCH_MC_N", 10_000))
MC_T = float(os.environ.get("SPHERECTL_BENCH_MC_T", 1.0))
MC_BLOCK = 100


def _mc_setup(name):
    fis = paper_fis().compile() if name == "proposed" else None
    loop = make_loop(name, noise=True, fis=fis)
    nominal = sc.MotorParams.default()
    pb = sc.MotorParams.stack([nominal.perturbed(0.3, seed=s) for s in range(MC_N)])
    scen = {"motor.params": pb, "disturbance.seed": np.arange(MC_N)}
    fl = FusedLoop(loop, batched_kernels(loop, scen, MC_N))
    cl = compile_loop(fl)
    x0 = np.tile(initial_state(loop), (MC_N, 1))
    cols = np.array(fl.output_index("e") + fl.output_index("tau"), np.int64)
    return loop, cl, x0, cols


def _mc_run(cl, x0, t, cols):
    x = x0.copy()
    sq = np.zeros((x.shape[0], 3))
    failed = np.zeros(x.shape[0], bool)
    for k0 in range(0, t.size, MC_BLOCK):
        tb = t[k0:k0 + MC_BLOCK]
        Y, code, _ = cl.run_block(tb, x, cols, last=k0 + MC_BLOCK >= t.size)
        failed |= code > 0
        e = Y[:, :, :3]
        sq += np.einsum("ntj,ntj->nj", e, e)  # streaming RMS of e
    return np.sqrt(sq / t.size), failed


@pytest.mark.full
@pytest.mark.parametrize("name", LOOPS)
def test_monte_carlo(benchmark, name):
    benchmark.group = f"Monte Carlo {MC_N} runs x {MC_T:g} s, perturbed plants + noise (per plant step)"
    loop, cl, x0, cols = _mc_setup(name)
    t = time_grid(loop, MC_T)
    cl.run_block(t[:3], x0.copy(), cols)  # warm-up: compiles the parallel step
    cpu = []

    def timed():
        c0 = time.process_time()
        out = _mc_run(cl, x0, t, cols)
        cpu.append(time.process_time() - c0)  # CPU seconds of every thread: what the work costs, load aside
        return out
    rms, failed = benchmark.pedantic(timed, rounds=1, iterations=1)
    assert not failed.any() and np.all(np.isfinite(rms))
    assert np.ptp(rms[:, 0]) > 0  # the runs differ
    steps = MC_N * (t.size - 1)
    us = benchmark.stats.stats.min / steps * 1e6
    RESULTS[(name, "mc")] = us
    RESULTS[(name, "mc-cpu")] = cpu[0] / steps * 1e6
    benchmark.extra_info["us_per_plant_step"] = us
    benchmark.extra_info["cpu_us_per_plant_step"] = RESULTS[(name, "mc-cpu")]
    benchmark.extra_info["s_for_10000_x_10s"] = us * 1e-6 * 10_000 * 10_000


@pytest.fixture(scope="module", autouse=True)
def summary():
    """Print the per-step costs and ratios after the module's benchmarks (visible with -s)."""
    yield
    if RESULTS:
        print(_summary())


def _summary():
    lines = ["", f"{'loop':9s} {'case':22s} {'us/step':>10s} {'x compiled':>11s}"]
    for name in LOOPS:
        base = RESULTS.get((name, "compiled"))
        for case in HORIZON:
            v = RESULTS.get((name, case))
            if v is not None:
                ratio = f"{v / base:11.1f}" if base else ""
                lines.append(f"{name:9s} {case:22s} {v:10.3f} {ratio}")
        peers = [RESULTS[(name, c)] for c in ("drake", "bdsim") if (name, c) in RESULTS]
        if base:
            lines.append(f"{name:9s} compiled vs C (0.25 us): {base / C_US_PER_STEP:.1f}x C's cost"
                         + (f"; faster peer / compiled = {min(peers) / base:.0f}x" if peers else ""))
        if (name, "mc") in RESULTS:
            us = RESULTS[(name, "mc")]
            cpu = RESULTS[(name, "mc-cpu")]
            lines.append(f"{name:9s} Monte Carlo: {us:.3f} us per plant step (wall) -> {us * 100:.0f} s for "
                         f"10,000 x 10 s; CPU {cpu:.3f} us per plant step over all threads "
                         f"(-> {cpu * 100 / (os.cpu_count() or 1):.0f} s on {os.cpu_count()} free cores)")
    lines.append(f"(measured {time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, load average "
                 f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return "\n".join(lines)
