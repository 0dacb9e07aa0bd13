"""Controller blocks (each a python-control IO system) and named presets."""
from .surface import tracking_error, filtered_derivative, sliding_surface
from .model_based import model_equivalent, computed_torque
from .switching import switching_law, modified_pd_switching, LAWS
from .fuzzy_equivalent import fuzzy_equivalent, fuzzy_gains
from .envelope import Envelope, EnvelopeWarning
from .fuzzy_scaling import FuzzyScaling, fuzzy_scaling, reference_torque_bound, DESIGN_REFERENCE
from .adaptive_fuzzy import adaptive_fuzzy_equivalent, rule_strengths
from .adaptive import adaptive_switching
from .super_twisting import super_twisting, sta_gains
from .pid import pid
from .junctions import torque_sum, torque_saturation, zero_torque
from .presets import Controller, controller, PRESETS, DEFAULT_GAINS

__all__ = [
    "tracking_error", "filtered_derivative", "sliding_surface", "model_equivalent", "computed_torque",
    "switching_law", "modified_pd_switching", "LAWS", "fuzzy_equivalent", "fuzzy_gains",
    "Envelope", "EnvelopeWarning", "FuzzyScaling", "fuzzy_scaling", "reference_torque_bound", "DESIGN_REFERENCE", "adaptive_fuzzy_equivalent",
    "rule_strengths",
    "adaptive_switching", "super_twisting", "sta_gains", "pid", "torque_sum", "torque_saturation", "zero_torque", "Controller", "controller",
    "PRESETS", "DEFAULT_GAINS",
]
