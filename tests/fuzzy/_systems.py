"""Fuzzy systems shared by the fuzzy tests (imported as ``from _systems import ...``)."""
import spherectl.fuzzy as F


def odd_variables():
    """``(x, y, z)``: variables with shoulders, a trapezoid, a vertical edge and plateaus (x, z), and three
    even triangles (y), for testing the numba kernel beyond the paper's triangles."""
    x = F.LinguisticVariable("x", (0, 10), {"lo": F.Triangle(0, 0, 5), "mid": F.Trapezoid(2, 4, 6, 8),
                                            "drop": F.PiecewiseLinear([3, 3, 6], [0.2, 0.9, 0.0]),
                                            "hi": F.RightShoulder(5, 10)})
    y = F.LinguisticVariable("y", (-1, 1), F.evenly_spaced_triangles((-1, 1), ["n", "z", "p"]))
    z = F.LinguisticVariable("z", (0, 20), {"a": F.Trapezoid(0, 0, 4, 8), "b": F.Triangle(5, 10, 15),
                                            "c": F.PiecewiseLinear([10, 12, 16, 20], [0, 0.6, 0.6, 1.0])})
    return x, y, z
