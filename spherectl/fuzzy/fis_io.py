"""Read and write MATLAB Fuzzy Logic Toolbox ``.fis`` text files.

Supported: ``[System]``, ``[InputN]``, ``[Output1]`` (single output) and
``[Rules]`` sections; membership types ``trimf``, ``trapmf``, ``gaussmf``,
``gbellmf``, ``sigmf``, ``linzmf``, ``linsmf`` and, for Sugeno outputs,
``constant`` and ``linear``; rule lines ``i1 i2 ..., o (w) : c`` (negative
index = NOT, 0 = don't care, ``c`` 1 = and, 2 = or).

Notes
-----
* Names and labels that are not identifiers / contain spaces are sanitised
  (non-alphanumerics -> ``_``) when read.
* ``AggMethod='bounded_sum'`` is an extension of this package (MATLAB knows
  ``max``, ``sum``, ``probor``).
* A :class:`MamdaniFIS` with ``defuzz_domain="support"`` is written with its
  output ``Range`` widened to the integration domain, so MATLAB semantics
  (integration over the range) reproduce the same outputs; read back, the
  system's ``output_range`` is that wider range.

Examples
--------
>>> from spherectl.fuzzy import paper_fis, read_fis, write_fis
>>> fis = paper_fis()
>>> back = read_fis(write_fis(fis))
>>> abs(back(0.3, 1.2) - fis(0.3, 1.2)) < 1e-12
True
"""
from __future__ import annotations

import os
import re

from .inference import Constant, Linear, MamdaniFIS, SugenoFIS, SugenoOutput
from .membership import Bell, Gaussian, LeftShoulder, RightShoulder, Sigmoid, Trapezoid, Triangle
from .rules import Clause, Rule
from .variables import LinguisticVariable

__all__ = ["read_fis", "write_fis"]

_MF_READERS = {
    "trimf": (3, lambda p: Triangle(*p)),
    "trapmf": (4, lambda p: Trapezoid(*p)),
    "gaussmf": (2, lambda p: Gaussian(p[1], p[0])),
    "gbellmf": (3, lambda p: Bell(*p)),
    "sigmf": (2, lambda p: Sigmoid(*p)),
    "linzmf": (2, lambda p: LeftShoulder(*p)),
    "linsmf": (2, lambda p: RightShoulder(*p)),
}


def _ident(s: str) -> str:
    s = re.sub(r"\W", "_", s.strip())
    return s if s and not s[0].isdigit() else f"_{s}"


def _label(s: str) -> str:
    return re.sub(r"\s+", "_", s.strip())


def _value(raw: str):
    raw = raw.strip()
    if raw.startswith("'"):
        return raw.strip("'")
    if raw.startswith("["):
        inner = raw.strip("[]").replace(",", " ").split()
        return [float(t) for t in inner]
    try:
        return float(raw)
    except ValueError:
        return raw


def _parse(text: str):
    sections, order, cur = {}, [], None
    for n, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith(("%", "#")):
            continue
        m = re.fullmatch(r"\[(\w+)\]", line)
        if m:
            cur = m.group(1)
            if cur in sections:
                raise ValueError(f".fis line {n}: duplicate section [{cur}]")
            sections[cur] = [] if cur == "Rules" else {}
            order.append(cur)
            continue
        if cur is None:
            raise ValueError(f".fis line {n}: content before the first section: {line!r}")
        if cur == "Rules":
            sections[cur].append((n, line))
            continue
        if "=" not in line:
            raise ValueError(f".fis line {n}: expected key=value, got {line!r}")
        k, v = line.split("=", 1)
        sections[cur][k.strip()] = v.strip()
    return sections


