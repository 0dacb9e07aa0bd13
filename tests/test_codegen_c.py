"""Exported C (spherectl.codegen) against the Python blocks: every preset compiles with the strict
flags, and the exported step, fed the signals of a Python (NumPy-kernel) closed loop, returns the Python
controller's torque to 1e-12."""
import os

import numpy as np
import pytest

import spherectl as sc
from spherectl.codegen import (
    CodegenError,
    compile_check,
    controller_spec,
    export_c,
    find_compiler,
    load_c,
)
from spherectl.codegen._gen import ControllerC
from spherectl.controllers.presets import PRESETS
from spherectl.sim.engine import run_engine
from spherectl.sim.simulate import initial_state, time_grid

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine (cc/gcc/clang)")
DT = 1e-3


def python_run(ctrl, T, fis="exact"):
    """Signals of the closed loop on the NumPy kernels (Python plant and Python controller)."""
    spec, fl, idx, _, _ = controller_spec(ctrl, DT, fis=fis)
    t = time_grid(fl.loop, T)
    x0 = initial_state(fl.loop, t0=0.0, kernels=dict(zip(fl.names, fl.kernels)))
    res = run_engine(fl, t, x0[None], out_cols=np.arange(fl.ny), record=True, compiled=False)
    assert res.code[0] == 0
    gen = ControllerC(spec, fl, idx, name="c", dt=DT, precision="double", x0=x0)
    return res.recorded[0], gen


def c_torque(tmp_path, ctrl, Y, gen, **kw):
    export_c(ctrl, tmp_path, dt=DT, name="ctl", **kw)
    h = load_c(tmp_path)
    h.reset(gen.x0)  # the Python run's initial controller state
    return h, h.run(Y[:, gen.in_cols])


@needs_cc
@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_compiles_strict(tmp_path, preset):
    export_c(sc.controller(preset, dt=DT), tmp_path, dt=DT, name="ctl")
    assert os.path.exists(compile_check(str(tmp_path / "ctl.c"), include_dir=str(tmp_path)))
    # only the three allowed headers (plus its own)
    src = (tmp_path / "ctl.c").read_text() + (tmp_path / "ctl.h").read_text()
    incs = {line.split()[1] for line in src.splitlines() if line.startswith("#include")}
    assert incs <= {"<math.h>", "<stdint.h>", "<string.h>", '"ctl.h"'}
    assert "malloc" not in src and "calloc" not in src


@needs_cc
@pytest.mark.parametrize("preset", PRESETS)
def test_export_equals_python_short(tmp_path, preset):
    ctrl = sc.controller(preset, dt=DT)
    Y, gen = python_run(ctrl, 0.5)
    _, U = c_torque(tmp_path, ctrl, Y, gen)
    ref = Y[:, gen.out_cols]
    assert np.abs(ref).max() > 1e-5       # the controller does something
    np.testing.assert_allclose(U, ref, rtol=0, atol=1e-12)


@pytest.mark.slow
@needs_cc
@pytest.mark.parametrize("preset", PRESETS)
def test_export_equals_python_10s(tmp_path, preset):
    ctrl = sc.controller(preset, dt=DT)
    Y, gen = python_run(ctrl, 10.0)
    _, U = c_torque(tmp_path, ctrl, Y, gen)
    np.testing.assert_allclose(U, Y[:, gen.out_cols], rtol=0, atol=1e-12)


@needs_cc
def test_lookup_export_equals_python_lookup(tmp_path):
    ctrl = sc.controller("proposed", dt=DT)
    Y, gen = python_run(ctrl, 0.5, fis="lookup")
    _, U = c_torque(tmp_path, ctrl, Y, gen, fis="lookup")
    np.testing.assert_allclose(U, Y[:, gen.out_cols], rtol=0, atol=1e-12)
    assert "sc_fuzzy_lookup_output(" in (tmp_path / "ctl.c").read_text()


@needs_cc
def test_handle_step_reset_and_header_order(tmp_path):
    ctrl = sc.controller("sta", dt=DT)
    Y, gen = python_run(ctrl, 0.05)
    h, U = c_torque(tmp_path, ctrl, Y, gen)
    assert h.input_labels == gen.in_labels and h.input_labels[0] == "reference.qd[0]"
    assert h.output_labels == ["sum.tau_cmd[0]", "sum.tau_cmd[1]", "sum.tau_cmd[2]"]
    h.reset(gen.x0)
    u = [h.step(y) for y in Y[:5, gen.in_cols]]
    np.testing.assert_array_equal(np.array(u), U[:5])
    with pytest.raises(ValueError, match="y must have shape"):
        h.step(np.zeros(3))


