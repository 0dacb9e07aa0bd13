"""Mamdani and Sugeno fuzzy inference systems.

Evaluation semantics (both classes)
-----------------------------------
``fis(x1, x2, ...)`` takes the inputs positionally in variable order, or by
keyword (``fis(e=..., edot=...)``), as scalars or broadcastable arrays; the
result has the broadcast shape (a python ``float`` for all-scalar input).

* NaN or inf inputs raise ``ValueError``.
* Inputs outside a variable's universe are **clipped** to it, unless the
  system was built with ``strict=True`` (or ``strict=True`` is passed to the
  call), which raises ``ValueError`` instead.
* When no rule fires (zero aggregated area / zero total weight) the output is
  ``default`` (constructor argument; ``None`` means the centre of the output
  universe, as in MATLAB), never NaN.

Immutability and backends
-------------------------
A FIS is immutable once built (assigning an attribute raises
``AttributeError``); :meth:`~MamdaniFIS.replace` builds a changed copy, so
the compiled plan and every backend always describe the same system.
``backend="auto"`` (default) asks the one backend switch of the package
(:func:`spherectl.sim.set_backend` / ``SPHERECTL_BACKEND``) *at call time*
whether to run the numba kernel; ``"numpy"`` / ``"numba"`` on the FIS (or on
one call) override it.

Exactness
---------
When every output term is piecewise linear and the aggregation is ``max``,
``sum`` or ``bounded_sum``, all defuzzifiers are exact (see ``_kernel``).
Otherwise (Gaussian/bell/sigmoid/S/Z/pi outputs or ``probor`` aggregation)
the centroid and bisector use ``scipy.integrate.quad`` (``epsabs=1e-10``,
``epsrel=1e-10``, term characteristic points as break hints; bisector by
``brentq`` to ``xtol=1e-12``), and MOM/SOM/LOM use a 20,001-point sampling of
the integration domain (accurate to one sample step).  These systems, and
systems with smooth *input* terms, run the NumPy path only; the numba kernel
covers the exact piecewise-linear systems.

MATLAB's ``evalfis`` samples the output universe at 101 points
(``NumSamplePoints``) and defuzzifies the samples; this package computes the
value of the continuous set instead (MATLAB's number converges to it as the
sampling is refined: e.g. MOM/SOM/LOM differ by at most one sample step,
``(hi - lo) / 100``).
"""
from __future__ import annotations

import html
import numbers

import numpy as np

from .. import _backend
from . import _kernel as K
from ._inputs import prepare, scalar_args
from ._validate import check_name, real, universe as _universe
from .defuzz import AggregatedSet
from .membership import Complement
from .rules import Rule, parse_rule
from .variables import LinguisticVariable, term_index

__all__ = ["MamdaniFIS", "SugenoFIS", "SugenoOutput", "Constant", "Linear"]

BACKENDS = ("auto", "numpy", "numba")

#: Largest magnitude of a Mamdani integration domain: the exact centroid sums ``y * mu * h``
#: and ``slope * h**3``, which overflow float64 for wider domains (refused with a ValueError).
MAX_OUTPUT_MAGNITUDE = 1e100


def _choice(value, table, what):
    if not isinstance(value, str):
        raise TypeError(f"{what} must be a str, got {type(value).__name__}")
    if value not in table:
        raise ValueError(f"unknown {what} {value!r} (choose from {', '.join(table)})")
    return table[value]


