"""Elementwise block laws: the checked, parsed form and the numba source generated from it.

A kernel's ``law_output`` / ``law_update`` / ``law_deriv`` (see
:class:`spherectl.blocks.Kernel` and the guide page on writing a block) is a
plain Python function written *per axis* in a small subset of NumPy that
NumPy, numba and C all accept:

* local assignments ``a = expr`` and one final ``return expr`` or
  ``return (e1, e2, ...)``;
* numbers, names (its arguments and earlier locals), ``+ - * / **``, unary ``-``;
* calls to ``np.<fn>`` for ``fn`` in :data:`FUNCTIONS`; comparisons
  (``< <= > >= == !=``) only as the first argument of ``np.where``.

NumPy runs the function itself, vectorised (its arguments are whole ``(..., 3)``
arrays). :func:`parse_law` checks the body and returns a :class:`Law` (the
argument names, the assignments and the returned expressions as ``ast`` nodes);
:func:`numba_source` writes the one-row numba twin of a kernel from the
kernel's ports and its laws. Issue 23's C emitter reads the same :class:`Law`.

NumPy's semantics are the reference: ``np.sign(nan)`` is NaN and
``np.sign(0)`` is 0; ``np.minimum``/``np.maximum``/``np.clip`` propagate NaN.
The generated numba helpers keep them.
"""
from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import textwrap

__all__ = ["FUNCTIONS", "Law", "LawError", "parse_law", "numba_source"]

#: ``np.<fn>`` a law may call.
FUNCTIONS = ("sign", "abs", "sqrt", "tanh", "exp", "log", "sin", "cos", "minimum", "maximum", "where", "clip")

_HELPER_OK: dict = {}  # law name -> names of other law functions it may call (set by parse_law)
_NARGS = {"minimum": 2, "maximum": 2, "where": 3, "clip": 3}
_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
_CMPOPS = (ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq)


class LawError(TypeError):
    """A law function uses something outside the allowed subset (the message names the law and the construct)."""


@dataclasses.dataclass(frozen=True)
class Law:
    """A checked elementwise law.

    Attributes
    ----------
    name : str
        The function's name (for messages).
    args : tuple of str
        Argument names, bound by name to ports, fields, derived values and ``t``.
    assigns : tuple of (str, ast.expr)
        Local assignments in order.
    returns : tuple of ast.expr
        The returned expressions (one per output / state port, in port order).
    """

    name: str
    args: tuple
    assigns: tuple
    returns: tuple


def _check_expr(node, law, names):
    """Refuse anything outside the subset in ``node`` (``names``: the names defined so far)."""
    def bad(what):
        raise LawError(f"law {law}: {what} is not allowed in a law (line {getattr(node, 'lineno', '?')}); "
                       f"use numbers, names, + - * / **, unary -, np.{{{', '.join(FUNCTIONS)}}} "
                       "and comparisons only as np.where's condition")

    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            bad(f"the constant {node.value!r}")
    elif isinstance(node, ast.Name):
        if node.id not in names:
            bad(f"the name {node.id!r} (not an argument or an earlier local)")
    elif isinstance(node, ast.BinOp):
        if not isinstance(node.op, _BINOPS):
            bad(f"the operator {type(node.op).__name__}")
        _check_expr(node.left, law, names)
        _check_expr(node.right, law, names)
    elif isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, (ast.USub, ast.UAdd)):
            bad(f"the operator {type(node.op).__name__}")
        _check_expr(node.operand, law, names)
    elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        if node.func.id not in _HELPER_OK.get(law, ()) or node.keywords:
            bad(f"the call {node.func.id}(...) (only np.<fn> and other laws of the same module)")
        for a in node.args:
            _check_expr(a, law, names)
    elif isinstance(node, ast.Call):
        f = node.func
        if not (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "np"
                and f.attr in FUNCTIONS):
            bad(f"the call {ast.unparse(f)}")
        if node.keywords:
            bad(f"keyword arguments to np.{f.attr}")
        n = _NARGS.get(f.attr, 1)
        if len(node.args) != n:
            bad(f"np.{f.attr} with {len(node.args)} argument(s) (it takes {n})")
        for j, a in enumerate(node.args):
            if f.attr == "where" and j == 0:
                if not (isinstance(a, ast.Compare) and len(a.ops) == 1 and isinstance(a.ops[0], _CMPOPS)):
                    bad("a condition of np.where that is not one comparison")
                _check_expr(a.left, law, names)
                _check_expr(a.comparators[0], law, names)
            else:
                _check_expr(a, law, names)
    else:
        bad(type(node).__name__)


