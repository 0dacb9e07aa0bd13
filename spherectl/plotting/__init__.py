"""Matplotlib figures (each function returns a Figure and never calls ``plt.show``)."""
from .capability import plot_capability

__all__ = ["plot_capability"]
