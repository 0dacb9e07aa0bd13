"""C text of a :class:`~spherectl.sim.compiled.LoopSpec`: the firmware controller step and the loop runner.

Both walk the same data as the numba step generator (:mod:`spherectl.sim.compiled.codegen`): blocks
in evaluation order, their input gathers from the output vector ``Y``, one call per block output and
per stateful block update, each block's parameters in its twin's order. Block C functions come from
the package's C sources (:mod:`._sources`) or, for kernels that declare an elementwise law, from the
law AST (:mod:`.emit`).
"""
from __future__ import annotations

import math

import numpy as np

from . import _sources
from .emit import law_functions

_VIEW = {("f", False): "sc_arr", ("f", True): "sc_buf", ("i", False): "sc_iarr", ("i", True): "sc_ibuf",
         ("u", False): "sc_uarr", ("b", False): "sc_barr"}
_SCAL = {"f": "sc_real", "i": "int64_t", "u": "uint64_t", "b": "int"}
_ELEM = {"f": "sc_real", "i": "int64_t", "u": "uint64_t", "b": "unsigned char"}
_NP = {"f": np.float64, "i": np.int64, "u": np.uint64, "b": np.uint8}


class CodegenError(TypeError):
    """A block cannot be written in C (no C implementation of its twin, an unsupported parameter)."""


def _letter(dtype_str):
    return {"<f8": "f", "<i8": "i", "<u8": "u", "|b1": "b"}[dtype_str]


class Arg:
    """One parameter of a block function: where it lives and how it is passed."""

    def __init__(self, name, kind, letter, shape, value):
        self.name, self.kind, self.letter, self.shape, self.value = name, kind, letter, tuple(shape), value

    @property
    def size(self):
        return int(np.prod(self.shape)) if self.shape else 1

    def dims(self):
        if len(self.shape) == 1:
            return self.shape[0], 1
        if len(self.shape) == 2:
            return self.shape
        raise CodegenError(f"parameter {self.name}: arrays of {len(self.shape)} dimensions are not supported")

    def decl(self, member):
        """Struct member declaration."""
        if not self.shape:
            return f"{_SCAL[self.letter]} {member};"
        return f"{_ELEM[self.letter]} {member}[{max(self.size, 1)}];"

    def shape_note(self):
        """``"14 x 17: "`` for a 2-D table (stored flat, row-major), else empty."""
        return f"{self.shape[0]} x {self.shape[1]}: " if len(self.shape) == 2 else ""

    def view(self, ptr):
        """The C argument expression for a pointer ``ptr`` to the data (arrays) or the value (scalars)."""
        if not self.shape:
            return ptr
        n0, n1 = self.dims()
        return f"({_VIEW[(self.letter, self.kind == 'scratch')]}){{{ptr}, {n0}, {n1}}}"


class Block:
    """A block of the spec with its C function names and arguments."""

    def __init__(self, spec, fused, b):
        blk = spec.blocks[b]
        self.b, self.blk, self.name = b, blk, blk.name
        self.kernel = fused.kernels[b]
        self.extra_src = ""
        law = law_functions(self.kernel, blk)
        if law is not None:  # a declared kernel: C from its laws, called with the twin's parameters
            self.out_fn, self.upd_fn, names, _, self.extra_src = law
            self.files, self.check_fn = (), None
        else:
            found = _sources.c_function(blk.output)
            if found is None:
                raise CodegenError(f"block {blk.name!r} ({blk.kernel.rsplit('.', 1)[-1]}): no C implementation of "
                                   f"its compiled step {blk.output}")
            self.out_fn, self.files = found
            if blk.update and _sources.c_function(blk.update) is None:
                raise CodegenError(f"block {blk.name!r}: no C implementation of {blk.update}")
            self.upd_fn = _sources.c_function(blk.update)[0] if blk.update else None
            self.check_fn = _sources.c_function(blk.check)[0] if blk.check else None
            names = _sources.parameter_names(self.out_fn, self.files)
        if len(names) != len(blk.params):
            raise CodegenError(f"block {blk.name!r}: C function {self.out_fn} takes {len(names)} parameters, "
                               f"the twin {len(blk.params)}")
        self.args = []
        for nm, (kind, dts, nd, row), v in zip(names, blk.params, spec.values[b]):
            if row != "item":
                raise CodegenError(f"block {blk.name!r}: row-slice parameters are not supported")
            if kind == "scratch":
                shape, dtype = v
                self.args.append(Arg(nm, kind, _letter(np.dtype(dtype).str), shape, None))
            else:
                a = np.asarray(v)
                lead = _sources.C_LEADING.get((self.out_fn, nm))
                if lead is not None and kind == "static" and a.ndim == 1:
                    a = a[:lead]  # the C function reads only these (see _sources.C_LEADING)
                self.args.append(Arg(nm, kind, _letter(dts), a.shape if kind == "static" else a.shape[1:], a))
        self.matrix = spec.values[b][-1] if blk.gather[0] == "matrix" else None

    def row_value(self, arg, r):
        """Value of ``arg`` for scenario ``r`` (batched) or the table (static)."""
        return arg.value if arg.kind == "static" else arg.value[r]


