"""The paper's fuzzy compensator: Table 1 rule base and the printed Table 2 lookup.

Table 1 (``data/table1_rules.csv``) is a 7x7 rule base: rows ``e`` terms
NB..PB, columns ``edot`` terms FL..FR, entries output terms LL..LR.  The
sets are seven evenly spaced triangles per variable with peaks at the ends of
the universes (``e`` in [-1, 1], ``edot`` in [-6, 6], ``tau`` in [-85, 85]);
min AND, min implication, max aggregation, centroid.

Defuzzification domain.  The end output triangles LL/LR peak at -85/85 and
extend one spacing (170/6) past the universe.  :func:`paper_fis` integrates
over their whole support (``defuzz_domain="support"``): then a fully fired LL
gives exactly -85, the outputs span exactly [-85, 85], and the surface is odd.
Truncating at the universe (MATLAB/scikit-fuzzy/fuzzylite semantics,
``defuzz_domain="universe"``) would cap the surface at +-75.56, while the
printed Table 2 reaches -85 and 84 in its corners.

Table 2 (``data/table2_lookup.csv``) is the printed 13x13 lookup; its row
values (-0.83, -0.66, -0.5, -0.33, -0.16, ...) are used exactly as printed for
the grid (they are not the nominal multiples of 1/6).  Table 2 is *not* the
Table 1 surface and is not odd-symmetric (e.g. 6 at (0, 0), -54 at (-1, 6)
where Table 1 gives 0); :func:`table2_discrepancy` measures how far it is.

Examples
--------
>>> from spherectl.fuzzy import paper_fis, paper_table2
>>> fis = paper_fis()
>>> round(fis(-1, -6), 9), abs(round(fis(0, 0), 9)), round(fis(1, 6), 9)
(-85.0, 0.0, 85.0)
>>> paper_table2()(0.0, 0.0)
6.0
"""
from __future__ import annotations

import csv
import io
from importlib import resources

import numpy as np

from .inference import MamdaniFIS
from .lookup import LookupFIS
from .rules import rule_table
from .variables import LinguisticVariable

__all__ = ["E_LABELS", "EDOT_LABELS", "TAU_LABELS", "load_table1", "load_table2", "paper_fis",
           "paper_table2", "table2_discrepancy"]

E_LABELS = ("NB", "NM", "NS", "Z", "PS", "PM", "PB")
EDOT_LABELS = ("FL", "ML", "SL", "Z", "SR", "MR", "FR")
TAU_LABELS = ("LL", "ML", "SL", "Z", "SR", "MR", "LR")
E_RANGE, EDOT_RANGE, TAU_RANGE = (-1.0, 1.0), (-6.0, 6.0), (-85.0, 85.0)


def _read(name):
    text = resources.files("spherectl.fuzzy").joinpath("data", name).read_text(encoding="utf-8")
    return list(csv.reader(io.StringIO(text)))


def load_table1():
    """Table 1 as ``(e_labels, edot_labels, table)`` (table[i][j] = output label).

    Examples
    --------
    >>> e, d, t = load_table1()
    >>> t[0][0], t[3][3], t[6][6]
    ('LL', 'Z', 'LR')
    """
    rows = [r for r in _read("table1_rules.csv") if r]
    cols = [c.strip() for c in rows[0][1:]]
    labels = [r[0].strip() for r in rows[1:]]
    table = [[c.strip() for c in r[1:]] for r in rows[1:]]
    if tuple(labels) != E_LABELS or tuple(cols) != EDOT_LABELS:
        raise ValueError("table1_rules.csv has unexpected labels")
    return labels, cols, table


def load_table2():
    """Printed Table 2 as ``(e_values, edot_values, values)`` arrays.

    Examples
    --------
    >>> e, d, v = load_table2()
    >>> v.shape, float(e[1]), float(d[0])
    ((13, 13), -0.83, -6.0)
    """
    rows = [r for r in _read("table2_lookup.csv") if r]
    d = np.array([float(c) for c in rows[0][1:]])
    e = np.array([float(r[0]) for r in rows[1:]])
    v = np.array([[float(c) for c in r[1:]] for r in rows[1:]])
    return e, d, v


