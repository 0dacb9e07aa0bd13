"""Search spaces of the tuner: documented per-preset gain bounds.

Every gain is searched as one scalar shared by the three axes (the rotor is
axisymmetric and the reference loads all axes). ``log=True`` gains are
searched uniformly in ``log10`` (gains spanning decades); the others
linearly. Gains not listed keep the preset default (e.g. the paper's
derivative filter ``tau_f = 0.1 s``, the FIS input scalings, PID ``tf``).

================  ==============================================================================
preset            searched gains (bounds from :meth:`Envelope.default() <spherectl.Envelope.default>`; all log
                  scale except ``zeta``)
================  ==============================================================================
smc               lam [2, 200], K [dtau, 0.05]
smc-bl            lam [2, 200], K [dtau, 0.05], phi [1e-3, 1]
proposed          lam [2, 200], K [1e-6, cap], Kv [1e-3, Kv_max], tau_margin [1, 10]
proposed-adaptive lam [2, 200], K0 [1e-6, cap], Kv [1e-3, Kv_max], gamma [0.1, 1000], tau_margin [1, 10]
pid               kp [0.01, 10], ki [0.01, 100], kd [1e-3, 1]
ctc               omega [2, 400], zeta [0.2, 3]
sta               lam [2, 200], k1 [k1(dtau), 0.1], k2 [k2(dtau), 1]
proposed-sta      lam [2, 200], k1 [1e-5, 20 cap], k2 [1e-6, cap w], Kv [1e-3, Kv_max], tau_margin [1, 10]
================  ==============================================================================

``dtau`` is the envelope's model-error bound (:meth:`Envelope.uncertainty_bound`, 0.00445 N m by
default: the model-based presets' switching must at least cover it); ``k1(dtau), k2(dtau)`` the
super-twisting gains that reject a disturbance of that size at the envelope's fastest frequency ``w``;
``cap`` a hundredth of the envelope's needed torque (0.00012 N m: the fuzzy presets' switching amplitude
stays small so that their fuzzy part carries the torque); ``Kv_max`` half the sampled loop's damping
limit at 1 kHz (:func:`~spherectl.controllers.fuzzy_scaling.sampling_damping_limit`, 0.228 N m s/rad),
the FIS's damping taking the rest. Every preset has the same kind of ``lam`` bound.
``tau_margin`` scales the fixed FIS's output edge (a multiple of the envelope's needed-torque bound, see
:func:`spherectl.controllers.fuzzy_scaling`); at 1 kHz the edge widens the FIS's universes rather than
stiffening the loop past what the sample rate holds (``presets._scaling``). ``gamma`` of
``proposed-adaptive`` is the consequent adaptation rate of its fuzzy equivalent (its switching part's
``gamma_s = 0.2`` and leakage ``leakage_s = 1 1/s`` are hand-set: searched, ``gamma_s`` only traded the
fuzzy part's share for nothing the objective sees). With the measured
derivative, ``lam dt <= 0.2`` and ``omega dt <= 0.4`` at 1 kHz keep the sampled loops inside their
stability limits; the fuzzy presets must also pass :func:`design_rule`.
"""
from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["Bound", "PRESET_BOUNDS", "search_space", "envelope_bounds", "design_rule", "FUZZY_PRESETS", "SWITCHING_SHARE", "equivalent_stiffness",
           "NO_MARGIN_PRESETS", "MARGIN_PRESETS",
           "RULE_MIN_PM", "RULE_MIN_GM_UP"]


@dataclasses.dataclass(frozen=True)
class Bound:
    """Search interval ``[lo, hi]`` of one gain (``log``: searched uniformly in log10)."""

    lo: float
    hi: float
    log: bool = False

    def __post_init__(self):
        lo, hi = float(self.lo), float(self.hi)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"bound must satisfy finite lo < hi, got ({self.lo}, {self.hi})")
        if self.log and lo <= 0:
            raise ValueError(f"a log-scale bound needs lo > 0, got {self.lo}")

    @property
    def search(self):
        """The interval in search coordinates."""
        return (np.log10(self.lo), np.log10(self.hi)) if self.log else (float(self.lo), float(self.hi))

    def to_gain(self, z):
        return 10.0 ** z if self.log else z


_LAM = Bound(2.0, 200.0, True)
_MARGIN = Bound(1.0, 10.0, True)

#: Largest ratio of the switching part's linear stiffness ``Kv lam`` to the FIS's ``tau_max / e_max`` that the
#: design rule allows in the fuzzy presets (see :func:`design_rule`).
SWITCHING_SHARE = 0.05
#: The fuzzy presets' switching amplitudes (``K``, ``K0``; ``k2`` per unit of the envelope's frequency) are at
#: most this fraction of the envelope's needed-torque bound, so that the fuzzy part carries the torque.
RESIDUAL_SHARE = 0.01


