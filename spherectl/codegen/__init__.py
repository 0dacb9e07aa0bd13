"""Embedded C from the same blocks: the controller a user flashes, and whole loops in C.

:func:`export_c` writes a controller (or a whole sampled loop) as C99 with no dynamic memory and
nothing beyond ``<math.h>``, ``<stdint.h>`` and ``<string.h>``: ``name.h`` (parameter and state
structs, the input and output order) and ``name.c`` (``name_init``, ``name_step``), plus an example
``main.c`` and ``BUILD.txt``. The C is generated from the loop's compiled step as data
(:class:`~spherectl.sim.compiled.LoopSpec`): each block calls the one C implementation of its
algorithm, written once beside its kernel (plant RK4, exact Mamdani inference, adaptive FIS, noise,
references), or C generated from its declared elementwise law (:mod:`.emit`).

:func:`load_c` builds an export with the system C compiler and loads it through ctypes
(:class:`CController`: ``reset()``, ``step(y) -> u``); :func:`firmware_report` gives what a firmware
engineer asks first (bytes, time per step, maths-library calls). ``simulate(loop, T, method="c")`` and
``run_batch(..., method="c")`` run whole loops in C (:func:`c_loop`).

Examples
--------
>>> import tempfile, spherectl as sc
>>> from spherectl.codegen import export_c
>>> d = tempfile.mkdtemp()
>>> files = export_c(sc.controller("smc-bl", dt=1e-3), d, dt=1e-3, name="smcbl")
>>> sorted(p.rsplit("/", 1)[-1] for p in files)
['BUILD.txt', 'main.c', 'smcbl.c', 'smcbl.h']
>>> "void smcbl_step(const smcbl_params *p, smcbl_state *s, const double y[], double u[]);" in open(d + "/smcbl.h").read()
True
"""
from __future__ import annotations

import ctypes
import dataclasses
import hashlib
import os
import re
import shutil
import subprocess
import tempfile

import numpy as np

from ._gen import CodegenError, ControllerC, LoopC

__all__ = [
    "CFLAGS",
    "CController",
    "CLoop",
    "CodegenError",
    "CompilerNotFound",
    "c_loop",
    "compile_check",
    "controller_spec",
    "export_c",
    "find_compiler",
    "firmware_report",
    "float_error",
    "load_c",
]

#: Flags of every build: strict C99, no contraction into FMA (the results must equal NumPy's to rounding).
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math")
_WARN = ("-Wall", "-Wextra", "-Werror", "-pedantic")


class CompilerNotFound(RuntimeError):
    """No C compiler on this machine (``$CC``, ``cc``, ``gcc`` or ``clang``)."""


def find_compiler():
    """Path of the system C compiler (``$CC``, then ``cc``, ``gcc``, ``clang``), or None."""
    for c in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if c:
            p = shutil.which(c)
            if p:
                return p
    return None


def _compiler():
    cc = find_compiler()
    if cc is None:
        raise CompilerNotFound("no C compiler found ($CC, cc, gcc or clang): method='c' and load_c need one; "
                               "export_c still writes the C files")
    return cc


def _check_name(name):
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]{0,62}", name):
        raise ValueError(f"name must be a C identifier (letters, digits, _; not starting with a digit), got {name!r}")
    return name


def _check_precision(precision):
    if precision not in ("double", "float"):
        raise ValueError(f"precision must be 'double' or 'float', got {precision!r}")
    return precision


# ---------------------------------------------------------------- building the spec

def _controller_loop(ctrl, dt):
    """A closed loop around ``ctrl`` (the plant and reference only feed the spec; they are not exported)."""
    from ..loops import closed_loop
    from ..motor import spherical_motor
    from ..signals import references

    return closed_loop(spherical_motor(dt=dt), references.circle(0.35, 4.0, dt=dt), ctrl)


def _lookup_kernels(fl, fis, lookup_shape):
    from ..controllers.fuzzy_equivalent import FuzzyEquivalentKernel

    if fis == "exact":
        return None
    if fis != "lookup":
        raise ValueError(f"fis must be 'exact' (the FIS as data: memberships and rules) or 'lookup' "
                         f"(its compiled table), got {fis!r}")
    out = {}
    for nm, k in zip(fl.names, fl.kernels):
        if isinstance(k, FuzzyEquivalentKernel) and hasattr(k.fis, "compile"):
            out[nm] = dataclasses.replace(k, fis=k.fis.compile(tuple(lookup_shape)))
    return out


