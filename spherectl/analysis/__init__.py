"""Analysis: tracking and control-effort metrics, linearised loop analysis."""
from .metrics import (
    rms, max_abs, iae, itae, ise, control_energy, chattering_index, ChatteringIndex,
    step_metrics, StepMetrics, signal, time_to_band, DEFAULT_CHATTER_CUTOFF,
)

__all__ = [
    "rms", "max_abs", "iae", "itae", "ise", "control_energy", "chattering_index", "ChatteringIndex",
    "step_metrics", "StepMetrics", "signal", "time_to_band", "DEFAULT_CHATTER_CUTOFF",
]
