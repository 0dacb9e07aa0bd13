"""Named controller presets: one entry point, documented default gains.

A :class:`Controller` is an ordered set of blocks whose signals are wired by
name (``e``, ``edot``, ``edot_f``, ``S``, ``S_f``, ``tau_eq``, ``tau_sw``,
``tau_cmd``); swap one block for another with the same signals using
:meth:`Controller.replace`.

Each preset is one small builder function registered in :data:`BUILDERS`
with its defaults in :data:`DEFAULT_GAINS`; add a preset with
:func:`register_preset`. Preset gain names are the block arguments they set
(``K``, ``Kv``, ``law``, ``phi``, ...); the old names ``Ks`` and ``switch`` of
the ``proposed`` preset still work with a DeprecationWarning.

Every design number that is not a tuned gain comes from the controller's
design envelope (:class:`~spherectl.Envelope`, ``controller(name,
envelope=...)``, default :meth:`Envelope.default() <spherectl.Envelope.default>`):
the fuzzy presets scale their FIS with
:func:`~spherectl.controllers.fuzzy_scaling`: input envelope ``e_max`` (rad,
the envelope's unless the gain is given) with ``edot_max = lam * e_max``
unless given, output edge ``tau_max`` = ``tau_margin`` times the envelope's
needed-torque bound (:meth:`Envelope.torque_bound`, the worst case over its
motion and plant boxes) unless a bound is given; ``proposed-adaptive``'s
projection bounds are ``theta_bound`` times that edge (equivalent) and, for
the switching part, the envelope's model-error bound
(:meth:`Envelope.uncertainty_bound`) unless ``theta_bounds`` is given.
Default gains are the tuned ones (:mod:`spherectl.data`) for
:meth:`spherectl.MotorParams.default` at 1 kHz.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from typing import Any
    
    from ..motor.params import MotorParams

import dataclasses
import functools
import numbers
import warnings
from collections.abc import Sequence

import numpy as np

from .adaptive import adaptive_switching
from .adaptive_fuzzy import adaptive_fuzzy_equivalent
from .._validation import as_vec3, check_positive
from .common import DEFAULT_LAM
from .fuzzy_equivalent import fuzzy_equivalent
from .envelope import Envelope
from .fuzzy_scaling import fuzzy_scaling, sampling_damping_limit, sampling_stiffness_limit
from .junctions import torque_sum
from .model_based import computed_torque, model_equivalent
from .pid import pid
from .surface import filtered_derivative, sliding_surface, tracking_error
from .switching import modified_pd_switching, switching_law
from .super_twisting import STA_DEFAULT_GAINS, super_twisting
from ..data import apply_tuned_gains

__all__ = ["Controller", "controller", "PRESETS", "DEFAULT_GAINS", "HAND_GAINS", "BUILDERS", "register_preset",
           "DEPRECATED_GAINS"]

#: Default gains of each preset (SI units). ``lam``: sliding-surface slope (1/s).
DEFAULT_GAINS = {
    "smc": {"lam": DEFAULT_LAM, "K": 0.004},
    "smc-bl": {"lam": DEFAULT_LAM, "K": 0.004, "phi": 0.05},
    "proposed": {"lam": DEFAULT_LAM, "K": 0.0001, "Kv": 0.02, "law": "sign", "phi": 0.05, "tau_f": 0.1,
                 "e_max": None, "edot_max": None, "tau_max": None, "tau_margin": 1.0, "fis": None, "fis_edot": "measured",
                 "switch_edot": "filtered"},
    "proposed-adaptive": {"lam": DEFAULT_LAM, "gamma": 16.0, "theta_bound": 3.0, "leakage": 0.1, "dead_zone": 0.0,
                          "K0": 0.0002, "phi0": 0.05, "gamma_s": 0.2, "leakage_s": 1.0, "n_mf": 7, "S_max": 0.05, "Kv": 0.2,
                          "theta_bounds": None, "tau_f": 0.1, "e_max": None, "edot_max": None,
                          "tau_max": None, "tau_margin": 1.0, "fis": None, "fis_edot": "measured", "switch_edot": "measured"},
    "pid": {"lam": DEFAULT_LAM, "kp": 0.6, "ki": 2.0, "kd": 0.04, "tf": 0.005, "u_max": float("inf")},
    "ctc": {"lam": DEFAULT_LAM, "omega": 20.0, "zeta": 1.0},
}

#: Old preset gain names still accepted (with a DeprecationWarning): ``{preset: {old: new}}``.
DEPRECATED_GAINS = {"proposed": {"Ks": "K", "switch": "law"}}

#: Gains that are not numbers (names, objects, tuples).
_NON_NUMERIC = {"law", "fis", "fis_edot", "switch_edot", "theta_bounds", "n_mf"}

_EDOT = {"measured": "edot", "filtered": "edot_f"}


def _edot_signal(g, key):
    v = g[key]
    if v not in _EDOT:
        raise ValueError(f"{key} must be 'measured' (qd_dot - qdot) or 'filtered' (s/(tau_f s + 1) e), got {v!r}")
    return _EDOT[v]


def _smc_blocks(g, nominal, dt, switching):
    return [tracking_error(dt=dt), sliding_surface(g["lam"], dt=dt), model_equivalent(nominal, g["lam"], dt=dt),
            switching, torque_sum(dt=dt)]


def _smc(g, nominal, dt):
    """Model-based equivalent (eqs. (14), (21), (24) as corrected in ERRATA) + ``K sign(S)``."""
    return _smc_blocks(g, nominal, dt, switching_law(g["K"], law="sign", dt=dt))


def _smc_bl(g, nominal, dt):
    """Model-based equivalent + the boundary-layer switching ``K sat(S / phi)``."""
    return _smc_blocks(g, nominal, dt, switching_law(g["K"], law="sat", phi=g["phi"], dt=dt))


def _error_blocks(g, dt):
    """Measured error and surface, plus the filtered derivative and its surface when any block uses them."""
    blocks = [tracking_error(dt=dt), sliding_surface(g["lam"], dt=dt)]
    check_positive(g["tau_f"], "tau_f")  # checked even when no block uses it (a bad value is never silent)
    if "filtered" in (g["fis_edot"], g["switch_edot"]):
        blocks += [filtered_derivative(g["tau_f"], outputs="edot_f", dt=dt),
                   sliding_surface(g["lam"], edot="edot_f", output="S_f", name="surface_f", dt=dt)]
    return blocks


_PAPER_FIS = []


def _fis(g):
    """The preset's FIS: the gain ``fis``, or the paper's Table 1 (built once and shared: it is immutable)."""
    if g["fis"] is not None:
        return g["fis"]
    if not _PAPER_FIS:
        from ..fuzzy import paper_fis

        _PAPER_FIS.append(paper_fis())
    return _PAPER_FIS[0]


def _scaling(g, nominal, dt):
    """The FIS scalings of a fuzzy preset from its envelope (``g["envelope"]``) and gains.

    Sampled (``dt > 0``), the FIS's stiffness and damping near the origin stay within what the sample
    rate holds on the envelope's smallest inertia: unless ``e_max`` is given, it widens until the
    stiffness is within :func:`~spherectl.controllers.fuzzy_scaling.sampling_stiffness_limit`; unless
    ``edot_max`` is given, it widens past ``lam * e_max`` until the damping is within
    :func:`~spherectl.controllers.fuzzy_scaling.sampling_damping_limit` (half the sampled limit
    ``2 lambda_min / dt``). ``Kv`` must stay below that limit too, so that the two together stay below the
    sampled limit; the scaling does not depend on ``Kv`` (a batch over ``switching.Kv`` is the same
    controller as one built with each ``Kv``).
    """
    env = g["envelope"]
    e_max = env.e_max if g["e_max"] is None else g["e_max"]
    dt_s = 0.0 if dt is True else dt   # python-control's dt=True (sampled, period unspecified): no limit
    d_lim = sampling_damping_limit(env, dt_s)
    kv = float(np.max(as_vec3(g.get("Kv", 0.0), "Kv", nonnegative=True)))
    if kv >= d_lim:
        raise ValueError(f"Kv={kv:.4g} N m s/rad reaches the sampled loop's damping limit {d_lim:.4g} "
                         f"(0.5 * 2 * lambda_min(H) / dt over the envelope, the FIS taking up to as much again); "
                         f"lower Kv or the sample time")
    k_lim = sampling_stiffness_limit(env, dt_s) if g["e_max"] is None else np.inf
    return fuzzy_scaling(_fis(g), e_max=e_max, edot_max=g["edot_max"], lam=g["lam"], tau_max=g["tau_max"],
                         envelope=env, margin=check_positive(g["tau_margin"], "tau_margin"),
                         stiffness_max=None if not np.isfinite(k_lim) else k_lim,
                         damping_max=None if not np.isfinite(d_lim) else d_lim)


def _proposed(g, nominal, dt):
    """The paper's method, reading (b) of ERRATA: fixed Table-1 FIS equivalent + modified-PD switching.

    ``tau = k_u FIS(k_e e, k_d edot) + K sign(S_f) + Kv S_f`` (eqs. (35)-(37), (40)): the FIS sees ``e`` and
    the measured ``edot = qd_dot - qdot`` (text before Table 1; ``fis_edot="filtered"`` feeds it the filtered
    derivative instead), scaled by :func:`fuzzy_scaling`; the switching term acts on
    ``S_f = edot_f + lam e`` with ``edot_f = s/(tau_f s + 1) e`` (eq. (36); ``switch_edot="measured"`` uses S).
    """
    sc = _scaling(g, nominal, dt)
    eq = fuzzy_equivalent(_fis(g), scaling=sc, edot=_edot_signal(g, "fis_edot"), dt=dt)
    sw_in = "S_f" if _edot_signal(g, "switch_edot") == "edot_f" else "S"
    sw = modified_pd_switching(g["K"], g["Kv"], law=g["law"], phi=g["phi"], input=sw_in, dt=dt)
    return [*_error_blocks(g, dt), eq, sw, torque_sum(dt=dt)]


def _proposed_adaptive(g, nominal, dt):
    """The paper's method, reading (a) of ERRATA: adaptive fuzzy equivalent + adaptive fuzzy switching + ``Kv S``.

    ``tau = theta^T zeta(e, edot) + theta_s^T zeta_s(S) + Kv S`` with ``theta' = gamma S zeta`` (eqs. (40)-(42),
    (52), (55); :func:`~spherectl.controllers.adaptive_fuzzy_equivalent`, consequents initialised from Table 1
    scaled by :func:`fuzzy_scaling`) and ``theta_s' = gamma_s S zeta_s(S)`` (eqs. (50)-(55);
    :func:`~spherectl.controllers.adaptive_switching`); ``Kv S`` is the ``lambda S`` of eq. (45). Every part
    uses the measured ``S = (qd_dot - qdot) + lam e``, the surface the Lyapunov proof (43)-(58) assumes.
    """
    sc = _scaling(g, nominal, dt)
    eq = adaptive_fuzzy_equivalent(_fis(g), scaling=sc, gamma=g["gamma"], theta_bound=g["theta_bound"],
                                   leakage=g["leakage"], dead_zone=g["dead_zone"], edot=_edot_signal(g, "fis_edot"),
                                   dt=dt)
    sw_in = "S_f" if _edot_signal(g, "switch_edot") == "edot_f" else "S"
    tb = g["theta_bounds"]
    if tb is None:  # the switching part covers the model error the envelope allows
        d = float(g["envelope"].uncertainty_bound().max())
        tb = (-d, d)
    sw = adaptive_switching(g["K0"], g["phi0"], n_mf=g["n_mf"], S_max=g["S_max"], gamma=as_vec3(g["gamma_s"], "gamma_s", nonnegative=True), Kv=g["Kv"],
                            leakage=as_vec3(g["leakage_s"], "leakage_s", nonnegative=True),
                            theta_bounds=tb, input=sw_in, dt=dt)
    return [*_error_blocks(g, dt), eq, sw, torque_sum(dt=dt)]


def _pid(g, nominal, dt):
    """Per-axis PID on ``e`` (``lam`` only defines the reported surface ``S``)."""
    return [tracking_error(dt=dt), sliding_surface(g["lam"], dt=dt),
            pid(g["kp"], g["ki"], g["kd"], tf=g["tf"], u_max=g["u_max"], dt=dt)]


def _ctc(g, nominal, dt):
    """Computed torque with ``kp = omega^2``, ``kd = 2 zeta omega`` (``lam`` only defines the reported ``S``)."""
    return [tracking_error(dt=dt), sliding_surface(g["lam"], dt=dt),
            computed_torque(nominal, g["omega"], g["zeta"], dt=dt)]


def _sta(g, nominal, dt):
    """Model-based equivalent + super-twisting ``k1 |S|^(1/2) sign(S) + v``, ``v' = k2 sign(S)`` (+ ``Kv S``)."""
    return _smc_blocks(g, nominal, dt, super_twisting(g["k1"], g["k2"], Kv=g["Kv"], dt=dt))


