"""Adversarial review of this round's changes (reproduce tasks, merged scenario sets, numeric-gain batching,
pooled claim 4, the stack probe's absolute floor): each test pins a bug found in review."""
import dataclasses

import numpy as np
import pytest

import spherectl as sc
from spherectl.blocks import Kernel, make_block
from spherectl.sim.stack import stack_loops

DT = 1e-3


@dataclasses.dataclass(frozen=True)
class _TwoGains(Kernel):
    """``tau = (g u0, h u1, h u2)``, with a broadcasting bug in ``h``: every row uses the first row's ``h``."""

    g: float
    h: float

    def output(self, t, x, u):
        u = np.asarray(u, float)
        g = np.reshape(np.asarray(self.g, float), (-1,))
        h_first = np.reshape(np.asarray(self.h, float), (-1,))[0]  # the bug
        return np.concatenate([(g * u[..., 0])[..., None], h_first * u[..., 1:]], axis=-1)


def _gain_loop(g, h):
    act = make_block(_TwoGains(g, h), inputs=["tau_cmd"], outputs=["tau"], name="actuator", dt=DT)
    return sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.3, 4.0, dt=DT),
                          sc.controller("smc-bl", dt=DT), actuator=act)


def test_stack_probe_floor_is_per_output_not_global():
    """The probe's absolute floor was rtol x the largest output of the whole block (every row, every channel):
    one large channel (here g = 1e14 in row 0) lifted the floor to ~30 for every other channel and row, so a
    field that does not broadcast at all (rows 1, 2 get row 0's h: 100 % wrong) passed the probe and the batch
    would have run silently wrong. The probe before this round (atol=0) refused it. Truth: row i of the batch
    must be loop i's own kernel output (h_i u, not h_0 u)."""
    loops = [_gain_loop(g, h) for g, h in ((1e14, 1.0), (1.0, 2.0), (1.0, 3.0))]
    with pytest.raises(ValueError, match=r"does not batch the field\(s\) \['g', 'h'\]"):
        stack_loops(loops)
    # the same bug without the large channel is refused (the probe sees it)
    with pytest.raises(ValueError, match="does not batch"):
        stack_loops([_gain_loop(1.0, h) for h in (1.0, 2.0, 3.0)])


def test_scenario_set_offset_must_have_three_entries():
    """EvalSet took any initial_offset_deg: (5.0,) broadcast silently to 5 deg on *every* axis in x0.motor
    (evaluate / evaluate_sets ran a different experiment than the one described), 5.0 failed later with
    "'float' object is not iterable". Scenario refuses both; EvalSet must too, naming the argument."""
    from spherectl.tuning import training_set

    base = training_set(1, T=0.2, t_start=0.1, noise=False)
    for bad in ((5.0,), (1.0, 2.0), (1.0, 2.0, 3.0, 4.0), 5.0):
        with pytest.raises((ValueError, TypeError), match="initial_offset_deg"):
            dataclasses.replace(base, initial_offset_deg=bad)
    with pytest.raises(ValueError, match="initial_offset_deg"):
        dataclasses.replace(base, initial_offset_deg=(1.0, float("nan"), 0.0))
    ok = dataclasses.replace(base, initial_offset_deg=np.array([1, -2, 3]))
    assert ok.initial_offset_deg == (1.0, -2.0, 3.0) and hash(ok.initial_offset_deg)


def test_paper_lyapunov_names_a_failed_run():
    """A failed run (response None, e.g. one of the 8 pooled claim-4 runs diverged) crashed with
    "AttributeError: 'NoneType' object has no attribute 'state_labels'"; it must be a ValueError naming the run
    and its status."""
    from spherectl.experiments import lyapunov_scenario, paper_lyapunov
    from spherectl.experiments.scenario import _failed

    s = lyapunov_scenario(T=0.2)
    bad = _failed(s, "diverged at t = 0.1 s")
    with pytest.raises(ValueError, match=r"lyapunov/proposed-adaptive/proof.*diverged"):
        paper_lyapunov(bad)
    from spherectl.experiments import run

    good = run(s)
    assert good.response is not None
    with pytest.raises(ValueError, match=r"fit run 'lyapunov/proposed-adaptive/proof'.*diverged"):
        paper_lyapunov(good, [bad])


def test_run_tasks_accepts_numpy_integer_jobs():
    """jobs=np.int64(2) (e.g. from a config array) was refused with "jobs must be a positive int, got 2"."""
    from spherectl.experiments.reproduce_tasks import Task, run_tasks

    assert run_tasks([Task("a", abs, (-1,)), Task("b", abs, (-2,))], jobs=np.int64(1)) == {"a": 1, "b": 2}
    with pytest.raises(ValueError, match="jobs must be a positive int"):
        run_tasks([Task("a", abs, (1,))], jobs=np.int64(0))


