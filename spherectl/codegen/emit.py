"""C from a kernel's declared elementwise law (the law subset of the kernel declarations).

A law is a static method written once, per axis ``i``: local assignments and one ``return`` of an
expression or a tuple, with numbers, ``+ - * / **``, unary ``-``, comparisons as the first argument of
``np.where``, and calls to ``np.sign, np.abs, np.sqrt, np.tanh, np.exp, np.log, np.sin, np.cos,
np.minimum, np.maximum, np.where, np.clip``. :func:`law_c` translates its AST into one C expression
per local and per returned value; NumPy's semantics are the reference (``np.sign(0) == 0``,
``np.sign(nan)`` is NaN, ``np.minimum``/``np.maximum``/``np.clip`` propagate NaN, ``x ** 2`` is ``x * x``
and ``x ** 0.5`` is ``sqrt(x)`` as NumPy's fast scalar powers).

Examples
--------
>>> import numpy as np
>>> def law(S, k1, Kv):
...     a = np.sqrt(np.abs(S))
...     return k1 * a * np.sign(S) + Kv * S
>>> print("\\n".join(law_c(law, {"S": "S", "k1": "k1", "Kv": "Kv"})[0]))
sc_real v_a = SC_SQRT(SC_FABS(S)); (void)v_a;
>>> law_c(law, {"S": "S", "k1": "k1", "Kv": "Kv"})[1]
['((k1 * v_a) * sc_sign(S)) + (Kv * S)']
"""
from __future__ import annotations

import ast
import hashlib
import re

import numpy as np

__all__ = ["ALLOWED_CALLS", "LawError", "law_c", "law_functions"]


class LawError(ValueError):
    """A law body outside the allowed subset (the message names the construct and the law)."""


_UNARY = {"sign": "sc_sign", "abs": "SC_FABS", "sqrt": "SC_SQRT", "tanh": "SC_TANH", "exp": "SC_EXP",
          "log": "SC_LOG", "sin": "SC_SIN", "cos": "SC_COS"}
_BINARY = {"minimum": "sc_npmin", "maximum": "sc_npmax"}
#: ``np.<name>`` calls a law may make.
ALLOWED_CALLS = tuple(_UNARY) + tuple(_BINARY) + ("where", "clip")
_OPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_CMP = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}


def _num(v):
    v = float(v)
    if not np.isfinite(v):
        raise LawError(f"non-finite constant {v!r}")
    return f"R({v!r})"


