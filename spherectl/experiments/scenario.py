"""Experiments as data: a :class:`Case` says everything needed to rerun one simulation.

Every parameter of every published number lives in a case (or in the
controller presets it names), so results are reproducible from the case
alone: ``run(Case(...))``.

Names: an experiment is a *case* (:class:`Case`, :class:`CaseResult`); a *scenario* is one row of a
batch (:mod:`spherectl.sim.scenarios`); the tuner's sets of runs are :class:`spherectl.tuning.EvalSet`.
The old names ``Scenario`` and ``ScenarioResult`` (and ``CaseResult.scenario``) still work, deprecated.
"""
from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np

from .._validation import check_nonnegative, check_positive
from ..analysis import metrics as M
from ..controllers import controller as make_controller
from ..controllers import torque_saturation
from ..loops import closed_loop
from ..motor import MotorParams, inverse_dynamics, spherical_motor
from ..signals import band_limited_white_noise, noise_power_for_fraction
from ..analysis.torque_share import needed_torque, share_of  # noqa: F401  (re-exported)
from ..signals.references import circle
from ..sim.simulate import simulate

__all__ = ["Case", "CaseResult", "run", "build_loop", "reference_torque", "scenario_metrics",
           "initial_plant_state", "torque_shares", "run_batched", "run_many", "needed_torque", "share_of"]


@dataclasses.dataclass(frozen=True)
class Case:
    """One closed-loop experiment.

    Parameters
    ----------
    name : str
        Label used in tables and file names.
    controller : str
        Preset name (:func:`spherectl.controller`).
    gains : dict
        Preset gain overrides (JSON-serialisable values).
    uncertainty : float
        Relative inertia error of the *plant* against the controller's
        nominal model: plant ``Ia, Ip = (1 + uncertainty) * nominal``.
    noise_fraction : float
        Band-limited white-noise torque disturbance whose variance is this
        fraction of the mean-square *reference torque* (the inverse dynamics
        of the nominal rotor along the reference, i.e. the ideal control
        input), per axis; 0.4 is the paper's "40 % of the input power".
    noise_sample_time : float
        Noise sample time Ts (s): the band limit is about 1/(2 Ts).
    seed : int
        Noise seed.
    radius_deg, period : float
        Circle reference: angular radius of the shaft-tip circle (deg) and period (s).
    dt : float
        Sample time of every block (s).
    T : float
        Horizon (s).
    t_start : float
        Metrics ignore ``t < t_start`` (transient).
    initial_offset_deg : tuple of 3 floats
        Initial orientation error ``q(0) - q_d(0)`` (deg).
    on_surface : bool
        Start on the sliding surface: initial velocity error ``edot(0) = -lam e(0)``
        (``lam`` of the controller), so ``S(0) = 0`` whatever ``lam`` is.
    torque_limit : float
        Actuator saturation (N m); ``inf`` for an ideal actuator.
    actuator : str
        ``"ideal"`` (saturation only) or ``"coils"`` (allocator + PM torque model).
    i_max : float
        Coil current limit (A) for ``actuator="coils"``.
    """

    name: str
    controller: str
    gains: dict = dataclasses.field(default_factory=dict)
    uncertainty: float = 0.0
    noise_fraction: float = 0.0
    noise_sample_time: float = 0.01
    seed: int = 1
    radius_deg: float = 20.0
    period: float = 4.0
    dt: float = 1e-3
    T: float = 8.0
    t_start: float = 4.0
    initial_offset_deg: tuple = (0.0, 0.0, 0.0)
    on_surface: bool = False
    torque_limit: float = float("inf")
    actuator: str = "ideal"
    i_max: float = 2.0

    def __post_init__(self):
        check_nonnegative(self.noise_fraction, "noise_fraction")
        check_positive(self.noise_sample_time, "noise_sample_time")
        check_positive(self.dt, "dt")
        check_positive(self.T, "T")
        check_nonnegative(self.t_start, "t_start")
        if self.t_start >= self.T:
            raise ValueError(f"t_start ({self.t_start}) must be < T ({self.T})")
        if not -1 < self.uncertainty < 10:
            raise ValueError(f"uncertainty must be in (-1, 10), got {self.uncertainty}")
        if self.actuator not in ("ideal", "coils"):
            raise ValueError(f"actuator must be 'ideal' or 'coils', got {self.actuator!r}")
        if len(self.initial_offset_deg) != 3:
            raise ValueError("initial_offset_deg must have 3 entries")

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)

    def as_dict(self):
        """Flat JSON-friendly description (gains as a JSON string)."""
        d = dataclasses.asdict(self)
        d["gains"] = json.dumps(self.gains, sort_keys=True, default=str)
        d["initial_offset_deg"] = json.dumps(list(self.initial_offset_deg))
        return d

    @property
    def nominal(self):
        return MotorParams.default()

    @property
    def plant_params(self):
        return self.nominal.scaled(Ia=1 + self.uncertainty, Ip=1 + self.uncertainty)