@functools.lru_cache(maxsize=None)
def _parse_source(src, name):
    tree = ast.parse(textwrap.dedent(src))
    fns = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    if len(fns) != 1:
        raise LawError(f"law {name}: expected one function definition")
    fn = fns[0]
    a = fn.args
    if a.vararg or a.kwarg or a.kwonlyargs or a.posonlyargs or a.defaults:
        raise LawError(f"law {fn.name}: only plain positional arguments without defaults are allowed")
    args = tuple(x.arg for x in a.args)
    names = set(args)
    assigns, returns = [], None
    body = [s for s in fn.body if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant)
                                       and isinstance(s.value.value, str))]  # docstring
    for j, st in enumerate(body):
        if isinstance(st, ast.Assign) and len(st.targets) == 1 and isinstance(st.targets[0], ast.Name):
            _check_expr(st.value, fn.name, names)
            assigns.append((st.targets[0].id, st.value))
            names.add(st.targets[0].id)
        elif isinstance(st, ast.Return) and j == len(body) - 1 and st.value is not None:
            vals = st.value.elts if isinstance(st.value, ast.Tuple) else [st.value]
            for v in vals:
                _check_expr(v, fn.name, names)
            returns = tuple(vals)
        else:
            raise LawError(f"law {fn.name}: statement {type(st).__name__} on line {st.lineno} is not allowed "
                           "(only 'name = expr' assignments and one final return)")
    if returns is None:
        raise LawError(f"law {fn.name}: it must end with a return")
    return Law(fn.name, args, tuple(assigns), returns)