def _proposed_sta(g, nominal, dt):
    """The fuzzy equivalent of ``proposed`` (Table-1 FIS on ``e`` and the measured ``edot``, scaled by
    :func:`fuzzy_scaling`) + super-twisting on the measured ``S`` (+ ``Kv S``)."""
    eq = fuzzy_equivalent(_fis(g), scaling=_scaling(g, nominal, dt), edot=_edot_signal(g, "fis_edot"), dt=dt)
    sw = super_twisting(g["k1"], g["k2"], Kv=g["Kv"], leakage=g["leakage_v"], dt=dt)
    return [*_error_blocks({**g, "switch_edot": "measured"}, dt), eq, sw, torque_sum(dt=dt)]


#: Preset builders ``f(gains, nominal_params, dt) -> list of blocks``.
BUILDERS = {"smc": _smc, "smc-bl": _smc_bl, "proposed": _proposed, "proposed-adaptive": _proposed_adaptive,
            "pid": _pid, "ctc": _ctc, "sta": _sta, "proposed-sta": _proposed_sta}

DEFAULT_GAINS.update(STA_DEFAULT_GAINS)  # super-twisting presets (issue 11)
#: The hand-set defaults above, before tuned gains are applied (kept for old-vs-tuned comparisons).
HAND_GAINS = {k: dict(v) for k, v in DEFAULT_GAINS.items()}
# Tuned gains shipped as package data (spherectl/data/tuned_gains.json, written by `spherectl tune`)
# replace the hand-set ones for every preset the file marks final; spherectl.data.gains_source(name)
# tells where a preset's defaults came from (budget, seed, objective, version of the tuning run).
apply_tuned_gains(DEFAULT_GAINS)