def _lit(v, letter):
    if letter == "f":
        v = float(v)
        if math.isnan(v):
            return "NAN"
        if math.isinf(v):
            return "INFINITY" if v > 0 else "-INFINITY"
        s = repr(v)
        return s if ("e" in s or "." in s or "n" in s) else s + ".0"
    if letter == "u":
        return f"UINT64_C({int(v)})"
    if letter == "i":
        return f"INT64_C({int(v)})"
    return str(int(bool(v)))


def literal(value, letter):
    """C initializer of a value: a literal, or ``{...}`` for an array (flattened)."""
    a = np.asarray(value)
    if a.ndim == 0:
        return _lit(a.item(), letter)
    if a.size == 0:
        return "{0}"  # an empty table (C has no zero-size arrays): one unused element
    items = [_lit(v, letter) for v in a.ravel().tolist()]
    lines, cur = [], []
    for it in items:
        cur.append(it)
        if len(cur) == 6:
            lines.append(", ".join(cur))
            cur = []
    if cur:
        lines.append(", ".join(cur))
    return "{" + (",\n        ".join(lines)) + "}"


def constants():
    """``#define`` lines of the constants the C sources read from Python (one source of truth)."""
    from ..signals import noise
    from ..signals.disturbance import SAMPLE_EPS
    from ..motor import _twin_plant as plant

    L = [f"#define SC_Q_MAX {_lit(plant.Q_MAX, 'f')}", f"#define SC_SAMPLE_EPS {_lit(SAMPLE_EPS, 'f')}"]
    for nm in ("G", "H", "M1", "M2"):
        L.append(f"#define SC_NOISE_{nm} UINT64_C({int(getattr(noise, '_' + nm))})")
    L.append(f"#define SC_NOISE_TWO_M53 {_lit(noise._TWO_M53, 'f')}")
    return L


def sources(blocks):
    """The prelude, the constants and the blocks' C sources (each file once, in dependency order)."""
    seen, out = [], []
    for bl in blocks:
        for rel in bl.files:
            if rel not in seen:
                seen.append(rel)
                out.append(f"/* ---- spherectl/{rel} */\n" + _sources.source_text(rel))
        if bl.extra_src and bl.extra_src not in out:
            out.append(bl.extra_src)
    return (_sources.source_text("codegen/_prelude.h") + "\n" + "\n".join(constants()) + "\n\n"
            + "\n".join(out))


def input_columns(blk):
    """Columns of ``Y`` that a block reads."""
    g = blk.gather
    if g[0] == "slice":
        return list(range(g[1], g[2]))
    return list(g[1])


def gather_lines(bl, Y, ind, U, mat):
    """C lines that gather block ``bl``'s input from ``Y`` into ``U`` and the input pointer expression
    (a slice of ``Y`` needs no copy). ``mat`` is the C expression of a weighted gather's matrix."""
    g = bl.blk.gather
    if g[0] == "slice":
        return [], f"{Y} + {g[1]}"
    if g[0] == "index":
        return [f"{ind}{U}[{q}] = {Y}[{i}];" for q, i in enumerate(g[1])], U
    cols, nu = g[1], g[2]
    L = []
    for q in range(nu):
        L.append(f"{ind}acc = R(0.0);")
        for k, c in enumerate(cols):
            L.append(f"{ind}acc += {Y}[{c}] * {mat}[{k * nu + q}];")
        L.append(f"{ind}{U}[{q}] = acc;")
    return L, U