def controller_spec(ctrl, dt, *, fis="exact", lookup_shape=(41, 41)):
    """The controller's step as data, inside a loop built around it (plant and reference not exported).

    Returns
    -------
    (spec, fused, blocks, x0, kernels)
        The :class:`~spherectl.sim.compiled.LoopSpec`, the :class:`~spherectl.sim.FusedLoop`, the indices
        of the controller's blocks, the loop state with the controller blocks' initial states, and the
        replaced kernels (``fis="lookup"``: the fuzzy equivalents with compiled tables; else None).
    """
    from ..sim.compiled.spec import loop_spec
    from ..sim.fused import FusedLoop

    loop = _controller_loop(ctrl, dt)
    base = FusedLoop(loop)
    kern = _lookup_kernels(base, fis, lookup_shape)
    fl = FusedLoop(loop, kern) if kern else base
    idx = {i for i, n in enumerate(fl.names) if n in set(ctrl.block_names)}
    x0 = np.zeros(fl.nx)
    for i in idx:
        xs = fl.xs[i]
        if xs.stop > xs.start:
            x0[xs] = np.asarray(fl.kernels[i].initial_state(), float)
    return loop_spec(fl), fl, idx, x0, kern


def _check_dt(obj_dt, dt):
    if dt is None:
        if not obj_dt:
            raise ValueError("dt is required: the sample time of the exported step (s)")
        return float(obj_dt)
    dt = float(dt)
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"dt must be a positive sample time (s), got {dt!r}")
    if obj_dt and abs(float(obj_dt) - dt) > 1e-12 * dt:
        raise ValueError(f"dt = {dt!r} differs from the sample time the blocks were built with ({obj_dt!r}); "
                         "build them with that dt")
    if not obj_dt:
        raise ValueError("the blocks are continuous-time (dt = 0): build them with dt=... to export a sampled step")
    return dt


# ---------------------------------------------------------------- export

_MAIN = """/* main.c -- example: step the exported controller {name} (generated by spherectl.codegen). */
#include <stdio.h>
#include "{name}.h"

int main(void)
{{
    static {name}_params p;
    static {name}_state s;
    double y[{NP}_NY] = {{0}}, u[{NP}_NU];
    int k, i;
    {name}_init(&p, &s);
    for (k = 0; k < 1000; k++) {{
        /* fill y with the reference and the measurement in the header's order */
        {fill}
        {name}_step(&p, &s, y, u);
    }}
    for (i = 0; i < {NP}_NU; i++)
        printf("u[%d] = %.17g\\n", i, u[i]);
    return 0;
}}
"""

_BUILD = """Build the exported controller {name} (C99, no dynamic memory; <math.h>, <stdint.h>, <string.h>):

    cc -std=c99 -O2 -ffp-contract=off -Wall -Wextra -pedantic -c {name}.c
    cc -std=c99 -O2 -o example main.c {name}.o -lm && ./example

Keep -ffp-contract=off (and no -ffast-math) for results equal to spherectl's Python step to rounding.
On a microcontroller, add {name}.c to the firmware build; call {name}_init once and {name}_step every
dt = {dt!r} s with y in the order written in {name}.h. precision: {precision}.
"""


