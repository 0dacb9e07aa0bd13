"""Read and write MATLAB Fuzzy Logic Toolbox ``.fis`` text files.

Both file generations are read: the classic format (no ``Version`` key, or
``Version=1.0``; parameter lists padded with zeros to the longest one) and
the ``Version=2.0`` files written by ``writeFIS`` in newer releases.

Supported
---------
* ``[System]``: ``Name``, ``Type`` (``mamdani`` / ``sugeno``), ``Version``,
  ``NumInputs``, ``NumOutputs`` (any number >= 1), ``NumRules``,
  ``AndMethod`` (``min``, ``prod``), ``OrMethod`` (``max``, ``probor``),
  ``ImpMethod`` (``min``, ``prod``), ``AggMethod`` (``max``, ``sum``,
  ``probor``; ``bounded_sum`` is an extension of this package),
  ``DefuzzMethod`` (``centroid``, ``bisector``, ``mom``, ``som``, ``lom``;
  ``wtaver``, ``wtsum`` for Sugeno).  A missing key takes MATLAB's default.
  For Sugeno systems ``ImpMethod`` / ``AggMethod`` are read and ignored
  (MATLAB fixes them to ``prod`` / ``sum``).
* ``[InputN]`` / ``[OutputN]``: ``Name``, ``Range``, ``NumMFs`` (0 allowed for
  inputs no rule uses) and ``MFk='label':'type',[params]`` with every
  built-in type: ``trimf``, ``trapmf``, ``gaussmf``, ``gauss2mf``,
  ``gbellmf``, ``sigmf``, ``dsigmf``, ``psigmf``, ``smf``, ``zmf``, ``pimf``,
  ``linsmf``, ``linzmf``; ``constant`` and ``linear`` for Sugeno outputs.
  Trailing zero parameters beyond a type's count (classic padding, e.g.
  ``gbellmf [2 4 -4 0]``) are dropped; a non-zero extra is refused.
* ``[Rules]``: ``i1 i2 ..., o1 o2 ... (w) : c`` -- input term indices
  (negative = NOT, 0 = don't care), one output index per output (0 = the
  rule does not act on that output; negative = the complement ``1 - mu`` of
  the output term, Mamdani only), weight ``w`` in [0, 1], connective
  ``c`` (1 = AND, 2 = OR).  Indices must be integers (``1.5`` is refused).

An output no rule acts on (or a file with ``NumRules=0``) always gives the
system's ``default``, the middle of the output range, as MATLAB does.

A file with ``NumOutputs > 1`` is read as a
:class:`~spherectl.fuzzy.multi.MultiOutputFIS` (one system per output, see
there); ``NumOutputs=1`` gives a :class:`MamdaniFIS` / :class:`SugenoFIS`.

Every error is a ``ValueError`` naming the file (or ``<text>``), the line,
the section and the key, e.g. ``tipper.fis, line 12 [Input1] MF2: ...``.

Not supported (refused with such an error): type-2 systems, custom
membership / method functions, negated Sugeno consequents, rules without
any antecedent or consequent, output terms of zero
width (``trimf [a a a]``; they have no area), ``gaussmf`` / ``gauss2mf`` with
``sigma = 0`` and ``gbellmf`` with ``a = 0`` (MATLAB refuses these too).

Notes
-----
* Names and labels are sanitised to identifiers (non-alphanumerics ->
  ``_``, made unique with a numeric suffix) when read; each change is
  reported by a :class:`FisNameWarning` naming file, line, section and key.
  A control character (e.g. a NUL byte) in a name is an error.
* Membership functions are read as MATLAB's ``readfis`` reads them: the
  ``NumMFs`` lines ``MFk=...`` of a section in file order, positionally. A
  key repeated within a section (``MF2=`` twice) is therefore the next term
  (a :class:`FisNameWarning` says so); the count of MF lines must equal
  ``NumMFs``.
* A section beyond ``NumInputs`` / ``NumOutputs`` (e.g. ``[Output3]`` with
  ``NumOutputs=2``) is an error, not ignored.
* A Sugeno output may have the degenerate range ``[0 0]`` (MATLAB's shipped
  Sugeno examples do): its range only sets the output when no rule fires
  (the middle of the range). Inputs and Mamdani outputs need ``lo < hi``.
* A :class:`MamdaniFIS` with ``defuzz_domain="support"`` is written with its
  output ``Range`` widened to the integration domain, so MATLAB semantics
  (integration over the range) reproduce the same outputs; read back, the
  system's ``output_range`` is that wider range.
* A :class:`MultiOutputFIS` is written with one rule line per (rule,
  output), so reading it back gives the same systems.

Examples
--------
>>> from spherectl.fuzzy import paper_fis, read_fis, write_fis
>>> fis = paper_fis()
>>> back = read_fis(write_fis(fis))
>>> abs(back(0.3, 1.2) - fis(0.3, 1.2)) < 1e-12
True
"""
from __future__ import annotations