class _FISBase:
    """Shared machinery: inputs, rules, firing strengths, argument handling, immutability."""

    def __setattr__(self, name, value):
        if self.__dict__.get("_frozen", False):
            raise AttributeError(
                f"{type(self).__name__} is immutable: cannot set {name!r} after construction "
                f"(build a changed copy with fis.replace({name}=...))")
        object.__setattr__(self, name, value)

    def __delattr__(self, name):
        raise AttributeError(f"{type(self).__name__} is immutable: cannot delete {name!r}")

    def replace(self, **changes):
        """A new system equal to this one except for the given constructor arguments.

        Examples
        --------
        >>> from spherectl.fuzzy import paper_fis
        >>> fis = paper_fis()
        >>> fis.replace(defuzzification="mom").defuzzification, fis.defuzzification
        ('mom', 'centroid')
        """
        unknown = set(changes) - set(self._args)
        if unknown:
            raise TypeError(f"replace() got unknown argument(s) {sorted(unknown)} "
                            f"(constructor arguments: {', '.join(self._args)})")
        kw = dict(self._args)
        kw.update(changes)
        return type(self)(**kw)

    def __getstate__(self):  # the compiled-kernel cache is rebuilt on demand, not pickled
        state = dict(self.__dict__)
        state["_cache"] = {}
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def _freeze(self, args):
        self._args = args
        self._cache = {}
        self._frozen = True

    def _init_common(self, inputs, rules, and_method, or_method, default, strict, name):
        inputs = tuple(inputs)
        if not inputs:
            raise ValueError("a FIS needs at least one input variable")
        for v in inputs:
            if not isinstance(v, LinguisticVariable):
                raise TypeError(f"inputs must be LinguisticVariable, got {type(v).__name__}")
        names = [v.name for v in inputs]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate input variable names: {names}")
        if self.output.name in names:
            raise ValueError(f"output name {self.output.name!r} clashes with an input name")
        self._inputs = inputs
        self._names = names
        self._ranges = [v.universe for v in inputs]
        parsed = []
        for r in rules:
            if isinstance(r, str):
                r = parse_rule(r, inputs, self.output)
            elif isinstance(r, Rule):
                r.validate(inputs, self.output)
            else:
                raise TypeError(f"rules must be Rule or str, got {type(r).__name__}")
            parsed.append(r)
        self._rules = tuple(parsed)
        self.and_method, self.or_method = and_method, or_method
        self._and = _choice(and_method, K.AND, "and_method")
        self._or = _choice(or_method, K.OR, "or_method")
        if not isinstance(strict, bool):
            raise TypeError(f"strict must be a bool, got {type(strict).__name__}")
        self.strict = strict
        self.name = name if isinstance(name, str) else str(name)
        lo, hi = self.output_range
        self.default = 0.5 * lo + 0.5 * hi if default is None else real(default, "default")
        self._tin = K.input_tables(inputs)
        ant, conn, cons, w = K.rule_index_tables(self)
        self._ant, self._conn, self._cons, self._w = ant, conn, cons, w
        self._firing = K.FiringPlan(ant, conn, w, int(self._tin.offsets[-1]), self._and, self._or)

    # ------------------------------------------------------------------ properties
    @property
    def inputs(self) -> tuple:
        """Input :class:`LinguisticVariable` objects, in call order."""
        return self._inputs

    @property
    def rules(self) -> tuple:
        return self._rules

    @property
    def input_names(self) -> list[str]:
        return list(self._names)

    @property
    def input_ranges(self) -> list[tuple[float, float]]:
        """``[(lo, hi), ...]`` universes of the inputs (the clipping ranges)."""
        return list(self._ranges)

    @property
    def output_range(self) -> tuple[float, float]:
        """``(lo, hi)`` universe of the output."""
        return self.output.universe

    def output_terms_index(self, label):
        return self.output.index(label)

    def _consequent_index(self, clause):
        """Index of a rule's consequent in the output terms the kernels use."""
        if clause.negated:
            raise ValueError(f"negated consequent 'not {clause.term}': only Mamdani systems have complements of "
                             "output terms")
        return self.output.index(clause.term)

    # ------------------------------------------------------------------ helpers
    def _prep(self, args, kwargs, strict):
        return prepare(args, kwargs, self._names, self._ranges, self.strict if strict is None else strict)

    def firing_strengths(self, *args, strict=None, **kwargs):
        """Weighted firing strength of every rule, shape ``broadcast_shape + (n_rules,)``.

        Examples
        --------
        >>> from spherectl.fuzzy import paper_fis
        >>> w = paper_fis().firing_strengths(0.0, 0.0)
        >>> w.shape, float(w.max())
        ((49,), 1.0)
        """
        X, shape = self._prep(args, kwargs, strict)
        mu = K.fuzzify(X, self._inputs, self._tin)
        return self._firing.fire(mu).reshape(shape + (len(self._rules),))

    def compile(self, shape=None, refine: int = 4, backend=None):
        """Tabulate on a uniform grid -> :class:`~spherectl.fuzzy.lookup.LookupFIS`.

        Parameters
        ----------
        shape : tuple of int
            Grid points per input (>= 2 each), default 101 per input.
        refine : int
            ``max_error`` is measured against this exact FIS on the grid that
            splits every cell edge into ``refine`` parts (cell midpoints and
            edge midpoints for ``refine=2``); default 4.

        Examples
        --------
        >>> from spherectl.fuzzy import paper_fis
        >>> lut = paper_fis().compile((41, 61))
        >>> lut.max_error < 2.0
        True
        """
        from .lookup import LookupFIS, check_axis

        n = len(self._inputs)
        if shape is None:
            shape = (101,) * n
        shape = tuple(shape)
        if len(shape) != n or any((not isinstance(s, numbers.Integral)) or s < 2 for s in shape):
            raise ValueError(f"shape must be {n} integers >= 2, got {shape}")
        if not isinstance(refine, numbers.Integral) or refine < 1:
            raise ValueError(f"refine must be an integer >= 1, got {refine!r}")
        with np.errstate(over="ignore", invalid="ignore"):
            axes = [np.linspace(lo, hi, s) for (lo, hi), s in zip(self._ranges, shape)]
        for i, a in enumerate(axes):
            if not (np.isfinite(a).all() and np.all(a[1:] > a[:-1])):
                raise ValueError(f"axis {i} ({self._names[i]!r}): the universe [{a[0]:g}, {a[-1]:g}] cannot be "
                                 f"gridded with {len(a)} points in float64 (rescale the input)")
            check_axis(a, i, self._names[i])
        grids = np.meshgrid(*axes, indexing="ij")
        values = self(*grids, backend=backend) if isinstance(self, MamdaniFIS) else self(*grids)
        lut = LookupFIS(axes, values, self._names, self.output.name, self._ranges, self.output_range,
                        strict=self.strict, name=f"{self.name}_lookup")
        fine = [np.linspace(lo, hi, (s - 1) * refine + 1) for (lo, hi), s in zip(self._ranges, shape)]
        fg = np.meshgrid(*fine, indexing="ij")
        exact = self(*fg, backend=backend) if isinstance(self, MamdaniFIS) else self(*fg)
        lut.max_error = float(np.max(np.abs(lut(*fg) - exact)))
        return lut

    # ------------------------------------------------------------------ display
    def rule_matrix(self):
        """For a 2-input system whose rules are a full grid: list of rows of output labels."""
        if len(self._inputs) != 2:
            raise ValueError("rule_matrix needs exactly 2 inputs")
        a, b = self._inputs
        M = [[None] * len(b.labels) for _ in a.labels]
        for r in self._rules:
            if r.connective != "and" or len(r.antecedent) != 2 or any(c.negated for c in r.antecedent):
                raise ValueError("rules are not a plain 2-input grid")
            ca = {c.variable: c.term for c in r.antecedent}
            M[a.index(ca[a.name])][b.index(ca[b.name])] = r.consequent.term
        return M

    def _summary_lines(self):
        kind = type(self).__name__
        lines = [f"{kind} {self.name!r}: {len(self._inputs)} input(s), {len(self._rules)} rule(s)"]
        for v in self._inputs:
            lines.append(f"  input  {v.name} in [{v.universe[0]:g}, {v.universe[1]:g}]: {' '.join(v.labels)}")
        o = self.output
        lines.append(f"  output {o.name} in [{o.universe[0]:g}, {o.universe[1]:g}]: {' '.join(o.labels)}")
        lines.append("  " + self._operators_text())
        return lines

    def __repr__(self):
        lines = self._summary_lines()
        try:
            M = self.rule_matrix()
            a, b = self._inputs
            w = max(len(s) for s in list(b.labels) + list(a.labels) + [x or "-" for row in M for x in row])
            lines.append("  rules (" + f"{a.name} \\ {b.name}):")
            lines.append("    " + " " * w + " " + " ".join(f"{s:>{w}}" for s in b.labels))
            for la, row in zip(a.labels, M):
                lines.append("    " + f"{la:>{w}} " + " ".join(f"{(x or '-'):>{w}}" for x in row))
        except ValueError:
            lines.extend(f"  {r}" for r in self._rules[:20])
            if len(self._rules) > 20:
                lines.append(f"  ... ({len(self._rules) - 20} more)")
        return "\n".join(lines)

    def _repr_html_(self):
        e = html.escape
        out = [f"<div><b>{e(type(self).__name__)}</b> <code>{e(self.name)}</code> &mdash; {e(self._operators_text())}"]
        out.append("<table><tr><th>variable</th><th>role</th><th>universe</th><th>terms</th></tr>")
        for v in self._inputs:
            out.append(f"<tr><td>{e(v.name)}</td><td>input</td><td>[{v.universe[0]:g}, {v.universe[1]:g}]</td>"
                       f"<td>{e(', '.join(f'{lab}: {mf!r}' for lab, mf in v.terms.items()))}</td></tr>")
        o = self.output
        out.append(f"<tr><td>{e(o.name)}</td><td>output</td><td>[{o.universe[0]:g}, {o.universe[1]:g}]</td>"
                   f"<td>{e(', '.join(f'{lab}: {mf!r}' for lab, mf in o.terms.items()))}</td></tr></table>")
        try:
            M = self.rule_matrix()
            a, b = self._inputs
            out.append(f"<table><tr><th>{e(a.name)} \\ {e(b.name)}</th>"
                       + "".join(f"<th>{e(s)}</th>" for s in b.labels) + "</tr>")
            for la, row in zip(a.labels, M):
                out.append(f"<tr><th>{e(la)}</th>" + "".join(f"<td>{e(x or '-')}</td>" for x in row) + "</tr>")
            out.append("</table>")
        except ValueError:
            out.append("<ol>" + "".join(f"<li>{e(str(r))}</li>" for r in self._rules) + "</ol>")
        out.append("</div>")
        return "".join(out)


