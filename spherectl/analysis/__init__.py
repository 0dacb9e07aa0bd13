"""Analysis: tracking and control-effort metrics, linearised loop analysis."""
from .metrics import (
    rms, max_abs, iae, itae, ise, control_energy, chattering_index, ChatteringIndex,
    step_metrics, StepMetrics, signal, time_to_band, DEFAULT_CHATTER_CUTOFF,
)

__all__ = [
    "rms", "max_abs", "iae", "itae", "ise", "control_energy", "chattering_index", "ChatteringIndex",
    "step_metrics", "StepMetrics", "signal", "time_to_band", "DEFAULT_CHATTER_CUTOFF",
]

# the linear-analysis submodule (``sc.analysis.linear``), imported last: it needs the loop builders
from . import linear  # noqa: E402
from .linear import axis_margins, closed_loop_poles, hold_reference, linearize_loop, loop_transfer, pole_scan  # noqa: E402

from .torque_share import needed_torque, share_of  # noqa: E402

__all__ += ["needed_torque", "share_of", "linear", "linearize_loop", "closed_loop_poles", "loop_transfer", "axis_margins", "pole_scan",
            "hold_reference"]
