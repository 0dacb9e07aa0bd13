"""Summing junction and actuator (torque saturation) blocks."""
from __future__ import annotations

import dataclasses
import functools

import numpy as np

from ..blocks import Kernel, make_block, param, port

__all__ = ["torque_sum", "torque_saturation", "zero_torque", "SumKernel", "SaturationKernel", "ZeroKernel"]


@dataclasses.dataclass(frozen=True)
class SumKernel(Kernel):
    """Sum of ``n`` vector inputs of width 3 (summed in order, ``u0 + u1 + ...``)."""

    n: int = param(structural=True, doc="number of summed inputs")

    def ports(self):
        return tuple(port(f"u{j}") for j in range(self.n)), (), (port("y"),)

    def law_function(self, kind):
        return _sum_law(self.n) if kind == "output" else None


@functools.lru_cache(maxsize=None)
def _sum_law(n):
    """The law ``u0 + u1 + ... + u{n-1}`` (its source kept for the twin generators)."""
    names = [f"u{j}" for j in range(n)]
    src = f"def sum_law({', '.join(names)}):\n    return {' + '.join(names)}\n"
    ns = {}
    exec(src, ns)  # noqa: S102 - a fixed template over integer-named arguments
    ns["sum_law"].__law_source__ = src
    return ns["sum_law"]


def torque_sum(inputs=("tau_eq", "tau_sw"), output="tau_cmd", *, name="sum", dt=0):
    """Summing junction: ``output = sum of the named 3-vector inputs``."""
    inputs = list(inputs)
    if not inputs:
        raise ValueError("torque_sum needs at least one input name")
    return make_block(SumKernel(len(inputs)), inputs=inputs, outputs=[output], name=name, dt=dt)


@dataclasses.dataclass(frozen=True)
class SaturationKernel(Kernel):
    """``tau = clip(tau_cmd, -limit, limit)`` per axis (``inf``: ideal actuator)."""

    limit: np.ndarray = param(axis=True, rule="positive_inf", doc="torque limit (N m); inf: none")
    inputs, outputs = (port("tau_cmd"),), (port("tau"),)

    @staticmethod
    def law_output(tau_cmd, limit):
        return np.clip(tau_cmd, -limit, limit)


def torque_saturation(limit=np.inf, *, name="actuator", dt=0):
    """Actuator block ``tau = clip(tau_cmd, -limit, +limit)`` per axis.

    ``limit = inf`` (default) gives an ideal actuator that passes
    ``tau_cmd`` through unchanged; a per-axis ``inf`` leaves that axis
    unlimited (``[0.5, inf, 0.5]``). NaN, ``-inf`` and limits ``<= 0`` are refused.

    Examples
    --------
    >>> torque_saturation(0.5).output(0, [], [1.0, -0.2, -3.0]).tolist()
    [0.5, -0.2, -0.5]
    """
    return make_block(SaturationKernel(limit), inputs=["tau_cmd"], outputs=["tau"], name=name, dt=dt)


@dataclasses.dataclass(frozen=True)
class ZeroKernel(Kernel):
    """A block with no inputs whose 3-vector output is zero."""

    inputs, outputs = (), (port("y"),)

    @staticmethod
    def law_output():
        return 0.0


def zero_torque(output="tau_eq", *, name="equivalent", dt=0):
    """A block that outputs zero on ``output``: e.g. "no equivalent part" in a sliding-mode loop.

    Examples
    --------
    >>> zero_torque().output(0, [], []).tolist()
    [0.0, 0.0, 0.0]
    """
    return make_block(ZeroKernel(), inputs=[], outputs=[output], name=name, dt=dt)