class MamdaniFIS(_FISBase):
    """Mamdani fuzzy inference system.

    Parameters
    ----------
    inputs : sequence of LinguisticVariable
    output : LinguisticVariable
    rules : sequence of Rule or str
        Text rules are parsed with :func:`~spherectl.fuzzy.rules.parse_rule`.
        May be empty (MATLAB allows it): the output is then always ``default``.
    and_method : {"min", "prod"}
    or_method : {"max", "probor"}
    implication : {"min", "prod"}
    aggregation : {"max", "sum", "bounded_sum", "probor"}
        ``sum`` is the plain (MATLAB) sum, ``bounded_sum`` is ``min(1, sum)``.
    defuzzification : {"centroid", "bisector", "mom", "som", "lom"}
        MATLAB's methods and semantics, computed on the continuous set (not
        on MATLAB's 101-point sampling): ``mom`` is the mean of the maximal
        plateaus (length-weighted; the mean of the distinct maximisers when the
        maximum is attained at isolated points only), ``som`` / ``lom`` the maximiser of
        smallest / largest magnitude ``|y|``.
    default : float, optional
        Output when no rule fires; default the centre of the output universe.
    strict : bool
        Raise instead of clipping out-of-universe inputs.
    backend : {"auto", "numpy", "numba"}
        ``auto`` uses the numba kernel when numba is importable and the system
        is exact-PWL, else NumPy.  Both give the same result to 1e-12.
    defuzz_domain : {"universe", "support"}
        Integrate the aggregated set over the output universe (MATLAB,
        scikit-fuzzy, fuzzylite semantics) or over the whole support of the
        output terms (terms may extend past the universe, e.g. end triangles
        peaking at the universe ends; PWL outputs with bounded support only).
    name : str

    Examples
    --------
    >>> from spherectl.fuzzy import LinguisticVariable, MamdaniFIS
    >>> x = LinguisticVariable.evenly_spaced("x", (0, 1), ["lo", "hi"])
    >>> y = LinguisticVariable.evenly_spaced("y", (0, 1), ["lo", "hi"], ends="shoulder")
    >>> fis = MamdaniFIS([x], y, ["if x is lo then y is lo", "if x is hi then y is hi"], backend="numpy")
    >>> round(fis(0.5), 12), fis([0.0, 1.0]).shape
    (0.5, (2,))
    """

    def __init__(self, inputs, output, rules, *, and_method="min", or_method="max", implication="min",
                 aggregation="max", defuzzification="centroid", default=None, strict=False,
                 backend="auto", defuzz_domain="universe", name="mamdani"):
        if not isinstance(output, LinguisticVariable):
            raise TypeError(f"output must be a LinguisticVariable, got {type(output).__name__}")
        self.output = output
        self.implication, self.aggregation, self.defuzzification = implication, aggregation, defuzzification
        self._imp = _choice(implication, K.IMP, "implication")
        self._agg = _choice(aggregation, K.AGG, "aggregation")
        self._defuzz_code = _choice(defuzzification, K.DEFUZZ, "defuzzification")
        if defuzz_domain not in ("universe", "support"):
            raise ValueError(f"defuzz_domain must be 'universe' or 'support', got {defuzz_domain!r}")
        self.defuzz_domain = defuzz_domain
        if not output.labels:
            raise ValueError(f"output {output.name!r} needs at least one term")
        for lab, mf in output.terms.items():
            if mf.kind == "singleton":
                raise ValueError(f"output term {lab!r} is a singleton (zero area): use a SugenoFIS")
        self._complements = []  # output terms used negated (then y is not T): appended as 1 - mu_T
        self._init_common(inputs, rules, and_method, or_method, default, strict, name)
        self._out_mfs = tuple(output.mfs) + tuple(Complement(output[t]) for t in self._complements)
        self.exact = output.piecewise_linear and self._agg != 3
        lo, hi = output.universe
        if defuzz_domain == "support":
            sup = [mf.support for mf in self._out_mfs]
            if not self.exact or any(not np.isfinite(s).all() for s in sup):
                raise ValueError("defuzz_domain='support' needs PWL output terms with bounded support")
            lo = min([lo] + [s[0] for s in sup])
            hi = max([hi] + [s[1] for s in sup])
        if max(abs(lo), abs(hi)) > MAX_OUTPUT_MAGNITUDE:
            raise ValueError(
                f"output {output.name!r}: integration domain [{lo:g}, {hi:g}] exceeds {MAX_OUTPUT_MAGNITUDE:g} "
                "in magnitude; the defuzzification integrals would overflow (rescale the output variable)")
        self._dom = (float(lo), float(hi))
        self._levels = K.LevelPlan(self._cons, len(self._out_mfs), self._agg)
        if self.exact:
            self._tout = K.output_tables(self._out_mfs)
            self._static = K.static_candidates(self._tout, self._imp, self._agg, *self._dom)
        if not isinstance(backend, str) or backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        self._backend = backend
        self._nb_ok = bool(self.exact and self._tin.pwl)
        if backend == "numba" and not (self._nb_ok and _backend.numba_available()):
            raise ValueError("backend='numba' needs numba installed and an exact-PWL system")
        self._freeze(dict(inputs=inputs, output=output, rules=self._rules, and_method=and_method,
                          or_method=or_method, implication=implication, aggregation=aggregation,
                          defuzzification=defuzzification, default=default, strict=strict, backend=backend,
                          defuzz_domain=defuzz_domain, name=name))

    @property
    def backend(self) -> str:
        """The path a call runs now: ``"numba"`` or ``"numpy"`` (see the module docstring)."""
        return "numba" if self._kernel(None) is not None else "numpy"

    def _kernel(self, backend):
        """The numba kernel a call with ``backend`` (None = the FIS's own setting) runs, or None."""
        b = self._backend if backend is None else backend
        if b == "numpy":
            return None
        if b == "numba":
            if not (self._nb_ok and _backend.numba_available()):
                raise ValueError("numba backend unavailable for this system (needs numba and an exact-PWL system)")
        elif b == "auto":
            if not (self._nb_ok and _backend.use_numba()):
                return None
        else:
            raise ValueError(f"backend must be one of {BACKENDS} or None, got {backend!r}")
        nb = self._cache.get("numba")
        if nb is None:
            from . import _numba

            nb = self._cache["numba"] = _numba.NumbaKernel(self)
        return nb

    def _consequent_index(self, clause):
        k = self.output.index(clause.term)
        if not clause.negated:
            return k
        if clause.term not in self._complements:
            self._complements.append(clause.term)
        return len(self.output.mfs) + self._complements.index(clause.term)

    @property
    def integration_domain(self) -> tuple[float, float]:
        """Interval over which the aggregated set is defuzzified."""
        return self._dom

    def _operators_text(self):
        return (f"and={self.and_method} or={self.or_method} implication={self.implication} "
                f"aggregation={self.aggregation} defuzz={self.defuzzification} "
                f"domain={self.defuzz_domain} backend={self.backend}")

    def __call__(self, *args, strict=None, backend=None, **kwargs):
        nb = self._kernel(backend)
        if not kwargs and strict is None:
            xs = scalar_args(args, self._names, self._ranges, self.strict)
            if xs is not None:
                # always finite: a weighted mean inside the domain (|domain| <= MAX_OUTPUT_MAGNITUDE) or `default`
                return nb.scalar(xs) if nb is not None else float(self._evaluate_numpy(np.array([xs]))[0])
        X, shape = self._prep(args, kwargs, strict)
        if nb is not None:
            out = nb.batch(X)
        else:
            out = self._evaluate_numpy(X)
        if shape == ():
            return float(out[0])
        return out.reshape(shape)

    def _evaluate_numpy(self, X, method=None):
        if self.exact:
            return K.evaluate_exact(X, self, method)
        return _quadrature(X, self, self._defuzz_code if method is None else method)

    def _implied(self, x_row):
        mu = K.fuzzify(x_row[None], self._inputs, self._tin)
        lev = self._levels.levels(self._firing.fire(mu))[0]
        return lev, self._levels.set_term

    def aggregate(self, *args, strict=None, **kwargs) -> AggregatedSet:
        """Aggregated output set at ONE input point (exact knots for PWL systems).

        Examples
        --------
        >>> from spherectl.fuzzy import paper_fis
        >>> fis = paper_fis()
        >>> s = fis.aggregate(0.2, -1.0)
        >>> abs(s.centroid() - fis(0.2, -1.0)) < 1e-9
        True
        """
        X, shape = self._prep(args, kwargs, strict)
        if X.shape[0] != 1:
            raise ValueError("aggregate() takes a single input point")
        lo, hi = self._dom
        if not self.exact:
            ys = np.linspace(lo, hi, 20001)
            lev, term = self._implied(X[0])
            return AggregatedSet(ys, _agg_function(self, lev, term)(ys), exact=False)
        mu = K.fuzzify(X, self._inputs, self._tin)
        lev, term = K.compress(self._levels.levels(self._firing.fire(mu)), self._levels.set_term)
        if lev is None:
            return AggregatedSet(np.array([lo, hi]), np.zeros(2))
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, h, ym, m, sl = (a[0] for a in K.exact_pieces(lev, term, self._tout, self._imp, self._agg, lo, hi, self._static))
        ok = h > 0
        t0, h, m, sl = t0[ok], h[ok], m[ok], sl[ok]
        v0, v1 = m - 0.5 * sl * h, m + 0.5 * sl * h
        t1 = np.append(t0[1:], t0[-1] + h[-1])
        xs, ys = [t0[0]], [v0[0]]
        for i in range(len(t0)):
            if i and (t0[i] != xs[-1] or abs(v0[i] - ys[-1]) > 1e-14):
                xs.append(t0[i])
                ys.append(v0[i])
            xs.append(t1[i])
            ys.append(v1[i])
        return AggregatedSet(np.array(xs), np.maximum(np.array(ys), 0.0))


