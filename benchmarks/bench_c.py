"""Exported C (spherectl.codegen) timings, side by side in one session.

Run (``-s`` prints per-step numbers)::

    PYTHONPATH=. python -m pytest benchmarks/bench_c.py --benchmark-only -q -s --benchmark-group-by=group

* ``controller-step``: the exported ``proposed`` controller stepping through 1000 recorded inputs inside
  C (one ctypes call per 1000 steps), exact Mamdani FIS vs its 41 x 41 lookup table; targets <= 2 us
  and <= 0.3 us per step (``extra_info["us_per_step"]``).
* ``loop-c``: ``method="c"`` for the ``smc-bl`` loop (10 s at 1 kHz, the generated runner through
  :class:`~spherectl.codegen.CLoop`) vs the hand-written C loop of the same maths
  (``benchmarks/c/smc_bl_hand.c``, built with the same flags); target ratio <= 1.5.
  The hand loop's trajectory is checked against the generated one first (<= 1e-9 rad; it sums in
  its own order, so it is not bit-identical).

Timings on a loaded machine are noisy; compare ratios within one session.
"""
import ctypes
import os

import numpy as np
import pytest

import spherectl as sc
from spherectl.codegen import (
    CFLAGS,
    c_loop,
    controller_spec,
    export_c,
    find_compiler,
    load_c,
)
from spherectl.codegen._gen import ControllerC
from spherectl.motor.params import coefficients
from spherectl.sim.engine import run_engine
from spherectl.sim.fused import FusedLoop
from spherectl.sim.simulate import initial_state, time_grid

if find_compiler() is None:
    pytest.skip("no C compiler", allow_module_level=True)

DT = 1e-3
HERE = os.path.dirname(os.path.abspath(__file__))


@pytest.fixture(scope="module")
def proposed_inputs():
    ctrl = sc.controller("proposed", dt=DT)
    spec, fl, idx, _, _ = controller_spec(ctrl, DT)
    t = time_grid(fl.loop, 1.0)
    x0 = initial_state(fl.loop)
    res = run_engine(fl, t, x0[None], out_cols=np.arange(fl.ny), record=True)
    gen = ControllerC(spec, fl, idx, name="c", dt=DT, precision="double", x0=x0)
    return ctrl, np.ascontiguousarray(res.recorded[0][:1000][:, gen.in_cols])


@pytest.mark.parametrize("fis", ["exact", "lookup"])
def test_controller_step(benchmark, tmp_path, proposed_inputs, fis):
    ctrl, Y = proposed_inputs
    benchmark.group = "controller-step"
    export_c(ctrl, tmp_path, dt=DT, name="ctl", fis=fis)
    h = load_c(tmp_path)
    h.reset()
    benchmark(h.run, Y)
    st = benchmark.stats.stats
    us, us_min = st.mean / len(Y) * 1e6, st.min / len(Y) * 1e6
    benchmark.extra_info["us_per_step"] = us
    benchmark.extra_info["us_per_step_min"] = us_min
    print(f"\nproposed ({fis} FIS): {us_min:.3f} us per step (min; mean {us:.3f}; target "
          f"{2.0 if fis == 'exact' else 0.3} us)")


class _HandPar(ctypes.Structure):
    _fields_ = [("Ia", ctypes.c_double), ("Ip", ctypes.c_double), ("f", ctypes.c_double * 3),
                ("mgl", ctypes.c_double), ("lam", ctypes.c_double * 3), ("K", ctypes.c_double * 3),
                ("phi", ctypes.c_double * 3), ("r", ctypes.c_double), ("w", ctypes.c_double),
                ("spin", ctypes.c_double), ("ph", ctypes.c_double), ("nsub", ctypes.c_int)]


@pytest.fixture(scope="module")
def smc_bl():
    import subprocess
    import tempfile

    ctrl = sc.controller("smc-bl", dt=DT)
    plant = sc.spherical_motor(dt=DT)
    ref = sc.references.circle(0.35, 4.0, dt=DT)
    loop = sc.closed_loop(plant, ref, ctrl)
    fl = FusedLoop(loop)
    d = tempfile.mkdtemp()
    so = os.path.join(d, "hand.so")
    subprocess.run([find_compiler(), *CFLAGS, "-fPIC", "-shared", os.path.join(HERE, "c", "smc_bl_hand.c"), "-o", so,
                    "-lm"], check=True)
    lib = ctypes.CDLL(so)
    pk, rk = plant.kernel, ref.kernel
    Ia, Ip, fr, mgl = coefficients(pk.params)
    eq = ctrl.block("equivalent").kernel
    sw = ctrl.block("switching").kernel
    lam = np.broadcast_to(np.asarray(eq.kd, float), (3,))
    p = _HandPar(float(Ia), float(Ip), (ctypes.c_double * 3)(*np.broadcast_to(fr, 3)), float(mgl),
                 (ctypes.c_double * 3)(*lam), (ctypes.c_double * 3)(*np.broadcast_to(sw.K, 3)),
                 (ctypes.c_double * 3)(*np.broadcast_to(sw.phi, 3)), float(rk.radius), float(rk.omega),
                 float(rk.spin_rate), float(rk.phase), int(pk.substeps))
    return fl, loop, lib, p


def test_loop_c_generated(benchmark, smc_bl):
    fl, loop, lib, p = smc_bl
    benchmark.group = "loop-c"
    cl = c_loop(fl)
    t = time_grid(loop, 10.0)
    x0 = initial_state(loop)
    cols = np.asarray(fl.signal_columns("q"), np.int64)

    def run():
        x = x0[None].copy()
        return cl.run_block(t, x, cols, last=True)[0]

    Yg = run()
    # the hand loop computes the same trajectory
    x = x0.copy()
    q = np.zeros((t.size, 3))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.hand_run(ctypes.byref(p), ctypes.c_double(DT), ctypes.c_int64(t.size), x.ctypes.data_as(dp), q.ctypes.data_as(dp))
    assert np.abs(q - Yg[0]).max() < 1e-9
    benchmark(run)


def test_loop_c_hand_written(benchmark, smc_bl):
    _, loop, lib, p = smc_bl
    benchmark.group = "loop-c"
    t = time_grid(loop, 10.0)
    x0 = initial_state(loop)
    dp = ctypes.POINTER(ctypes.c_double)
    q = np.zeros((t.size, 3))

    def run():
        x = x0.copy()
        lib.hand_run(ctypes.byref(p), ctypes.c_double(DT), ctypes.c_int64(t.size), x.ctypes.data_as(dp),
                     q.ctypes.data_as(dp))
        return q

    benchmark(run)
