"""Gain tuning by differential evolution on the batch engine.

:func:`tune` searches a preset's gains on documented bounds
(:mod:`spherectl.tuning.space`) with :func:`scipy.optimize.differential_evolution`
(``vectorized=True``, hence ``updating="deferred"``): each generation's whole
population, times every training scenario, runs as *one* batch
(:func:`spherectl.tuning.evaluate`). The population is initialised with a
Latin hypercube drawn from ``seed``, its size ``M`` fixed, and the number of
generations chosen so that at most ``budget`` candidates are evaluated
(``M (generations + 1) <= budget``; no polishing, ``tol = 0`` so the budget is
used unless every candidate scores the same). Same seed, same gains, bit for
bit, locally and on Dask: the batch engine's rows are independent of how the
batch is chunked.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from collections.abc import Callable, Mapping
    from typing import Any

import dataclasses
import inspect
import json

import numpy as np

from ..sim.studies import Table
from .objective import PENALTY, RobustObjective
from .scenarios import as_sets, evaluate_pooled
from .space import design_rule, search_space

__all__ = ["tune", "TuneResult", "minimise", "population_plan", "tune_presets", "write_gains"]


def population_plan(budget, ndim):
    """``(population_size, generations)`` with ``population_size * (generations + 1) <= budget``.

    The population is ``10 ndim`` (at least 5), shrunk so that at least one
    generation follows the initial population.

    Examples
    --------
    >>> population_plan(1000, 3)
    (30, 32)
    >>> population_plan(12, 3)
    (6, 1)
    """
    budget, ndim = int(budget), int(ndim)
    if ndim < 1:
        raise ValueError(f"need at least one gain to search, got {ndim}")
    if budget < 10:
        raise ValueError(f"budget must be >= 10 candidates (a population of 5 and one generation), got {budget}")
    m = max(5, 10 * ndim)
    m = min(m, budget // 2)
    return m, budget // m - 1


def _de_kwargs(rng):
    from scipy.optimize import differential_evolution

    params = inspect.signature(differential_evolution).parameters
    return {"rng": rng} if "rng" in params else {"seed": rng}


def minimise(fun, bounds, *, budget=1000, seed=0, callback=None):
    """Minimise ``fun`` over a box by vectorised differential evolution within ``budget`` evaluations.

    Parameters
    ----------
    fun : callable
        ``fun(X) -> (S,)`` for ``X`` of shape ``(ndim, S)`` (a whole population).
    bounds : sequence of (lo, hi)
        Box in the search coordinates.
    budget : int
        Maximum number of evaluated points.
    seed : int
        Seeds the initial Latin hypercube and the evolution.
    callback : callable, optional
        ``callback(generation, best_value)`` after each generation.

    Returns
    -------
    scipy.optimize.OptimizeResult

    Examples
    --------
    >>> import numpy as np
    >>> r = minimise(lambda X: ((X - 0.3) ** 2).sum(0), [(-1, 1), (-1, 1)], budget=400, seed=1)
    >>> bool(np.allclose(r.x, 0.3, atol=1e-2)), r.nfev <= 400
    (True, True)
    """
    from scipy.optimize import differential_evolution

    lo, hi = np.asarray(bounds, float).T
    d = lo.size
    m, gens = population_plan(budget, d)
    rng = np.random.default_rng(seed)
    # Latin hypercube: one point per stratum of every coordinate, strata shuffled per coordinate
    u = (rng.permuted(np.tile(np.arange(m), (d, 1)), axis=1).T + rng.random((m, d))) / m
    init = lo + u * (hi - lo)
    kw = _de_kwargs(rng)
    if callback is not None:
        gen = [0]

        def cb(intermediate_result):  # scipy >= 1.12 passes an OptimizeResult to a parameter of this name
            gen[0] += 1
            callback(gen[0], float(intermediate_result.fun))
        kw["callback"] = cb
    return differential_evolution(fun, list(zip(lo, hi)), maxiter=gens, init=init, tol=0.0, atol=0.0,
                                  polish=False, vectorized=True, updating="deferred", **kw)


def _describe_sets(sets):
    """Provenance of the training sets: one set's description, or ``{name: description}``."""
    if len(sets) == 1:
        return next(iter(sets.values())).describe()
    return {k: v.describe() for k, v in sets.items()}


