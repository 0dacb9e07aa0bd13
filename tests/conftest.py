import matplotlib

matplotlib.use("Agg")

import pytest


@pytest.fixture
def hand_gains(monkeypatch):
    """Pin every preset to its hand-set defaults (``presets.HAND_GAINS``).

    For tests whose expected values are derived for those gains (analytic
    margins of CTC at omega = 20, a row that must diverge at a given K, ...).
    The shipped tuned defaults are checked by tests/test_tuning.py and measured
    by ``spherectl reproduce``.
    """
    from spherectl.controllers import presets

    for name, g in presets.HAND_GAINS.items():
        monkeypatch.setitem(presets.DEFAULT_GAINS, name, dict(g))


def pytest_sessionfinish(session):
    """Collect once and freeze the heap before the session reports back to pytest-xdist's controller.

    Why: when the controller closes a worker, execnet gives the worker's main thread 5 s to finish and
    then sends the worker a SIGINT. After it has reported ``workerfinished`` the worker still runs
    pytest's unraisable-exception cleanup, a full ``gc.collect()``; with this suite's large heap
    (compiled loops, figures, python-control systems) that collection took longer than 5 s on a loaded
    machine, and the SIGINT became a ``KeyboardInterrupt`` raised in the first Python code run after
    the C-level collection: hypothesis' gc callback (``Exception ignored in: gc callback``) just before
    "passed". This hook runs inside xdist's ``pytest_sessionfinish`` wrapper, so before
    ``workerfinished`` is sent; after ``gc.freeze()`` the later collection has almost nothing to walk.
    Unraisable exceptions found by this collection are still reported (pytest's hook is in place).
    """
    import gc

    gc.collect()
    gc.freeze()