def _member(bl, arg):
    return _ident(f"{bl.name}_{arg.name}")


def _ident(s):
    import re

    s = re.sub(r"\W", "_", s)
    return s if not s[0].isdigit() else "_" + s


def y_labels(fused):
    """Label ``block.signal`` of every column of the output vector ``Y``."""
    labels = []
    for sys, ys in zip(fused.loop.syslist, fused.ys):
        labels += [f"{sys.name}.{lab}" for lab in sys.output_labels[: ys.stop - ys.start]]
    return labels


#: Header comments of the FIS tables (the FIS as data) and other named parameters.
_DOCS = {
    "IN": "FIS input terms, one row each: nk, input, breakpoints xs[K], ys[K], segment a[K+1], b[K+1], flag",
    "OUT": "FIS output sets, one row each: breakpoints, segment coefficients, sloped pieces, heights, support",
    "RUL": "FIS rules, one row each: term per input (1-based; <0 NOT; 0 any), connective (0 AND, 1 OR), "
           "consequent set, weight",
    "ST": "FIS static defuzzification candidates (breakpoints of the output sets)",
    "P": "FIS sizes and operators: n_in, terms, K, sets, Kout, S, H, rules, and, or, imp, agg, defuzz, "
         "lo, hi, default, n_static, n_sets, n_candidates",
    "a0": "lookup table axis of input 0", "a1": "lookup table axis of input 1",
    "flat": "lookup table values, row-major (input 0 major)", "uni": "axis uniformly spaced (0/1)",
    "k_e": "input scaling of e", "k_d": "input scaling of edot", "k_u": "output scaling",
    "lo": "FIS input lower bounds (clip)", "hi": "FIS input upper bounds (clip)",
    "TE": "e terms (triangles a, b, c)", "TD": "edot terms (triangles a, b, c)",
    "theta0": "initial / leakage-target consequents (3 x rules)",
}


