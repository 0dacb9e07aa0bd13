"""Fuzzy inference for the spherical-motor compensator (``spherectl.fuzzy``).

Exact Mamdani (piecewise-linear centroid/bisector/MOM/SOM/LOM computed
analytically) and Sugeno systems, multi-output systems, compiled lookup
tables, MATLAB ``.fis`` interop (every built-in membership type and method,
both file generations), the paper's Table 1 compensator and Table 2 lookup,
and plots.

Examples
--------
>>> from spherectl.fuzzy import paper_fis
>>> fis = paper_fis()
>>> round(fis(0.3, 1.2), 6)
23.962766
>>> fis(e=[-0.5, 0.5], edot=0.0).round(6).tolist()
[-42.5, 42.5]
"""
from .defuzz import (AggregatedSet, bisector, centroid, defuzzify, largest_of_maximum, mean_of_maximum,
                     smallest_of_maximum, weighted_average)
from .fis_io import FisNameWarning, read_fis, write_fis
from .inference import Constant, Linear, MamdaniFIS, SugenoFIS, SugenoOutput
from .interop import to_skfuzzy
from .lookup import LookupFIS
from .membership import (Bell, Complement, DiffSigmoid, Gaussian, Gaussian2, LeftShoulder, MembershipFunction, PiecewiseLinear,
                         PiShape, ProdSigmoid, RightShoulder, Sigmoid, Singleton, SShape, Trapezoid, Triangle, ZShape)
from .multi import MultiOutputFIS
from .paper import load_table1, load_table2, paper_fis, paper_table2, table2_discrepancy
from .plots import plot_rule_firing, plot_surface, plot_variable
from .rules import Clause, Rule, parse_rule, parse_rules, rule_table
from .variables import LinguisticVariable, evenly_spaced_triangles

__all__ = [
    "AggregatedSet", "Bell", "Clause", "Complement", "Constant", "DiffSigmoid", "Gaussian", "Gaussian2", "LeftShoulder", "Linear",
    "LinguisticVariable", "LookupFIS", "MamdaniFIS", "MembershipFunction", "MultiOutputFIS", "PiShape",
    "PiecewiseLinear", "ProdSigmoid", "RightShoulder", "Rule", "SShape", "Sigmoid", "Singleton", "SugenoFIS",
    "SugenoOutput", "Trapezoid", "Triangle", "ZShape", "bisector", "centroid", "defuzzify",
    "evenly_spaced_triangles", "largest_of_maximum", "load_table1", "load_table2", "mean_of_maximum",
    "paper_fis", "paper_table2", "parse_rule", "parse_rules", "plot_rule_firing", "plot_surface",
    "plot_variable", "read_fis", "FisNameWarning", "rule_table", "smallest_of_maximum", "table2_discrepancy", "to_skfuzzy",
    "weighted_average", "write_fis",
]