def paper_fis(*, defuzz_domain="support", backend="auto", ends="triangle"):
    """The Table 1 Mamdani compensator ``tau = f(e, edot)``.

    Parameters
    ----------
    defuzz_domain : {"support", "universe"}
        See the module docstring; ``"support"`` (default) reproduces the
        +-85 corners of the paper.
    backend : {"auto", "numpy", "numba"}
    ends : {"triangle", "shoulder"}
        End terms of the sets (inputs are clipped, so this only changes the
        output sets; ``"shoulder"`` requires ``defuzz_domain="universe"``).

    Examples
    --------
    >>> fis = paper_fis()
    >>> fis.input_ranges, fis.output_range
    ([(-1.0, 1.0), (-6.0, 6.0)], (-85.0, 85.0))
    >>> round(fis(0.5, 0.0), 6)
    42.5
    """
    el, dl, table = load_table1()
    e = LinguisticVariable.evenly_spaced("e", E_RANGE, el, ends=ends)
    edot = LinguisticVariable.evenly_spaced("edot", EDOT_RANGE, dl, ends=ends)
    tau = LinguisticVariable.evenly_spaced("tau", TAU_RANGE, TAU_LABELS, ends=ends)
    return MamdaniFIS([e, edot], tau, rule_table([e, edot], tau, table), and_method="min",
                      implication="min", aggregation="max", defuzzification="centroid",
                      defuzz_domain=defuzz_domain, backend=backend, name="paper_table1")


def paper_table2():
    """The printed Table 2 as a :class:`LookupFIS` on its 13x13 (printed) grid.

    Examples
    --------
    >>> lut = paper_table2()
    >>> lut(-1, 6), lut(1, -6)
    (-54.0, 66.0)
    """
    e, d, v = load_table2()
    return LookupFIS([e, d], v, ["e", "edot"], "tau", [E_RANGE, EDOT_RANGE], TAU_RANGE, name="paper_table2")


def table2_discrepancy(fis=None) -> dict:
    """How far the printed Table 2 is from the exact Table 1 surface.

    Compares at the 169 printed grid points (printed coordinates).

    Returns
    -------
    dict
        ``max_abs``, ``rms``, ``mean_abs`` of ``table2 - exact``;
        ``argmax`` = ``(e, edot, table2, exact)`` of the largest difference;
        ``odd_symmetric`` (bool) and ``max_odd_residual`` =
        ``max |T(e, edot) + T(-e, -edot)|`` over the table; ``exact_odd_residual``
        for the exact surface; ``t2_at_origin`` and ``t2_at_(-1,6)``.

    Examples
    --------
    >>> d = table2_discrepancy()
    >>> d["odd_symmetric"], d["max_abs"] > 10
    (False, True)
    """
    fis = paper_fis() if fis is None else fis
    e, dd, v = load_table2()
    E, D = np.meshgrid(e, dd, indexing="ij")
    exact = fis(E, D)
    diff = v - exact
    i, j = np.unravel_index(np.argmax(np.abs(diff)), diff.shape)
    odd = v + v[::-1, ::-1]
    return {
        "max_abs": float(np.abs(diff).max()),
        "rms": float(np.sqrt(np.mean(diff**2))),
        "mean_abs": float(np.abs(diff).mean()),
        "argmax": (float(e[i]), float(dd[j]), float(v[i, j]), float(exact[i, j])),
        "odd_symmetric": bool(np.abs(odd).max() < 1e-9),
        "max_odd_residual": float(np.abs(odd).max()),
        "exact_odd_residual": float(np.abs(exact + exact[::-1, ::-1]).max()),
        "t2_at_origin": float(v[6, 6]),
        "t2_at_(-1,6)": float(v[0, 12]),
    }
