"""Reference trajectories and disturbance sources as python-control blocks.

References (no inputs; outputs ``qd``, ``qd_dot``, ``qd_ddot``, 3 each, analytic
derivatives): :func:`circle`, :func:`step`, :func:`ramp`, :func:`sine`,
:func:`from_callable`, and :func:`make_reference` by name.

Disturbances (no inputs; outputs ``d[0..2]``): :func:`band_limited_white_noise`
(Simulink semantics, reproducible counter-based noise), :func:`step_disturbance`,
:func:`sine_disturbance`, :func:`sum_disturbances`, :func:`make_disturbance`;
:func:`noise_power_for_fraction` sizes the noise relative to a signal's power.
"""
from .disturbance import (
    DISTURBANCES,
    NoiseKernel,
    SineDisturbanceKernel,
    StepDisturbanceKernel,
    SumKernel,
    band_limited_white_noise,
    make_disturbance,
    noise_power_for_fraction,
    sine_disturbance,
    step_disturbance,
    sum_disturbances,
)
from .noise import standard_normal
from .references import (
    CIRCLE_MARGIN,
    REFERENCE_OUTPUTS,
    REFERENCES,
    CallableKernel,
    CircleKernel,
    RampKernel,
    SignalKernel,
    SineKernel,
    StepKernel,
    circle,
    from_callable,
    make_reference,
    ramp,
    sine,
    step,
)

__all__ = [
    "circle", "step", "ramp", "sine", "from_callable", "REFERENCES", "make_reference",
    "band_limited_white_noise", "noise_power_for_fraction", "step_disturbance", "sine_disturbance",
    "sum_disturbances", "DISTURBANCES", "make_disturbance", "standard_normal",
    "SignalKernel", "CircleKernel", "StepKernel", "RampKernel", "SineKernel", "CallableKernel",
    "NoiseKernel", "StepDisturbanceKernel", "SineDisturbanceKernel", "SumKernel",
    "CIRCLE_MARGIN", "REFERENCE_OUTPUTS",
]
