"""The independent pieces of :func:`~spherectl.experiments.reproduce`, and a runner that spreads them over processes.

Every task is a module-level function of plain (picklable) arguments that
runs its simulations, writes its own figures and returns only what the
report needs: scenario results *without* their responses (the responses of
an 8 s run weigh megabytes), paths of the files written and log lines.
:func:`run_tasks` runs a list of tasks in order in this process
(``jobs=1``) or on a pool of ``jobs`` processes (``spawn`` start method:
safe with numba's and BLAS's threads), each worker set to one numba and one
BLAS thread so that the workers, not threads inside each, share the cores.
Every task is deterministic, so the numbers do not depend on ``jobs``.
"""
from __future__ import annotations

import dataclasses
import numbers
import os
from pathlib import Path

import numpy as np

__all__ = ["Task", "run_tasks", "default_jobs", "check_jobs"]

_THREAD_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclasses.dataclass(frozen=True)
class Task:
    """One piece of work: ``fn(*args)`` under the label ``key`` (``cost``: relative run time, for ordering)."""

    key: str
    fn: object
    args: tuple = ()
    cost: float = 1.0


def default_jobs():
    """Worker processes for ``jobs="auto"``: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def check_jobs(jobs):
    """``jobs`` as a positive int: an integer ``>= 1`` (NumPy integers included) or ``"auto"`` (:func:`default_jobs`)."""
    if isinstance(jobs, str) and jobs == "auto":
        return default_jobs()
    if isinstance(jobs, (bool, np.bool_)) or not isinstance(jobs, numbers.Integral) or jobs < 1:
        raise ValueError(f"jobs must be a positive int or 'auto', got {jobs!r}")
    return int(jobs)


def _init_worker(backend):
    from .._backend import set_backend

    set_backend(backend)


def _pool(workers):
    """A ``spawn`` process pool, or None (with a warning) where this system cannot make one.

    ``ProcessPoolExecutor`` needs working semaphores (``/dev/shm``) and a process that may have children (not
    a daemonic one); without them the tasks run in this process instead.
    """
    import multiprocessing as mp
    import warnings
    from concurrent.futures import ProcessPoolExecutor

    from .._backend import get_backend

    if mp.current_process().daemon:
        warnings.warn("run_tasks: a daemonic process cannot start workers; running the tasks here (jobs=1)",
                      RuntimeWarning, stacklevel=3)
        return None
    try:
        return ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                   initializer=_init_worker, initargs=(get_backend(),))
    except (OSError, NotImplementedError, ImportError) as exc:
        warnings.warn(f"run_tasks: no process pool on this system ({type(exc).__name__}: {exc}); running the "
                      "tasks here (jobs=1)", RuntimeWarning, stacklevel=3)
        return None


def run_tasks(tasks, jobs=1, *, done=None):
    """Run ``tasks``; returns ``{task.key: result}``.

    Parameters
    ----------
    tasks : sequence of Task
    jobs : int or "auto"
        1: in this process, in the given order; more (``"auto"``: one per CPU): a pool of that many
        processes, the most expensive tasks first (in this process, with a
        ``RuntimeWarning``, where the system cannot make a process pool).
    done : callable, optional
        ``done(key, result)`` as each task finishes (in the parent process).

    Examples
    --------
    >>> run_tasks([Task("a", divmod, (7, 2)), Task("b", pow, (2, 5))])
    {'a': (3, 1), 'b': 32}
    """
    tasks = list(tasks)
    jobs = check_jobs(jobs)
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError(f"task keys must be unique, got {keys}")
    out = {}
    pool = None if jobs == 1 or len(tasks) <= 1 else _pool(min(jobs, len(tasks)))
    if pool is None:
        for t in tasks:
            out[t.key] = t.fn(*t.args)
            if done:
                done(t.key, out[t.key])
        return out
    from concurrent.futures import FIRST_COMPLETED, wait

    saved = {v: os.environ.get(v) for v in _THREAD_VARS}
    os.environ.update(dict.fromkeys(_THREAD_VARS, "1"))  # inherited by the spawned workers only
    try:
        with pool:
            futs = {pool.submit(t.fn, *t.args): t.key for t in sorted(tasks, key=lambda t: -t.cost)}
            pending = set(futs)
            try:
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for f in finished:
                        out[futs[f]] = f.result()
                        if done:
                            done(futs[f], out[futs[f]])
            except BaseException:  # a task failed (or an interrupt): drop the tasks not yet started
                pool.shutdown(wait=True, cancel_futures=True)
                raise
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old
    return {k: out[k] for k in keys}


def _light(results):
    """Case results without their responses."""
    from .scenario import CaseResult

    return [CaseResult(r.case, None, r.metrics) for r in results]


# --- the tasks ----------------------------------------------------------------------------------


def table_task(scenarios, figures, out):
    """The conditions of one controller (one batch), and the paper figures drawn from those runs.

    ``figures``: ``{figure_key: (index into scenarios, title)}``; the key
    ``"shaft_path"`` draws the 3-D shaft path instead of the tracking figure.
    """
    from ..plotting import plot_shaft_path, plot_tracking, save_figure
    from .paper import run_table

    res = run_table(scenarios)
    files = []
    for key, (i, title) in figures.items():
        plot = plot_shaft_path if key == "shaft_path" else plot_tracking
        files += save_figure(plot(res[i].response, title=title), str(Path(out) / key))
    return {"results": _light(res), "files": files}


def lambda_task(controller, lams, T, out, sampling=False):
    """One controller's lambda sweep (claim 3) with its convergence evidence and figure; ``sampling=True``:
    the sampling-limit runs beyond the claim's grid (no figure)."""
    from ..plotting import plot_lambda_sweep, save_figure
    from .paper import convergence_evidence, lambda_scenarios, run_table

    res = run_table(lambda_scenarios(controller, lams, T=T, sampling=sampling))
    for r in res:
        r.metrics.update(convergence_evidence(r))
    files = [] if sampling else save_figure(plot_lambda_sweep(res), str(Path(out) / f"lambda_sweep_{controller}"))
    return {"results": _light(res), "files": files}


