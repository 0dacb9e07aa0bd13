"""C generated from declared laws (spherectl.codegen.emit) on a kernel declared here with param()/port(),
against the kernel's NumPy output/update from the same laws (NumPy's semantics are the reference:
sign(0) = 0, sign(NaN) = NaN, NaN propagation of minimum/maximum/clip, where)."""
import ctypes
import dataclasses
import subprocess

import numpy as np
import pytest

from spherectl import _law
from spherectl.blocks import Kernel, param, port
from spherectl.codegen import CFLAGS, find_compiler
from spherectl.codegen._sources import source_text
from spherectl.codegen.emit import LawError, law_c, law_functions
from spherectl.sim.compiled.registry import law_source

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine (cc/gcc/clang)")


@dataclasses.dataclass(frozen=True)
class DemoKernel(Kernel):
    k1: np.ndarray = param(axis=True, rule="positive", default=1.5)  # noqa: RUF009 (param() is a field)
    k2: np.ndarray = param(axis=True, rule="positive", default=3.0)  # noqa: RUF009
    lim: float = param(rule="positive", default=0.7)
    dt: float = param(rule="dt", static=True, default=1e-3)

    inputs = (port("S"), port("e"))
    outputs = (port("tau"), port("aux"))
    states = (port("v"),)

    @staticmethod
    def law_output(S, e, v, k1, lim):
        a = k1 * np.sqrt(np.abs(S)) * np.sign(S)
        b = np.where(S > 0.1, np.tanh(e / lim), -(e ** 2))
        return (np.clip(a + v, -lim, lim), np.minimum(np.maximum(b, -lim), np.exp(-np.abs(e))) + np.log(1.0 + S ** 2))

    @staticmethod
    def law_update(S, e, v, k2, dt):
        return v + dt * (k2 * np.sign(S) - np.sin(e) * np.cos(S))


def _build(tmp_path, src, fo, fu, params, axis):
    decl = "".join(f", const double *{p}" if p in axis else f", double {p}" for p in params)
    views = " ".join(f"sc_arr v_{p} = {{{p}, 3, 1}};" for p in params if p in axis)
    call = "".join(f", v_{p}" if p in axis else f", {p}" for p in params)
    wrap = (f"\nvoid out(const double *x, const double *u, double *y{decl})\n{{ {views} {fo}(0.0, x, u, y{call}); }}\n"
            f"int upd(const double *x, const double *u, double *xn{decl})\n{{ {views} return {fu}(0.0, x, u, xn{call}); }}\n")
    c = tmp_path / "law.c"
    c.write_text(source_text("codegen/_prelude.h") + src + wrap)
    so = tmp_path / "law.so"
    r = subprocess.run([find_compiler(), *CFLAGS, "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC", "-shared",
                        str(c), "-o", str(so), "-lm"], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    return ctypes.CDLL(str(so))


@needs_cc
def test_generated_c_equals_numpy_law(tmp_path):
    k = DemoKernel(k1=[1.5, 0.5, 2.0], k2=[3.0, 1.0, 0.25])
    fo, fu, params, _, src = law_functions(k)
    _, tw_params, axis = law_source(k)
    assert params == tw_params == ["k1", "k2", "lim", "dt"]    # the generated twin's parameters, in order
    lib = _build(tmp_path, src, fo, fu, params, axis)
    rng = np.random.default_rng(3)
    dp = ctypes.POINTER(ctypes.c_double)
    vals = [np.asarray(getattr(k, p), float) for p in params]
    args = [v.ctypes.data_as(dp) if p in axis else ctypes.c_double(float(v)) for p, v in zip(params, vals)]
    cases = [rng.normal(size=6) * s for s in (0.01, 0.3, 3.0) for _ in range(30)]
    cases += [np.array([0.0, -0.0, 0.1, 0.2, 0.0, -1.0]), np.array([np.nan, 1.0, -2.0, 0.5, np.nan, 0.0])]
    for u in cases:
        x = rng.normal(size=3)
        y, xn = np.zeros(6), np.zeros(3)
        lib.out(x.ctypes.data_as(dp), u.ctypes.data_as(dp), y.ctypes.data_as(dp), *args)
        lib.upd(x.ctypes.data_as(dp), u.ctypes.data_as(dp), xn.ctypes.data_as(dp), *args)
        with np.errstate(all="ignore"):
            y_np = k.output(0.0, x[None], u[None])[0]        # the kernel's NumPy form of the same laws
            xn_np = k.update(0.0, x[None], u[None])[0]
        # libm vs NumPy's SIMD exp/log/tanh/sin/cos: a few ulp
        np.testing.assert_allclose(y, y_np, rtol=1e-14, atol=1e-16, equal_nan=True)
        np.testing.assert_allclose(xn, xn_np, rtol=1e-14, atol=1e-16, equal_nan=True)
    assert "sc_sign(u[0 + i])" in src and "SC_TANH(" in src and "sc_npmin(sc_npmax(" in src


def _loops(S):
    for _ in range(2):
        S = S + 1
    return S


def _attr(S):
    return S.T


def _cmp_outside(S):
    return S > 0


def test_law_outside_the_subset_is_refused():
    for fn in (_loops, _attr, _cmp_outside):
        with pytest.raises((LawError, _law.LawError)):
            law_c(fn, {"S": "s"})
    with pytest.raises(LawError, match="no binding"):
        law_c(_powers, {})


def _powers(S):
    return S ** 2 + S ** 0.5 + S ** -1 + S ** 3


def test_powers_follow_numpy_fast_paths():
    _, (v,) = law_c(_powers, {"S": "s"})
    assert "(s * s)" in v and "SC_SQRT(s)" in v and "(R(1.0) / s)" in v and "SC_POW(s, R(3.0))" in v
