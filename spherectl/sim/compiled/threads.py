"""Rows of a compiled step over threads: the one place that decides how many compute threads run.

The generated step (:mod:`.codegen`) is one serial, ``nogil`` numba function
of a row range ``[r0, r1)``; :func:`run_rows` splits the ``N`` rows of a block
into contiguous chunks and runs them on a process-wide thread pool. Rows are
independent, so the result does not depend on the split (bit for bit). One
compiled variant thus serves ``N = 1`` and ``N > 1``.

The thread count is :func:`threads`: the innermost :func:`thread_limit` of the
calling thread, else :func:`set_threads`, else ``numba.config.NUMBA_NUM_THREADS``
(which honours ``$NUMBA_NUM_THREADS``; the number of CPUs by default). A Dask
task of :func:`spherectl.run_study` runs under ``thread_limit(1)``: a worker
then runs as many compute threads as it has task threads (``threads_per_worker``),
not ``threads_per_worker x`` CPUs.

Examples
--------
>>> from spherectl.sim.compiled import threads, thread_limit
>>> with thread_limit(1):
...     threads()
1
"""
from __future__ import annotations

import contextlib
import itertools
import threading
from concurrent.futures import ThreadPoolExecutor

__all__ = ["threads", "set_threads", "thread_limit", "run_rows", "MIN_ROWS"]

#: Fewest rows per chunk worth a thread (smaller batches run in the calling thread).
MIN_ROWS = 16

_local = threading.local()
_state = {"threads": None, "pool": None, "size": 0}
_lock = threading.Lock()


def _default():
    try:
        import numba

        return max(1, int(numba.config.NUMBA_NUM_THREADS))
    except Exception:  # pragma: no cover - numba is present whenever a step is compiled
        import os

        return os.cpu_count() or 1


def threads():
    """Compute threads a compiled step of the calling thread may use (at least 1)."""
    lim = getattr(_local, "limit", None)
    base = _state["threads"] or _default()
    return max(1, min(base, lim) if lim is not None else base)


def set_threads(n):
    """Set the process-wide compute thread count of compiled steps (None: the default); returns the old value."""
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise ValueError(f"threads must be a positive integer or None, got {n!r}")
    old = _state["threads"]
    _state["threads"] = n
    return old


@contextlib.contextmanager
def thread_limit(n):
    """Limit the compiled steps run by the calling thread to ``n`` compute threads (nestable)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"thread_limit needs a positive integer, got {n!r}")
    old = getattr(_local, "limit", None)
    _local.limit = n if old is None else min(old, n)
    try:
        yield
    finally:
        _local.limit = old


def _pool(n):
    with _lock:
        if _state["pool"] is None or _state["size"] < n:
            old = _state["pool"]
            _state["pool"] = ThreadPoolExecutor(max_workers=n, thread_name_prefix="spherectl-step")
            _state["size"] = n
            if old is not None:
                old.shutdown(wait=False)
        return _state["pool"]


def run_rows(step, N, args):
    """``step(r0, r1, *args)`` over the rows ``[0, N)``, in chunks on :func:`threads` threads."""
    nt = min(threads(), N // MIN_ROWS)
    if nt <= 1:
        step(0, N, *args)
        return
    nc = min(4 * nt, N // MIN_ROWS)  # a few chunks per thread: balance rows that stop early
    edges = [N * i // nc for i in range(nc + 1)]
    pool = _pool(nt - 1)
    nxt = itertools.count()  # next chunk; next() on a count is atomic under the GIL

    def work():
        for i in iter(lambda: next(nxt), None):
            if i >= nc:
                return
            step(edges[i], edges[i + 1], *args)

    futs = [pool.submit(work) for _ in range(nt - 1)]
    work()  # the calling thread works too
    for f in futs:
        f.result()