def _not_finite(fis, x):
    raise ValueError(f"{type(fis).__name__} {fis.name!r}: output is not finite at inputs "
                     f"{dict(zip(fis.input_names, np.asarray(x, float).tolist()))} (numerical overflow: "
                     "rescale the variables)")


def _agg_function(fis, lev, term):
    """Aggregated set as a vectorised function of y (quadrature/sampling path)."""
    mfs = fis._out_mfs
    active = [(float(c), mfs[t]) for c, t in zip(lev, term) if c > 0]

    def f(y):
        y = np.asarray(y, float)
        acc = np.zeros_like(y)
        for c, mf in active:
            v = np.minimum(c, mf(y)) if fis._imp == 0 else c * mf(y)
            if fis._agg == 0:
                acc = np.maximum(acc, v)
            elif fis._agg == 3:
                acc = acc + v - acc * v
            else:
                acc = acc + v
        if fis._agg == 2:
            acc = np.minimum(acc, 1.0)
        return acc

    return f, active


def _quadrature(X, fis, method):
    import warnings

    from scipy.integrate import IntegrationWarning

    with warnings.catch_warnings():
        # quad may report roundoff near its tolerance floor; the result is still
        # accurate far below the documented 1e-9 (tested against a brute force)
        warnings.simplefilter("ignore", IntegrationWarning)
        return _quadrature_impl(X, fis, method)