def export_c(obj, out_dir, *, dt=None, name="spherectl_ctrl", precision="double", fis="exact",
             lookup_shape=(41, 41)):
    """Write a controller (or a whole sampled loop) as C99.

    Parameters
    ----------
    obj : Controller or control.InterconnectedSystem
        A controller (:func:`spherectl.controller`), exported as ``name_init`` / ``name_step``;
        or a sampled loop (:func:`spherectl.closed_loop`): plant, reference, noise and controller,
        exported as the runner ``name_run`` that ``simulate(..., method="c")`` uses.
    out_dir : str or path
        Directory to write into (created).
    dt : float
        Sample time (s); must equal the blocks' (default: theirs).
    name : str
        C prefix of the files, structs and functions.
    precision : {"double", "float"}
        Scalar type of the controller's arithmetic (``float`` for single-precision FPUs; inputs and
        outputs stay ``double``). Loops are double only.
    fis : {"exact", "lookup"}
        Fuzzy equivalents: the FIS as data (membership breakpoints and rules, exact Mamdani
        inference in C) or its compiled lookup table (bilinear interpolation) of ``lookup_shape``.

    Returns
    -------
    list of str
        The files written: ``BUILD.txt``, ``name.c``, ``name.h``, ``main.c``.

    Raises
    ------
    CodegenError
        A block has no C implementation (named).
    ValueError
        Bad arguments (a non-identifier ``name``, a ``dt`` that differs from the blocks').
    """
    from ..controllers.presets import Controller

    name = _check_name(name)
    precision = _check_precision(precision)
    os.makedirs(out_dir, exist_ok=True)
    if isinstance(obj, Controller):
        dt = _check_dt(obj.dt, dt)
        spec, fl, idx, x0, _ = controller_spec(obj, dt, fis=fis, lookup_shape=lookup_shape)
        gen = ControllerC(spec, fl, idx, name=name, dt=dt, precision=precision, x0=x0)
        h, c = gen.header(), gen.source()
        fill = "/* e.g. y[0] = ...; */"
        main = _MAIN.format(name=name, NP=name.upper(), fill=fill)
    else:
        import control

        if not isinstance(obj, control.InputOutputSystem):
            raise TypeError(f"export_c takes a Controller or a sampled loop, got {type(obj).__name__}")
        if precision != "double":
            raise ValueError("whole loops are exported in double precision only (precision='double')")
        from ..sim.compiled.spec import loop_spec
        from ..sim.fused import FusedLoop

        dt = _check_dt(obj.dt if obj.dt not in (True, None) else 0, dt)
        fl = FusedLoop(obj)
        gen = LoopC(loop_spec(fl), fl, name=name)
        c = f'#include "{name}.h"\n' + gen.source()
        h = _loop_header(gen, fl, name)
        main = _LOOP_MAIN.format(name=name)
    files = {f"{name}.h": h, f"{name}.c": c, "main.c": main,
             "BUILD.txt": _BUILD.format(name=name, dt=dt, precision=precision)}
    out = []
    for fn, text in files.items():
        p = os.path.join(out_dir, fn)
        with open(p, "w", encoding="utf-8") as f:
            f.write(text)
        out.append(p)
    return sorted(out)


_LOOP_MAIN = """/* main.c -- the exported loop {name}: see {name}.h for the runner's arguments. */
#include "{name}.h"
int main(void) {{ return 0; }}
"""


def _loop_header(gen, fl, name):
    from ._gen import y_labels

    labs = y_labels(fl)
    L = [f"/* {name}.h -- whole-loop runner generated by spherectl.codegen; do not edit.", " *",
         f" * State x[{gen.spec.nx}] per scenario:"]
    L += [f" *   x[{i}] = {s}" for i, s in enumerate(fl.loop.state_labels)]
    L += [f" * Output vector Y[{gen.spec.ny}] (record columns cols[] of it):"]
    L += [f" *   Y[{i}] = {s}" for i, s in enumerate(labs)]
    L += [" * P[] holds the parameter arrays in the order spherectl.codegen.LoopC.values gives them.", " */",
          f"#ifndef {name.upper()}_H", f"#define {name.upper()}_H", "#include <stdint.h>",
          f"int {name}_run(int64_t r0, int64_t r1, int64_t nb, const double *tb, double *x, int64_t m,",
          "            const int64_t *cols, int last, double *Yrec, int rx, double *Xrec, int8_t *code,",
          "            int64_t *kfail, double qdot_max, double cos_margin, const void *const *P);",
          "#endif", ""]
    return "\n".join(L)


# ---------------------------------------------------------------- building and loading