class _Emit:
    def __init__(self, fname, names):
        self.fname, self.names = fname, dict(names)

    def fail(self, node, what):
        raise LawError(f"law {self.fname}: {what} (line {getattr(node, 'lineno', '?')}) is outside the law subset "
                       "(local assignments, one return, numbers, + - * / **, unary -, np.where/np.clip/np.<fn> "
                       f"calls with fn in {list(ALLOWED_CALLS)})")

    def expr(self, n, cond_ok=False):
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)) and not isinstance(n.value, bool):
            return _num(n.value)
        if isinstance(n, ast.Name):
            if n.id not in self.names:
                self.fail(n, f"unknown name {n.id!r}")
            return self.names[n.id]
        if isinstance(n, ast.UnaryOp) and isinstance(n.op, (ast.USub, ast.UAdd)):
            return ("-" if isinstance(n.op, ast.USub) else "+") + "(" + self.expr(n.operand) + ")"
        if isinstance(n, ast.BinOp):
            if isinstance(n.op, ast.Pow):
                return self.power(n)
            op = _OPS.get(type(n.op))
            if op is None:
                self.fail(n, f"operator {type(n.op).__name__}")
            return f"({self.expr(n.left)} {op} {self.expr(n.right)})"
        if isinstance(n, ast.Compare):
            if not cond_ok:
                self.fail(n, "a comparison outside the first argument of np.where")
            if len(n.ops) != 1 or type(n.ops[0]) not in _CMP:
                self.fail(n, "a chained or unsupported comparison")
            return f"({self.expr(n.left)} {_CMP[type(n.ops[0])]} {self.expr(n.comparators[0])})"
        if isinstance(n, ast.Call):
            return self.call(n)
        self.fail(n, type(n).__name__)

    def power(self, n):
        b = self.expr(n.left)
        e = n.right
        neg = isinstance(e, ast.UnaryOp) and isinstance(e.op, ast.USub) and isinstance(e.operand, ast.Constant)
        if isinstance(e, ast.Constant) or neg:
            v = float(-e.operand.value if neg else e.value)
            if v == 2.0:
                return f"({b} * {b})"
            if v == 1.0:
                return f"(+{b})"
            if v == 0.5:
                return f"SC_SQRT({b})"
            if v == -1.0:
                return f"(R(1.0) / {b})"
            if v == 0.0:
                return "R(1.0)"
            return f"SC_POW({b}, {_num(v)})"
        return f"SC_POW({b}, {self.expr(e)})"

    def call(self, n):
        f = n.func
        if not (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "np"):
            self.fail(n, "a call that is not np.<fn>")
        if n.keywords:
            self.fail(n, f"keyword arguments to np.{f.attr}")
        a = n.args
        if f.attr in _UNARY and len(a) == 1:
            return f"{_UNARY[f.attr]}({self.expr(a[0])})"
        if f.attr in _BINARY and len(a) == 2:
            return f"{_BINARY[f.attr]}({self.expr(a[0])}, {self.expr(a[1])})"
        if f.attr == "where" and len(a) == 3:
            return f"({self.expr(a[0], cond_ok=True)} ? {self.expr(a[1])} : {self.expr(a[2])})"
        if f.attr == "clip" and len(a) == 3:  # np.clip(a, lo, hi) = minimum(maximum(a, lo), hi)
            return f"sc_npmin(sc_npmax({self.expr(a[0])}, {self.expr(a[1])}), {self.expr(a[2])})"
        self.fail(n, f"np.{f.attr} with {len(a)} arguments")


def law_c(fn, names):
    """Translate the law ``fn`` into C.

    Parameters
    ----------
    fn : function
        The law (a function or staticmethod), parsed by :func:`spherectl._law.parse_law` (the one
        parser of the law subset; helper-law calls inlined).
    names : dict
        ``{argument: C expression}`` for every argument of the law.

    Returns
    -------
    (locals, values) : list of str, list of str
        C declarations of the local variables (``sc_real v_<name> = ...;``, in order) and the C
        expression of each returned value.

    Raises
    ------
    spherectl._law.LawError, LawError
        A construct outside the law subset (named, with its line), an unbound argument.
    """
    from .._law import parse_law

    law = parse_law(getattr(fn, "__func__", fn))
    missing = [a for a in law.args if a not in names]
    if missing:
        raise LawError(f"law {law.name}: no binding for argument(s) {missing}")
    return law_parts_c(law.name, law.assigns, law.returns, names)


def law_parts_c(name, assigns, returns, names):
    """:func:`law_c` on a parsed law: ``assigns`` ``[(local, ast.expr)]``, ``returns`` ``[ast.expr]``
    (e.g. ``spherectl._law.parse_law(fn)``, helper calls inlined)."""
    em = _Emit(name, names)
    decls = []
    for nm, node in assigns:
        c = em.expr(node)
        em.names[nm] = f"v_{nm}"
        decls.append(f"sc_real v_{nm} = {c}; (void)v_{nm};")  # (void): inlined helper arguments may go unused
    return decls, [_strip(em.expr(e)) for e in returns]


def _strip(c):
    """Drop one pair of outer parentheses (readability of the emitted C)."""
    if c.startswith("(") and c.endswith(")"):
        depth = 0
        for k, ch in enumerate(c):
            depth += ch == "("
            depth -= ch == ")"
            if depth == 0 and k < len(c) - 1:
                return c
        return c[1:-1]
    return c


# ---------------------------------------------------------------- kernels with declared laws

def _cname(s):
    return re.sub(r"\W", "_", s)