def _quadrature_impl(X, fis, method):
    from scipy.integrate import quad
    from scipy.optimize import brentq

    lo, hi = fis._dom
    out = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        lev, term = fis._implied(X[n])
        f, active = _agg_function(fis, lev, term)
        if not active:
            out[n] = fis.default
            continue
        pts = {p for _, mf in active for p in mf.characteristic_points() if lo < p < hi}
        # kinks (clip points, crossings of two sets): where the active branch
        # of the max/min changes on a 4001-point sampling -> break hints
        ys = np.linspace(lo, hi, 4001)
        vals = np.stack([np.minimum(c, mf(ys)) if fis._imp == 0 else c * mf(ys) for c, mf in active])
        branch = vals.argmax(axis=0) * 2 + (np.isclose(vals.max(axis=0), max(c for c, _ in active)))
        ch = np.flatnonzero(np.diff(branch) != 0)
        pts.update((0.5 * (ys[ch] + ys[ch + 1])).tolist())
        pts = sorted(pts)
        kw = dict(points=pts or None, epsabs=1e-10, epsrel=1e-10, limit=max(200, 4 * len(pts)))
        if method in (0, 1):
            area = quad(f, lo, hi, **kw)[0]
            if area <= 0:
                out[n] = fis.default
            elif method == 0:
                out[n] = quad(lambda y: y * f(y), lo, hi, **kw)[0] / area
            else:
                def g(t):
                    p = [q for q in pts if q < t]
                    return quad(f, lo, t, points=p or None, epsabs=1e-10, epsrel=1e-10, limit=max(200, 4 * len(p)))[0] - 0.5 * area
                out[n] = brentq(g, lo, hi, xtol=1e-12)
        else:
            ys = np.linspace(lo, hi, 20001)
            v = f(ys)
            vmax = v.max()
            if vmax <= 0:
                out[n] = fis.default
                continue
            at = ys[v >= vmax - K.MAX_TOL]
            # MATLAB defuzz: som / lom = smallest / largest |y| of the maximisers (first on a tie)
            out[n] = {2: at.mean(), 3: at[np.argmin(np.abs(at))], 4: at[np.argmax(np.abs(at))]}[method]
    return out