import math
import os
import re
import warnings

from ._validate import RESERVED_NAMES
from .inference import MAX_OUTPUT_MAGNITUDE, Constant, Linear, MamdaniFIS, SugenoFIS, SugenoOutput
from .membership import (Bell, DiffSigmoid, Gaussian, Gaussian2, LeftShoulder, PiShape, ProdSigmoid, RightShoulder,
                         Sigmoid, SShape, Trapezoid, Triangle, ZShape)
from .multi import MultiOutputFIS
from .rules import Clause, Rule
from .variables import LinguisticVariable

__all__ = ["read_fis", "write_fis", "MF_TYPES", "FisNameWarning"]


class FisNameWarning(UserWarning):
    """A ``.fis`` name or MF key read differently from how it is written (renamed, or a repeated MF key)."""


def _trimf(a, b, c):
    if a == c and a <= b <= c:  # zero width: a spike, 1 at x == a (MATLAB trimf)
        return Trapezoid(a, a, a, a)
    return Triangle(a, b, c)


def _gaussmf(sigma, c):
    if sigma == 0:
        raise ValueError("gaussmf sigma must be non-zero (MATLAB refuses sigma = 0 too)")
    return Gaussian(c, abs(sigma))


#: MATLAB type -> (number of parameters, constructor from the parameters in MATLAB order)
MF_TYPES = {
    "trimf": (3, _trimf),
    "trapmf": (4, Trapezoid),
    "gaussmf": (2, _gaussmf),
    "gauss2mf": (4, Gaussian2),
    "gbellmf": (3, Bell),
    "sigmf": (2, Sigmoid),
    "dsigmf": (4, DiffSigmoid),
    "psigmf": (4, ProdSigmoid),
    "smf": (2, SShape),
    "zmf": (2, ZShape),
    "pimf": (4, PiShape),
    "linsmf": (2, RightShoulder),
    "linzmf": (2, LeftShoulder),
}

_METHODS = {
    "AndMethod": ("min", "prod"),
    "OrMethod": ("max", "probor"),
    "ImpMethod": ("min", "prod"),
    "AggMethod": ("max", "sum", "probor", "bounded_sum"),
}
_DEFUZZ = {"mamdani": ("centroid", "bisector", "mom", "som", "lom"), "sugeno": ("wtaver", "wtsum")}
_DEFAULTS = {
    "mamdani": {"AndMethod": "min", "OrMethod": "max", "ImpMethod": "min", "AggMethod": "max",
                "DefuzzMethod": "centroid"},
    "sugeno": {"AndMethod": "prod", "OrMethod": "probor", "ImpMethod": "prod", "AggMethod": "sum",
               "DefuzzMethod": "wtaver"},
}
_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"