def reference_torque(scenario):
    """Ideal input torque along the reference: nominal inverse dynamics over one period, (n, 3)."""
    t = np.arange(0.0, scenario.period, scenario.dt)
    y = circle(np.radians(scenario.radius_deg), scenario.period).kernel.evaluate(t)
    return inverse_dynamics(y[:, 0:3], y[:, 3:6], y[:, 6:9], scenario.nominal)


def build_loop(scenario, *, disturbance=True, hardware=None):
    """The python-control loop of a scenario (reference, controller, actuator, plant, noise).

    ``disturbance=True`` (default) has the noise block even without noise (power 0: it
    adds exactly 0.0 to the torque, so the numbers are those of a loop without it), so
    that noisy and noise-free cases of a controller share one loop structure: one batch,
    and one compiled loop step instead of two. ``False`` omits the block when the case
    has no noise.
    ``hardware``: a :class:`spherectl.hardware.Hardware` bundle (e.g.
    ``spherectl.hardware.realistic(dt)``) wired by :func:`~spherectl.closed_loop`'s
    keywords; its coil drive, if any, replaces the scenario's ideal actuator.
    """
    s = scenario
    dt = s.dt
    noisy = s.noise_fraction > 0 or disturbance
    plant = spherical_motor(s.plant_params, dt=dt, disturbance=noisy)
    ref = circle(np.radians(s.radius_deg), s.period, dt=dt)
    ctrl = make_controller(s.controller, s.nominal, dt=dt, **s.gains)
    if s.actuator == "coils":
        from ..motor import actuator_chain

        actuator = list(actuator_chain(i_max=s.i_max, dt=dt))
    else:
        actuator = torque_saturation(s.torque_limit, dt=dt)
    dist = None
    if noisy:
        power = (noise_power_for_fraction(reference_torque(s), s.noise_fraction, sample_time=s.noise_sample_time)
                 if s.noise_fraction > 0 else np.zeros(3))
        dist = band_limited_white_noise(power, s.noise_sample_time, seed=s.seed, dt=dt)
    if hardware is not None:
        hw = dict(hardware)
        if hw.get("drive") is not None:
            if s.actuator == "coils" or np.isfinite(s.torque_limit):
                raise ValueError(f"scenario {s.name!r}: the hardware's coil drive replaces the actuator; use "
                                 "actuator='ideal' without a torque limit (or a bundle without a drive)")
            actuator = None
        return closed_loop(plant, ref, ctrl, disturbance=dist, actuator=actuator, **hw)
    return closed_loop(plant, ref, ctrl, disturbance=dist, actuator=actuator)


@dataclasses.dataclass
class CaseResult:
    """A case, its response and its metrics."""

    case: Case
    response: object
    metrics: dict

    @property
    def scenario(self):
        """Deprecated name of :attr:`case`."""
        warnings.warn("CaseResult.scenario is deprecated: use CaseResult.case", DeprecationWarning, stacklevel=2)
        return self.case


#: Deprecated names of this module: ``{old: new}`` (a ``DeprecationWarning`` on use).
DEPRECATED_NAMES = {"Scenario": "Case", "ScenarioResult": "CaseResult"}


def __getattr__(name):
    if name in DEPRECATED_NAMES:
        new = DEPRECATED_NAMES[name]
        warnings.warn(f"spherectl.experiments.{name} is deprecated: use {new} (an experiment is a Case; a "
                      "'scenario' is one row of a batch, spherectl.sim)", DeprecationWarning, stacklevel=2)
        return globals()[new]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def scenario_metrics(t, e, tau, t_start):
    """The metrics every table reports (see :mod:`spherectl.analysis.metrics` for formulas).

    Tracking errors in degrees, torques in N m; ``chatter_tv`` is the total
    variation of ``tau`` per second summed over axes, ``chatter_hf`` the largest
    per-axis fraction of ``tau``'s power above 20 Hz.
    """
    out = {}
    e_deg = np.degrees(e)
    r = M.rms(t, e_deg, t_start)
    for j in range(3):
        out[f"rms_e{j}_deg"] = float(r[j])
    out["rms_e_deg"] = float(M.rms(t, e_deg, t_start, axis_total=True))
    out["max_e_deg"] = float(M.max_abs(t, e_deg, t_start, axis_total=True))
    ci = M.chattering_index(t, tau, t_start=t_start)
    out["chatter_tv"] = float(np.sum(ci.total_variation_rate))
    out["chatter_hf"] = float(np.max(ci.hf_power_fraction))
    out["energy"] = float(M.control_energy(t, tau, t_start, axis_total=True))
    out["max_tau"] = float(M.max_abs(t, tau, t_start).max())
    return out