# ------------------------------------------------------------------------ Sugeno
class Constant:
    """Zero-order Sugeno output term ``z = value``."""

    kind = "constant"

    def __init__(self, value):
        self.value = real(value, "constant: value")

    def evaluate(self, X):
        return np.full(X.shape[0], self.value)

    def __eq__(self, other):
        return isinstance(other, Constant) and other.value == self.value

    __hash__ = None

    def __repr__(self):
        return f"Constant({self.value!r})"


class Linear:
    """First-order Sugeno output term ``z = sum_i coefficients[i] * x_i + constant``."""

    kind = "linear"

    def __init__(self, coefficients, constant=0.0):
        self.coefficients = tuple(real(c, f"linear: coefficient {i}") for i, c in enumerate(coefficients))
        self.constant = real(constant, "linear: constant")

    def evaluate(self, X):
        if X.shape[1] != len(self.coefficients):
            raise ValueError(f"linear output has {len(self.coefficients)} coefficients for {X.shape[1]} inputs")
        return X @ np.array(self.coefficients) + self.constant

    def __eq__(self, other):
        return isinstance(other, Linear) and (other.coefficients, other.constant) == (self.coefficients, self.constant)

    __hash__ = None

    def __repr__(self):
        return f"Linear({list(self.coefficients)!r}, {self.constant!r})"