@dataclasses.dataclass
class TuneResult:
    """Result of :func:`tune`.

    Attributes
    ----------
    preset : str
    gains : dict
        The tuned gains (the searched ones; the others keep the preset defaults).
    objective : float
        Objective of ``gains`` on the training set.
    history : Table
        One row per evaluated candidate: ``generation``, ``candidate``, every
        searched gain, ``objective``, ``rms_deg``, ``tv``, ``n_failed``.
    train : dict
        ``{name: EvalSet}``: the scenarios the gains were tuned on.
    space : dict
        ``{gain: Bound}`` searched.
    budget, seed : int
    n_evaluations : int
        Candidates evaluated (``<= budget``).
    objective_description : str
    """

    preset: str
    gains: dict
    objective: float
    history: Table
    train: dict
    space: dict
    budget: int
    seed: int
    n_evaluations: int
    objective_description: str

    def at_bound(self, tol=0.02):
        """``{gain: "lower" | "upper"}`` for tuned gains within ``tol`` (fraction of the searched interval,
        in search coordinates) of a bound: the optimum may lie outside; widen that bound and re-tune."""
        out = {}
        for k, b in self.space.items():
            lo, hi = b.search
            z = np.log10(self.gains[k]) if b.log else self.gains[k]
            if z - lo <= tol * (hi - lo):
                out[k] = "lower"
            elif hi - z <= tol * (hi - lo):
                out[k] = "upper"
        return out

    def provenance(self):
        """JSON-friendly record of how the gains were obtained."""
        from .._version import __version__

        return {"preset": self.preset, "budget": self.budget, "seed": self.seed,
                "n_evaluations": self.n_evaluations, "objective": self.objective_description,
                "objective_value": self.objective, "version": __version__, "train": _describe_sets(self.train),
                "at_bound": self.at_bound(),
                "bounds": {k: [b.lo, b.hi, "log" if b.log else "lin"] for k, b in self.space.items()}}


def _progress_callback(progress, total, preset):
    if callable(progress):
        return lambda g, best: progress(g, total, best)
    if progress:
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover - tqdm is optional
            return None
        bar = tqdm(total=total, desc=f"tune {preset}", leave=False)

        def cb(g, best):
            bar.update(1)
            bar.set_postfix(best=f"{best:.4g}")
            if g >= total:
                bar.close()
        return cb
    return None


def _default_train():
    from .families import family_training_sets

    return family_training_sets()


def _check_space(preset, space, train):
    """Refuse bounds that cannot be searched: structural gains, values the preset refuses, ignored gains.

    Each searched gain is built into the preset at both ends of its bound (the
    other gains at their defaults) with the training sample time: a value the
    constructors refuse (a negative end of a positive gain) is refused here,
    naming the bound, instead of failing inside the optimiser; a gain whose two
    ends give the very same controller blocks is not used by the preset (its
    objective would be flat and the tuned value arbitrary).
    """
    from ..controllers import controller
    from ..controllers.presets import _NON_NUMERIC
    from ..motor import MotorParams
    from ..sim.fingerprint import loop_fingerprint

    dt = next(iter(train.values())).dt
    nominal = MotorParams.default()
    for k, b in space.items():
        if k in _NON_NUMERIC:
            raise ValueError(f"bounds[{k!r}]: {k!r} is a structural gain of preset {preset!r} (an integer count, a "
                             "name or an object), which tune cannot search; build the preset with the value you "
                             "want and search its real-valued gains")
        prints = []
        for v in (b.lo, b.hi):
            try:
                ctrl = controller(preset, nominal, dt=dt, **{k: float(v)})
            except (TypeError, ValueError) as exc:
                raise ValueError(f"bounds[{k!r}] = ({b.lo!r}, {b.hi!r}): preset {preset!r} refuses {k}={v!r} "
                                 f"({exc}); keep the bound inside the values the gain allows") from None
            prints.append([(blk.name, loop_fingerprint(blk)) for blk in _torque_blocks(ctrl.blocks)])
        if prints[0] == prints[1]:
            raise ValueError(f"bounds[{k!r}]: preset {preset!r} does not use gain {k!r} with its other gains (the "
                             f"torque it commands is computed the same way for {k}={b.lo!r} and {k}={b.hi!r}), "
                             "so its objective is flat and a tuned value would be arbitrary; leave it out of bounds")


def _torque_blocks(blocks, output="tau_cmd"):
    """The controller blocks the torque ``output`` depends on (blocks feeding only reported signals, such as
    the surface ``S`` of ``pid``, are left out), in block order."""
    producer = {lab.split("[")[0]: b for b in blocks for lab in b.output_labels}
    need, todo = set(), [output]
    while todo:
        b = producer.get(todo.pop())
        if b is not None and b.name not in need:
            need.add(b.name)
            todo += [lab.split("[")[0] for lab in b.input_labels]
    return [b for b in blocks if b.name in need]