_GLUE = """/* spherectl ctypes glue (not part of the export) */
#include <string.h>
#include <time.h>
#include "{name}.h"
size_t sc_glue_params_size(void) {{ return sizeof({name}_params); }}
size_t sc_glue_state_size(void) {{ return sizeof({name}_state); }}
void sc_glue_set_x({name}_state *s, const double *x) {{ int i; for (i = 0; i < {NP}_NX; i++) s->x[i] = ({name}_real)x[i]; }}
void sc_glue_get_x(const {name}_state *s, double *x) {{ int i; for (i = 0; i < {NP}_NX; i++) x[i] = (double)s->x[i]; }}
/* n steps with inputs Y[n][NY], outputs into U[n][NU] */
void sc_glue_run(const {name}_params *p, {name}_state *s, const double *Y, double *U, long n)
{{
    long k;
    for (k = 0; k < n; k++)
        {name}_step(p, s, Y + k * {NP}_NY, U + k * {NP}_NU);
}}
/* seconds for `reps` passes over the n recorded inputs (U overwritten) */
double sc_glue_time(const {name}_params *p, {name}_state *s, const double *Y, double *U, long n, long reps)
{{
    struct timespec a, b;
    long r;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (r = 0; r < reps; r++)
        sc_glue_run(p, s, Y, U, n);
    clock_gettime(CLOCK_MONOTONIC, &b);
    return (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
}}
"""


