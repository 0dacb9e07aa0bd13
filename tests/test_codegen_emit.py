"""The law -> C emitter (spherectl.codegen.emit) on a kernel declared here, against NumPy evaluating
the same law (NumPy's semantics are the reference: sign(0) = 0, NaN propagation of minimum/maximum/clip)."""
import ctypes
import dataclasses
import subprocess

import numpy as np
import pytest

from spherectl.codegen import CFLAGS, find_compiler
from spherectl.codegen._sources import source_text
from spherectl.codegen.emit import LawError, law_c, law_functions

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine (cc/gcc/clang)")


@dataclasses.dataclass(frozen=True)
class DemoKernel:
    k1: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.5, 0.5, 2.0]), metadata={"axis": True})
    k2: np.ndarray = dataclasses.field(default_factory=lambda: np.array([3.0, 1.0, 0.25]), metadata={"axis": True})
    lim: float = 0.7
    dt: float = 1e-3

    inputs = (("S", 3), ("e", 3))
    outputs = (("tau", 3), ("aux", 3))
    states = (("v", 3),)

    @staticmethod
    def law_output(S, e, v, k1, lim):
        a = k1 * np.sqrt(np.abs(S)) * np.sign(S)
        b = np.where(S > 0.1, np.tanh(e / lim), -(e ** 2))
        return (np.clip(a + v, -lim, lim), np.minimum(np.maximum(b, -lim), np.exp(-np.abs(e))) + np.log(1.0 + S ** 2))

    @staticmethod
    def law_update(S, e, v, k2, dt):
        return v + dt * (k2 * np.sign(S) - np.sin(e) * np.cos(S) + e ** 0.5 * 0.0)


def _build(tmp_path, src):
    c = tmp_path / "law.c"
    wrap = """
void out(const double *x, const double *u, double *y, const double *k1, const double *k2, double lim, double dt)
{ sc_arr a = {k1, 3, 1}, b = {k2, 3, 1}; %s(0.0, x, u, y, a, b, lim, dt); }
int upd(const double *x, const double *u, double *xn, const double *k1, const double *k2, double lim, double dt)
{ sc_arr a = {k1, 3, 1}, b = {k2, 3, 1}; return %s(0.0, x, u, xn, a, b, lim, dt); }
"""
    c.write_text(source_text("codegen/_prelude.h") + src + wrap % ("sc_law_" + TAG + "_output", "sc_law_" + TAG + "_update"))
    so = tmp_path / "law.so"
    r = subprocess.run([find_compiler(), *CFLAGS, "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC", "-shared",
                        str(c), "-o", str(so), "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return ctypes.CDLL(str(so))


TAG = "test_codegen_emit_DemoKernel".replace(".", "_")


@needs_cc
def test_generated_c_equals_numpy_law(tmp_path):
    k = DemoKernel()
    fo, fu, used, values, src = law_functions(k)
    assert used == ["k1", "k2", "lim", "dt"] and fo.endswith("_output") and fu.endswith("_update")
    lib = _build(tmp_path, src)
    rng = np.random.default_rng(3)
    dp = ctypes.POINTER(ctypes.c_double)
    p = lambda a: a.ctypes.data_as(dp)  # noqa: E731
    cases = [rng.normal(size=6) * s for s in (0.01, 0.3, 3.0) for _ in range(30)]
    cases += [np.array([0.0, -0.0, 0.1, 0.2, 0.0, -1.0]), np.array([np.nan, 1.0, -2.0, 0.5, np.nan, 0.0])]
    for u in cases:
        x = rng.normal(size=3)
        y = np.zeros(6)
        xn = np.zeros(3)
        args = (p(k.k1), p(k.k2), ctypes.c_double(k.lim), ctypes.c_double(k.dt))
        lib.out(p(x), p(u), p(y), *args)
        lib.upd(p(x), p(u), p(xn), *args)
        S, e = u[:3], u[3:]
        with np.errstate(all="ignore"):
            tau, aux = DemoKernel.law_output(S, e, x, k.k1, k.lim)
            vn = DemoKernel.law_update(S, e, x, k.k2, k.dt)
        np.testing.assert_allclose(y, np.concatenate([tau, aux]), rtol=1e-14, atol=1e-16, equal_nan=True)  # libm vs NumPy exp/log/tanh: a few ulp
        np.testing.assert_allclose(xn, vn, rtol=1e-14, atol=1e-16, equal_nan=True)  # libm vs NumPy exp/log/tanh: a few ulp
    # NumPy's sign: 0 at 0, NaN at NaN, as emitted
    assert "sc_sign(u[0 + i])" in src


def test_law_subset_is_enforced():
    def loops(S):
        for _ in range(2):
            S = S + 1
        return S

    def attr(S):
        return S.T

    def call(S):
        return abs(S)

    def cmp_outside(S):
        return S > 0

    def no_return(S):
        a = S  # noqa: F841

    for fn, what in [(loops, "For"), (attr, "Attribute"), (call, "not np."), (cmp_outside, "comparison"),
                     (no_return, "must end with")]:
        with pytest.raises(LawError, match=what):
            law_c(fn, {"S": "s"})
    with pytest.raises(LawError, match="unknown name"):
        law_c(lambda S: S, {"S": "s"}) if False else law_c(_uses_unknown, {"S": "s"})


def _uses_unknown(S):
    return S * gain  # noqa: F821


def test_powers_follow_numpy_fast_paths():
    def p(S):
        return S ** 2 + S ** 0.5 + S ** -1 + S ** 3

    _, (v,) = law_c(p, {"S": "s"})
    assert "(s * s)" in v and "SC_SQRT(s)" in v and "(R(1.0) / s)" in v and "SC_POW(s, R(3.0))" in v