def _all_failed_message(preset, space, rows):
    """Why every candidate failed: the bounds and the most common failure reasons."""
    reasons = {}
    for r in rows:
        for why in np.asarray(r["reasons"]).ravel().tolist():
            if why:
                reasons[why] = reasons.get(why, 0) + 1
    common = sorted(reasons.items(), key=lambda kv: -kv[1])[:3]
    n = sum(len(r["objective"]) for r in rows)
    box = {k: (b.lo, b.hi, "log" if b.log else "lin") for k, b in space.items()}
    return (f"tune({preset!r}): every one of the {n} candidates failed on at least one training scenario "
            f"(reasons: {', '.join(f'{w!r} x {c}' for w, c in common) or 'unknown'}), so no gains were found; "
            f"the bounds {box} hold no gains that finish the training runs: move or narrow them")


def tune(preset: str, *, train: Any = None, objective: Callable[..., Any] | None = None, budget: int = 1000,
         seed: int = 0, bounds: Mapping[str, Any] | None = None, client: Any = None,
         progress: bool | Callable[..., Any] | None = None, rule: bool = True) -> TuneResult:
    """Tune a preset's gains on a training scenario set.

    Parameters
    ----------
    preset : str
        A preset of :func:`spherectl.controller`.
    train : EvalSet or dict of EvalSet, optional
        Training scenarios, pooled (default
        :func:`~spherectl.tuning.family_training_sets`: 16 scenarios of 6 s
        over four reference families, plants over the envelope's box, half
        with the 40 % noise, half starting 10 or 25 deg off).
    objective : callable, optional
        ``objective(metrics) -> (n_candidates,)`` (see
        :mod:`spherectl.tuning.objective`); default
        :class:`~spherectl.tuning.RobustObjective` (mean + CVaR of the
        per-scenario RMS error in deg + 0.01 x torque total-variation rate in
        N m/s; a failure or a lost reference -> 1e6).
    budget : int
        Maximum number of candidate gain sets evaluated (each on every training scenario).
    seed : int
        Seed of the search (same seed, same gains).
    bounds : dict, optional
        ``{gain: (lo, hi) | (lo, hi, "log") | Bound}``; default
        :data:`~spherectl.tuning.PRESET_BOUNDS` ``[preset]``. Unlisted gains keep their defaults.
    client : distributed.Client, optional
        Run each generation's batch as Dask tasks (same result as locally).
    progress : bool or callable, optional
        True: a tqdm bar over generations; a callable gets
        ``(generation, n_generations, best_objective)``.
    rule : bool
        Apply :func:`~spherectl.tuning.space.design_rule` (every preset but
        ``sta``: the sampled smooth part's margins; the fuzzy presets also: the
        switching part's linear term at most a twentieth of the fuzzy part's);
        a candidate that breaks it is infeasible and is not simulated.

    Returns
    -------
    TuneResult

    Examples
    --------
    >>> from spherectl.tuning import tune, training_set
    >>> small = training_set(2, T=1.0, t_start=0.5)
    >>> r = tune("smc-bl", train=small, budget=12, seed=0)
    >>> sorted(r.gains), r.n_evaluations <= 12, len(r.history) == r.n_evaluations
    (['K', 'lam', 'phi'], True, True)
    """
    space = search_space(preset, bounds)
    train = as_sets(_default_train() if train is None else train)
    _check_space(preset, space, train)
    objective = RobustObjective() if objective is None else objective
    if not callable(objective):
        raise TypeError(f"objective must be callable as objective(metrics), got {type(objective).__name__}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)):
        raise TypeError(f"budget must be an integer number of candidates, got {budget!r}")
    names = list(space)
    bnds = [space[k].search for k in names]
    _, gens = population_plan(budget, len(names))
    rows = []

    def gains_of(z):
        return {k: float(space[k].to_gain(z[i])) for i, k in enumerate(names)}

    errors = []

    def fun(X):
        try:
            return evaluate(X)
        except Exception as exc:  # scipy would wrap it in its "map-like callable" RuntimeError
            errors.append(exc)
            raise

    def evaluate(X):
        X = np.atleast_2d(X)
        cands = [gains_of(X[:, s]) for s in range(X.shape[1])]
        ok = np.array([design_rule(preset, c) if rule else True for c in cands])
        n = len(cands)
        j = np.full(n, float(getattr(objective, "penalty", PENALTY)))
        rms, tv, nf = np.full(n, np.nan), np.full(n, np.nan), np.zeros(n, int)
        reasons = np.full((n, 1), "design rule", dtype=object)
        if ok.any():
            sub = [c for c, k in zip(cands, ok) if k]
            metrics = evaluate_pooled(preset, sub, train, client=client)
            try:
                js = np.asarray(objective(metrics), float)
            except (TypeError, ValueError) as exc:
                raise TypeError(f"objective must return {len(sub)} real numbers (one per candidate), and "
                                f"converting what it returned to floats failed: {exc}") from exc
            if js.shape != (len(sub),):
                raise ValueError(f"objective must return one value per candidate, shape ({len(sub)},), got shape "
                                 f"{js.shape}")
            if not np.all(np.isfinite(js)):
                bad = js[~np.isfinite(js)][0]
                raise ValueError(f"objective must return finite values, got {bad!r} for candidate "
                                 f"{int(np.flatnonzero(~np.isfinite(js))[0])}: give infeasible candidates a large "
                                 "finite penalty (spherectl.tuning.PENALTY)")
            j[ok] = js
            if hasattr(objective, "terms"):
                t0, t1 = objective.terms(metrics)
                rms[ok], tv[ok] = t0, t1
            nf[ok] = (~np.asarray(metrics["ok"], bool)).sum(1)
            nf[~ok] = 1  # a candidate refused by the design rule counts as failed
            rs = np.asarray(metrics.get("reason", np.zeros((len(sub), 0), str)), dtype=object)
            reasons = np.full((n,) + rs.shape[1:], "design rule", dtype=object)
            reasons[ok] = rs
        else:
            nf[:] = 1
        gen = len(rows)
        rows.append({"generation": np.full(n, gen), "candidate": np.arange(n),
                     **{k: np.array([c[k] for c in cands]) for k in names}, "objective": j,
                     "rms_deg": rms, "tv": tv, "n_failed": nf, "rule_ok": ok, "reasons": reasons})
        return j

    cb = _progress_callback(progress, gens, preset)
    try:
        res = minimise(fun, bnds, budget=budget, seed=int(seed), callback=cb)
    except Exception:
        if errors:  # the error of spherectl's own objective code, not scipy's wrapper around it
            errors[0].__suppress_context__ = True
            raise errors[0]
        raise
    if all(np.all(r["n_failed"] > 0) for r in rows):
        raise ValueError(_all_failed_message(preset, space, rows))
    history = Table.concat([Table({k: v for k, v in r.items() if k != "reasons"}) for r in rows])
    best = int(np.argmin(history["objective"]))  # first of equal minima: deterministic
    gains = {k: float(history[k][best]) for k in names}
    desc = objective.describe() if hasattr(objective, "describe") else repr(objective)
    if float(res.fun) != float(history["objective"][best]):
        # DE's x is the best of the final population, which is the best evaluated point (deferred
        # updating keeps the best); a mismatch would mean the history and the optimiser disagree
        raise RuntimeError(f"tuner bookkeeping mismatch: optimiser best {res.fun} != history best "
                           f"{history['objective'][best]}")
    return TuneResult(preset, gains, float(history["objective"][best]), history, train, space, int(budget),
                      int(seed), len(history), desc)


def tune_presets(presets, *, budget=1000, seed=0, train=None, client=None, progress=None, status="final",
                 note="", wall_time=False):
    """Tune several presets with the same budget and seed; return the tuned-gains document.

    The document is what :mod:`spherectl.data` ships and loads
    (``{"provenance": ..., "presets": {name: {"gains", "objective", "status", "provenance"}}}``).

    Parameters
    ----------
    presets : sequence of str
    budget, seed, train, client, progress
        As for :func:`tune` (the same for every preset).
    status : {"final", "provisional"}
        ``"final"`` entries become the presets' defaults when shipped;
        ``"provisional"`` ones never do.
    note : str
        Free text stored in the provenance.
    wall_time : bool
        Store each preset's tuner wall time (s) in its provenance (``wall_time_s``); off by default so that
        the same seed writes the same file.
    """
    from .._version import __version__
    from ..data import FINAL, PROVISIONAL

    if status not in (FINAL, PROVISIONAL):
        raise ValueError(f"status must be {FINAL!r} or {PROVISIONAL!r}, got {status!r}")
    import time

    out = {}
    objective_desc = None
    for p in presets:
        t0 = time.perf_counter()
        r = tune(p, train=train, budget=budget, seed=seed, client=client, progress=progress)
        wall = time.perf_counter() - t0
        objective_desc = r.objective_description
        out[p] = {"gains": r.gains, "objective": r.objective, "status": status,
                  "provenance": {**r.provenance(), **({"wall_time_s": round(wall, 1)} if wall_time else {})}}
    return {"provenance": {"budget": int(budget), "seed": int(seed), "objective": objective_desc,
                           "version": __version__, "status": status, "note": note,
                           "command": f"spherectl tune --preset {','.join(presets)} --budget {budget} --seed {seed}"},
            "presets": out}


def write_gains(doc, path):
    """Write a tuned-gains document as JSON (sorted keys, repr-exact floats); returns ``path``."""
    with open(path, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1, sort_keys=True, allow_nan=False)
        f.write("\n")
    return path