class ControllerC:
    """The firmware step of the blocks ``ctrl`` of a spec (one scenario), as C text and layout."""

    def __init__(self, spec, fused, ctrl, *, name, dt, precision, x0):
        self.name, self.dt, self.precision = name, float(dt), precision
        self.blocks = [Block(spec, fused, b) for b in range(len(spec.blocks)) if b in ctrl]
        bmap = {bl.b: bl for bl in self.blocks}
        labels = y_labels(fused)
        owner = {}
        for b, blk in enumerate(spec.blocks):
            for c in range(*blk.ys):
                owner[c] = b
        self.in_cols = sorted({c for bl in self.blocks for c in input_columns(bl.blk) if owner[c] not in bmap})
        self.out_cols = sorted({c for b, blk in enumerate(spec.blocks) if b not in bmap
                                for c in input_columns(blk) if owner.get(c) in bmap})
        self.in_labels = [labels[c] for c in self.in_cols]
        self.out_labels = [labels[c] for c in self.out_cols]
        self.order = [b for b in spec.order if b in bmap]
        self.stateful = [b for b in spec.stateful if b in bmap]
        self.xoff, off = {}, 0
        self.state_labels = []
        state_labels = list(fused.loop.state_labels)
        for bl in self.blocks:
            self.xoff[bl.b] = off
            n = bl.blk.nx
            self.state_labels += state_labels[bl.blk.xs[0]:bl.blk.xs[1]]
            off += n
        self.nx = off
        self.ny = spec.ny
        self.x0 = np.concatenate([np.asarray(x0[bl.blk.xs[0]:bl.blk.xs[1]], float) for bl in self.blocks]) \
            if self.blocks else np.zeros(0)
        self.bmap = bmap

    # ---- layout
    def params_members(self):
        out = [("dt", "sc_real", (), self.dt, "sample time (s)")]
        for bl in self.blocks:
            for a in bl.args:
                if a.kind != "scratch":
                    doc = f"block {bl.name}" + (f": {_DOCS[a.name]}" if a.name in _DOCS else "")
                    out.append((_member(bl, a), a, a.shape, bl.row_value(a, 0), doc))
            if bl.matrix is not None:
                m = np.asarray(bl.matrix, float)
                out.append((_ident(f"{bl.name}_M"), Arg("M", "static", "f", m.shape, m), m.shape, m,
                            f"block {bl.name}: input matrix"))
        return out

    def scratch_members(self):
        return [(_member(bl, a), a) for bl in self.blocks for a in bl.args if a.kind == "scratch"]

    def work_bytes(self):
        """Bytes of the state struct's work buffers (the blocks' scratch arrays)."""
        rs = 4 if self.precision == "float" else 8
        return sum((rs if a.letter == "f" else 8) * max(a.size, 1) for _, a in self.scratch_members())

    def params_bytes(self, real_size):
        size = real_size
        for nm, a, shape, v, doc in self.params_members()[1:]:
            size += (real_size if a.letter == "f" else (1 if a.letter == "b" else 8)) * a.size
        return size

    # ---- text
    def header(self):
        N, P = self.name, self.name.upper()
        real = "float" if self.precision == "float" else "double"
        L = [f"/* {N}.h -- generated by spherectl.codegen.export_c; do not edit.",
             " *",
             f" * Controller step at dt = {self.dt!r} s in {real} precision. C99, no dynamic memory.",
             " * Usage: name_params p; name_state s; name_init(&p, &s); then every dt: name_step(&p, &s, y, u).",
             " *",
             f" * Inputs y[0..{len(self.in_cols) - 1}] (double):"]
        L += [f" *   y[{i}] = {lab}" for i, lab in enumerate(self.in_labels)]
        L += [f" * Outputs u[0..{len(self.out_cols) - 1}] (double):"]
        L += [f" *   u[{i}] = {lab}" for i, lab in enumerate(self.out_labels)]
        if self.nx:
            L += [" * States s.x (initial values set by name_init):"]
            L += [f" *   x[{i}] = {lab}" for i, lab in enumerate(self.state_labels)]
        L += [" */", f"#ifndef {P}_H", f"#define {P}_H", "", "#include <stdint.h>", "",
              f"typedef {real} {N}_real;", f"#define {P}_NY {len(self.in_cols)}", f"#define {P}_NU {len(self.out_cols)}",
              f"#define {P}_NX {self.nx}",
              f"/* bytes of {N}_state that are per-step work buffers (no value carried between steps) */",
              f"#define {P}_WORK_BYTES {self.work_bytes()}", "", "typedef struct {"]
        for nm, a, shape, v, doc in self.params_members():
            if isinstance(a, str):
                L.append(f"    {N}_real {nm};  /* {doc} */")
                continue
            d = a.decl(nm).replace("sc_real", f"{N}_real")
            L.append(f"    {d}  /* {a.shape_note()}{doc} */")
        L += [f"}} {N}_params;", "", "typedef struct {",
              f"    {N}_real x[{max(self.nx, 1)}];  /* controller states */",
              "    int64_t k;  /* steps taken (time k dt) */"]
        for nm, a in self.scratch_members():
            L.append(f"    {a.decl(nm).replace('sc_real', N + '_real')}  /* {a.shape_note()}work buffer */")
        L += [f"}} {N}_state;", "",
              "/* Fill p with the exported gains and s with the initial state. */",
              f"void {N}_init({N}_params *p, {N}_state *s);",
              f"/* One sample: read y[{P}_NY], write u[{P}_NU], advance the states. */",
              f"void {N}_step(const {N}_params *p, {N}_state *s, const double y[], double u[]);", "",
              f"#endif /* {P}_H */", ""]
        return "\n".join(L)

    def arg_expr(self, bl, a):
        if a.kind == "scratch":
            return a.view(f"s->{_member(bl, a)}")
        return a.view(f"p->{_member(bl, a)}")

    def source(self):
        N = self.name
        L = [f"/* {N}.c -- generated by spherectl.codegen.export_c; do not edit. */",
             f'#include "{N}.h"']
        if self.precision == "float":
            L.append("#define SC_FLOAT 1")
        L.append(sources(self.blocks))
        L += ["", f"static const {N}_params {N}_defaults = {{"]
        items = []
        for nm, a, shape, v, doc in self.params_members():
            letter = "f" if isinstance(a, str) else a.letter
            items.append(f"    .{nm} = {literal(v, letter)}")
        L.append(",\n".join(items))
        L += ["};", "", f"void {N}_init({N}_params *p, {N}_state *s)", "{", f"    *p = {N}_defaults;",
              "    memset(s, 0, sizeof *s);"]
        for i, v in enumerate(self.x0):
            if v != 0.0:
                L.append(f"    s->x[{i}] = {_lit(v, 'f')};")
        L += ["}", "", f"void {N}_step(const {N}_params *p, {N}_state *s, const double y[], double u[])", "{",
              f"    sc_real Y[{self.ny}], xn[{max(self.nx, 1)}];", "    sc_real acc;",
              "    double t = (double)s->k * (double)p->dt;", "    (void)acc; (void)xn;",
              "    memset(Y, 0, sizeof Y);"]
        nu = max([bl.blk.nu for bl in self.blocks if bl.blk.gather[0] != "slice"] + [1])
        L.insert(len(L) - 3, f"    sc_real U[{nu}];")
        L += [f"    Y[{c}] = (sc_real)y[{i}];" for i, c in enumerate(self.in_cols)]
        for b in self.order:
            bl = self.bmap[b]
            g, uptr = gather_lines(bl, "Y", "    ", "U", f"p->{_ident(bl.name + '_M')}")
            L += g
            args = "".join(", " + self.arg_expr(bl, a) for a in bl.args)
            L.append(f"    {bl.out_fn}(t, s->x + {self.xoff[b]}, {uptr}, Y + {bl.blk.ys[0]}{args});")
        L += [f"    u[{i}] = (double)Y[{c}];" for i, c in enumerate(self.out_cols)]
        for b in self.stateful:
            bl = self.bmap[b]
            g, uptr = gather_lines(bl, "Y", "    ", "U", f"p->{_ident(bl.name + '_M')}")
            L += g
            args = "".join(", " + self.arg_expr(bl, a) for a in bl.args)
            L.append(f"    (void){bl.upd_fn}(t, s->x + {self.xoff[b]}, {uptr}, xn + {self.xoff[b]}{args});")
        if self.nx:
            L.append("    memcpy(s->x, xn, sizeof s->x);")
        L += ["    s->k++;", "}", ""]
        return "\n".join(L)


