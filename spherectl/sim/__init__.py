"""Simulation: ``simulate()`` over python-control's simulator and the fused kernel path."""
from .simulate import simulate, initial_state, time_grid, METHODS
from .fused import FusedLoop, UnsupportedBlock

__all__ = ["simulate", "initial_state", "time_grid", "METHODS", "FusedLoop", "UnsupportedBlock"]
