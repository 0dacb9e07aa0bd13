"""Where the C implementation of each compiled twin function lives (package data ``.c`` files).

The algorithms with hand-written twins (plant RK4, exact Mamdani inference, adaptive FIS, noise and
the other sources) have one C implementation each, written once beside their kernel. Kernels declared
with elementwise laws have none here: their C is generated from the law (:mod:`.emit`). Each C function
``sc_<name>`` takes the twin's arguments in the twin's order: ``t, x, u, y`` (or ``xn`` for updates),
then one argument per :class:`~spherectl.sim.compiled.Param` (a scalar by value, an array as an
``sc_arr``/``sc_buf`` view of its data and shape, see ``_prelude.h``).
"""
from __future__ import annotations

import os
import re

from ..fuzzy._numba import _P_CMAX

_PKG = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

_DYN = "motor/_dynamics.c"
_MAM = "fuzzy/_mamdani.c"

#: twin function reference -> (C function, source files in dependency order)
C_FUNCTIONS: dict[str, tuple[str, tuple[str, ...]]] = {}


def _add(module, files, *names):
    for n in names:
        C_FUNCTIONS[f"{module}:{n}"] = (f"sc_{n}", tuple(files))


_add("spherectl.motor._twin_plant", [_DYN], "motor_output", "motor_update", "motor_update_dist", "motor_check")
_add("spherectl.controllers._twin_model", [_DYN, "controllers/_model_based.c"], "inverse_dynamics_output")
_add("spherectl.controllers._twin_model", ["controllers/_adaptive.c"], "adaptive_output", "adaptive_update")
_add("spherectl.controllers._twin_fuzzy", [_MAM, "controllers/_fuzzy_equivalent.c"], "fuzzy_mamdani_output")
_add("spherectl.controllers._twin_fuzzy", [_MAM, "controllers/_fuzzy_equivalent.c"], "fuzzy_lookup_output")  # one file holds both
_add("spherectl.controllers._twin_adaptive_fuzzy", ["controllers/_adaptive_fuzzy.c"], "adaptive_fuzzy_output", "adaptive_fuzzy_update")
_add("spherectl.signals._twin", ["signals/_sources.c"], "reference_output", "circle_output", "step_output", "ramp_output", "sine_output",
     "noise_output", "step_disturbance_output", "sine_disturbance_output", "disturbance_sum_output")

#: array arguments of which a C function reads only the leading entries: ``{(C function, argument): n}``.
#: The exported tables keep only those (the exact FIS's ``P`` carries the numba grid fast path's tables
#: after its ``_P_CMAX + 1`` general entries; the C kernel reads the general ones).
C_LEADING: dict[tuple[str, str], int] = {("sc_fuzzy_mamdani_output", "P"): _P_CMAX + 1}

_TEXT: dict[str, str] = {}


def source_text(rel):
    """Text of a package C source (``rel`` relative to the spherectl package)."""
    if rel not in _TEXT:
        with open(os.path.join(_PKG, rel), encoding="utf-8") as f:
            _TEXT[rel] = f.read()
    return _TEXT[rel]


_BY_NAME = {ref.split(":")[1]: v for ref, v in C_FUNCTIONS.items()}


def c_function(ref):
    """``(C name, files)`` of a twin function reference (``module:name``), or None when it has no C
    implementation. Found by the full reference, else by the function name (a twin that moved module)."""
    if ref is None:
        return None
    return C_FUNCTIONS.get(ref) or _BY_NAME.get(ref.split(":")[-1])


def parameter_names(cname, files):
    """Names of the C function's arguments after ``t, x, u, y`` (read from its definition)."""
    for rel in files:
        m = re.search(r"\b" + re.escape(cname) + r"\s*\(([^)]*)\)\s*\{", source_text(rel))
        if m:
            args = [a.strip() for a in m.group(1).replace("\n", " ").split(",")]
            return [re.split(r"[\s*]+", a)[-1] for a in args[4:]]
    raise LookupError(f"C function {cname} not found in {files}")