def _build(srcs, out, extra=()):
    cc = _compiler()
    cmd = [cc, *CFLAGS, "-fPIC", "-shared", "-o", out, *srcs, *extra, "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if r.returncode:
        raise CodegenError(f"C build failed ({' '.join(cmd)}):\n{r.stderr[-4000:]}")
    return out


def compile_check(c_file, include_dir=None):
    """Compile ``c_file`` to an object with ``-std=c99 -O2 -Wall -Wextra -Werror -pedantic``; the
    compiler's messages on failure (a CodegenError), else the object path."""
    cc = _compiler()
    obj = os.path.splitext(c_file)[0] + ".o"
    cmd = [cc, *CFLAGS, *_WARN, "-c", c_file, "-o", obj] + ([f"-I{include_dir}"] if include_dir else [])
    r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if r.returncode:
        raise CodegenError(f"{' '.join(cmd)} failed:\n{r.stderr[-4000:]}")
    return obj


def _header_info(out_dir, name):
    path = os.path.join(out_dir, f"{name}.h")
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no exported controller {name!r} in {out_dir} (export_c writes it)")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    P = name.upper()
    get = lambda k: int(re.search(rf"#define {P}_{k} (\d+)", text).group(1))
    real = re.search(rf"typedef (double|float) {name}_real;", text).group(1)
    m = re.search(rf"#define {P}_WORK_BYTES (\d+)", text)
    work = int(m.group(1)) if m else 0
    ins = re.findall(r"\*   y\[\d+\] = (\S+)", text)
    outs = re.findall(r"\*   u\[\d+\] = (\S+)", text)
    return get("NY"), get("NU"), get("NX"), real, ins, outs, work


def _find_name(out_dir):
    hs = [f[:-2] for f in os.listdir(out_dir) if f.endswith(".h") and os.path.exists(os.path.join(out_dir, f[:-2] + ".c"))]
    if len(hs) != 1:
        raise ValueError(f"{out_dir} holds {len(hs)} exports ({hs}); pass name=")
    return hs[0]


class CController:
    """An exported controller built and loaded through ctypes (from :func:`load_c`).

    Attributes
    ----------
    ny, nu, nx : int
        Inputs, outputs and states of the step.
    input_labels, output_labels : list of str
        The header's input and output order.
    precision : {"double", "float"}
    params_bytes, state_bytes : int
        ``sizeof`` of the parameter and state structs.
    work_bytes : int
        Bytes of the state struct that are per-step work buffers (e.g. the Mamdani candidates).
    """

    def __init__(self, lib, name, info, lib_path):
        self._lib, self.name, self.path = lib, name, lib_path
        self.ny, self.nu, self.nx, self.precision, self.input_labels, self.output_labels, self.work_bytes = info
        lib.sc_glue_params_size.restype = ctypes.c_size_t
        lib.sc_glue_state_size.restype = ctypes.c_size_t
        self.params_bytes = int(lib.sc_glue_params_size())
        self.state_bytes = int(lib.sc_glue_state_size())
        self._p = ctypes.create_string_buffer(self.params_bytes)
        self._s = ctypes.create_string_buffer(self.state_bytes)
        self._init = getattr(lib, f"{name}_init")
        self._step = getattr(lib, f"{name}_step")
        dp = ctypes.POINTER(ctypes.c_double)
        self._step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, dp, dp]
        lib.sc_glue_run.argtypes = [ctypes.c_void_p, ctypes.c_void_p, dp, dp, ctypes.c_long]
        lib.sc_glue_time.argtypes = [ctypes.c_void_p, ctypes.c_void_p, dp, dp, ctypes.c_long, ctypes.c_long]
        lib.sc_glue_time.restype = ctypes.c_double
        lib.sc_glue_set_x.argtypes = lib.sc_glue_get_x.argtypes = [ctypes.c_void_p, dp]
        self._y = np.zeros(self.ny)
        self._u = np.zeros(self.nu)
        self.reset()

    def reset(self, x=None):
        """``name_init``: the exported gains and initial state; ``x`` (``(nx,)``) replaces the state."""
        self._init(self._p, self._s)
        if x is not None:
            x = np.ascontiguousarray(x, float)
            if x.shape != (self.nx,):
                raise ValueError(f"x must have shape ({self.nx},), got {x.shape}")
            self._lib.sc_glue_set_x(self._s, x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))

    @property
    def x(self):
        """The controller's states now (a copy)."""
        out = np.zeros(self.nx)
        self._lib.sc_glue_get_x(self._s, out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
        return out

    def step(self, y):
        """One sample: ``u = name_step(y)`` (``y`` in :attr:`input_labels` order)."""
        y = np.ascontiguousarray(y, float)
        if y.shape != (self.ny,):
            raise ValueError(f"y must have shape ({self.ny},) in the order {self.input_labels}, got {y.shape}")
        u = np.zeros(self.nu)
        dp = ctypes.POINTER(ctypes.c_double)
        self._step(self._p, self._s, y.ctypes.data_as(dp), u.ctypes.data_as(dp))
        return u

    def run(self, Y):
        """Step through the rows of ``Y`` (``(n, ny)``) inside C; returns ``U`` (``(n, nu)``)."""
        Y = np.ascontiguousarray(Y, float)
        if Y.ndim != 2 or Y.shape[1] != self.ny:
            raise ValueError(f"Y must have shape (n, {self.ny}), got {Y.shape}")
        U = np.zeros((Y.shape[0], self.nu))
        dp = ctypes.POINTER(ctypes.c_double)
        self._lib.sc_glue_run(self._p, self._s, Y.ctypes.data_as(dp), U.ctypes.data_as(dp), Y.shape[0])
        return U

    def time_per_step(self, Y, reps=10):
        """Seconds per step measured in C over ``reps`` passes through the inputs ``Y`` (state advances)."""
        Y = np.ascontiguousarray(Y, float)
        U = np.zeros((Y.shape[0], self.nu))
        dp = ctypes.POINTER(ctypes.c_double)
        s = self._lib.sc_glue_time(self._p, self._s, Y.ctypes.data_as(dp), U.ctypes.data_as(dp), Y.shape[0],
                                   int(reps))
        return s / (Y.shape[0] * int(reps))


def _build_dir(out_dir, key):
    d = os.path.join(out_dir, "_build", key)
    os.makedirs(d, exist_ok=True)
    return d


def load_c(out_dir, name=None):
    """Build an export of :func:`export_c` with the system C compiler and load it (ctypes).

    Returns
    -------
    CController
        ``reset()``, ``step(y) -> u``, ``run(Y) -> U``.

    Raises
    ------
    CompilerNotFound
        No C compiler on this machine.
    """
    out_dir = os.fspath(out_dir)
    name = _check_name(name) if name is not None else _find_name(out_dir)
    info = _header_info(out_dir, name)
    src = os.path.join(out_dir, f"{name}.c")
    with open(src, "rb") as f:
        text = f.read() + _GLUE.encode()
    key = hashlib.sha1(text).hexdigest()[:16]
    d = _build_dir(out_dir, key)
    glue = os.path.join(d, "glue.c")
    with open(glue, "w") as f:
        f.write(_GLUE.format(name=name, NP=name.upper()))
    lib_path = os.path.join(d, f"lib{name}.so")
    if not os.path.exists(lib_path):
        tmp = lib_path + f".{os.getpid()}.tmp"
        _build([src, glue], tmp, extra=[f"-I{out_dir}", "-D_POSIX_C_SOURCE=199309L"])
        os.replace(tmp, lib_path)
    return CController(ctypes.CDLL(lib_path), name, info, lib_path)


# ---------------------------------------------------------------- whole loops in C

class CLoop:
    """A sampled loop's step in C (N scenarios): ``run_block`` as :class:`~spherectl.sim.compiled.CompiledLoop`.

    Build with :func:`c_loop`; ``simulate(loop, T, method="c")`` and ``run_batch(..., method="c")``
    use it through the engine.
    """

    def __init__(self, fused, spec, qdot_max, cos_margin, lib_path, gen):
        self.fused, self.spec, self.n = fused, spec, spec.n
        self.qdot_max, self.cos_margin = float(qdot_max), float(cos_margin)
        self._gen = gen
        self._lib = ctypes.CDLL(lib_path)
        self._run = getattr(self._lib, f"{gen.name}_run")
        self._run.restype = ctypes.c_int
        self._vals = {}

    @property
    def nx(self):
        return self.spec.nx

    @property
    def ny(self):
        return self.spec.ny

    def _values(self, N):
        if N not in self._vals:
            if N == self.spec.n:
                vals = self._gen.values
            elif self.spec.n == 1:
                vals = [np.ascontiguousarray(np.broadcast_to(v, (N,) + v.shape[1:])) if kind == "batched" else v
                        for v, kind in zip(self._gen.values, self._gen.kinds)]
            else:
                raise ValueError(f"x has {N} rows but the loop's kernels are stacked over {self.spec.n} scenarios")
            arr = (ctypes.c_void_p * max(len(vals), 1))(*[v.ctypes.data for v in vals])
            self._vals = {N: (vals, arr)}
        return self._vals[N][1]

    def run_block(self, t_block, x, out_cols, *, last=False, states=None):
        """As :meth:`spherectl.sim.compiled.CompiledLoop.run_block`, in C."""
        tb = np.ascontiguousarray(t_block, dtype=float)
        if not isinstance(x, np.ndarray) or x.dtype != np.float64 or not x.flags.c_contiguous or x.ndim != 2:
            raise TypeError("x must be a C-contiguous float64 array of shape (N, nx) (it is updated in place)")
        if x.shape[1] != self.nx:
            raise ValueError(f"x must have {self.nx} columns (the loop's states), got shape {x.shape}")
        cols = np.ascontiguousarray(out_cols, dtype=np.int64)
        if cols.ndim != 1 or (cols.size and (cols.min() < 0 or cols.max() >= self.ny)):
            raise ValueError(f"out_cols must be a 1-D array of indices in [0, {self.ny}), got {out_cols!r}")
        N, nb = x.shape[0], tb.size
        P = self._values(N)
        Yrec = np.empty((N, nb, cols.size))
        rx = states is not None
        Xrec = states if rx else np.empty((N, nb, 0))
        if rx and (Xrec.dtype != np.float64 or not Xrec.flags.c_contiguous or Xrec.shape != (N, nb, self.nx)):
            raise ValueError(f"states must be a C-contiguous float64 array of shape {(N, nb, self.nx)}")
        code = np.zeros(N, np.int8)
        kfail = np.full(N, -1, np.int64)
        if nb:
            c = ctypes.c_void_p
            self._run(ctypes.c_int64(0), ctypes.c_int64(N), ctypes.c_int64(nb), c(tb.ctypes.data), c(x.ctypes.data),
                      ctypes.c_int64(cols.size), c(cols.ctypes.data), ctypes.c_int(bool(last)), c(Yrec.ctypes.data),
                      ctypes.c_int(rx), c(Xrec.ctypes.data), c(code.ctypes.data), c(kfail.ctypes.data),
                      ctypes.c_double(self.qdot_max), ctypes.c_double(self.cos_margin), P)
        return Yrec, code, kfail

    def output_columns(self):
        fl = self.fused
        return None if fl.output_matrix is not None else np.asarray(fl.output_cols, np.int64)


def _c_cache_dir():
    from ..sim.compiled.codegen import cache_dir

    d = os.path.join(cache_dir(), "c")
    os.makedirs(d, exist_ok=True)
    return d


def c_loop(fused, *, qdot_max=None, cos_margin=None):
    """The loop's step in C (:class:`CLoop`), generated from its spec, built and cached by source hash.

    ``qdot_max``, ``cos_margin``: health-limit overrides; None: the blocks' own (the plant's fields).

    Raises
    ------
    CompilerNotFound
        No C compiler.
    CodegenError, NotCompilable
        A block without a C implementation / a loop that cannot be compiled (continuous, ...).
    """
    from ..sim.compiled.loop import _fused, _infer_n
    from ..sim.compiled.spec import loop_spec

    _compiler()
    fl = _fused(fused)
    if qdot_max is None or cos_margin is None:
        own = fl.health_limits()
        if own is None:
            raise CodegenError("the blocks hold different health limits (qdot_max, cos_margin); the C step "
                               "checks one pair: pass qdot_max= and cos_margin=")
        qdot_max = own[0] if qdot_max is None else qdot_max
        cos_margin = own[1] if cos_margin is None else cos_margin
    spec = loop_spec(fl, _infer_n(fl))
    gen = LoopC(spec, fl)
    src = gen.source()
    key = hashlib.sha1((src + " ".join(CFLAGS)).encode()).hexdigest()[:20]
    d = _c_cache_dir()
    lib_path = os.path.join(d, f"spherectl_loop_{key}.so")
    if not os.path.exists(lib_path):
        cfile = os.path.join(d, f"spherectl_loop_{key}.c")
        with open(cfile, "w") as f:
            f.write(src)
        tmp = lib_path + f".{os.getpid()}.tmp"
        _build([cfile], tmp)
        os.replace(tmp, lib_path)
    return CLoop(fl, spec, qdot_max, cos_margin, lib_path, gen)


# ---------------------------------------------------------------- reports

def _math_calls(obj_path):
    """Maths-library functions an object file calls (its undefined symbols from libm)."""
    nm = shutil.which("nm")
    if nm is None:
        return None
    r = subprocess.run([nm, "-u", obj_path], capture_output=True, text=True, check=False)
    libm = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log", "pow",
            "sqrt", "floor", "ceil", "fabs", "fmod", "hypot", "exp2", "log2", "log10", "expm1", "log1p", "cbrt",
            "sincos"}  # gcc fuses sin(a), cos(a) of one angle into sincos
    libm |= {f + "f" for f in set(libm)}
    out = set()
    for line in r.stdout.split():
        s = line.split("@")[0].lstrip("_")
        if s in libm:
            out.add(s)
    return sorted(out)