class PresetNames(Sequence):
    """The preset names as a live, read-only sequence (``spherectl.PRESETS``).

    It is never rebound: it reads :data:`DEFAULT_GAINS` on every use, so a preset added by
    :func:`register_preset` shows in ``sc.PRESETS`` (and in every module that imported it)
    at once. Compares equal to the tuple of the same names.

    Examples
    --------
    >>> import spherectl as sc
    >>> from spherectl.controllers import presets
    >>> presets.register_preset("smc-copy", presets.BUILDERS["smc"], presets.DEFAULT_GAINS["smc"])
    >>> "smc-copy" in sc.PRESETS, sc.PRESETS[-1], len(sc.PRESETS) == len(presets.DEFAULT_GAINS)
    (True, 'smc-copy', True)
    >>> presets.unregister_preset("smc-copy")
    >>> "smc-copy" in sc.PRESETS
    False
    """

    __slots__ = ()

    def __getitem__(self, i):
        return tuple(DEFAULT_GAINS)[i]

    def __len__(self):
        return len(DEFAULT_GAINS)

    def __iter__(self):
        return iter(tuple(DEFAULT_GAINS))

    def __contains__(self, name):
        return isinstance(name, str) and name in DEFAULT_GAINS

    def __eq__(self, other):
        if isinstance(other, (PresetNames, tuple, list)):
            return tuple(self) == tuple(other)
        return NotImplemented

    __hash__ = None

    def __repr__(self):
        return repr(tuple(self))