def lyapunov_task(T, quick):
    """Claim 4 on eq. (43): the proof's setting (projection inactive) from the 8 initial errors of
    :data:`~spherectl.experiments.paper.LYAPUNOV_OFFSETS`, pooled, and the preset's bounds from the first
    one. Every run has a noise-free fit run (``8 s``; ``2 T`` in quick mode) for ``theta*``. The fit runs
    run as one batch and the examined runs as another (they differ only in the initial error and the
    consequent bound). Returns ``{"proof": result, "preset": result}``: the first run of each, with the
    (pooled) :func:`~spherectl.experiments.lyapunov.paper_lyapunov` metrics."""
    from .lyapunov import paper_lyapunov
    from .paper import lyapunov_scenario, lyapunov_scenarios, run_table

    proof = lyapunov_scenarios(T=T)
    scs = proof + [lyapunov_scenario(T=T, projection=True)]
    fits = run_table([sc.replace(T=2 * T if quick else 8.0, t_start=T) for sc in scs])
    runs = run_table(scs)
    n = len(proof)
    runs[0].metrics.update(paper_lyapunov(runs[:n], fits[:n]))
    runs[n].metrics.update(paper_lyapunov(runs[n], fits[n]))
    return {"proof": _light(runs[:1])[0], "preset": _light(runs[n:])[0]}


def margins_task(controller, orientations):
    """Linearised margins of one preset's smooth part."""
    from ..analysis.linear import preset_margins

    return preset_margins(controller, orientations)


