"""spherectl: modelling and robust nonlinear / fuzzy control of 3-DOF spherical motors.

Built on python-control: the plant and every controller part are
``control.NonlinearIOSystem`` blocks with named signals, wired with
``control.interconnect``; their math lives once, in vectorised NumPy kernels
that the fast simulators call directly.

Conventions: ``q = (alpha, beta, gamma)`` intrinsic X-Y-Z Euler angles,
``tau`` the generalised torque in Euler coordinates, tracking error
``e = q_d - q``, sliding surface ``S = edot + lambda e``. SI units, radians.
"""
from ._validation import SimulationError, SingularOrientationError
from .motor import (
    MotorParams, spherical_motor, linearize_plant,
    rotation_matrix, euler_from_matrix, shaft_direction, euler_from_pointing,
    forward_dynamics, inverse_dynamics, inertia_matrix, kinetic_energy, angular_momentum,
    generalized_from_stator_torque, generalized_from_body_torque, stator_from_generalized_torque,
    ActuatorLayout, TorqueProfile, torque_matrix, allocate_currents, AllocationResult, RankDeficientWarning,
    capability_radius, torque_capability, CapabilityMap, torque_model_block, current_allocator, actuator_chain,
)
from .motor import condition_number as torque_condition_number

from . import analysis, controllers, experiments, fuzzy, motor, plotting, signals, sim
from . import references  # the short name of spherectl.signals.references (a thin module, spherectl/references.py)
from .controllers import Controller, controller, PRESETS, Envelope, EnvelopeWarning
from .loops import check_loop, closed_loop, replace_block
from .sim import simulate, run_batch, run_study, monte_carlo, sweep, Table, set_backend, stack_loops
from . import tuning
from . import hardware  # issue 21: sensor, estimators, delay, coil drive
from .tuning import tune, TuneResult

from ._version import __version__

__all__ = [
    "__version__", "SingularOrientationError", "SimulationError", "analysis", "controllers", "experiments", "fuzzy", "motor", "plotting", "signals",
    "sim", "references",
    "Controller", "controller", "PRESETS", "Envelope", "EnvelopeWarning", "closed_loop", "replace_block", "check_loop", "simulate",
    "run_batch", "run_study", "monte_carlo", "sweep", "Table", "set_backend", "stack_loops", "tuning", "tune",
    "TuneResult", "hardware",
    "MotorParams", "spherical_motor", "linearize_plant",
    "rotation_matrix", "euler_from_matrix", "shaft_direction", "euler_from_pointing",
    "forward_dynamics", "inverse_dynamics", "inertia_matrix", "kinetic_energy", "angular_momentum",
    "generalized_from_stator_torque", "generalized_from_body_torque", "stator_from_generalized_torque",
    "ActuatorLayout", "TorqueProfile", "torque_matrix", "allocate_currents", "AllocationResult",
    "RankDeficientWarning", "capability_radius", "torque_capability", "CapabilityMap", "torque_model_block",
    "current_allocator", "actuator_chain", "torque_condition_number",
]