def envelope_bounds(preset, envelope=None):
    """The search bounds of ``preset`` read off the design envelope (module docstring), ``{gain: Bound}``."""
    from ..controllers import Envelope
    from ..controllers.fuzzy_scaling import sampling_damping_limit
    from ..controllers.super_twisting import sta_gains

    env = Envelope.default() if envelope is None else envelope
    tau = float(env.torque_bound().max())          # the torque the task needs (worst case of the box)
    dtau = float(env.uncertainty_bound().max())    # what the nominal model misses
    w_env = float(np.max(env.qddot_max / np.maximum(env.qdot_max, 1e-12)))  # the envelope's fastest frequency
    k1f, k2f = sta_gains(dtau * w_env / env.nominal.Ia, inertia=env.nominal.Ia)
    cap = RESIDUAL_SHARE * tau                      # the fuzzy presets' switching amplitude ceiling
    # Kv: at most half the sampled loop's damping limit at 1 kHz (the FIS takes the rest, presets._scaling)
    kv = Bound(1e-3, 0.5 * sampling_damping_limit(env, 1e-3), True)
    b = {
        "smc": {"lam": _LAM, "K": Bound(dtau, 0.05, True)},
        "smc-bl": {"lam": _LAM, "K": Bound(dtau, 0.05, True), "phi": Bound(1e-3, 1.0, True)},
        "proposed": {"lam": _LAM, "K": Bound(1e-6, cap, True), "Kv": kv, "tau_margin": _MARGIN},
        "proposed-adaptive": {"lam": _LAM, "K0": Bound(1e-6, cap, True), "Kv": kv,
                              "gamma": Bound(0.1, 1000.0, True), "tau_margin": _MARGIN},
        "pid": {"kp": Bound(0.01, 10.0, True), "ki": Bound(0.01, 100.0, True), "kd": Bound(1e-3, 1.0, True)},
        "ctc": {"omega": Bound(2.0, 400.0, True), "zeta": Bound(0.2, 3.0)},
        "sta": {"lam": _LAM, "k1": Bound(k1f, 0.1, True), "k2": Bound(k2f, 1.0, True)},
        "proposed-sta": {"lam": _LAM, "k1": Bound(1e-5, 20 * cap, True), "k2": Bound(1e-6, cap * w_env, True),
                         "Kv": kv, "tau_margin": _MARGIN},
    }
    if preset is None:
        return b
    if preset not in b:
        raise ValueError(f"preset {preset!r} has no default search bounds; pass bounds={{gain: (lo, hi)}}")
    return b[preset]


#: Default search bounds per preset, from :meth:`spherectl.Envelope.default` (see the module docstring).
PRESET_BOUNDS = envelope_bounds(None)

#: Presets whose fuzzy part must carry the torque (the design rule of :func:`design_rule` applies).
FUZZY_PRESETS = ("proposed", "proposed-adaptive", "proposed-sta")


def equivalent_stiffness(ctrl, rel=1e-3):
    """Stiffness ``d tau_eq / d e`` (N m/rad, per axis) of a controller's ``equivalent`` block at the origin.

    Central differences of the block's output along ``e`` (``edot``, ``S`` and the state at zero), with a
    step of ``rel`` times the FIS's error envelope ``1 / k_e`` (the universe's edge is 1 in the paper).

    Examples
    --------
    >>> import spherectl as sc
    >>> k = equivalent_stiffness(sc.controller("proposed", dt=1e-3))
    >>> bool((k > 0).all())
    True
    """
    blk = ctrl.block("equivalent")
    h = rel / np.asarray(blk.kernel.k_e, float)
    x = np.zeros(blk.nstates)
    if blk.nstates:  # an adaptive block's state is its consequents: start from their initial values
        x = np.asarray(blk.kernel.initial_state(), float)
    n_rest = blk.ninputs - 3

    def out(e):
        return np.asarray(blk.output(0.0, x, np.r_[e, np.zeros(n_rest)]), float)

    return np.array([(out(h[j] * np.eye(3)[j]) - out(-h[j] * np.eye(3)[j]))[j] / (2 * h[j]) for j in range(3)])


#: Loop margins the design rule asks of a preset's smooth part (sampled at 1 kHz, broken at the plant input,
#: :func:`spherectl.analysis.linear.preset_margins`): phase margin (deg) and upward gain margin.
RULE_MIN_PM = 45.0
RULE_MIN_GM_UP = 2.0
#: Presets the margin condition does not apply to, with the reason: super-twisting's ``k1 |S|^(1/2) sign(S)``
#: has no finite slope at ``S = 0``, so its smooth part has no linearisation to take margins of.
NO_MARGIN_PRESETS = {"sta": "k1 |S|^(1/2) sign(S) has no finite slope at S = 0 (no linearisation)"}
#: The built-in presets the margin condition applies to (a preset added with ``register_preset`` may hold
#: blocks :func:`spherectl.analysis.linear.smooth_part` cannot linearise; the rule does not guess for it).
MARGIN_PRESETS = ("smc", "smc-bl", "pid", "ctc", "proposed", "proposed-adaptive", "proposed-sta")