def _mf(n_line_key, raw, sugeno_output, n_inputs):
    m = re.fullmatch(r"'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]", raw)
    if not m:
        raise ValueError(f".fis {n_line_key}: cannot parse membership function {raw!r}")
    label, typ, params = _label(m.group(1)), m.group(2), [float(t) for t in m.group(3).replace(",", " ").split()]
    if sugeno_output:
        if typ == "constant":
            if len(params) != 1:
                raise ValueError(f".fis {n_line_key}: constant needs 1 parameter, got {params}")
            return label, Constant(params[0])
        if typ == "linear":
            if len(params) != n_inputs + 1:
                raise ValueError(f".fis {n_line_key}: linear needs {n_inputs + 1} parameters, got {params}")
            return label, Linear(params[:-1], params[-1])
        raise ValueError(f".fis {n_line_key}: Sugeno output MF type must be constant/linear, got {typ!r}")
    if typ not in _MF_READERS:
        raise ValueError(f".fis {n_line_key}: unsupported membership function type {typ!r} "
                         f"(supported: {', '.join(_MF_READERS)})")
    npar, make = _MF_READERS[typ]
    if len(params) != npar:
        raise ValueError(f".fis {n_line_key}: {typ} needs {npar} parameters, got {params}")
    try:
        return label, make(params)
    except ValueError as exc:
        raise ValueError(f".fis {n_line_key}: {exc}") from None


def _variable(sec, key, sugeno_output=False, n_inputs=0):
    name = _ident(_value(sec.get("Name", f"'{key}'")))
    if "Range" not in sec:
        raise ValueError(f".fis [{key}]: missing Range")
    rng = _value(sec["Range"])
    nmf = int(_value(sec.get("NumMFs", "0")))
    terms = [_mf(f"[{key}] MF{i}", sec[f"MF{i}"], sugeno_output, n_inputs) for i in range(1, nmf + 1)
             if f"MF{i}" in sec or _missing(key, i)]
    if sugeno_output:
        return SugenoOutput(name, rng, terms)
    return LinguisticVariable(name, rng, terms)


def _missing(key, i):
    raise ValueError(f".fis [{key}]: NumMFs says {i} but MF{i} is missing")