#: The preset names, live (:class:`PresetNames`): ``register_preset`` / ``unregister_preset`` show through it.
PRESETS = PresetNames()


def register_preset(name, builder, defaults):
    """Add (or replace) a preset: ``builder(gains, nominal_params, dt) -> blocks``, default gains ``defaults``.

    Examples
    --------
    >>> from spherectl.controllers import presets
    >>> presets.register_preset("smc-fast", presets.BUILDERS["smc-bl"], {"lam": 40.0, "K": 0.004, "phi": 0.05})
    >>> presets.controller("smc-fast").gains["lam"]
    40.0
    >>> presets.unregister_preset("smc-fast")
    """
    if not isinstance(name, str) or not name:
        raise TypeError(f"preset name must be a non-empty str, got {name!r}")
    if not callable(builder):
        raise TypeError("builder must be callable as builder(gains, nominal_params, dt)")
    BUILDERS[name] = builder
    DEFAULT_GAINS[name] = dict(defaults)


def unregister_preset(name):
    """Remove a preset added by :func:`register_preset`."""
    BUILDERS.pop(name)
    DEFAULT_GAINS.pop(name)


@dataclasses.dataclass(frozen=True)
class Controller:
    """A controller as an ordered tuple of named IO blocks.

    Attributes
    ----------
    name : str
        Preset name (or a user's label).
    blocks : tuple of control.NonlinearIOSystem
        The blocks, wired by signal name by :func:`spherectl.closed_loop`.
    gains : dict
        The gains the preset was built with.
    dt : float
        Common sample time (0: continuous).
    envelope : Envelope or None
        The design envelope it was built for (:func:`spherectl.closed_loop`
        warns when the loop's reference leaves it).
    """

    name: str
    blocks: tuple
    gains: dict = dataclasses.field(default_factory=dict)
    dt: float = 0.0
    envelope: object = None

    def __post_init__(self):
        names = [b.name for b in self.blocks]
        if len(set(names)) != len(names):
            raise ValueError(f"controller blocks must have unique names, got {names}")

    @property
    def block_names(self):
        return [b.name for b in self.blocks]

    def block(self, name):
        """The block called ``name``."""
        for b in self.blocks:
            if b.name == name:
                return b
        raise KeyError(f"no block named {name!r}; blocks are {self.block_names}")

    def replace(self, new_block, name=None, *, label=None):
        """Copy with block ``name`` (default: ``new_block.name``) replaced by ``new_block``.

        Passing ``new_block=None`` removes the block (e.g. the equivalent part).
        The copy is no longer the preset: its ``name`` becomes ``label``
        (default ``"<name> with <block> replaced"``) and its ``gains`` are
        emptied, since they no longer describe it.
        """
        if new_block is None and name is None:
            raise TypeError("give the name of the block to remove: replace(None, name)")
        target = name or new_block.name
        self.block(target)
        blocks = tuple(b for b in (new_block if b.name == target else b for b in self.blocks) if b is not None)
        what = "removed" if new_block is None else "replaced"
        new_name = label if label is not None else f"{self.name} with {target} {what}"
        return dataclasses.replace(self, name=new_name, blocks=blocks, gains={})

    @property
    def discontinuous(self):
        return any(getattr(getattr(b, "kernel", None), "discontinuous", False) for b in self.blocks)

    @functools.cached_property
    def system(self):
        """The blocks as one ``control.InterconnectedSystem`` named like the controller.

        Inputs: the signals no block of the controller drives (``qd``, ``qd_dot``, ``q``, ``qdot``, ...,
        each feeding every block that reads it); outputs: every block output (``e``, ``S``, ``tau_eq``,
        ``tau_sw``, ``tau_cmd``, ...), with their names. A :class:`Controller` hands python-control this
        system for every attribute it does not have itself, so it goes straight into
        ``control.interconnect([plant, reference, ctrl, actuator], ...)`` like any IO system.

        Examples
        --------
        >>> import control, numpy as np, spherectl as sc
        >>> ctrl = sc.controller("smc-bl", dt=1e-3)
        >>> ctrl.input_labels[:3], ctrl.output_labels[-3:]
        (['qd[0]', 'qd[1]', 'qd[2]'], ['tau_cmd[0]', 'tau_cmd[1]', 'tau_cmd[2]'])
        >>> plant = sc.spherical_motor(dt=1e-3)
        >>> ref = sc.references.circle(np.radians(20), 4.0, dt=1e-3)
        >>> act = sc.controllers.torque_saturation(dt=1e-3)
        >>> loop = control.interconnect([plant, ref, ctrl, act], inplist=[], outlist=["motor.q[0]"])
        >>> loop.nstates == plant.nstates + ctrl.nstates
        True
        """
        import control

        blocks = list(self.blocks)
        outs = [lab for b in blocks for lab in b.output_labels]
        ins = list(dict.fromkeys(lab for b in blocks for lab in b.input_labels if lab not in outs))
        return control.interconnect(blocks, inplist=ins, inputs=ins, outlist=outs, outputs=outs, name=self.name,
                                    check_unused=False, dt=self.dt if self.dt else 0)

    def __hash__(self):  # python-control keys its subsystems by object; equal controllers hash alike
        return hash((self.name, self.blocks, self.dt))

    def __getattr__(self, attr):
        # python-control's IO-system interface (input_labels, _rhs, copy, ...) from self.system; never for
        # dunders or the dataclass fields (pickling and copying look those up on half-built instances)
        if attr.startswith("__") or attr in ("name", "blocks", "gains", "dt", "system"):
            raise AttributeError(attr)
        return getattr(self.system, attr)

    def _repr_html_(self):  # Jupyter: blocks and gains as tables (spherectl._repr)
        from .._repr import controller_html; return controller_html(self)  # noqa: E702