_DRIVER = """/* spherectl: step the export through inputs read from a file (instruction counting; not part of the export) */
#include <stdio.h>
#include "{name}.h"
int main(int argc, char **argv)
{{
    static {name}_params p;
    static {name}_state s;
    double y[{NP}_NY], u[{NP}_NU];
    long n = 0, k;
    FILE *f = fopen(argv[1], "rb");
    (void)argc;
    {name}_init(&p, &s);
    if (!f) return 2;
    if (fread(&n, sizeof n, 1, f) != 1) return 3;
    for (k = 0; k < n; k++) {{
        if (fread(y, sizeof(double), {NP}_NY, f) != {NP}_NY) return 4;
        if (argc < 3) {name}_step(&p, &s, y, u);
    }}
    fclose(f);
    return 0;
}}
"""


def _instructions(out_dir, name, Y):
    """Mean instructions per step (callgrind) over the inputs ``Y``, or None without valgrind."""
    vg = shutil.which("valgrind")
    if vg is None:
        return None
    cc = _compiler()
    d = tempfile.mkdtemp(prefix="spherectl-ir-")
    drv = os.path.join(d, "driver.c")
    with open(drv, "w") as f:
        f.write(_DRIVER.format(name=name, NP=name.upper()))
    exe = os.path.join(d, "driver")
    r = subprocess.run([cc, *CFLAGS, f"-I{out_dir}", drv, os.path.join(out_dir, f"{name}.c"), "-o", exe, "-lm"],
                       capture_output=True, text=True, check=False)
    if r.returncode:
        raise CodegenError(f"driver build failed:\n{r.stderr[-2000:]}")
    data = os.path.join(d, "y.bin")
    with open(data, "wb") as f:
        f.write(np.int64(Y.shape[0]).tobytes() + np.ascontiguousarray(Y, float).tobytes())

    def count(*extra):
        out = os.path.join(d, "cg.out")
        r = subprocess.run([vg, "--tool=callgrind", f"--callgrind-out-file={out}", exe, data, *extra],
                           capture_output=True, text=True, check=False)
        m = re.search(r"refs:\s+([\d,]+)", r.stderr)
        return int(m.group(1).replace(",", "")) if m and r.returncode == 0 else None

    full, base = count(), count("nostep")  # the difference: the steps alone
    shutil.rmtree(d, ignore_errors=True)
    return None if full is None or base is None else (full - base) / Y.shape[0]


