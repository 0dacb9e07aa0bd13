"""python-control blocks of the PM spherical actuator: torque model and current allocator.

The actuator chain of a loop is::

    controller --tau_cmd--> allocator --i--> torque model --tau--> plant
                               ^                  ^
                               q -----------------+---- (from the plant)

* :func:`torque_model_block`: inputs ``i[0..C-1]`` (coil currents, A) and
  ``q[0..2]``; output ``tau[0..2] = E_s(q)^T K(q) i`` (generalised torque).
* :func:`current_allocator`: inputs ``tau_cmd[0..2]`` and ``q[0..2]``; output
  ``i[0..C-1]``: ``T = E_s(q)^-T tau_cmd`` is allocated to the coils
  (:mod:`~spherectl.motor.allocation`).

Both are static (no states, direct feedthrough) and take ``dt`` (0 for
continuous-time loops, the sample time for sampled-data loops: python-control
only interconnects blocks with the same ``dt``). Because the signals are
named, either block can be swapped (e.g. an ideal actuator that passes
``tau_cmd`` straight to ``tau``) without touching the rest of the loop.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from ..blocks import KernelSystem
    from .torque_model import ActuatorLayout

import dataclasses
from typing import Any

import numpy as np

from .._validation import check_dt, check_positive
from ..blocks import Kernel, make_block, signal_names
from .allocation import RCOND, allocation_core, check_method
from .kinematics import E_stator, rotation_matrix, stator_from_generalized_torque
from .torque_model import _k_from_rotation, _layout

__all__ = ["TorqueModelKernel", "AllocatorKernel", "torque_model_block", "current_allocator", "actuator_chain"]


@dataclasses.dataclass(frozen=True)
class TorqueModelKernel(Kernel):
    """Math of the torque-model block: ``u = (i[0..C-1], q[0..2])`` -> ``tau = E_s^T K(q) i``."""
    twin = "spherectl.motor._twin_torque:TWIN_TORQUE_MODEL"  # hand twin, loaded lazily

    layout: Any

    nstates = 0
    feedthrough = True

    def output(self, t, x, u):
        u = np.asarray(u, dtype=float)
        n = self.layout.n_coils
        cur, q = u[..., :n], u[..., n:n + 3]
        T = np.einsum("...ac,...c->...a", _k_from_rotation(self.layout, rotation_matrix(q)), cur)
        return np.einsum("...ji,...j->...i", E_stator(q), T)


@dataclasses.dataclass(frozen=True)
class AllocatorKernel(Kernel):
    """Math of the allocator block: ``u = (tau_cmd[0..2], q[0..2])`` -> coil currents.

    ``i_max`` (A) may be stacked over a batch (shape ``(N,)``, one limit per
    scenario, :meth:`~spherectl.blocks.Kernel.batched`) for the limited
    methods; ``method``, ``layout`` and ``rcond`` are one value per batch.

    Examples
    --------
    >>> import numpy as np
    >>> k = current_allocator(i_max=2.0).kernel.batched(i_max=np.array([2.0, 0.01]))
    >>> i = k.output(0.0, np.zeros((2, 0)), [[0.05, 0.0, 0.0, 0.1, 0.0, 0.0]] * 2)
    >>> free = current_allocator().kernel.output(0.0, np.zeros((1, 0)), [[0.05, 0.0, 0.0, 0.1, 0.0, 0.0]])
    >>> bool(np.allclose(i[0], free[0])), float(np.abs(i[1]).max())   # 2 A is not reached; 10 mA is
    (True, 0.01)
    """
    twin = "spherectl.motor._twin_torque:TWIN_ALLOCATOR"  # hand twin, loaded lazily

    layout: Any
    method: str = "min_norm"
    i_max: float | None = None
    rcond: float = RCOND

    nstates = 0
    feedthrough = True
    constraints = {"i_max": "positive"}
    unbatchable = ("rcond",)

    def check_value(self, field, value, label):
        """``i_max`` is only meaningful for the limited methods (``"min_norm"`` has no limit)."""
        if field == "i_max" and self.method == "min_norm":
            raise ValueError(f"{label}: the allocator's method is 'min_norm' (no current limit); build it with "
                             "i_max (method 'scale' or 'bounded') to set a limit")

    def output(self, t, x, u):
        u = np.asarray(u, dtype=float)
        tau_cmd, q = u[..., :3], u[..., 3:6]
        T = stator_from_generalized_torque(q, tau_cmd)
        K = _k_from_rotation(self.layout, rotation_matrix(q))
        return allocation_core(K, T, self.i_max, self.method, self.rcond)[2]


def torque_model_block(layout: ActuatorLayout | None = None, *, dt: float = 0, name: str = "torque_model") -> KernelSystem:
    """Orientation-varying torque model as a python-control ``NonlinearIOSystem``.

    Inputs ``i[0..C-1]`` (coil currents, A) then ``q[0..2]`` (rad); output
    ``tau[0..2] = E_s(q)^T K(q) i`` (generalised torque, N m). Static.

    Parameters
    ----------
    layout : ActuatorLayout, optional
        Default :meth:`~spherectl.motor.torque_model.ActuatorLayout.default`.
    dt : float
        0 (continuous) or the sample time of a sampled-data loop.
    name : str
        System name.

    Examples
    --------
    >>> import numpy as np
    >>> tm = torque_model_block()
    >>> tm.ninputs, tm.output_labels
    (27, ['tau[0]', 'tau[1]', 'tau[2]'])
    >>> tm.output(0, [], np.zeros(27)).tolist()
    [0.0, 0.0, 0.0]
    """
    lay = _layout(layout)
    dt = check_dt(dt)
    inputs = signal_names("i", lay.n_coils) + signal_names("q")
    return make_block(TorqueModelKernel(lay), inputs=inputs, outputs=signal_names("tau"), name=name, dt=dt)


def current_allocator(layout: ActuatorLayout | None = None, i_max: float | None = None, *,
                      method: str | None = None, dt: float = 0, name: str = "allocator",
                      rcond: float = RCOND) -> KernelSystem:
    """Current allocator as a python-control ``NonlinearIOSystem``.

    Inputs ``tau_cmd[0..2]`` (generalised torque, N m) then ``q[0..2]``;
    outputs ``i[0..C-1]`` (A). The command is converted to the physical
    stator torque ``T = E_s(q)^-T tau_cmd`` (raises
    :class:`~spherectl.SingularOrientationError` near ``beta = +-90 deg``)
    and allocated. Static.

    Parameters
    ----------
    layout : ActuatorLayout, optional
    i_max : float, optional
        Per-coil current limit (A). None: no limit (minimum-norm currents).
    method : {"min_norm", "scale", "bounded"}, optional
        Default ``"min_norm"`` without ``i_max`` and ``"scale"`` (vectorised,
        direction-preserving rescale of the min-norm currents, see
        :mod:`~spherectl.motor.allocation`) with it. ``"bounded"`` solves a
        bounded least-squares problem at every evaluation (exact but slower).
    dt : float
        0 (continuous) or the sample time.
    name : str
    rcond : float
        Singular-value cut-off; at a rank-deficient ``K(q)`` the
        least-squares (minimum-norm) currents are returned, never NaN.

    Examples
    --------
    >>> import numpy as np
    >>> alloc = current_allocator(i_max=2.0)
    >>> alloc.input_labels[:4], alloc.noutputs
    (['tau_cmd[0]', 'tau_cmd[1]', 'tau_cmd[2]', 'q[0]'], 24)
    >>> bool(np.max(np.abs(alloc.output(0, [], [50.0, 0, 0, 0.1, 0, 0])) <= 2.0 + 1e-12))
    True
    """
    lay = _layout(layout)
    dt = check_dt(dt)
    method, i_max = check_method(method, i_max, limited_default="scale")
    rcond = check_positive(rcond, "rcond")
    kern = AllocatorKernel(lay, method=method, i_max=i_max, rcond=rcond)
    return make_block(kern, inputs=signal_names("tau_cmd") + signal_names("q"),
                      outputs=signal_names("i", lay.n_coils), name=name, dt=dt)


def actuator_chain(layout: ActuatorLayout | None = None, i_max: float | None = None, dt: float = 0, *,
                   method: str | None = None,
                   names: tuple[str, str] = ("allocator", "torque_model")) -> tuple[KernelSystem, KernelSystem]:
    """The allocator and the torque model, ready for ``control.interconnect``.

    ``tau_cmd`` -> allocator -> ``i`` -> torque model -> ``tau``; both read ``q``.

    Returns
    -------
    (allocator, torque_model) : tuple of KernelSystem

    Examples
    --------
    >>> import numpy as np, control
    >>> alloc, tm = actuator_chain()
    >>> act = control.interconnect([alloc, tm], inputs=alloc.input_labels, outputs=tm.output_labels)
    >>> tau = act.output(0, [], [0.01, -0.02, 0.005, 0.1, -0.2, 0.3])
    >>> bool(np.allclose(tau, [0.01, -0.02, 0.005]))
    True
    """
    lay = _layout(layout)
    if len(names) != 2 or not all(isinstance(n, str) for n in names):
        raise ValueError(f"names must be two strings (allocator, torque model), got {names!r}")
    alloc = current_allocator(lay, i_max, method=method, dt=dt, name=names[0])
    tm = torque_model_block(lay, dt=dt, name=names[1])
    return alloc, tm