def read_fis(source, **options):
    """Read a ``.fis`` file (path or text) into a :class:`MamdaniFIS` / :class:`SugenoFIS`.

    Extra keyword ``options`` go to the constructor (e.g. ``backend``, ``strict``).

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
    if isinstance(source, os.PathLike) or (isinstance(source, str) and "\n" not in source
                                           and source.lower().endswith(".fis")):
        with open(source, encoding="utf-8") as fh:
            text = fh.read()
    elif isinstance(source, str):
        text = source
    else:
        raise TypeError(f"read_fis takes a path or the file text, got {type(source).__name__}")
    secs = _parse(text)
    if "System" not in secs:
        raise ValueError(".fis: missing [System] section")
    sy = secs["System"]
    typ = str(_value(sy.get("Type", "'mamdani'"))).lower()
    if typ not in ("mamdani", "sugeno"):
        raise ValueError(f".fis: unsupported Type {typ!r}")
    n_in = int(_value(sy.get("NumInputs", "0")))
    n_out = int(_value(sy.get("NumOutputs", "1")))
    if n_out != 1:
        raise ValueError(f".fis: only single-output systems are supported, NumOutputs={n_out}")
    inputs = []
    for i in range(1, n_in + 1):
        if f"Input{i}" not in secs:
            raise ValueError(f".fis: missing [Input{i}] section")
        inputs.append(_variable(secs[f"Input{i}"], f"Input{i}"))
    if "Output1" not in secs:
        raise ValueError(".fis: missing [Output1] section")
    output = _variable(secs["Output1"], "Output1", typ == "sugeno", n_in)
    rules = []
    for n, line in secs.get("Rules", []):
        m = re.fullmatch(r"([-\d\s.]+),\s*([-\d\s.]+)\(\s*([\d.eE+-]+)\s*\)\s*:\s*(\d)", line)
        if not m:
            raise ValueError(f".fis rule line {n}: cannot parse {line!r}")
        ant = [int(float(t)) for t in m.group(1).split()]
        outs = [int(float(t)) for t in m.group(2).split()]
        if len(ant) != n_in or len(outs) != 1:
            raise ValueError(f".fis rule line {n}: expected {n_in} input indices and 1 output index: {line!r}")
        clauses = []
        for v, k in zip(inputs, ant):
            if k == 0:
                continue
            if abs(k) > len(v.labels):
                raise ValueError(f".fis rule line {n}: input {v.name!r} has no term {abs(k)}")
            clauses.append(Clause(v.name, v.labels[abs(k) - 1], k < 0))
        if not 1 <= outs[0] <= len(output.labels):
            raise ValueError(f".fis rule line {n}: output {output.name!r} has no term {outs[0]}")
        conn = {"1": "and", "2": "or"}.get(m.group(4))
        if conn is None:
            raise ValueError(f".fis rule line {n}: connection must be 1 (and) or 2 (or)")
        rules.append(Rule(tuple(clauses), Clause(output.name, output.labels[outs[0] - 1]), conn,
                          float(m.group(3))))
    common = dict(and_method=_value(sy.get("AndMethod", "'min'")), or_method=_value(sy.get("OrMethod", "'max'")),
                  name=_ident(str(_value(sy.get("Name", "'fis'")))))
    if typ == "sugeno":
        common["defuzzification"] = _value(sy.get("DefuzzMethod", "'wtaver'"))
        common.update(options)
        return SugenoFIS(inputs, output, rules, **common)
    common.update(implication=_value(sy.get("ImpMethod", "'min'")), aggregation=_value(sy.get("AggMethod", "'max'")),
                  defuzzification=_value(sy.get("DefuzzMethod", "'centroid'")))
    common.update(options)
    return MamdaniFIS(inputs, output, rules, **common)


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


def write_fis(fis, path=None) -> str:
    """Write ``fis`` as ``.fis`` text; also save it to ``path`` if given. Returns the text.

    Examples
    --------
    >>> from spherectl.fuzzy import paper_fis
    >>> write_fis(paper_fis()).splitlines()[:3]
    ['[System]', "Name='paper_table1'", "Type='mamdani'"]
    """
    sugeno = isinstance(fis, SugenoFIS)
    lines = ["[System]", f"Name='{fis.name}'", f"Type='{'sugeno' if sugeno else 'mamdani'}'", "Version=2.0",
             f"NumInputs={len(fis.inputs)}", "NumOutputs=1", f"NumRules={len(fis.rules)}",
             f"AndMethod='{fis.and_method}'", f"OrMethod='{fis.or_method}'"]
    if sugeno:
        lines += ["ImpMethod='prod'", "AggMethod='sum'", f"DefuzzMethod='{fis.defuzzification}'"]
    else:
        lines += [f"ImpMethod='{fis.implication}'", f"AggMethod='{fis.aggregation}'",
                  f"DefuzzMethod='{fis.defuzzification}'"]
    lines.append("")

    def var_block(title, v, rng):
        out = [f"[{title}]", f"Name='{v.name}'", f"Range=[{_num(rng[0])} {_num(rng[1])}]", f"NumMFs={len(v.labels)}"]
        out += [_mf_line(i, lab, mf) for i, (lab, mf) in enumerate(zip(v.labels, v.mfs), 1)]
        return out + [""]

    for i, v in enumerate(fis.inputs, 1):
        lines += var_block(f"Input{i}", v, v.universe)
    out_rng = fis.output.universe if sugeno else fis.integration_domain
    lines += var_block("Output1", fis.output, out_rng)
    lines.append("[Rules]")
    for r in fis.rules:
        idx = {c.variable: (-1 if c.negated else 1) * (fis.inputs[fis.input_names.index(c.variable)].index(c.term) + 1)
               for c in r.antecedent}
        ant = " ".join(str(idx.get(v.name, 0)) for v in fis.inputs)
        lines.append(f"{ant}, {fis.output.index(r.consequent.term) + 1} ({_num(r.weight)}) : "
                     f"{1 if r.connective == 'and' else 2}")
    text = "\n".join(lines) + "\n"
    if path is not None:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    return text