def firmware_report(out_dir, name=None, *, Y=None, reps=20, count_instructions=True):
    """What a firmware engineer asks first about an export: memory, time per step, maths calls.

    Parameters
    ----------
    out_dir : str
        Directory of an :func:`export_c` controller.
    Y : ndarray (n, ny), optional
        Inputs to time the step on (default: 1000 steps of zeros); e.g. recorded from a Python run.
    count_instructions : bool
        Also count the instructions per step with valgrind's callgrind (repeatable under load;
        ``None`` in the report without valgrind).

    Returns
    -------
    dict
        ``params_bytes``, ``state_bytes`` (``sizeof`` of the structs), ``work_bytes`` (the part of the
        state that is per-step work buffers), ``ns_per_step`` (measured in C
        on this machine; a microcontroller is slower), ``math_functions`` (libm symbols the object
        calls; ``sincos`` where the compiler fused ``sin`` and ``cos`` of one angle), ``precision``,
        ``instructions_per_step`` (callgrind, mean over ``Y``), ``text`` (a short printable report).
    """
    out_dir = os.fspath(out_dir)
    name = name or _find_name(out_dir)
    h = load_c(out_dir, name)
    obj = compile_check(os.path.join(out_dir, f"{name}.c"), include_dir=out_dir)
    calls = _math_calls(obj)
    Y = np.zeros((1000, h.ny)) if Y is None else np.asarray(Y, float)
    h.reset()
    t = h.time_per_step(Y, reps=reps)
    h.reset()
    ir = _instructions(out_dir, name, Y) if count_instructions else None
    rep = {"name": name, "precision": h.precision, "params_bytes": h.params_bytes, "state_bytes": h.state_bytes,
           "work_bytes": h.work_bytes, "instructions_per_step": ir,
           "ns_per_step": t * 1e9, "math_functions": calls, "inputs": h.input_labels, "outputs": h.output_labels}
    rep["text"] = (f"{name} ({h.precision}): params {h.params_bytes} B, state {h.state_bytes} B "
                   f"(of which work buffers {h.work_bytes} B), "
                   f"{t * 1e9:.0f} ns/step measured here"
                   + (f", {ir:.0f} instructions/step (callgrind)" if ir is not None else "")
                   + f", libm: {', '.join(calls or []) or 'none'}")
    return rep