def design_rule(preset, gains, envelope=None, *, margins=True):
    """Whether a preset's gains make a design the rule allows (the tuner refuses the others).

    Two conditions:

    * (the fuzzy presets, :data:`FUZZY_PRESETS`) the switching part's linear term stays below the
      fuzzy part's: the FIS acts near the origin like a PD (:mod:`spherectl.controllers.fuzzy_scaling`)
      whose stiffness :func:`equivalent_stiffness` measures on the FIS as built at 1 kHz (the
      sampled-loop cap may widen its universes); the ``Kv S`` term adds ``Kv lam``; the rule asks
      ``Kv lam <= SWITCHING_SHARE * stiffness`` (a twentieth), so that the fuzzy part, not the
      switching part, supplies the equivalent torque;
    * (``margins``; the built-in presets of :data:`MARGIN_PRESETS`, every one but those of
      :data:`NO_MARGIN_PRESETS`) the smooth part of the sampled loop
      (1 kHz) at the default analysis orientations has a phase margin of at least
      :data:`RULE_MIN_PM`, an upward gain margin of at least :data:`RULE_MIN_GM_UP` and no
      closed-loop pole outside the unit circle (:func:`spherectl.analysis.linear.preset_margins`):
      a boundary layer or a FIS whose linear part out-damps the sampled inertia chatters inside it.

    Examples
    --------
    >>> design_rule("proposed", {"Kv": 0.02, "lam": 50.0, "tau_margin": 1.0})
    True
    >>> design_rule("proposed-sta", {"Kv": 0.9, "lam": 93.0, "tau_margin": 1.0}, margins=False)
    False
    >>> design_rule("smc-bl", {"K": 0.05, "phi": 0.01, "lam": 100.0})   # K / phi = 5 N m s/rad at 1 kHz
    False
    """
    from ..controllers import DEFAULT_GAINS, Envelope, controller

    env = Envelope.default() if envelope is None else envelope
    if preset in FUZZY_PRESETS:
        g = {**DEFAULT_GAINS[preset], **gains}
        try:  # the FIS as built at 1 kHz: its universes may be wider than the envelope's (sampled-loop caps)
            ctrl = controller(preset, dt=1e-3, envelope=env, **gains)
        except ValueError:  # e.g. Kv alone past the sampled loop's damping limit
            return False
        stiffness = float(np.min(equivalent_stiffness(ctrl)))
        if not float(np.max(g["Kv"])) * float(np.max(g["lam"])) <= SWITCHING_SHARE * stiffness:
            return False
    if not margins or preset not in MARGIN_PRESETS:
        return True
    from ..analysis.linear import preset_margins

    m = preset_margins(preset, dt=1e-3, envelope=env, **gains)
    return bool(m["min_pm"] >= RULE_MIN_PM and m["min_gm_up"] >= RULE_MIN_GM_UP and m["max_radius"] <= 1.0 + 1e-9)


def _as_bound(name, v):
    if isinstance(v, Bound):
        return v
    try:
        v = tuple(v)
    except TypeError:
        raise TypeError(f"bounds[{name!r}] must be a Bound or (lo, hi[, 'log']), got {v!r}") from None
    if len(v) == 2:
        return Bound(*v)
    if len(v) == 3 and v[2] in ("log", "lin"):
        return Bound(v[0], v[1], v[2] == "log")
    raise ValueError(f"bounds[{name!r}] must be (lo, hi) or (lo, hi, 'log'|'lin'), got {v!r}")


def search_space(preset, bounds=None):
    """``{gain: Bound}`` searched for ``preset``: ``bounds`` (if given) else :data:`PRESET_BOUNDS`.

    Every name must be a gain of the preset (checked against
    :data:`spherectl.controllers.DEFAULT_GAINS`).
    """
    from ..controllers import DEFAULT_GAINS

    if preset not in DEFAULT_GAINS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {list(DEFAULT_GAINS)}")
    if bounds is None:
        if preset not in PRESET_BOUNDS:
            raise ValueError(f"preset {preset!r} has no default search bounds; pass bounds={{gain: (lo, hi)}}")
        bounds = PRESET_BOUNDS[preset]
    space = {k: _as_bound(k, v) for k, v in dict(bounds).items()}
    if not space:
        raise ValueError("bounds must name at least one gain")
    unknown = sorted(set(space) - set(DEFAULT_GAINS[preset]))
    if unknown:
        raise ValueError(f"bounds name gain(s) {unknown} that preset {preset!r} does not have; "
                         f"its gains are {sorted(DEFAULT_GAINS[preset])}")
    return space