def initial_plant_state(scenario):
    """``{"motor": x0}`` for a scenario with an initial offset (None: start on the reference)."""
    s = scenario
    if not any(s.initial_offset_deg):
        return None
    y0 = circle(np.radians(s.radius_deg), s.period).kernel.evaluate(np.array([0.0]))[0]
    off = np.radians(s.initial_offset_deg)
    qdot0 = y0[3:6]
    if s.on_surface:
        from ..controllers import DEFAULT_GAINS

        lam = np.asarray(s.gains.get("lam", DEFAULT_GAINS[s.controller]["lam"]), float)
        qdot0 = qdot0 - lam * off  # e0 = -off, edot0 = -lam e0 = lam off, qdot0 = qd_dot0 - edot0
    return {"motor": np.r_[y0[0:3] + off, qdot0]}


def torque_shares(result):
    """RMS over ``t >= t_start`` of ``tau_eq``, of the ideal torque (true-plant inverse dynamics along the
    reference) and of their difference (N m, norm over axes); NaN without a ``tau_eq`` signal."""
    s, r = result.case, result.response
    keys = ("rms_tau_eq", "rms_tau_ideal", "rms_tau_diff")
    if r is None or "tau_eq[0]" not in r.output_labels:
        return dict.fromkeys(keys, float("nan"))
    t = r.time
    y = circle(np.radians(s.radius_deg), s.period).kernel.evaluate(t)
    ideal = inverse_dynamics(y[:, 0:3], y[:, 3:6], y[:, 6:9], s.plant_params)
    teq = M.signal(r, "tau_eq")
    vals = [M.rms(t, x, s.t_start, axis_total=True) for x in (teq, ideal, teq - ideal)]
    return {k: float(v) for k, v in zip(keys, vals)}


def run(scenario, *, method="auto"):
    """Simulate a scenario and compute its metrics.

    A failed run (singular orientation, divergence) is returned with
    ``metrics["status"] = "failed: <reason>"`` and NaN-free metrics set to
    ``inf``, so tables still build.
    """
    s = scenario
    loop = build_loop(s)
    x0 = initial_plant_state(s)
    try:
        with np.errstate(over="raise", invalid="raise"):
            resp = simulate(loop, s.T, x0, method=method)
        return _finish(s, resp)
    except (ValueError, RuntimeError, FloatingPointError, OverflowError) as exc:
        return _failed(s, f"{type(exc).__name__}: {exc}")


_METRIC_KEYS = ("rms_e0_deg", "rms_e1_deg", "rms_e2_deg", "rms_e_deg", "max_e_deg", "chatter_tv", "chatter_hf",
                "energy", "max_tau")


def _failed(s, reason):
    """A failed run: ``status = "failed: <reason>"``, NaN-free metrics set to ``inf``."""
    met = {k: float("inf") for k in _METRIC_KEYS}
    met.update(dict.fromkeys(("rms_tau_eq", "rms_tau_ideal", "rms_tau_diff"), float("nan")))
    met["status"] = f"failed: {reason}".replace("\n", " ")[:200]
    return CaseResult(s, None, met)


def _finish(s, resp):
    """Metrics of a finished response (the same for solo and batched runs)."""
    e, tau = M.signal(resp, "e"), M.signal(resp, "tau")
    if not (np.all(np.isfinite(e)) and np.all(np.isfinite(tau))):
        raise FloatingPointError("non-finite trajectory")
    met = scenario_metrics(resp.time, e, tau, s.t_start)
    met["status"] = "ok"
    met.update(torque_shares(CaseResult(s, resp, met)))
    return CaseResult(s, resp, met)


#: Case fields that may differ inside one batch (the rest must be equal).
_BATCH_FIELDS = ("name", "uncertainty", "noise_fraction", "seed", "gains", "initial_offset_deg", "i_max")


class _CannotBatch(ValueError):
    pass