def test_export_writes_files_without_compiler(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    monkeypatch.setenv("PATH", "")
    files = export_c(sc.controller("smc-bl", dt=DT), tmp_path, dt=DT, name="ctl")
    assert {os.path.basename(f) for f in files} == {"ctl.h", "ctl.c", "main.c", "BUILD.txt"}
    from spherectl.codegen import CompilerNotFound

    with pytest.raises(CompilerNotFound, match="no C compiler"):
        load_c(tmp_path)


def test_bad_arguments(tmp_path):
    ctrl = sc.controller("smc-bl", dt=DT)
    with pytest.raises(ValueError, match="name must be a C identifier"):
        export_c(ctrl, tmp_path, dt=DT, name="9bad-name")
    with pytest.raises(ValueError, match="precision"):
        export_c(ctrl, tmp_path, dt=DT, precision="half")
    with pytest.raises(ValueError, match="differs from the sample time"):
        export_c(ctrl, tmp_path, dt=2e-3)
    with pytest.raises(ValueError, match="continuous-time"):
        export_c(sc.controller("smc-bl"), tmp_path, dt=DT)
    with pytest.raises(ValueError, match="fis must be"):
        export_c(sc.controller("proposed", dt=DT), tmp_path, dt=DT, fis="table")
    assert issubclass(CodegenError, TypeError)


@needs_cc
@pytest.mark.parametrize("preset", ["proposed", "proposed-adaptive"])
def test_float_precision_error_along_a_run(tmp_path, preset):
    from spherectl.codegen import float_error

    ctrl = sc.controller(preset, dt=DT)
    Y, gen = python_run(ctrl, 1.0)
    export_c(ctrl, tmp_path / "f", dt=DT, name="ctl", precision="float")
    compile_check(str(tmp_path / "f" / "ctl.c"), include_dir=str(tmp_path / "f"))
    assert "typedef float ctl_real;" in (tmp_path / "f" / "ctl.h").read_text()
    rep = float_error(ctrl, Y[:, gen.in_cols], dt=DT, out_dir=str(tmp_path))
    assert rep["abs"].shape == (Y.shape[0], 3)
    # single precision: rounding shows (not bit-equal to double); e = qd - q cancels digits in float and
    # sign(S) may flip near S = 0, so the error is ~1e-3 of the peak torque, far above double's 1e-16
    assert 1e-9 < rep["max_rel"] < 1e-2
    np.testing.assert_allclose(rep["u_double"][1:], Y[1:, gen.out_cols], rtol=0, atol=1e-12)  # double = Python


@needs_cc
def test_firmware_report(tmp_path):
    from spherectl.codegen import firmware_report

    export_c(sc.controller("proposed", dt=DT), tmp_path, dt=DT, name="ctl")
    rep = firmware_report(tmp_path)
    h = (tmp_path / "ctl.h").read_text()
    # bytes: sizeof of the structs; the state holds 3 filter states + the Mamdani work buffers
    assert rep["state_bytes"] >= 8 * 3 and rep["params_bytes"] >= 8 * (1 + 3 + 3)
    assert "ctl_real edot_filter_tau_f;" in h
    assert rep["ns_per_step"] > 0
    if rep["instructions_per_step"] is not None:  # valgrind present: three Mamdani points cost thousands
        assert 1e3 < rep["instructions_per_step"] < 1e6
    # the Mamdani work buffers: 3 axes share one set; 6 candidate arrays of P[18] doubles and more
    from spherectl.fuzzy._numba import NumbaKernel

    P = NumbaKernel(sc.controller("proposed", dt=DT).block("equivalent").kernel.fis).tables[4]
    assert rep["work_bytes"] >= 8 * 6 * int(P[18]) and rep["state_bytes"] >= rep["work_bytes"] + 8 * 3
    assert set(rep["math_functions"]) <= {"sqrt", "sin", "cos", "sincos", "tanh", "exp", "log", "pow", "fabs"}
    assert "params" in rep["text"] and rep["inputs"][0] == "reference.qd[0]"
    export_c(sc.controller("smc-bl", dt=DT), tmp_path / "s", dt=DT, name="ctl")
    rep2 = firmware_report(tmp_path / "s")
    trig = set(rep2["math_functions"])                           # H(q) and N(q, qdot) of the model equivalent
    assert {"sin", "cos"} <= trig or "sincos" in trig


def test_exported_fis_tables_hold_only_what_the_c_kernel_reads(tmp_path):
    # the exact FIS's P carries the numba grid fast path's tables after its general entries; the C kernel
    # reads P[0.._P_CMAX] only, so the export keeps those (the firmware's parameters do not grow with them)
    from spherectl.codegen._sources import C_LEADING
    from spherectl.fuzzy import paper_fis
    from spherectl.fuzzy._numba import _P_CMAX, NumbaKernel

    P = NumbaKernel(paper_fis()).tables[4]
    assert P.size > _P_CMAX + 1  # the grid tables are there for numba
    assert C_LEADING[("sc_fuzzy_mamdani_output", "P")] == _P_CMAX + 1
    export_c(sc.controller("proposed", dt=DT), tmp_path, dt=DT, name="ctl")
    h = (tmp_path / "ctl.h").read_text()
    assert f"equivalent_P[{_P_CMAX + 1}];" in h and f"equivalent_P[{P.size}]" not in h