def float_error(ctrl, Y, *, dt=None, fis="exact", out_dir=None):
    """Error of the ``precision="float"`` export against the double one along the inputs ``Y``.

    Both exports step through the same inputs (e.g. recorded from a Python run).

    Returns
    -------
    dict
        ``abs`` (``(n, nu)`` of ``|u_float - u_double|``), ``max_abs``, ``max_rel`` (over the run, relative
        to the largest ``|u_double|`` of each output) and ``u_double``.
    """
    out_dir = out_dir or tempfile.mkdtemp(prefix="spherectl-float-")
    ed = os.path.join(out_dir, "double")
    ef = os.path.join(out_dir, "float")
    export_c(ctrl, ed, dt=dt, name="ctrl_d", precision="double", fis=fis)
    export_c(ctrl, ef, dt=dt, name="ctrl_f", precision="float", fis=fis)
    ud = load_c(ed, "ctrl_d").run(Y)
    uf = load_c(ef, "ctrl_f").run(Y)
    err = np.abs(uf - ud)
    scale = np.maximum(np.max(np.abs(ud), axis=0), np.finfo(float).tiny)
    return {"abs": err, "max_abs": float(err.max()) if err.size else 0.0,
            "max_rel": float((err / scale).max()) if err.size else 0.0, "u_double": ud, "u_float": uf}

