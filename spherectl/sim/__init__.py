"""Simulation: ``simulate()`` over python-control's simulator and the one stepping engine
(fused kernels, compiled when available), batch simulation of many scenarios, Monte Carlo / sweep
studies (in-process or on Dask)."""
from .._backend import backend, get_backend, numba_available, set_backend
from .._validation import SimulationError
from .batch import BatchResult, progress_bar, run_batch
from .engine import REASONS, EngineResult, run_engine, run_sampled
from .fused import FusedLoop, UnsupportedBlock
from .metrics_stream import METRIC_NAMES, StreamingMetrics
from .scenarios import batched_kernels, normalise_scenarios, param_kernels, scenario_count, take_scenarios
from .initial import initial_state, initial_states
from .simulate import METHODS, SimulationResult, simulate, time_grid
from .fingerprint import loop_fingerprint
from .studies import StudyChunkWarning, Table, monte_carlo, run_study, sweep
from .stack import stack_loops

__all__ = ["simulate", "initial_state", "initial_states", "time_grid", "METHODS", "SimulationResult",
           "SimulationError", "FusedLoop", "UnsupportedBlock", "run_engine", "run_sampled", "EngineResult", "REASONS",
           "run_batch", "BatchResult", "take_scenarios", "scenario_count", "normalise_scenarios", "batched_kernels",
           "param_kernels", "progress_bar", "StreamingMetrics", "METRIC_NAMES",
           "run_study", "monte_carlo", "sweep", "Table", "StudyChunkWarning", "loop_fingerprint",
           "set_backend", "get_backend", "backend", "numba_available", "stack_loops"]
