"""Matplotlib figures (each function returns a Figure, or an animation, and never calls ``plt.show``)."""
from .animation import animate_rotor
from .capability import plot_capability
from .decimate import DEFAULT_MAX_POINTS, minmax_decimate
from .responses import AXIS_NAMES, CONTROLLER_NAMES, chattering_window, plot_shaft_path, plot_tracking, scenario_title
from .saving import layout_once, save_figure
from .studies import METRIC_LABELS, metric_label, plot_actuator_limits, plot_comparison, plot_lambda_sweep

__all__ = ["plot_capability", "plot_tracking", "plot_shaft_path", "animate_rotor", "save_figure", "scenario_title",
           "chattering_window", "plot_lambda_sweep", "plot_comparison", "plot_actuator_limits", "metric_label",
           "METRIC_LABELS", "AXIS_NAMES", "CONTROLLER_NAMES", "minmax_decimate", "DEFAULT_MAX_POINTS",
           "layout_once"]