def law_functions(kernel, blk=None):
    """C of ``kernel``'s declared laws, or None when its output/update are not laws.

    Returns ``(output_fn, update_fn or None, param_names, None, c_source)``: the C function names
    (twin signatures ``(t, x, u, y, params...)``), the generated twin's parameters (the loop passes
    the spec's values) and the C text. See :func:`_declared_law_functions`.
    """
    if callable(getattr(kernel, "is_law_kernel", None)) and kernel.is_law_kernel():
        return _declared_law_functions(kernel)
    return None


def _declared_law_functions(kernel):
    """C of a kernel declared with :func:`spherectl.blocks.param` / ``port`` and elementwise laws.

    The C functions take the generated twin's parameters (``registry.law_source``: the non-structural
    declared fields, then the derived values, those some law uses), so the loop passes them the
    spec's values as for any twin. Returns ``(output_fn, update_fn, param_names, None, c_source)``.
    """
    from .._law import parse_law
    from ..sim.compiled.registry import law_source

    cls = type(kernel)
    ins, sts, outs = kernel.ports()
    out_law = parse_law(kernel.law_function("output"))
    upd_law = parse_law(kernel.law_function("update")) if sts else None
    _, params, axis = law_source(kernel)
    tag = "@TAG@"  # replaced by a hash of the text: identical laws share one C function
    args = "".join(f", sc_arr {p}" if p in axis else f", sc_real {p}" for p in params)

    def offsets(ports):
        out, off = {}, 0
        for p in ports:
            out[p.name] = off
            off += p.size
        return out

    oi, os_, oo = offsets(ins), offsets(sts), offsets(outs)

    def bind(law):
        names = {}
        for a in law.args:
            if a in oi:
                names[a] = f"u[{oi[a]} + i]"
            elif a in os_:
                names[a] = f"x[{os_[a]} + i]"
            elif a == "t":
                names[a] = "(sc_real)t"
            elif a in params:
                names[a] = f"{a}.d[i]" if a in axis else a
            else:
                raise LawError(f"law {law.name} of {cls.__name__}: argument {a!r} is neither a port nor a parameter")
        return names

    def fn(law, kind, target, ports, offs):
        decls, vals = law_parts_c(law.name, law.assigns, law.returns, bind(law))
        if len(vals) != len(ports):
            raise LawError(f"law {law.name} of {cls.__name__} returns {len(vals)} values for {len(ports)} ports")
        widths = {p.size for p in ports} | {p.size for p in ins} | {p.size for p in sts}
        if widths - {3}:
            raise LawError(f"{cls.__name__}: ports of width {sorted(widths - {3})} (elementwise laws are per axis, width 3)")
        unused = [p for p in params if p not in law.args]
        ret = "int" if kind == "update" else "void"
        L = [f"SC_FN {ret} sc_law_{tag}_{kind}(double t, const sc_real *x, const sc_real *u, sc_real *{target}{args})",
             "{", "    int i;", "    (void)t; (void)x; (void)u;" + "".join(f" (void){p};" for p in unused),
             "    for (i = 0; i < 3; i++) {"]
        L += [f"        {d}" for d in decls]
        L += [f"        {target}[{offs[p.name]} + i] = {v};" for p, v in zip(ports, vals)]
        L += ["    }"] + (["    return 0;"] if kind == "update" else []) + ["}", ""]
        return "\n".join(L)

    src = f"/* generated by spherectl.codegen.emit from the laws of {cls.__module__}.{cls.__qualname__} */\n"
    src += fn(out_law, "output", "y", outs, oo)
    fu = None
    if upd_law is not None:
        src += fn(upd_law, "update", "xn", sts, os_)
        fu = f"sc_law_{tag}_update"
    tag = _cname(cls.__qualname__) + "_" + hashlib.sha1(src.encode()).hexdigest()[:8]
    src = src.replace("@TAG@", tag)
    return f"sc_law_{tag}_output", fu and fu.replace("@TAG@", tag), list(params), None, src