class SugenoOutput:
    """Output of a Sugeno system: name, range and ``label -> Constant | Linear`` terms.

    Examples
    --------
    >>> SugenoOutput("z", (0, 10), {"low": Constant(1.0), "ramp": Linear([2.0], 1.0)}).labels
    ('low', 'ramp')
    """

    def __init__(self, name, universe, terms):
        self.name = check_name(name, "variable name")
        # a Sugeno output's range only sets the no-rule-fired default (its middle); MATLAB accepts [0 0]
        self.universe = _universe(universe, f"universe of variable {name!r}", allow_point=True)
        items = list(terms.items()) if hasattr(terms, "items") else list(terms)
        labels = []
        for lab, t in items:
            if not isinstance(lab, str):
                raise TypeError(f"term labels must be str, got {lab!r}")
            if lab in labels:
                raise ValueError(f"duplicate term label {lab!r} in output {name!r}")
            if not isinstance(t, (Constant, Linear)):
                raise TypeError(f"Sugeno term {lab!r} must be Constant or Linear, got {type(t).__name__}")
            labels.append(lab)
        if not labels:
            raise ValueError(f"output {name!r} needs at least one term")
        self._labels = tuple(labels)
        self._terms = tuple(t for _, t in items)

    labels = property(lambda self: self._labels)
    terms = property(lambda self: dict(zip(self._labels, self._terms)))
    mfs = property(lambda self: self._terms)

    def index(self, label):
        return term_index(self._labels, label, self.name)

    def __eq__(self, other):
        return (isinstance(other, SugenoOutput) and (self.name, self.universe, self._labels, self._terms)
                == (other.name, other.universe, other._labels, other._terms))

    __hash__ = None