class _Reader:
    """Line-aware parser of one file; every error names file, line, section and key."""

    def __init__(self, text, label):
        self.label = label
        self.sections = {}  # name -> (line, {key: (line, raw)}) or for Rules: (line, [(line, raw)])
        self.mf_lines = {}  # section -> [(line, key, raw)] of its MFk lines, in file order
        self.warnings = []
        self._parse(text)

    # -------------------------------------------------------------- errors
    def error(self, line, section, key, msg):
        where = f"{self.label}, line {line}" if line else self.label
        if section:
            where += f" [{section}]"
        if key:
            where += f" {key}"
        return ValueError(f"{where}: {msg}")

    # -------------------------------------------------------------- structure
    def _parse(self, text):
        cur = None
        for n, raw in enumerate(text.splitlines(), 1):
            line = raw.strip()
            if not line or line.startswith(("%", "#")):
                continue
            m = re.fullmatch(r"\[\s*([A-Za-z]+\d*)\s*\]", line)
            if m:
                cur = m.group(1)
                if not re.fullmatch(r"System|Rules|Input\d+|Output\d+", cur):
                    raise self.error(n, cur, None, "unknown section (expected [System], [InputN], [OutputN], [Rules])")
                if cur in self.sections:
                    raise self.error(n, cur, None, f"duplicate section (first at line {self.sections[cur][0]})")
                self.sections[cur] = (n, [] if cur == "Rules" else {})
                continue
            if cur is None:
                raise self.error(n, None, None, f"content before the first section: {line!r}")
            if cur == "Rules":
                self.sections[cur][1].append((n, line))
                continue
            if "=" not in line:
                raise self.error(n, cur, None, f"expected key=value, got {line!r}")
            k, v = (t.strip() for t in line.split("=", 1))
            keys = self.sections[cur][1]
            if re.fullmatch(r"MF\d+", k):  # membership functions are positional (see _mf_entries)
                self.mf_lines.setdefault(cur, []).append((n, k, v))
                continue
            if k in keys:
                raise self.error(n, cur, k, f"duplicate key (first at line {keys[k][0]})")
            keys[k] = (n, v)

    def section(self, name):
        if name not in self.sections:
            raise self.error(None, None, None, f"missing [{name}] section")
        return self.sections[name]

    # -------------------------------------------------------------- values
    def raw(self, section, key, default=None):
        n, keys = self.section(section)
        if key not in keys:
            if default is None:
                raise self.error(n, section, None, f"missing key {key!r}")
            return n, default
        return keys[key]

    def string(self, section, key, default=None):
        n, v = self.raw(section, key, None if default is None else f"'{default}'")
        m = re.fullmatch(r"'([^']*)'|\"([^\"]*)\"", v)
        if not m:
            raise self.error(n, section, key, f"expected a quoted string, got {v!r}")
        return n, m.group(1) if m.group(1) is not None else m.group(2)

    def integer(self, section, key, default=None, minimum=0):
        n, v = self.raw(section, key, None if default is None else str(default))
        if not re.fullmatch(r"[+-]?\d+", v):
            raise self.error(n, section, key, f"expected an integer, got {v!r}")
        i = int(v)
        if i < minimum:
            raise self.error(n, section, key, f"must be >= {minimum}, got {i}")
        return n, i

    def numbers(self, n, section, key, inner):
        toks = inner.replace(",", " ").split()
        out = []
        for t in toks:
            if not re.fullmatch(_NUMBER, t):
                raise self.error(n, section, key, f"{t!r} is not a number")
            x = float(t)
            if not math.isfinite(x):
                raise self.error(n, section, key, f"{t!r} is not finite")
            out.append(x)
        return out

    def range(self, section, point=False):
        n, v = self.raw(section, "Range")
        m = re.fullmatch(r"\[([^\]]*)\]", v)
        if not m:
            raise self.error(n, section, "Range", f"expected [lo hi], got {v!r}")
        r = self.numbers(n, section, "Range", m.group(1))
        if point and len(r) == 2 and r[0] == r[1]:  # a Sugeno output: MATLAB accepts [0 0] (range = default only)
            return tuple(r)
        if len(r) != 2 or not r[0] < r[1]:
            raise self.error(n, section, "Range", f"expected [lo hi] with lo < hi, got {v!r}")
        return tuple(r)

    def method(self, key, typ):
        n, v = self.string("System", key, _DEFAULTS[typ][key])
        allowed = _DEFUZZ[typ] if key == "DefuzzMethod" else _METHODS[key]
        if typ == "mamdani" or key in ("AndMethod", "OrMethod", "DefuzzMethod"):
            if v not in allowed:
                raise self.error(n, "System", key, f"unsupported method {v!r} (supported: {', '.join(allowed)}; "
                                 "custom functions are not)")
        return v

    # -------------------------------------------------------------- variables
    def mf(self, entry, section, role, n_inputs):
        n, key, raw = entry
        m = re.fullmatch(r"'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]", raw)
        if not m:
            raise self.error(n, section, key, f"expected 'label':'type',[params], got {raw!r}")
        label, typ = m.group(1), m.group(2)
        params = self.numbers(n, section, key, m.group(3))
        if role == "sugeno":
            if typ not in ("constant", "linear"):
                raise self.error(n, section, key, f"Sugeno output terms must be 'constant' or 'linear', got {typ!r}")
            npar = 1 if typ == "constant" else n_inputs + 1
        else:
            if typ not in MF_TYPES:
                raise self.error(n, section, key, f"unsupported membership function type {typ!r} "
                                 f"(supported: {', '.join(MF_TYPES)})")
            npar = MF_TYPES[typ][0]
        if len(params) < npar or any(p != 0 for p in params[npar:]):
            raise self.error(n, section, key, f"{typ} needs {npar} parameters (extra ones only as zero padding), "
                             f"got {params}")
        p = params[:npar]
        try:
            if typ == "constant":
                return label, Constant(p[0])
            if typ == "linear":
                return label, Linear(p[:-1], p[-1])
            mf = MF_TYPES[typ][1](*p)
        except (ValueError, TypeError) as exc:
            raise self.error(n, section, key, str(exc)) from None
        if role == "mamdani" and mf.piecewise_linear and mf.support[0] == mf.support[1]:
            raise self.error(n, section, key, f"{typ} {p} has zero width: an output term needs an area")
        return label, mf

    def name(self, section, key, value, taken, what):
        """A name read from the file, sanitised to an identifier and made unique, with a warning if changed."""
        if isinstance(key, tuple):  # (line, "MFk") of a term label
            line, key = key
        else:
            line = self.raw(section, key, "''")[0]
        bad = [c for c in value if ord(c) < 32 or ord(c) == 127]
        if bad:
            raise self.error(line, section, key, f"{what} {value!r} contains control character(s) "
                             f"{', '.join(repr(c) for c in dict.fromkeys(bad))}")
        out = _unique(_ident(value), taken)
        if out != value:
            self.warnings.append(self.error(line, section, key, f"{what} {value!r} read as {out!r}"
                                            + (" (the name is taken)" if _ident(value) != out else
                                               " (names must be Python identifiers)")).args[0])
        return out

    def _mf_entries(self, section, nmf, n_line):
        """The section's MF lines in file order: MATLAB's readfis takes the NumMFs MF lines positionally.

        A key repeated within a section (two ``MF2=`` lines) is then the next term, as in MATLAB; the numbering
        mismatch is reported as a warning. More or fewer MF lines than ``NumMFs`` is an error.
        """
        entries = self.mf_lines.get(section, [])
        if len(entries) != nmf:
            ln = entries[nmf][0] if len(entries) > nmf else n_line
            key = entries[nmf][1] if len(entries) > nmf else "NumMFs"
            raise self.error(ln, section, key, f"{len(entries)} MF lines for NumMFs={nmf} (line {n_line})")
        for i, (ln, k, _) in enumerate(entries, 1):
            if k != f"MF{i}":
                self.warnings.append(self.error(ln, section, k, f"read as MF{i} (MF line number {i} of the section; MATLAB reads "
                                                "MF lines in order)").args[0])
        return entries

    def variable(self, section, role, n_inputs, taken):
        _, name = self.string(section, "Name", section.lower())
        name = self.name(section, "Name", name, taken, "variable name")
        rng = self.range(section, point=role == "sugeno")
        if role == "mamdani" and max(abs(rng[0]), abs(rng[1])) > MAX_OUTPUT_MAGNITUDE:
            raise self.error(self.raw(section, "Range")[0], section, "Range",
                             f"{list(rng)} exceeds {MAX_OUTPUT_MAGNITUDE:g} in magnitude: the defuzzification "
                             "integrals would overflow (rescale the output)")
        n, nmf = self.integer(section, "NumMFs", 0, minimum=0 if role == "input" else 1)
        labels, terms = set(), []
        for entry in self._mf_entries(section, nmf, n):
            label, mf = self.mf(entry, section, role, n_inputs)
            lab = self.name(section, (entry[0], entry[1]), label, labels, "term label")
            terms.append((lab, mf))
        if role == "sugeno":
            return SugenoOutput(name, rng, terms)
        return LinguisticVariable(name, rng, terms)