def parse_law(fn):
    """The checked :class:`Law` of a law function, with calls to other law functions inlined.

    A law may call another law function of its module by name (``lowpass_next(x, e, a)``);
    NumPy runs the call, and the parsed form inlines it (fresh local names), so
    the generated twins see only the subset.

    Raises
    ------
    LawError
        If the body uses anything outside the subset (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> def law(S, k1, Kv):
    ...     return k1 * np.sqrt(np.abs(S)) * np.sign(S) + Kv * S
    >>> parse_law(law).args
    ('S', 'k1', 'Kv')
    >>> def bad(S):
    ...     return S if S > 0 else 0.0
    >>> parse_law(bad)
    Traceback (most recent call last):
    ...
    spherectl._law.LawError: law bad: IfExp is not allowed in a law (line 2); use numbers, names, + - * / **, \
unary -, np.{sign, abs, sqrt, tanh, exp, log, sin, cos, minimum, maximum, where, clip} and comparisons only as \
np.where's condition
    """
    if isinstance(fn, str):
        return _parse_source(fn, "<source>")
    fn = getattr(fn, "__func__", fn)
    src = getattr(fn, "__law_source__", None) or inspect.getsource(fn)
    name = getattr(fn, "__name__", "<law>")
    glb = getattr(fn, "__globals__", {})
    called = {n.func.id for n in ast.walk(ast.parse(textwrap.dedent(src)))
              if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    helpers = {c: glb[c] for c in called if callable(glb.get(c)) and not isinstance(glb.get(c), type)}
    _HELPER_OK[name] = tuple(helpers)
    law = _parse_source(src, name)
    if not helpers:
        return law
    sub = {c: parse_law(h) for c, h in helpers.items()}
    return _inline(law, sub)


class _Rename(ast.NodeTransformer):
    def __init__(self, mapping):
        self.mapping = mapping

    def visit_Name(self, node):
        return ast.copy_location(ast.Name(id=self.mapping.get(node.id, node.id), ctx=node.ctx), node)


def _inline(law, sub):
    """``law`` with calls to the helper laws ``sub`` replaced by their (renamed) bodies."""
    assigns, count = [], [0]

    class Expand(ast.NodeTransformer):
        def visit_Call(self, node):
            self.generic_visit(node)
            if not isinstance(node.func, ast.Name):
                return node
            h = sub[node.func.id]
            if len(h.returns) != 1 or len(node.args) != len(h.args):
                raise LawError(f"law {law.name}: {h.name} must take {len(h.args)} argument(s) and return one value")
            count[0] += 1
            pre = f"_{h.name}{count[0]}_"
            mapping = {a: pre + a for a in h.args}
            for a, v in zip(h.args, node.args):
                assigns.append((mapping[a], v))
            for nm, _ in h.assigns:
                mapping[nm] = pre + nm
            for nm, e in h.assigns:
                assigns.append((mapping[nm], _Rename(mapping).visit(_copy(e))))
            return _Rename(mapping).visit(_copy(h.returns[0]))

    def expand(e):
        return Expand().visit(_copy(e))

    for nm, e in law.assigns:
        v = expand(e)
        assigns.append((nm, v))
    rets = tuple(expand(e) for e in law.returns)
    return Law(law.name, law.args, tuple(assigns), rets)


def _copy(node):
    return ast.parse(ast.unparse(node), mode="eval").body


# ---------------------------------------------------------------- numba

#: Scalar helpers of the generated twins (NumPy semantics for NaN and signed zero), written into each module.
_HELPERS = '''
@numba.njit(cache=True, inline="always", error_model="numpy")
def _sign(s):
    return 1.0 if s > 0 else (-1.0 if s < 0 else s * 0.0)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _minimum(a, b):
    return a + b if (a != a or b != b) else (a if a <= b else b)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _maximum(a, b):
    return a + b if (a != a or b != b) else (a if a >= b else b)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _clip(v, lo, hi):
    return _minimum(_maximum(v, lo), hi)
'''

_NB = {"sign": "_sign", "abs": "abs", "sqrt": "np.sqrt", "tanh": "np.tanh", "exp": "np.exp", "log": "np.log",
       "sin": "np.sin", "cos": "np.cos", "minimum": "_minimum", "maximum": "_maximum", "clip": "_clip"}


class _ToScalar(ast.NodeTransformer):
    """Rename law names to ``a_<name>`` and NumPy calls to scalar numba calls (``np.where`` to ``a if c else b``)."""

    def visit_Name(self, node):
        return ast.copy_location(ast.Name(id=f"a_{node.id}", ctx=node.ctx), node)

    def visit_Call(self, node):
        args = [self.visit(a) for a in node.args]
        fn = node.func.attr
        if fn == "where":
            return ast.copy_location(ast.IfExp(test=args[0], body=args[1], orelse=args[2]), node)
        return ast.copy_location(ast.Call(func=ast.Name(id=_NB[fn], ctx=ast.Load()), args=args, keywords=[]),
                                 node)


def _scalar(expr):
    return ast.unparse(_ToScalar().visit(ast.fix_missing_locations(
        ast.parse(ast.unparse(expr), mode="eval").body)))


def _body(law, binds, writes, indent="        "):
    """Per-axis loop body lines: bind the used arguments, the assignments, write the returned values."""
    lines = []
    for a in law.args:
        lines.append(f"{indent}a_{a} = {binds[a]}")
    for name, expr in law.assigns:
        lines.append(f"{indent}a_{name} = {_scalar(expr)}")
    if len(law.returns) != len(writes):
        raise LawError(f"law {law.name} returns {len(law.returns)} value(s) for {len(writes)} port(s)")
    for j, (expr, target) in enumerate(zip(law.returns, writes)):
        lines.append(f"{indent}r{j} = {_scalar(expr)}")
    for j, target in enumerate(writes):
        lines.append(f"{indent}{target} = r{j}")
    return lines


def numba_source(inputs, states, outputs, params, axis, output_law, update_law=None):
    """Source of a module with the njit twin functions ``output`` (and ``update``) of an elementwise kernel.

    Parameters
    ----------
    inputs, states, outputs : sequence of (name, width)
        The kernel's ports in order (every width a multiple of 3; a law sees one axis).
    params : sequence of str
        Names of the twin's parameter arguments, in order (fields and derived values).
    axis : set of str
        Which of ``params`` are per axis (the twin receives a 1-D array and reads entry ``i``).
    output_law, update_law : Law
        ``update_law`` gives the next state (sampled blocks); None for stateless kernels.

    Returns
    -------
    str

    Examples
    --------
    >>> import numpy as np
    >>> def law(S, k):
    ...     return k * np.sign(S)
    >>> src = numba_source([("S", 3)], [], [("tau", 3)], ["k"], {"k"}, parse_law(law))
    >>> print(src.split("def output")[1].strip())
    (t, x, u, y, p_k):
        for i in range(3):
            a_S = u[0 + i]
            a_k = p_k[i]
            r0 = a_k * _sign(a_S)
            y[0 + i] = r0
    """
    def offsets(ports, arr):
        out, off = {}, 0
        for name, w in ports:
            if w != 3:
                raise LawError(f"port {name!r} has width {w}: an elementwise law needs ports of width 3")
            out[name] = f"{arr}[{off} + i]"
            off += w
        return out

    binds = {"t": "t"}
    binds.update(offsets(inputs, "u"))
    binds.update(offsets(states, "x"))
    for p in params:
        binds[p] = f"p_{p}[i]" if p in axis else f"p_{p}"

    def need(law):
        missing = [a for a in law.args if a not in binds]
        if missing:
            raise LawError(f"law {law.name}: argument(s) {missing} are neither ports, fields nor 't'")

    sig = "".join(f", p_{p}" for p in params)
    L = ["# generated by spherectl._law from an elementwise block law -- do not edit",
         "import numpy as np", "import numba", _HELPERS, ""]
    need(output_law)
    outs = list(offsets(outputs, "y").values())
    L += ['@numba.njit(cache=True, error_model="numpy")', f"def output(t, x, u, y{sig}):", "    for i in range(3):"]
    L += _body(output_law, binds, outs)
    if update_law is not None:
        need(update_law)
        xs = [v.replace("x[", "xn[") for v in offsets(states, "x").values()]
        L += ["", "", '@numba.njit(cache=True, error_model="numpy")', f"def update(t, x, u, xn{sig}):",
              "    for i in range(3):"]
        L += _body(update_law, binds, xs)
        L += ["    return False"]
    return "\n".join(L) + "\n"
