"""Training and held-out evaluation sets (EvalSet) for tuning, and their batched evaluation.

A :class:`EvalSet` is a list of plant / noise variations of one loop
structure (one reference, one horizon): scenario ``i`` runs the plant with
``params[i]`` and the noise seed ``seeds[i]``. Every candidate gain set of a
preset is built with the preset constructor (so every gain passes its
checks), all candidate loops are stacked with
:func:`spherectl.sim.stack.stack_loops`, and candidates x scenarios run as
one batch (:func:`evaluate`).

Defaults (``dt = 1 ms``, the controllers' model is
:meth:`MotorParams.default`):

* the noise is the paper's band-limited white torque noise with 40 % of the
  power of the reference torque of the 20 deg / 4 s circle (hold time
  10 ms), the same absolute level in every set;
* :func:`training_set`: the 20 deg / 4 s circle, 8 scenarios of 8 s, plant
  inertias ``Ia, Ip`` drawn uniformly within +-30 % of nominal, noise seeds
  ``1000..1007``; metrics from ``t = 2 s``; :func:`training_sets` (the
  tuner's default) adds ``"train-offset"``: 4 scenarios starting 10 deg off the
  reference on every axis, so tuned gains must also bring a large error in;
* :func:`heldout_sets`: ``"seeds"`` (8 other inertia draws within +-30 % and
  seeds ``2000..``), ``"inertia-outside"`` (inertias x 0.5, 0.6, 1.4, 1.6:
  outside the training range), ``"com-gravity"`` (centre of mass 0.05,
  0.1 mm off centre, so gravity acts and the nominal model ignores it),
  ``"circle-30deg-3s"`` (another circle), ``"step"`` (a smoothed 15 deg
  step on every axis at 1 s) and ``"offset"`` (the circle from another, larger
  initial error, (-15, 15, 8) deg).
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .._validation import as_float_array
from ..controllers import controller as make_controller
from ..controllers import torque_saturation
from ..loops import closed_loop
from ..motor import MotorParams, spherical_motor
from ..motor.params import ParamBatch
from ..signals import band_limited_white_noise
from ..sim.batch import take_scenarios
from ..sim.stack import stack_loops
from ..sim.studies import run_study

__all__ = ["EvalSet", "training_set", "training_sets", "heldout_sets", "evaluate", "evaluate_sets",
           "evaluate_pooled", "pool_metrics", "as_sets", "TRAIN_OFFSET_DEG", "HELDOUT_OFFSET_DEG", "build_loop", "reference_block",
           "NOISE_FRACTION", "NOISE_SAMPLE_TIME"]

NOISE_FRACTION = 0.4
NOISE_SAMPLE_TIME = 0.01


@dataclasses.dataclass(frozen=True)
class EvalSet:
    """Variations of one loop structure: the runs a candidate gain set is evaluated on (a training or a held-out set).

    (Formerly ``ScenarioSet``, a deprecated alias: a *scenario* is one row of a batch, :mod:`spherectl.sim`.)

    Parameters
    ----------
    name : str
    reference : tuple
        ``("circle", radius_deg, period_s[, spin_deg_per_s])``, ``("step", amplitude_deg, t0_s, rise_time_s)``
        (``amplitude_deg`` a number or 3 numbers) or ``("sine", amplitudes_deg, frequencies_hz, phases_rad)``
        (3 numbers each: one sinusoid per axis, e.g. a figure-eight or a Lissajous path).
    params : tuple of MotorParams
        Plant parameters per scenario (the controllers keep the nominal model).
    seeds : tuple of int
        Noise seed per scenario (same length as ``params``).
    noise_power : float or None
        Noise power (PSD, (N m)^2 s) per axis; None: no noise block.
    T, t_start, dt : float
        Horizon, start of the metric window, sample time (s).
    initial_offset_deg : tuple of 3 floats
        Initial orientation error ``q(0) - q_d(0)`` (deg) of every scenario.
    hardware : dict, optional
        None: ideal sensing and actuation. A dict: the ``realistic`` condition,
        :func:`spherectl.hardware.realistic` with these overrides (``{}``: its
        defaults). The tracking metrics are then those of the *measured* error
        ``e = qd - q_meas`` (what the controller sees).
    from_rest : bool
        Start at rest (``qdot(0) = 0``) instead of at the reference's velocity.
    family : str
        Reference family (``"circle"``, ``"figure-eight"``, ...; default: the reference's kind). Training
        and held-out sets are disjoint by family (:func:`spherectl.tuning.family_heldout_sets`).
    """

    name: str
    reference: tuple
    params: tuple
    seeds: tuple
    noise_power: object = None
    T: float = 8.0
    t_start: float = 2.0
    dt: float = 1e-3
    initial_offset_deg: tuple = (0.0, 0.0, 0.0)
    hardware: object = None
    family: str = ""
    from_rest: bool = False

    def __post_init__(self):
        if self.hardware is not None and not isinstance(self.hardware, dict):
            raise TypeError(f"scenario set {self.name!r}: hardware must be None or a dict of "
                            f"spherectl.hardware.realistic() options, got {type(self.hardware).__name__}")
        if len(self.params) != len(self.seeds) or not self.params:
            raise ValueError(f"scenario set {self.name!r}: params and seeds must be non-empty and equally long, "
                             f"got {len(self.params)} and {len(self.seeds)}")
        if not all(isinstance(p, MotorParams) for p in self.params):
            raise TypeError(f"scenario set {self.name!r}: params must be MotorParams")
        if self.reference[0] not in ("circle", "step", "sine"):
            raise ValueError(f"reference kind must be 'circle', 'step' or 'sine', got {self.reference[0]!r}")
        if not self.family:
            object.__setattr__(self, "family", str(self.reference[0]))
        if not 0 <= self.t_start < self.T:
            raise ValueError(f"t_start must be in [0, T), got {self.t_start} for T={self.T}")
        off = as_float_array(self.initial_offset_deg, "initial_offset_deg")
        if off.shape != (3,):
            raise ValueError(f"initial_offset_deg must have 3 entries (deg, one per axis), got shape {off.shape}")
        object.__setattr__(self, "initial_offset_deg", tuple(float(v) for v in off))

    def __len__(self):
        return len(self.params)

    def describe(self):
        """JSON-friendly summary (for provenance)."""
        return {"name": self.name, "family": self.family, "reference": _jsonable(self.reference), "n": len(self), "T": self.T,
                "t_start": self.t_start, "dt": self.dt, "seeds": [int(s) for s in self.seeds],
                "Ia": [float(p.Ia) for p in self.params], "Ip": [float(p.Ip) for p in self.params],
                "com_offset": [float(p.com_offset) for p in self.params],
                "friction": [[float(v) for v in p.friction] for p in self.params],
                "noise_power": None if self.noise_power is None else np.asarray(self.noise_power).tolist(),
                "initial_offset_deg": list(self.initial_offset_deg), "from_rest": bool(self.from_rest),
                **({} if self.hardware is None else {"hardware": dict(self.hardware)})}


def _jsonable(x):
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in x]
    return x if isinstance(x, str) else float(x)


def reference_block(spec, dt):
    """The reference block of a :class:`EvalSet` reference spec."""
    from ..signals.references import circle, sine, step

    if spec[0] == "circle":
        spin = np.radians(spec[3]) if len(spec) > 3 else 0.0
        return circle(np.radians(spec[1]), spec[2], spin_rate=spin, dt=dt)
    if spec[0] == "sine":
        return sine(np.radians(np.asarray(spec[1], float)), np.asarray(spec[2], float),
                    phase=np.asarray(spec[3], float), dt=dt)
    return step(np.radians(np.asarray(spec[1], float)), t0=spec[2], rise_time=spec[3], dt=dt)


def _noise_power():
    """Noise power: :data:`NOISE_FRACTION` of the reference torque's power (the ideal input torque, nominal
    inverse dynamics along one period of the 20 deg / 4 s circle sampled at 1 ms; the same value as
    ``experiments.reference_torque`` of the default experiment, without importing the layer above)."""
    from ..motor import inverse_dynamics
    from ..signals import noise_power_for_fraction
    from ..signals.references import circle

    y = circle(np.radians(20.0), 4.0).kernel.evaluate(np.arange(0.0, 4.0, 1e-3))
    torque = inverse_dynamics(y[:, 0:3], y[:, 3:6], y[:, 6:9], MotorParams.default())
    return noise_power_for_fraction(torque, NOISE_FRACTION, sample_time=NOISE_SAMPLE_TIME)


def _inertia_draws(n, rel, seed):
    nom = MotorParams.default()
    return tuple(nom.perturbed(rel, seed=np.random.default_rng(s), fields=("Ia", "Ip"))
                 for s in np.random.SeedSequence(seed).spawn(n))


def training_set(n=8, *, T=8.0, t_start=2.0, rel=0.3, seed=11, noise=True):
    """The default training set (see the module docstring): ``n`` scenarios of the 20 deg / 4 s circle.

    ``rel``: inertia spread; ``seed``: seed of the inertia draws; ``noise``: with the 40 % noise.
    """
    return EvalSet("train", ("circle", 20.0, 4.0), _inertia_draws(n, rel, seed),
                       tuple(range(1000, 1000 + n)), _noise_power() if noise else None, T=T, t_start=t_start)


#: Initial orientation error (deg) of the training set ``"train-offset"`` and of the held-out set ``"offset"``.
TRAIN_OFFSET_DEG = (10.0, -10.0, 10.0)
HELDOUT_OFFSET_DEG = (-15.0, 15.0, 8.0)


def training_sets(n=8, *, T=8.0, t_start=2.0, rel=0.3, seed=11, noise=True, n_offset=4, realistic=False):
    """The default training sets, ``{"train": training_set(...), "train-offset": ...}``.

    ``"train-offset"``: ``n_offset`` scenarios of the same circle that start
    :data:`TRAIN_OFFSET_DEG` off the reference (other inertia draws within
    ``rel`` and noise seeds ``1100..``), so tuned gains must also bring a
    large error in within ``t_start``, not only hold a run that starts on the
    reference. Both sets count equally per scenario (their metrics are pooled).
    ``realistic=True`` adds ``"train-realistic"``: the ``"train"`` scenarios
    under :func:`spherectl.hardware.realistic` (issue 21; a dict gives its overrides).

    Examples
    --------
    >>> sets = training_sets(2, T=1.0, t_start=0.5, n_offset=1)
    >>> {k: (len(v), v.initial_offset_deg) for k, v in sets.items()}
    {'train': (2, (0.0, 0.0, 0.0)), 'train-offset': (1, (10.0, -10.0, 10.0))}
    """
    base = training_set(n, T=T, t_start=t_start, rel=rel, seed=seed, noise=noise)
    extra = {}
    if realistic is not False:
        hw = {} if realistic is True else dict(realistic)
        extra["train-realistic"] = dataclasses.replace(base, name="train-realistic", hardware=hw)
    if not n_offset:
        return {"train": base, **extra}
    off = EvalSet("train-offset", base.reference, _inertia_draws(n_offset, rel, seed + 1000),
                      tuple(range(1100, 1100 + n_offset)), base.noise_power, T=T, t_start=t_start,
                      initial_offset_deg=TRAIN_OFFSET_DEG)
    return {"train": base, "train-offset": off, **extra}


def as_sets(train):
    """An :class:`EvalSet` or a ``{name: EvalSet}`` as a non-empty dict (``TypeError`` otherwise)."""
    if isinstance(train, EvalSet):
        return {train.name: train}
    if isinstance(train, dict) and train and all(isinstance(v, EvalSet) for v in train.values()):
        return dict(train)
    raise TypeError("train must be a spherectl.tuning.EvalSet or a non-empty dict of them, got "
                    f"{type(train).__name__}")


def pool_metrics(parts):
    """Concatenate per-set metric dicts (:func:`evaluate`) along the scenario axis."""
    parts = list(parts)
    keys = set.intersection(*(set(p) for p in parts))
    return {k: np.concatenate([p[k] for p in parts], axis=1) for k in keys}


def evaluate_pooled(preset, candidates, sets, **kw):
    """:func:`evaluate_sets` on ``sets`` (one set or a dict), the metrics of all sets pooled."""
    return pool_metrics(evaluate_sets(preset, candidates, as_sets(sets), **kw).values())


def heldout_sets(*, T=8.0):
    """The held-out sets (see the module docstring), ``{name: EvalSet}``."""
    nom = MotorParams.default()
    power = _noise_power()
    outside = tuple(nom.scaled(Ia=f, Ip=f) for f in (0.5, 0.6, 1.4, 1.6))
    com = tuple(nom.replace(com_offset=c) for c in (5e-5, 1e-4))
    return {
        "seeds": EvalSet("seeds", ("circle", 20.0, 4.0), _inertia_draws(8, 0.3, 22), tuple(range(2000, 2008)),
                             power, T=T),
        "inertia-outside": EvalSet("inertia-outside", ("circle", 20.0, 4.0), outside, tuple(range(3000, 3004)),
                                       power, T=T),
        "com-gravity": EvalSet("com-gravity", ("circle", 20.0, 4.0), com, (4000, 4001), power, T=T),
        "circle-30deg-3s": EvalSet("circle-30deg-3s", ("circle", 30.0, 3.0), _inertia_draws(4, 0.3, 33),
                                       tuple(range(5000, 5004)), power, T=T),
        "step": EvalSet("step", ("step", 15.0, 1.0, 0.5), _inertia_draws(4, 0.3, 44), tuple(range(6000, 6004)),
                            power, T=T),
        "offset": EvalSet("offset", ("circle", 20.0, 4.0), _inertia_draws(4, 0.3, 55), tuple(range(7000, 7004)),
                              power, T=T, initial_offset_deg=HELDOUT_OFFSET_DEG),
    }


def build_loop(preset, gains, sset):
    """The loop of one candidate (nominal plant, first seed) for a scenario set."""
    dt = sset.dt
    # the noise block is there without noise too (power 0 adds exactly 0.0): every set of a preset shares one
    # loop structure and one compiled step (experiments.scenario.build_loop does the same)
    plant = spherical_motor(MotorParams.default(), dt=dt, disturbance=True)
    ctrl = make_controller(preset, MotorParams.default(), dt=dt, **gains)
    power = np.zeros(3) if sset.noise_power is None else sset.noise_power
    dist = band_limited_white_noise(power, NOISE_SAMPLE_TIME, seed=int(sset.seeds[0]), dt=dt)
    if sset.hardware is not None:  # the realistic condition (issue 21): its coil drive is the actuator
        from ..hardware import realistic

        hw = realistic(dt, **sset.hardware)
        act = None if hw.drive is not None else torque_saturation(np.inf, dt=dt)
        return closed_loop(plant, reference_block(sset.reference, dt), ctrl, disturbance=dist, actuator=act, **hw)
    return closed_loop(plant, reference_block(sset.reference, dt), ctrl, disturbance=dist,
                       actuator=torque_saturation(np.inf, dt=dt))


def _x0_motor(sset):
    """``x0.motor`` of every scenario of ``sset``, ``(len(sset), 6)``: the reference's state at t = 0, the
    orientation offset by ``initial_offset_deg`` (what the engine starts from without an offset)."""
    y0 = reference_block(sset.reference, sset.dt).kernel.evaluate(np.array([0.0]))[0]
    q0 = y0[0:3] + np.radians(sset.initial_offset_deg) if any(sset.initial_offset_deg) else y0[0:3]
    v0 = np.zeros(3) if sset.from_rest else y0[3:6]
    return np.tile(np.r_[q0, v0], (len(sset), 1))


def _merge_key(sset):
    """What scenario sets must share to run as one batch (the reference's kind may not differ, its numbers
    and the initial offset may: every row gets its own ``x0.motor``)."""
    power = None if sset.noise_power is None else tuple(np.atleast_1d(np.asarray(sset.noise_power, float)))
    hw = None if sset.hardware is None else tuple(sorted(sset.hardware.items()))
    return (sset.reference[0], power, sset.T, sset.t_start, sset.dt) + ((hw,) if hw is not None else ())


def evaluate(preset, candidates, sset, *, client=None, chunk_size=None, hf=False):
    """Run every candidate gain set on every scenario of ``sset`` as one batch.

    Parameters
    ----------
    preset : str
    candidates : sequence of dict
        Gain overrides, one dict per candidate.
    sset : EvalSet
    client : distributed.Client, optional
        Split the batch into chunks run as Dask tasks (same numbers as locally).
    chunk_size : int, optional
        Rows per batch (default: all rows in one batch locally, one chunk per
        Dask worker thread otherwise).
    hf : bool
        Also compute the HF power fraction of the torque.

    Returns
    -------
    dict
        ``{metric: array (n_candidates, n_scenarios[, 3])}`` plus ``"ok"``
        (bool) and ``"reason"`` (str), from :func:`spherectl.run_study`.
    """
    return evaluate_sets(preset, candidates, {"set": sset}, client=client, chunk_size=chunk_size, hf=hf)["set"]


def evaluate_sets(preset, candidates, sets, *, client=None, chunk_size=None, hf=False):
    """:func:`evaluate` on several scenario sets, merging the sets that can share one batch.

    Sets with the same kind of reference, the same noise power, horizon,
    metric window and sample time run as one batch: every candidate's loop
    is built once per set (so each set keeps its own reference numbers, e.g.
    another circle) and all of them are stacked
    (:func:`~spherectl.sim.stack.stack_loops`); when a set starts off the
    reference, every row gets its own initial plant state (the others the
    reference's state at t = 0). Rows are independent in the
    batch engine, so the numbers equal those of one :func:`evaluate` call
    per set.

    Parameters
    ----------
    preset : str
    candidates : sequence of dict
    sets : dict
        ``{name: EvalSet}``.
    client, chunk_size, hf
        As for :func:`evaluate`.

    Returns
    -------
    dict
        ``{name: metrics}``, each as :func:`evaluate` returns it.

    Examples
    --------
    >>> from spherectl.tuning import training_set
    >>> a = training_set(2, T=0.2, t_start=0.1, noise=False)
    >>> b = dataclasses.replace(a, name="other", seeds=(7, 8))
    >>> out = evaluate_sets("smc-bl", [{}], {"a": a, "b": b})
    >>> sorted(out), out["a"]["e_rms"].shape, bool(out["b"]["ok"].all())
    (['a', 'b'], (1, 2, 3), True)
    """
    candidates = list(candidates)
    if not candidates:
        raise ValueError("candidates must hold at least one gain dict")
    if not hasattr(sets, "items"):
        raise TypeError(f"sets must be a dict {{name: EvalSet}}, got {type(sets).__name__}")
    sets = dict(sets)
    groups = {}
    for name, sset in sets.items():
        if not isinstance(sset, EvalSet):
            raise TypeError(f"sets[{name!r}] must be an EvalSet, got {type(sset).__name__}")
        groups.setdefault(_merge_key(sset), []).append(name)
    out = {}
    for names in groups.values():
        out.update(_evaluate_group(preset, candidates, [(n, sets[n]) for n in names], client, chunk_size, hf))
    return {name: out[name] for name in sets}


def _stacked_loops(preset, candidates, sets):
    """``stack_loops`` of the ``P x G`` loops (candidate-major) of ``candidates`` on ``sets``.

    Builds ``P + G`` loops instead of ``P G``: the candidates on the first set,
    and the first candidate on every set. A kernel field that varies with the
    candidate and one that varies with the set are taken from the one stack
    that moves it; when some field moves in both (a candidate's value that
    depends on the set), all ``P G`` loops are built and stacked, as before.
    """
    P, G = len(candidates), len(sets)
    if P > 1 and G > 1:
        loop, by_c = stack_loops([build_loop(preset, g, sets[0]) for g in candidates])
        _, by_s = stack_loops([build_loop(preset, candidates[0], s) for s in sets])
        if not set(by_c) & set(by_s):
            out = take_scenarios(by_c, np.repeat(np.arange(P), G)) if by_c else {}
            if by_s:
                out.update(take_scenarios(by_s, np.tile(np.arange(G), P)))
            return loop, out
    return stack_loops([build_loop(preset, g, sset) for g in candidates for sset in sets])


def _evaluate_group(preset, candidates, named_sets, client, chunk_size, hf):
    """One batch: rows ordered by candidate, then set, then scenario."""
    P, G = len(candidates), len(named_sets)
    first = named_sets[0][1]
    sets = [sset for _, sset in named_sets]
    loop, cscen = _stacked_loops(preset, candidates, sets)
    params = [p for sset in sets for p in sset.params]
    seeds = [v for sset in sets for v in sset.seeds]
    rows_loop = [c * G + k for c in range(P) for k, sset in enumerate(sets) for _ in range(len(sset))]
    S = len(params)
    scen = take_scenarios(cscen, np.asarray(rows_loop)) if cscen else {}
    rows_s = np.tile(np.arange(S), P)
    pb = MotorParams.stack(params)
    scen["motor.params"] = ParamBatch(*(np.asarray(f)[rows_s] for f in pb))
    if first.noise_power is not None:
        scen["disturbance.seed"] = np.asarray(seeds, np.uint64)[rows_s]
    if any(any(sset.initial_offset_deg) or sset.from_rest for sset in sets):
        scen["x0.motor"] = np.concatenate([_x0_motor(sset) for sset in sets])[rows_s]
    n = P * S
    if chunk_size is None:
        if client is None:
            chunk_size = n
        else:
            workers = max(1, sum(client.nthreads().values()))
            chunk_size = max(1, -(-n // workers))
    table = run_study(loop, first.T, scen, chunk_size=chunk_size, client=client, progress=False,
                      columns={}, t_start=first.t_start, hf=hf)
    full = {}
    for name in table.names:
        if name in ("scenario", "status", "reason", "t_fail"):
            continue
        base = name.split("[")[0]
        if base in full:
            continue
        full[base] = np.asarray(table[base], float).reshape((P, S) + np.shape(table[base])[1:])
    full["ok"] = (np.asarray(table["status"]) == "ok").reshape(P, S)
    full["reason"] = np.asarray(table["reason"]).reshape(P, S)
    out, start = {}, 0
    for name, sset in named_sets:
        stop = start + len(sset)
        out[name] = {k: v[:, start:stop] for k, v in full.items()}
        # the initial error ||e(0)|| (deg) of every run, for lost_reference's max rule
        out[name]["e0_deg"] = np.full((P, len(sset)), float(np.linalg.norm(sset.initial_offset_deg)))
        start = stop
    return out


#: Deprecated names of this module: ``{old: new}`` (a ``DeprecationWarning`` on use).
DEPRECATED_NAMES = {"ScenarioSet": "EvalSet"}


def __getattr__(name):
    if name in DEPRECATED_NAMES:
        new = DEPRECATED_NAMES[name]
        warnings.warn(f"spherectl.tuning.{name} is deprecated: use {new} (a 'scenario' is one row of a batch, "
                      "spherectl.sim)", DeprecationWarning, stacklevel=2)
        return globals()[new]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
