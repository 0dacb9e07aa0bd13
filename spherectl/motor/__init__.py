"""Spherical-motor rotor: parameters, kinematics, dynamics kernels and the plant block."""
from .params import MotorParams, ParamBatch, steel_rotor_inertia
from .kinematics import (
    rotation_matrix, euler_from_matrix, E_body, E_stator, body_rates, stator_rates,
    generalized_from_stator_torque, generalized_from_body_torque, stator_from_generalized_torque,
    shaft_direction, euler_from_pointing, dh_table, dh_forward, SINGULAR_COS,
)
from .dynamics import (
    inertia_matrix, paper_coriolis_matrix, paper_centrifugal_matrix, coriolis_matrix,
    gravity_torque, bias_torque, forward_dynamics, inverse_dynamics, kinetic_energy,
    potential_energy, angular_momentum,
)
from .plant import spherical_motor, linearize_plant, MotorKernel, STATE_NAMES
from .torque import *  # noqa: F401,F403  (torque model, allocation, capability)
from .torque import __all__ as _torque_all
from .torque_blocks import torque_model_block, current_allocator, actuator_chain, TorqueModelKernel, AllocatorKernel

__all__ = [
    "MotorParams", "ParamBatch", "steel_rotor_inertia",
    "rotation_matrix", "euler_from_matrix", "E_body", "E_stator", "body_rates", "stator_rates",
    "generalized_from_stator_torque", "generalized_from_body_torque", "stator_from_generalized_torque",
    "shaft_direction", "euler_from_pointing", "dh_table", "dh_forward", "SINGULAR_COS",
    "inertia_matrix", "paper_coriolis_matrix", "paper_centrifugal_matrix", "coriolis_matrix",
    "gravity_torque", "bias_torque", "forward_dynamics", "inverse_dynamics", "kinetic_energy",
    "potential_energy", "angular_momentum",
    "spherical_motor", "linearize_plant", "MotorKernel", "STATE_NAMES",
    "torque_model_block", "current_allocator", "actuator_chain", "TorqueModelKernel", "AllocatorKernel",
    *_torque_all,
]