def _batch_key(s):
    d = s.as_dict()
    return tuple((k, v) for k, v in sorted(d.items()) if k not in _BATCH_FIELDS) + (("gains", _structural_gains(s)),)


def _numeric_gain(v):
    """A gain value that only moves numeric kernel fields: a real number or a flat list of them."""
    vals = v if isinstance(v, (list, tuple)) else [v]
    return all(isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))
               for x in vals)


def _structural_gains(s):
    """Gains that are not numbers (a law name, a FIS): scenarios batch together only if these agree.

    Numeric gains may differ: each scenario's loop is built with its own gains and
    :func:`~spherectl.sim.stack.stack_loops` stacks the kernel fields they move (and
    refuses, so the group runs one by one, if a number changed the loop's structure).
    """
    return json.dumps({k: v for k, v in s.gains.items() if not _numeric_gain(v)}, sort_keys=True, default=str)


def run_batched(scenarios):
    """Run scenarios that share one loop structure as one batch.

    The scenarios may differ in ``uncertainty``, ``noise_fraction``, ``seed``,
    the initial offset, numeric gains (``lam``, ``K``, ``theta_bound``, ...) and
    the coil current limit ``i_max``. Every scenario's loop is built
    (noise-free ones with a zero-power disturbance, so the structure is
    shared); the kernel fields that differ (plant parameters, noise power and
    seed, every field a gain moves, including those derived from ``lam``:
    surface slopes, the SMC equivalent's ``kd``, the fuzzy input scaling
    ``k_d``; the allocator's ``i_max``) are stacked and
    stepped together by :func:`spherectl.run_batch`, with each plant's initial
    state as ``"x0.motor"``. Each row then gets exactly the metrics :func:`run`
    computes; rows the batch engine stops (divergence, singular orientation)
    are returned as failed.

    Returns
    -------
    list of CaseResult, in the order given

    Raises
    ------
    ValueError
        If the scenarios differ in anything else (structure or a non-numeric gain).
    """
    from ..sim.batch import run_batch
    from ..sim.stack import stack_loops

    scenarios = list(scenarios)
    if len({_batch_key(s) for s in scenarios}) != 1:
        raise ValueError("run_batched needs scenarios that differ only in uncertainty, noise_fraction, seed, "
                         "initial offset, numeric gains and i_max")
    loops = [build_loop(s) for s in scenarios]
    try:
        _, scen = stack_loops(loops)
    except ValueError as exc:  # a field that cannot be stacked: the caller runs the group one by one
        raise _CannotBatch(str(exc)) from exc
    x0s = [initial_plant_state(s) for s in scenarios]
    if any(x is not None for x in x0s):
        y0 = circle(np.radians(scenarios[0].radius_deg), scenarios[0].period).kernel.evaluate(np.array([0.0]))[0]
        scen["x0.motor"] = np.stack([x["motor"] if x is not None else y0[:6] for x in x0s])
    if not scen:
        scen = {"motor.params": [s.plant_params for s in scenarios]}
    with np.errstate(over="raise", invalid="raise"):
        res = run_batch(loops[0], scenarios[0].T, scen, keep=True, metrics=False)
    out = []
    for i, s in enumerate(scenarios):
        if res.status[i] != "ok":
            out.append(_failed(s, f"{res.reason[i]} at t = {res.t_fail[i]:.4g} s"))
            continue
        try:
            out.append(_finish(s, res.response(i)))
        except FloatingPointError as exc:
            out.append(_failed(s, f"{type(exc).__name__}: {exc}"))
    return out


def run_many(scenarios, *, batch=True, progress=None):
    """Run scenarios, batching consecutive ones that differ only in uncertainty, noise, seed, offset, numeric
    gains and the coil current limit ``i_max``.

    Batches of either actuator (``"ideal"`` or ``"coils"``) run on the batch
    engine (:func:`run_batched`, the same numbers as one by one); a group
    whose fields cannot be stacked runs one by one. ``batch=False`` runs each
    with :func:`run`. ``progress(scenario, result)`` is called per scenario.
    """
    scenarios = list(scenarios)
    results = []
    i = 0
    while i < len(scenarios):
        j = i + 1
        if batch:
            while j < len(scenarios) and _batch_key(scenarios[j]) == _batch_key(scenarios[i]):
                j += 1
        group = scenarios[i:j]
        got = None
        if len(group) > 1:
            try:
                got = run_batched(group)
            except _CannotBatch:
                got = None
        if got is None:
            got = [run(g) for g in group]
        for s, r in zip(group, got):
            results.append(r)
            if progress:
                progress(s, r)
        i = j
    return results