class SugenoFIS(_FISBase):
    """Takagi-Sugeno-Kang system (zero or first order).

    Output ``sum_r w_r z_r / sum_r w_r`` (``wtaver``) or ``sum_r w_r z_r``
    (``wtsum``), ``w_r`` the weighted firing strength and ``z_r`` the rule's
    output term evaluated at the (clipped) inputs.

    Examples
    --------
    >>> from spherectl.fuzzy import LinguisticVariable, SugenoFIS, SugenoOutput, Constant
    >>> x = LinguisticVariable.evenly_spaced("x", (0, 1), ["lo", "hi"])
    >>> z = SugenoOutput("z", (0, 10), {"a": Constant(0.0), "b": Constant(10.0)})
    >>> fis = SugenoFIS([x], z, ["if x is lo then z is a", "if x is hi then z is b"])
    >>> fis(0.25)
    2.5
    """

    def __init__(self, inputs, output, rules, *, and_method="prod", or_method="probor",
                 defuzzification="wtaver", default=None, strict=False, name="sugeno"):
        if not isinstance(output, SugenoOutput):
            raise TypeError(f"output must be a SugenoOutput, got {type(output).__name__}")
        if defuzzification not in ("wtaver", "wtsum"):
            raise ValueError(f"defuzzification must be 'wtaver' or 'wtsum', got {defuzzification!r}")
        self.output = output
        self.defuzzification = defuzzification
        self._init_common(inputs, rules, and_method, or_method, default, strict, name)
        self._freeze(dict(inputs=inputs, output=output, rules=self._rules, and_method=and_method,
                          or_method=or_method, defuzzification=defuzzification, default=default, strict=strict,
                          name=name))

    #: Sugeno systems always run the NumPy path.
    backend = "numpy"

    def _operators_text(self):
        return f"and={self.and_method} or={self.or_method} defuzz={self.defuzzification}"

    def __call__(self, *args, strict=None, **kwargs):
        X, shape = self._prep(args, kwargs, strict)
        w = self._firing.fire(K.fuzzify(X, self._inputs, self._tin))
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below, naming the inputs
            Z = np.stack([t.evaluate(X) for t in self.output.mfs], axis=1)[:, self._cons]
            num = (w * Z).sum(axis=1)
            if self.defuzzification == "wtsum":
                out = num
            else:
                s = w.sum(axis=1)
                out = np.where(s > 0, num / np.where(s > 0, s, 1.0), self.default)
        if not np.isfinite(out).all():
            _not_finite(self, X[np.flatnonzero(~np.isfinite(out))[0]])
        return float(out[0]) if shape == () else out.reshape(shape)