class _Stop(Exception):
    pass


def test_reproduce_says_when_an_explicit_tuned_is_dropped_by_quick(tmp_path, monkeypatch):
    """reproduce(quick=True, tuned=True) (CLI: --quick --tuned) dropped the tuned comparison without a word.
    The task list is captured (nothing runs) and the log must say why no tuned task is in it."""
    from spherectl.experiments import reproduce
    from spherectl.experiments import reproduce_tasks as rt

    seen = {}

    def capture(tasks, jobs=1, *, done=None):
        seen["keys"] = [t.key for t in tasks]
        raise _Stop

    monkeypatch.setattr(rt, "run_tasks", capture)
    logs = []
    with pytest.raises(_Stop):
        reproduce(tmp_path, quick=True, tuned=True, log=logs.append)
    assert not any(k.startswith("tuned/") for k in seen["keys"])
    assert any("tuned" in m and "quick" in m for m in logs), logs
    logs.clear()
    with pytest.raises(_Stop):  # not asked for: no message
        reproduce(tmp_path, quick=True, tuned=False, log=logs.append)
    assert not any("tuned" in m for m in logs)


def test_evaluate_sets_refuses_a_list_of_sets_by_name():
    """evaluate_sets(preset, cands, [set_a, set_b]) failed with "'EvalSet' object is not iterable" (from
    dict()); the error must name the argument and the expected {name: EvalSet} mapping."""
    from spherectl.tuning import evaluate_sets, training_set

    a = training_set(1, T=0.2, t_start=0.1, noise=False)
    with pytest.raises(TypeError, match=r"sets must be a dict \{name: EvalSet\}"):
        evaluate_sets("smc-bl", [{}], [a])


class _LazyPool:
    """Stand-in for ProcessPoolExecutor with its shutdown semantics: the first submitted task runs at once, the
    rest stay queued; ``shutdown(wait=True)`` runs every queued task unless ``cancel_futures=True``."""

    ran = []

    def __init__(self, max_workers=None, mp_context=None, initializer=None, initargs=()):
        self.queued = []

    def submit(self, fn, *args):
        from concurrent.futures import Future

        f = Future()
        if not self.queued and not _LazyPool.ran:
            _LazyPool.ran.append(fn)
            try:
                f.set_result(fn(*args))
            except Exception as exc:  # noqa: BLE001 - the future carries it, as in a real pool
                f.set_exception(exc)
        else:
            self.queued.append((f, fn, args))
        return f

    def shutdown(self, wait=True, *, cancel_futures=False):
        for f, fn, args in self.queued:
            if cancel_futures and f.cancel():
                continue
            if f.set_running_or_notify_cancel():
                _LazyPool.ran.append(fn)
                f.set_result(fn(*args))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.shutdown(wait=True)
        return False


def _fail(x):
    raise KeyError(x)


def test_run_tasks_does_not_run_the_queue_after_a_failure(monkeypatch):
    """When a task fails in a worker, run_tasks left the pool with ``shutdown(wait=True)``, which runs every
    task still queued before the error reaches the caller (a failing table task in reproduce waited for the
    whole reproduction). Tasks not yet started must be cancelled and the task's own exception raised."""
    import concurrent.futures

    from spherectl.experiments.reproduce_tasks import Task, run_tasks

    _LazyPool.ran = []
    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", _LazyPool)
    tasks = [Task("boom", _fail, ("x",), cost=9.0)] + [Task(f"m{i}", abs, (-i,)) for i in range(4)]
    with pytest.raises(KeyError, match="x"):
        run_tasks(tasks, jobs=2)
    assert _LazyPool.ran == [_fail]


def test_paper_lyapunov_refuses_what_is_not_a_result():
    """A generator of results (or any other object) gave an AttributeError deep inside; it must be a TypeError
    naming what is accepted."""
    from spherectl.experiments import lyapunov_scenario, paper_lyapunov
    from spherectl.experiments.scenario import _failed

    bad = _failed(lyapunov_scenario(T=0.2), "diverged")
    for what in (iter([bad]), 3.0):
        with pytest.raises(TypeError, match="CaseResult"):
            paper_lyapunov(what)


def test_run_tasks_falls_back_to_this_process_without_a_pool(monkeypatch):
    """No working semaphores (``ProcessPoolExecutor`` raises at construction): the tasks run here, with a warning."""
    import concurrent.futures

    from spherectl.experiments.reproduce_tasks import Task, run_tasks

    def broken(*a, **k):
        raise NotImplementedError("no working semaphores")

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", broken)
    with pytest.warns(RuntimeWarning, match="no process pool on this system"):
        assert run_tasks([Task("a", abs, (-1,)), Task("b", abs, (-2,))], jobs=2) == {"a": 1, "b": 2}
