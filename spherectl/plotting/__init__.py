"""Matplotlib figures (each function returns a Figure and never calls ``plt.show``)."""
from .capability import plot_capability
from .responses import AXIS_NAMES, plot_shaft_path, plot_tracking, save_figure
from .studies import plot_actuator_limits, plot_comparison, plot_lambda_sweep

__all__ = ["plot_capability", "plot_tracking", "plot_shaft_path", "save_figure", "plot_lambda_sweep",
           "plot_comparison", "plot_actuator_limits", "AXIS_NAMES"]
