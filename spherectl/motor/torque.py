"""Orientation-varying torque of a PM spherical actuator: model, current allocation, capability.

A facade over :mod:`~spherectl.motor.torque_model` (``K(q)``, layouts,
profiles), :mod:`~spherectl.motor.allocation` (coil currents for a torque)
and :mod:`~spherectl.motor.capability` (torque capability over the
workspace). The python-control blocks are in
:mod:`~spherectl.motor.torque_blocks`.

Examples
--------
>>> import numpy as np
>>> from spherectl.motor.torque import ActuatorLayout, torque_matrix, allocate_currents
>>> lay = ActuatorLayout.default()
>>> q = np.array([0.1, 0.2, 0.0])
>>> r = allocate_currents(q, [0.05, 0.0, -0.02], layout=lay)
>>> bool(np.allclose(torque_matrix(q, lay) @ r.currents, [0.05, 0.0, -0.02]))
True
"""
from .torque_model import ALIGNED_TOL, ActuatorLayout, TorqueProfile, generalized_torque, stator_torque, torque_matrix
from .allocation import (
    ALLOCATION_METHODS, DEFAULT_I_MAX, RCOND, AllocationResult, RankDeficientWarning, allocate_currents,
    allocate_for_matrix, condition_number, torque_rank,
)
from .capability import CapabilityMap, capability_radius, torque_capability, zonotope_inradius

__all__ = [
    "TorqueProfile", "ActuatorLayout", "torque_matrix", "stator_torque", "generalized_torque", "ALIGNED_TOL",
    "AllocationResult", "RankDeficientWarning", "allocate_currents", "allocate_for_matrix",
    "condition_number", "torque_rank", "DEFAULT_I_MAX", "RCOND", "ALLOCATION_METHODS",
    "zonotope_inradius", "capability_radius", "torque_capability", "CapabilityMap",
]