def _ident(s: str) -> str:
    s = re.sub(r"\W", "_", s.strip())
    s = s if s and not s[0].isdigit() else f"_{s}"
    return s + "_" if s in RESERVED_NAMES else s


def _unique(name, taken):
    out, k = name, 2
    while out in taken:
        out, k = f"{name}_{k}", k + 1
    taken.add(out)
    return out


def _read_text(source):
    if isinstance(source, bytes):
        data, label = source, "<bytes>"
    elif isinstance(source, os.PathLike) or (isinstance(source, str) and "\n" not in source
                                             and "[" not in source):
        label = os.fspath(source)
        if not os.path.exists(label) and not label.lower().endswith(".fis") and os.path.exists(label + ".fis"):
            label += ".fis"  # like MATLAB's readfis('tipper')
        source = label
        with open(source, "rb") as fh:
            data = fh.read()
    elif isinstance(source, str):
        return source.lstrip("\ufeff"), "<text>"
    else:
        raise TypeError(f"read_fis takes a path, the file text or its bytes, got {type(source).__name__}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ValueError(f"{label}, line {line}: invalid UTF-8 (byte {data[exc.start]:#04x} at offset "
                         f"{exc.start}); save the file as UTF-8") from None
    return text.lstrip("\ufeff"), label


def read_fis(source, **options):
    """Read a ``.fis`` file (path -- the ``.fis`` extension may be omitted --, text or bytes) into a fuzzy system.

    Returns a :class:`MamdaniFIS` / :class:`SugenoFIS` (``NumOutputs=1``) or a
    :class:`~spherectl.fuzzy.multi.MultiOutputFIS` (``NumOutputs > 1``).
    Extra keyword ``options`` go to every system's constructor (e.g.
    ``backend``, ``strict``, ``default``; ``backend`` is ignored for Sugeno
    systems, which run NumPy).  See the module docstring for what is read.

    Examples
    --------
    >>> text = '''[System]
    ... Name='t'
    ... Type='mamdani'
    ... NumInputs=1
    ... NumOutputs=1
    ... NumRules=2
    ... [Input1]
    ... Name='x'
    ... Range=[0 1]
    ... NumMFs=2
    ... MF1='lo':'trimf',[-1 0 1]
    ... MF2='hi':'trimf',[0 1 2]
    ... [Output1]
    ... Name='y'
    ... Range=[0 10]
    ... NumMFs=2
    ... MF1='lo':'trapmf',[0 0 2 6]
    ... MF2='hi':'trapmf',[4 8 10 10]
    ... [Rules]
    ... 1, 1 (1) : 1
    ... 2, 2 (1) : 1
    ... '''
    >>> fis = read_fis(text)
    >>> fis.input_names, fis.output.labels
    (['x'], ('lo', 'hi'))
    """
    text, label = _read_text(source)
    rd = _Reader(text, label)
    n_type, typ = rd.string("System", "Type", "mamdani")
    typ = typ.lower()
    if typ not in ("mamdani", "sugeno"):
        raise rd.error(n_type, "System", "Type", f"unsupported system type {typ!r} (mamdani or sugeno; "
                       "type-2 systems are not supported)")
    ln_in, n_in = rd.integer("System", "NumInputs", None, minimum=1)
    ln_out, n_out = rd.integer("System", "NumOutputs", 1, minimum=1)
    for sec, (ln, _) in rd.sections.items():  # a section beyond NumInputs / NumOutputs is not silently ignored
        m = re.fullmatch(r"(Input|Output)(\d+)", sec)
        if m and not 1 <= int(m.group(2)) <= (n_in if m.group(1) == "Input" else n_out):
            raise rd.error(ln, sec, None, f"beyond Num{m.group(1)}s={n_in if m.group(1) == 'Input' else n_out} "
                           f"(line {ln_in if m.group(1) == 'Input' else ln_out} of [System])")
    methods = {k: rd.method(k, typ) for k in ("AndMethod", "OrMethod", "ImpMethod", "AggMethod", "DefuzzMethod")}
    taken = set()
    inputs = [rd.variable(f"Input{i}", "input", n_in, taken) for i in range(1, n_in + 1)]
    role = "sugeno" if typ == "sugeno" else "mamdani"
    outputs = [rd.variable(f"Output{k}", role, n_in, taken) for k in range(1, n_out + 1)]
    per_output = _rules(rd, inputs, outputs)
    _, name = rd.string("System", "Name", "fis")
    name = rd.name("System", "Name", name, set(), "system name")
    for msg in rd.warnings:
        warnings.warn(msg, FisNameWarning, stacklevel=2)
    common = dict(and_method=methods["AndMethod"], or_method=methods["OrMethod"],
                  defuzzification=methods["DefuzzMethod"])
    if typ == "mamdani":
        common.update(implication=methods["ImpMethod"], aggregation=methods["AggMethod"])
        cls = MamdaniFIS
    else:
        options = {k: v for k, v in options.items() if k != "backend"}
        cls = SugenoFIS
    common.update(options)
    systems = []
    for k, (out, rules) in enumerate(zip(outputs, per_output), 1):
        sys_name = name if n_out == 1 else f"{name}_{out.name}"
        try:
            systems.append(cls(inputs, out, rules, name=sys_name, **common))
        except ValueError as exc:
            raise ValueError(f"{label}: {exc}") from None
    return systems[0] if n_out == 1 else MultiOutputFIS(systems, name=name)


def _rules(rd, inputs, outputs):
    """Rules per output from the [Rules] section."""
    n_in, n_out = len(inputs), len(outputs)
    lines = rd.section("Rules")[1] if "Rules" in rd.sections else []
    n_decl, n_rules = rd.integer("System", "NumRules", len(lines), minimum=0)
    if n_rules != len(lines):
        raise rd.error(n_decl, "System", "NumRules", f"says {n_rules} rules but [Rules] has {len(lines)} rule lines")
    per_output = [[] for _ in outputs]
    for r, (n, line) in enumerate(lines, 1):
        key = f"rule {r}"
        m = re.fullmatch(r"([^,]*),([^(]*)\(([^)]*)\)\s*:\s*(\S+)", line)
        if not m:
            raise rd.error(n, "Rules", key, f"expected 'i1 i2 ..., o1 ... (weight) : connective', got {line!r}")
        ant = _indices(rd, n, key, m.group(1), "input")
        cons = _indices(rd, n, key, m.group(2), "output")
        if len(ant) != n_in or len(cons) != n_out:
            raise rd.error(n, "Rules", key, f"expected {n_in} input and {n_out} output indices, got "
                           f"{len(ant)} and {len(cons)}: {line!r}")
        w = m.group(3).strip()
        if not re.fullmatch(_NUMBER, w) or not 0.0 <= float(w) <= 1.0:
            raise rd.error(n, "Rules", key, f"weight must be a number in [0, 1], got {w!r}")
        conn = {"1": "and", "2": "or"}.get(m.group(4))
        if conn is None:
            raise rd.error(n, "Rules", key, f"connective must be 1 (and) or 2 (or), got {m.group(4)!r}")
        clauses = []
        for v, k in zip(inputs, ant):
            if k == 0:
                continue
            if abs(k) > len(v.labels):
                raise rd.error(n, "Rules", key, f"input {v.name!r} has {len(v.labels)} terms, no term {abs(k)}")
            clauses.append(Clause(v.name, v.labels[abs(k) - 1], k < 0))
        if not clauses:
            raise rd.error(n, "Rules", key, "every input index is 0: a rule needs at least one antecedent")
        if not any(cons):
            raise rd.error(n, "Rules", key, "every output index is 0: the rule has no consequent")
        for j, (o, k) in enumerate(zip(outputs, cons)):
            if k == 0:
                continue
            if k < 0 and isinstance(o, SugenoOutput):
                raise rd.error(n, "Rules", key, f"negated consequent {k} for Sugeno output {o.name!r} "
                               "(only Mamdani outputs have complements)")
            if abs(k) > len(o.labels):
                raise rd.error(n, "Rules", key, f"output {o.name!r} has {len(o.labels)} terms, no term {abs(k)}")
            per_output[j].append(Rule(tuple(clauses), Clause(o.name, o.labels[abs(k) - 1], k < 0), conn,
                                      float(w)))
    return per_output


def _indices(rd, n, key, text, what):
    out = []
    for t in text.split():
        if not re.fullmatch(r"[+-]?\d+", t):
            raise rd.error(n, "Rules", key, f"{what} index {t!r} is not an integer")
        out.append(int(t))
    return out


# ---------------------------------------------------------------------------- writing
def _num(x: float) -> str:
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def _mf_line(i, label, mf):
    if isinstance(mf, Constant):
        return f"MF{i}='{label}':'constant',[{_num(mf.value)}]"
    if isinstance(mf, Linear):
        return f"MF{i}='{label}':'linear',[{' '.join(_num(c) for c in mf.coefficients + (mf.constant,))}]"
    if mf.matlab_type is None:
        raise ValueError(f"term {label!r} ({type(mf).__name__}) has no MATLAB .fis equivalent")
    return f"MF{i}='{label}':'{mf.matlab_type}',[{' '.join(_num(p) for p in mf.matlab_params())}]"


def _system_methods(fis):
    sugeno = isinstance(fis, SugenoFIS)
    imp, agg = ("prod", "sum") if sugeno else (fis.implication, fis.aggregation)
    return (fis.and_method, fis.or_method, imp, agg, fis.defuzzification)


def write_fis(fis, path=None) -> str:
    """Write ``fis`` (a single- or multi-output system) as ``.fis`` text; also save it to ``path``.

    Returns the text (``Version=2.0`` layout; :func:`read_fis` reads it back
    to an equal system).

    Examples
    --------
    >>> from spherectl.fuzzy import paper_fis
    >>> write_fis(paper_fis()).splitlines()[:3]
    ['[System]', "Name='paper_table1'", "Type='mamdani'"]
    """
    if isinstance(fis, MultiOutputFIS):
        systems, name = fis.systems, fis.name
    elif isinstance(fis, (MamdaniFIS, SugenoFIS)):
        systems, name = (fis,), fis.name
    else:
        raise TypeError(f"write_fis takes a MamdaniFIS, SugenoFIS or MultiOutputFIS, got {type(fis).__name__}")
    first = systems[0]
    sugeno = isinstance(first, SugenoFIS)
    for s in systems[1:]:
        if isinstance(s, SugenoFIS) != sugeno or _system_methods(s) != _system_methods(first):
            raise ValueError(f"system {s.name!r} differs in type or methods from {first.name!r}: a .fis file has "
                             "one type and one set of AND/OR/implication/aggregation/defuzzification methods")
    n_rules = sum(len(s.rules) for s in systems)
    and_m, or_m, imp, agg, dfz = _system_methods(first)
    lines = ["[System]", f"Name='{name}'", f"Type='{'sugeno' if sugeno else 'mamdani'}'", "Version=2.0",
             f"NumInputs={len(first.inputs)}", f"NumOutputs={len(systems)}", f"NumRules={n_rules}",
             f"AndMethod='{and_m}'", f"OrMethod='{or_m}'", f"ImpMethod='{imp}'", f"AggMethod='{agg}'",
             f"DefuzzMethod='{dfz}'", ""]

    def var_block(title, v, rng):
        out = [f"[{title}]", f"Name='{v.name}'", f"Range=[{_num(rng[0])} {_num(rng[1])}]", f"NumMFs={len(v.labels)}"]
        out += [_mf_line(i, lab, mf) for i, (lab, mf) in enumerate(zip(v.labels, v.mfs), 1)]
        return out + [""]

    for i, v in enumerate(first.inputs, 1):
        lines += var_block(f"Input{i}", v, v.universe)
    for k, s in enumerate(systems, 1):
        lines += var_block(f"Output{k}", s.output, s.output.universe if sugeno else s.integration_domain)
    lines.append("[Rules]")
    for k, s in enumerate(systems):
        for r in s.rules:
            idx = {c.variable: (-1 if c.negated else 1) * (s.inputs[s.input_names.index(c.variable)].index(c.term) + 1)
                   for c in r.antecedent}
            ant = " ".join(str(idx.get(v.name, 0)) for v in s.inputs)
            c = (-1 if r.consequent.negated else 1) * (s.output.index(r.consequent.term) + 1)
            outs = " ".join(str(c if j == k else 0) for j in range(len(systems)))
            lines.append(f"{ant}, {outs} ({_num(r.weight)}) : {1 if r.connective == 'and' else 2}")
    text = "\n".join(lines) + "\n"
    if path is not None:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    return text