_PTR = {"f": "const double *", "i": "const int64_t *", "u": "const uint64_t *", "b": "const unsigned char *"}


class LoopC:
    """The whole-loop runner of a spec (N scenarios, double precision): C text and its argument list."""

    def __init__(self, spec, fused, name="spherectl_loop"):
        self.spec, self.name = spec, name
        self.blocks = [Block(spec, fused, b) for b in range(len(spec.blocks))]
        self.values = []   # the arrays passed in P[], in order
        self.kinds = []    # "batched" (stacked over scenarios) or "static", per value
        self.index = {}
        for bl in self.blocks:
            for a in bl.args:
                if a.kind != "scratch":
                    self.index[(bl.b, a.name)] = len(self.values)
                    self.values.append(np.ascontiguousarray(a.value, _NP[a.letter]))
                    self.kinds.append(a.kind)
            if bl.matrix is not None:
                self.index[(bl.b, "__M")] = len(self.values)
                self.values.append(np.ascontiguousarray(bl.matrix, float))
                self.kinds.append("static")

    def arg_expr(self, bl, a):
        if a.kind == "scratch":
            return a.view(f"q{bl.b}_{a.name}")
        i = self.index[(bl.b, a.name)]
        ptr = f"(({_PTR[a.letter]})P[{i}])"
        if a.kind == "static":
            return a.view(ptr)
        if not a.shape:
            return f"{ptr}[r]"
        return a.view(f"{ptr} + r * {a.size}")

    def source(self):
        spec, N = self.spec, self.name
        NX, NY = spec.nx, spec.ny
        L = [f"/* {N}.c -- generated by spherectl.codegen (whole-loop runner); do not edit. */",
             sources(self.blocks), "",
             "/* Rows r0..r1-1 of the loop over the time points tb[0..nb-1]: the step of",
             " * spherectl.sim.compiled.codegen (checks on x_k, outputs Y_k, record, x_{k+1}). */",
             f"int {N}_run(int64_t r0, int64_t r1, int64_t nb, const double *tb, double *x, int64_t m,",
             "            const int64_t *cols, int last, double *Yrec, int rx, double *Xrec, int8_t *code,",
             "            int64_t *kfail, double qdot_max, double cos_margin, const void *const *P)", "{",
             "    int64_t r;", "    (void)P;",
             "    for (r = r0; r < r1; r++) {",
             f"        double xr[{max(NX, 1)}], xn[{max(NX, 1)}], Y[{NY}], acc;",
             "        int64_t j, i, q, jj, kf = 0;", "        int c = 0;", "        (void)acc;"]
        nu = max([bl.blk.nu for bl in self.blocks if bl.blk.gather[0] != "slice"] + [1])
        L.append(f"        double U[{nu}];")
        for bl in self.blocks:
            for a in bl.args:
                if a.kind == "scratch":
                    L.append(f"        {_ELEM[a.letter].replace('sc_real', 'double')} q{bl.b}_{a.name}[{max(a.size, 1)}];")
                    L.append(f"        memset(q{bl.b}_{a.name}, 0, sizeof q{bl.b}_{a.name});")
        L += ["        memset(Y, 0, sizeof Y);",
              f"        for (i = 0; i < {NX}; i++) xr[i] = x[r * {NX} + i];",
              "        for (j = 0; j < nb; j++) {", "            double t = tb[j];",
              "            if (rx)",
              f"                for (i = 0; i < {NX}; i++) Xrec[(r * nb + j) * {NX} + i] = xr[i];",
              f"            for (i = 0; i < {NX}; i++)", "                if (!isfinite(xr[i])) c = 1;"]
        J = "            "
        for bl in self.blocks:
            if bl.check_fn:
                L += [f"{J}if (c == 0) c = {bl.check_fn}(xr + {bl.blk.xs[0]}, qdot_max, cos_margin);"]
        L += [f"{J}if (c != 0) {{ kf = j; break; }}"]

        def mat(bl):
            return f"((const double *)P[{self.index[(bl.b, '__M')]}])" if bl.matrix is not None else ""

        for b in spec.order:
            bl = self.blocks[b]
            g, uptr = gather_lines(bl, "Y", J, "U", mat(bl))
            L += g
            args = "".join(", " + self.arg_expr(bl, a) for a in bl.args)
            L.append(f"{J}{bl.out_fn}(t, xr + {bl.blk.xs[0]}, {uptr}, Y + {bl.blk.ys[0]}{args});")
        L += [f"{J}for (i = 0; i < {NY}; i++)", f"{J}    if (!isfinite(Y[i])) c = 4;",
              f"{J}if (c != 0) {{ kf = j; break; }}",
              f"{J}for (q = 0; q < m; q++) Yrec[(r * nb + j) * m + q] = Y[cols[q]];",
              f"{J}if (j + 1 < nb || !last) {{", f"{J}    int bad = 0;"]
        for b in spec.stateful:
            bl = self.blocks[b]
            g, uptr = gather_lines(bl, "Y", J + "    ", "U", mat(bl))
            L += g
            args = "".join(", " + self.arg_expr(bl, a) for a in bl.args)
            L.append(f"{J}    if ({bl.upd_fn}(t, xr + {bl.blk.xs[0]}, {uptr}, xn + {bl.blk.xs[0]}{args})) bad = 1;")
        L += [f"{J}    if (bad) {{ c = 3; kf = j + 1; break; }}",
              f"{J}    for (i = 0; i < {NX}; i++) xr[i] = xn[i];", f"{J}}}",
              "        }",
              "        if (c != 0)",
              "            for (jj = kf; jj < nb; jj++) {",
              "                for (q = 0; q < m; q++) Yrec[(r * nb + jj) * m + q] = NAN;",
              "                if (rx)",
              f"                    for (i = 0; i < {NX}; i++) Xrec[(r * nb + jj) * {NX} + i] = NAN;",
              "            }",
              "        code[r] = (int8_t)c;", "        kfail[r] = c != 0 ? kf : -1;",
              f"        for (i = 0; i < {NX}; i++) x[r * {NX} + i] = xr[i];",
              "    }", "    return 0;", "}", ""]
        return "\n".join(L)