def _resolve_gains(name, gains):
    gains = dict(gains)
    for old, new in DEPRECATED_GAINS.get(name, {}).items():
        if old in gains:
            if new in gains:
                raise TypeError(f"give {new!r} or its deprecated name {old!r}, not both")
            warnings.warn(f"preset {name!r}: gain {old!r} is deprecated, use {new!r}", DeprecationWarning, stacklevel=3)
            gains[new] = gains.pop(old)
    unknown = set(gains) - set(DEFAULT_GAINS[name])
    if unknown:
        raise ValueError(f"unknown gain(s) {sorted(unknown)} for preset {name!r}; allowed: {sorted(DEFAULT_GAINS[name])}")
    for k, v in gains.items():
        if k not in _NON_NUMERIC and (isinstance(v, bool) or isinstance(v, (str, bytes))):
            raise TypeError(f"gain {k!r} of preset {name!r} must be a number or per-axis numbers, got {v!r}")
        if k == "n_mf" and (isinstance(v, bool) or not isinstance(v, numbers.Integral)):
            raise TypeError(f"gain 'n_mf' must be an int, got {v!r}")
    return {**DEFAULT_GAINS[name], **gains}


def controller(name: str, nominal_params: MotorParams | None = None, *, dt: float = 0, envelope: Envelope | None = None,
               **gains: Any) -> Controller:
    """Build a named controller preset.

    Parameters
    ----------
    name : {"smc", "smc-bl", "proposed", "proposed-adaptive", "pid", "ctc", "sta", "proposed-sta"}
        ``"smc"``: model-based equivalent + ``K sign(S)``; ``"smc-bl"``: with
        the boundary layer ``K sat(S/phi)``; ``"proposed"``: the paper's
        parallel fuzzy equivalent (7x7 Table-1 FIS on ``e`` and the measured
        ``edot``, scaled by :func:`~spherectl.controllers.fuzzy_scaling`) + the
        modified-PD switching ``K sign(S_f) + Kv S_f`` on the filtered-derivative
        surface; ``"proposed-adaptive"``: adaptive fuzzy equivalent (rule
        consequents adapted from ``S``) + adaptive fuzzy switching (eqs. 50-55)
        + ``Kv S``; ``"pid"``: per-axis PID; ``"ctc"``: computed torque;
        ``"sta"`` / ``"proposed-sta"``: model-based / fuzzy equivalent +
        super-twisting (:mod:`spherectl.controllers.super_twisting`). Each
        builder's docstring (:data:`BUILDERS`) says which equations it follows.
    nominal_params : MotorParams, optional
        The model used by model-based parts (``smc``, ``smc-bl``, ``ctc``) and by
        the fuzzy presets' output scaling; default :meth:`MotorParams.default`.
    dt : float
        Sample time of every block (0: continuous).
    envelope : Envelope, optional
        The design envelope (motion and plant uncertainty) the preset is built
        for; default :meth:`Envelope.default() <spherectl.Envelope.default>` of
        ``nominal_params``. The fuzzy presets read their FIS scalings, output
        edge and projection bounds from it, and :func:`spherectl.closed_loop`
        warns when the reference leaves it.
    **gains
        Overrides of :data:`DEFAULT_GAINS` ``[name]``; unknown keys are refused.

    Examples
    --------
    >>> from spherectl import controller
    >>> c = controller("smc-bl", K=0.01, dt=1e-3)
    >>> c.block_names
    ['error', 'surface', 'equivalent', 'switching', 'sum']
    >>> controller("proposed", dt=1e-3).block_names
    ['error', 'surface', 'edot_filter', 'surface_f', 'equivalent', 'switching', 'sum']
    """
    if not isinstance(name, str):
        raise TypeError(f"controller preset name must be a str, one of {list(PRESETS)}; got {type(name).__name__}")
    if name not in DEFAULT_GAINS:
        raise ValueError(f"unknown controller preset {name!r}; choose one of {list(PRESETS)}")
    g = _resolve_gains(name, gains)
    if envelope is None:
        envelope = Envelope.default(nominal_params)
    elif not isinstance(envelope, Envelope):
        raise TypeError(f"envelope must be a spherectl.Envelope (Envelope.from_reference/from_limits/default), "
                        f"got {type(envelope).__name__}")
    blocks = BUILDERS[name]({**g, "envelope": envelope}, nominal_params, dt)
    return Controller(name, tuple(blocks), g, float(dt), envelope)
