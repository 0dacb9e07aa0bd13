"""Compiled (numba) simulation of whole sampled loops.

Every block kernel has a numba *twin* (:mod:`.registry`): generated from its elementwise laws, or hand-written
beside the kernel and named by its ``twin`` attribute;
:func:`compile_loop` fuses a :class:`~spherectl.sim.fused.FusedLoop`'s ordered
block graph into one generated, njit-compiled step function that loops over
time and over scenarios inside compiled code (:mod:`.codegen`); the step is
described as data by a :class:`~.spec.LoopSpec` (block order, wiring, kernel
parameters), the natural input of a C generator.

numba is optional: without it (or under ``spherectl.set_backend("numpy")``)
:func:`compile_loop` raises :class:`NotCompilable` and callers use NumPy.
"""
from .loop import FAILURE_CODES, CompiledLoop, compile_loop, simulate_compiled
from .registry import NotCompilable, Param, Twin, evaluate_twin, register_twin, registered_kernels, twin_for
from .spec import BlockSpec, LoopSpec, loop_spec
from .threads import set_threads, thread_limit, threads

__all__ = ["compile_loop", "CompiledLoop", "simulate_compiled", "FAILURE_CODES", "NotCompilable", "Twin", "Param",
           "register_twin", "twin_for", "registered_kernels", "evaluate_twin", "LoopSpec", "BlockSpec", "loop_spec",
           "threads", "set_threads", "thread_limit"]