def label_fis_surface(ax, title):
    """Axis labels of the paper FIS's surface: normalised universes, and how they map to SI units."""
    ax.set_xlabel("e, normalised (FIS universe; x 1/k_e -> rad)", fontsize=8)
    ax.set_ylabel("edot, normalised (x 1/k_d -> rad/s)", fontsize=8)
    if hasattr(ax, "set_zlabel"):
        ax.set_zlabel("tau, FIS output (x k_u -> N m)", fontsize=8)
    ax.set_title(title + "\naxes normalised: the controller scales them (fuzzy_scaling: k_e, k_d, k_u)", fontsize=9)


def fis_task(out):
    """The paper FIS's control surface figure and the Table 2 discrepancy."""
    from ..fuzzy import paper_fis, plot_surface, table2_discrepancy
    from ..plotting import save_figure

    fis = paper_fis()
    fig = plot_surface(fis, kind="3d")
    fig = fig if hasattr(fig, "savefig") else fig.figure
    label_fis_surface(fig.axes[0], "paper FIS (Table 1): control surface tau(e, edot), exact centroid")
    return {"files": save_figure(fig, str(Path(out) / "fis_surface")), "discrepancy": table2_discrepancy(fis)}


def capability_task(quick, out):
    """Torque capability of the default actuator over the workspace, and its figure."""
    from ..motor import torque_capability
    from ..plotting import plot_capability, save_figure

    cap = torque_capability(n_tilt=7 if quick else 13, n_azimuth=12 if quick else 36, spins=3 if quick else 9)
    return {"capability": cap, "files": save_figure(plot_capability(cap), str(Path(out) / "torque_capability"))}


def scenarios_task(scenarios):
    """Run scenarios (batched where they share a structure); results without responses."""
    from .paper import run_table

    return _light(run_table(scenarios))


def compare_task(preset):
    """The tuned comparison of one preset (:func:`spherectl.tuning.compare`)."""
    from ..tuning import compare

    return compare(presets=[preset])


def transfer_task(preset):
    """The transfer check of one preset (issue 20): a plant and paths never used in design or training
    (:func:`spherectl.tuning.families.transfer_sets`), shipped gains; one row per run."""
    import numpy as np

    from ..tuning.families import transfer_sets
    from ..tuning.objective import lost_reference
    from ..tuning.scenarios import evaluate_sets

    rows = []
    for name, m in evaluate_sets(preset, [{}], transfer_sets()).items():
        rows.append({"preset": preset, "run": name[len("transfer-"):], "ok": bool(m["ok"][0, 0]),
                     "rms_deg": float(np.degrees(m["e_rms_total"][0, 0])),
                     "max_deg": float(np.degrees(m["e_max_total"][0, 0])), "lost": bool(lost_reference(m)[0, 0])})
    return rows


def shares_task(preset):
    """The fuzzy part's share of the needed torque on the clean held-out runs (:func:`spherectl.tuning.shares_table`)."""
    from ..tuning.compare import shares_table

    return shares_table([preset])


def realistic_task(preset, T, t_start):
    """One preset under ``ideal`` and ``realistic`` (issue 21, :func:`~spherectl.experiments.realistic.judge`)."""
    from .realistic import judge

    return judge([preset], T=T, t_start=t_start)


def realistic_lambda_task(T):
    """Claim 3's lambda sweeps under ``realistic`` (:func:`~spherectl.experiments.realistic.lambda_sweep_realistic`)."""
    from .realistic import lambda_sweep_realistic

    return lambda_sweep_realistic(T=T)


def realistic_lyapunov_task(T, fit_T):
    """Claim 4 under ``realistic`` (:func:`~spherectl.experiments.realistic.lyapunov_realistic`)."""
    from .realistic import lyapunov_realistic

    return lyapunov_realistic(T=T, fit_T=fit_T)


def robustness_task(preset, T, t_start, out):
    """Robustness curves of one preset (bits, delay, estimator) and their figure."""
    from ..plotting import save_figure
    from .realistic import plot_robustness, robustness

    curves = {"preset": preset, "condition": "nominal", **robustness(preset, T=T, t_start=t_start)}
    files = save_figure(plot_robustness(curves), str(Path(out) / "realistic_robustness"))
    return {"curves": curves, "files": files}
