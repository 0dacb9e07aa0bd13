"""The design envelope: the motion a controller is designed for and the plants it must hold.

Every number that a preset used to read off one case (the 20 deg / 4 s
circle on the nominal rotor) comes from an :class:`Envelope`:

* the **motion**: peak ``|q_j|``, ``|qdot_j|``, ``|qddot_j|`` per axis (a box
  centred on zero), and the tracking-error envelope ``e_max`` of the fuzzy
  compensators' inputs;
* the **plant uncertainty**: ranges of ``Ia`` and ``Ip``, the largest
  centre-of-mass offset ``|com_offset|`` (gravity acts, with the rotor's
  mass), and the largest viscous friction per axis.

From it (:meth:`Envelope.torque_bound`): the torque the task needs, the
largest ``|tau_j|`` of the inverse dynamics ``tau = H(q) qdd + N(q, qdot)``
over the whole motion box and the whole uncertainty box; and
(:meth:`Envelope.uncertainty_bound`) the torque that the *nominal* model
misses, the largest ``|tau_j(p) - tau_j(nominal)|``: the floor of a
switching gain that must dominate the model error.

How the maximum is found (exact up to the ``beta`` grid). The inverse
dynamics are linear and homogeneous in the coefficients ``(Ia, Ip,
friction, mgl)`` (so ``tau(p) - tau(p0) = tau`` with the coefficient
differences, and the maximum of ``|tau_j|`` over the box of coefficients is
at one of its vertices), linear in ``qddot``, and affine in every rate except
``alpha_dot``, in which they are quadratic (the ``(Ia - Ip) sb cb ad^2`` term);
``alpha`` only enters through gravity, ``sin(alpha)`` and ``cos(alpha)``,
whose extremes over ``[-alpha_max, alpha_max]`` are at ``0`` and the edges.
So the bound is the maximum over: a dense grid of ``beta``, ``alpha`` in
``{-a, 0, a}``, every vertex of the rate and acceleration box and of the
coefficient box, and along ``alpha_dot`` the vertex of the parabola through
its three values at ``-m, 0, m`` (when inside). The test suite checks it
against brute force over a dense sample of both boxes.

Examples
--------
>>> import numpy as np
>>> from spherectl import Envelope
>>> env = Envelope.default()
>>> bool(np.all(env.torque_bound() > env.uncertainty_bound()))
True
"""
from __future__ import annotations

import dataclasses
import itertools
import warnings

import numpy as np

from .._validation import as_vec3, check_nonnegative, check_positive

__all__ = ["Envelope", "EnvelopeWarning", "DEFAULT_ENVELOPE_LIMITS", "FUZZY_E_MAX"]

#: Default tracking-error envelope (rad) of the fuzzy compensators' ``e`` input.
FUZZY_E_MAX = 0.0005

#: The limits of :meth:`Envelope.default` (angles in deg, rates in deg/s and deg/s^2, SI otherwise).
DEFAULT_ENVELOPE_LIMITS = {
    "q_max_deg": (35.0, 35.0, 35.0), "qdot_max_deg": (75.0, 75.0, 45.0), "qddot_max_deg": (200.0, 200.0, 100.0),
    "inertia_rel": 0.3, "com_offset_max": 1e-4, "friction_max": 3e-4, "e_max": FUZZY_E_MAX,
}


#: Bounds already computed, per envelope (the same numbers give the same bounds; keyed by the fields).
_BOUND_CACHE = {}


class EnvelopeWarning(UserWarning):
    """A loop's reference (or plant) leaves the envelope its controller was designed for."""


def _range(v, nominal, name):
    lo, hi = (float(x) for x in v)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi):
        raise ValueError(f"{name} must be (lo, hi) with 0 < lo <= hi (kg m^2), got {v!r}")
    return (lo, hi)


@dataclasses.dataclass(frozen=True, eq=False)
class Envelope:
    """Motion and plant uncertainty a controller is designed for (see the module docstring).

    Parameters
    ----------
    q_max, qdot_max, qddot_max : array_like of 3
        Peak ``|q_j|`` (rad, ``beta`` below 90 deg), ``|qdot_j|`` (rad/s), ``|qddot_j|`` (rad/s^2).
    Ia_range, Ip_range : (float, float), optional
        Plant inertias (kg m^2); default: the nominal values.
    com_offset_max : float
        Largest ``|com_offset|`` of the plant (m); gravity acts with the nominal mass.
    friction_max : float or array_like of 3
        Largest viscous friction per axis (N m s/rad).
    e_max : float or array_like of 3
        Tracking-error envelope (rad) mapped to the edge of the fuzzy ``e`` universe.
    nominal : MotorParams, optional
        The controllers' model (default :meth:`MotorParams.default`).
    source : str
        Where the envelope came from (for reports).
    """

    q_max: np.ndarray
    qdot_max: np.ndarray
    qddot_max: np.ndarray
    Ia_range: tuple = None
    Ip_range: tuple = None
    com_offset_max: float = 0.0
    friction_max: np.ndarray = 0.0
    e_max: np.ndarray = FUZZY_E_MAX
    nominal: object = None
    source: str = "limits"

    def __post_init__(self):
        from ..motor import MotorParams

        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        nom = MotorParams.default() if self.nominal is None else self.nominal
        if not isinstance(nom, MotorParams):
            raise TypeError(f"nominal must be a MotorParams, got {type(nom).__name__}")
        set_("nominal", nom)
        set_("q_max", as_vec3(self.q_max, "q_max", nonnegative=True))
        if self.q_max[1] >= np.radians(85.0):
            raise ValueError(f"q_max[1] (beta) must stay below 85 deg (the Euler angles are singular at 90 deg), "
                             f"got {np.degrees(self.q_max[1]):.4g} deg")
        if self.q_max[0] > np.pi / 2:
            raise ValueError(f"q_max[0] (alpha) must be <= 90 deg, got {np.degrees(self.q_max[0]):.4g} deg")
        set_("qdot_max", as_vec3(self.qdot_max, "qdot_max", nonnegative=True))
        set_("qddot_max", as_vec3(self.qddot_max, "qddot_max", nonnegative=True))
        set_("Ia_range", _range((nom.Ia, nom.Ia) if self.Ia_range is None else self.Ia_range, nom.Ia, "Ia_range"))
        set_("Ip_range", _range((nom.Ip, nom.Ip) if self.Ip_range is None else self.Ip_range, nom.Ip, "Ip_range"))
        if self.Ip_range[1] > 2 * self.Ia_range[0]:
            raise ValueError(f"the box allows Ip > 2 Ia (not a rigid body): Ip_range {self.Ip_range}, "
                             f"Ia_range {self.Ia_range}")
        set_("com_offset_max", check_nonnegative(self.com_offset_max, "com_offset_max"))
        set_("friction_max", as_vec3(self.friction_max, "friction_max", nonnegative=True))
        set_("e_max", as_vec3(self.e_max, "e_max", positive=True))
        if not isinstance(self.source, str):
            raise TypeError(f"source must be a str, got {type(self.source).__name__}")
        key = (tuple(self.q_max), tuple(self.qdot_max), tuple(self.qddot_max), self.Ia_range, self.Ip_range,
               self.com_offset_max, tuple(self.friction_max), nom.Ia, nom.Ip, tuple(nom.friction), nom.mass, nom.g,
               nom.com_offset)
        set_("_cache", _BOUND_CACHE.setdefault(key, {}))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_limits(cls, q_max, qdot_max, qddot_max, *, inertia_rel=0.0, Ia_range=None, Ip_range=None,
                    com_offset_max=0.0, friction_max=0.0, e_max=FUZZY_E_MAX, nominal=None, source="limits"):
        """Envelope from stated limits; ``inertia_rel`` gives ``Ia, Ip`` within ``+-inertia_rel`` of nominal.

        Examples
        --------
        >>> env = Envelope.from_limits(0.5, 1.0, 3.0, inertia_rel=0.2, friction_max=1e-4)
        >>> [round(v * 1e3, 4) for v in env.Ia_range]
        [1.2746, 1.9119]
        """
        from ..motor import MotorParams

        nom = MotorParams.default() if nominal is None else nominal
        rel = check_nonnegative(inertia_rel, "inertia_rel")
        if rel >= 1:
            raise ValueError(f"inertia_rel must be < 1, got {rel}")
        Ia_range = (nom.Ia * (1 - rel), nom.Ia * (1 + rel)) if Ia_range is None else Ia_range
        Ip_range = (nom.Ip * (1 - rel), nom.Ip * (1 + rel)) if Ip_range is None else Ip_range
        return cls(q_max, qdot_max, qddot_max, Ia_range, Ip_range, com_offset_max, friction_max, e_max, nom, source)

    @classmethod
    def from_reference(cls, reference, T=None, *, margin=1.1, n=None, inertia_rel=0.3, com_offset_max=1e-4,
                       friction_max=3e-4, e_max=FUZZY_E_MAX, nominal=None, t_offset=0.0):
        """Envelope of one or more references over ``[0, T]``, times ``margin``, with the uncertainty box.

        Parameters
        ----------
        reference : reference block or sequence of them
            spherectl references (``kernel.evaluate(t)`` gives ``qd, qd_dot, qd_ddot``).
        T : float, optional
            Horizon (s); default: one period of a circle / the slowest sine, else 10 s.
        margin : float
            Factor (>= 1) on every peak.
        n : int, optional
            Samples over ``[0, T]`` (default one per ms, at least 2000).
        inertia_rel, com_offset_max, friction_max, e_max, nominal
            The uncertainty box (see :meth:`from_limits`).

        Examples
        --------
        >>> import numpy as np
        >>> from spherectl.references import circle
        >>> env = Envelope.from_reference(circle(np.radians(20), 4.0), margin=1.0)
        >>> round(float(np.degrees(env.q_max[1])), 6)
        20.0
        """
        refs = list(reference) if isinstance(reference, (list, tuple)) else [reference]
        if not refs:
            raise ValueError("reference must be a reference block or a non-empty sequence of them")
        margin = check_positive(margin, "margin")
        if margin < 1:
            raise ValueError(f"margin must be >= 1 (a factor on the peaks), got {margin}")
        peaks = np.zeros((3, 3))
        names = []
        for r in refs:
            y = _sample(r, T, n)
            peaks = np.maximum(peaks, np.abs(y).max(0).reshape(3, 3))
            names.append(type(r.kernel).__name__.replace("Kernel", "").lower())
        q, qd, qdd = margin * peaks
        env = cls.from_limits(q, qd, qdd, inertia_rel=inertia_rel, com_offset_max=com_offset_max,
                              friction_max=friction_max, e_max=e_max, nominal=nominal,
                              source=f"reference ({', '.join(names)}; margin {margin:g})")
        return env

    @classmethod
    def default(cls, nominal=None):
        """The documented default envelope (:data:`DEFAULT_ENVELOPE_LIMITS`).

        Angles up to 35 deg on every axis; rates up to 75 deg/s (alpha, beta) and
        45 deg/s (gamma); accelerations up to 200 deg/s^2 (alpha, beta) and
        100 deg/s^2 (gamma); inertias within +-30 % of nominal, the centre of
        mass up to 0.1 mm off the centre (with gravity), viscous friction up
        to 3e-4 N m s/rad per axis; ``e_max = 0.0005 rad``. It holds the 20 deg /
        4 s circle of the paper, a 30 deg / 3 s circle and figure-eights of
        similar size and speed.

        Examples
        --------
        >>> env = Envelope.default()
        >>> round(float(env.torque_bound().max()), 5)
        0.01199
        """
        d = DEFAULT_ENVELOPE_LIMITS
        return cls.from_limits(np.radians(d["q_max_deg"]), np.radians(d["qdot_max_deg"]),
                               np.radians(d["qddot_max_deg"]), inertia_rel=d["inertia_rel"],
                               com_offset_max=d["com_offset_max"], friction_max=d["friction_max"],
                               e_max=d["e_max"], nominal=nominal, source="default")

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ the uncertainty box
    def coefficient_box(self):
        """``(lo, hi)`` of the dynamics coefficients ``(Ia, Ip, friction[3], mgl)``, each shape (6,)."""
        mgl = self.nominal.mass * self.nominal.g * self.com_offset_max
        lo = np.r_[self.Ia_range[0], self.Ip_range[0], np.zeros(3), -mgl]
        hi = np.r_[self.Ia_range[1], self.Ip_range[1], self.friction_max, mgl]
        return lo, hi

    def corners(self):
        """The plants at the vertices of the uncertainty box (list of MotorParams)."""
        lo, hi = self.coefficient_box()
        out = []
        for v in _vertices(lo, hi):
            com = v[5] / (self.nominal.mass * self.nominal.g) if self.com_offset_max else 0.0
            out.append(self.nominal.replace(Ia=v[0], Ip=v[1], friction=v[2:5], com_offset=com))
        return out

    def contains_plant(self, params, rtol=1e-9):
        """Whether a MotorParams lies in the uncertainty box."""
        lo, hi = self.coefficient_box()
        c = np.r_[params.Ia, params.Ip, params.friction, params.mass * params.g * params.com_offset]
        tol = rtol * np.maximum(np.abs(lo), np.abs(hi))
        return bool(np.all(c >= lo - tol) and np.all(c <= hi + tol))

    # ------------------------------------------------------------------ bounds
    def torque_bound(self, n_beta=181):
        """Largest ``|tau_j|`` (N m, per axis) of the inverse dynamics over the motion and uncertainty boxes."""
        key = ("torque", int(n_beta))
        if key not in self._cache:
            self._cache[key] = _box_max(self.q_max, self.qdot_max, self.qddot_max, *self.coefficient_box(), n_beta)
        return self._cache[key].copy()

    def uncertainty_bound(self, n_beta=181):
        """Largest ``|tau_j(p) - tau_j(nominal)|`` (N m, per axis) over both boxes: what the nominal model misses."""
        lo, hi = self.coefficient_box()
        c0 = _coefficients(self.nominal)
        key = ("uncertainty", int(n_beta))
        if key not in self._cache:
            self._cache[key] = _box_max(self.q_max, self.qdot_max, self.qddot_max, lo - c0, hi - c0, n_beta)
        return self._cache[key].copy()

    def inertia_floor(self, n_beta=181):
        """Smallest eigenvalue of the inertia matrix ``H(q)`` (kg m^2) over the envelope's ``beta`` range and
        inertia box: the inertia a sampled velocity feedback must not out-damp (``D dt < 2 lambda_min(H)``).

        ``H`` has the eigenvalue ``Ia`` and those of ``[[Ia c^2 + Ip s^2, Ip s], [Ip s, Ip]]``
        (``c, s = cos beta, sin beta``), whose smaller one is ``(t - sqrt(t^2 - 4 Ia Ip c^2)) / 2``,
        ``t = Ia c^2 + Ip s^2 + Ip``; it falls as ``beta`` grows and with both inertias.

        Examples
        --------
        >>> env = Envelope.from_limits(0.0, 1.0, 1.0)      # beta = 0 only: H = diag(Ia, Ia, Ip)
        >>> import math
        >>> math.isclose(env.inertia_floor(), min(env.nominal.Ia, env.nominal.Ip), rel_tol=1e-12)
        True
        """
        key = ("inertia_floor", int(n_beta))
        if key not in self._cache:
            beta = np.linspace(0.0, float(self.q_max[1]), int(n_beta))
            c2, s2 = np.cos(beta) ** 2, np.sin(beta) ** 2
            best = np.inf
            for Ia in self.Ia_range:
                for Ip in self.Ip_range:
                    t = Ia * c2 + Ip * s2 + Ip
                    lo = 2 * Ia * Ip * c2 / (t + np.sqrt(np.maximum(t * t - 4 * Ia * Ip * c2, 0.0)))  # stable form
                    best = min(best, float(lo.min()), Ia)
            self._cache[key] = best
        return self._cache[key]

    def tau_max(self, margin=1.0):
        """The fuzzy compensators' output edge: ``margin`` times the largest axis' :meth:`torque_bound`, (3,)."""
        return np.full(3, check_positive(margin, "margin") * float(self.torque_bound().max()))

    def path_torque(self, reference, T=None, n=None):
        """Largest ``|tau_j|`` (N m) along a reference over ``[0, T]``, at the worst plant of the box."""
        y = _sample(reference, T, n)
        lo, hi = self.coefficient_box()
        from ..motor.dynamics import _inverse

        best = np.zeros(3)
        for v in _vertices(lo, hi):
            c = (v[0], v[1], v[2:5], v[5])
            best = np.maximum(best, np.abs(_inverse(y[:, 0:3], y[:, 3:6], y[:, 6:9], c)).max(0))
        return best

    def check_reference(self, reference, T=None, n=None):
        """Where a reference leaves the envelope: a list of sentences (empty if it stays inside).

        Examples
        --------
        >>> import numpy as np
        >>> from spherectl.references import circle
        >>> env = Envelope.from_reference(circle(np.radians(20), 4.0))
        >>> env.check_reference(circle(np.radians(20), 4.0))
        []
        >>> print(env.check_reference(circle(np.radians(30), 2.0))[0])  # doctest: +ELLIPSIS
        the path needs 0.0... N m; the envelope covers 0.00... N m (...x)
        """
        key = ("check", _kernel_key(reference), None if T is None else float(T), n)
        if key in self._cache:
            return list(self._cache[key])
        y = _sample(reference, T, n)
        need = self.path_torque(reference, T, n).max()
        have = float(self.torque_bound().max())
        out = []
        if need > have * (1 + 1e-9):
            out.append(f"the path needs {need:.3g} N m; the envelope covers {have:.3g} N m ({need / have:.2f}x)")
        peaks = np.abs(y).max(0).reshape(3, 3)
        for row, lim, what, unit in ((0, self.q_max, "angle", "deg"), (1, self.qdot_max, "rate", "deg/s"),
                                     (2, self.qddot_max, "acceleration", "deg/s^2")):
            for j in range(3):
                if peaks[row, j] > lim[j] * (1 + 1e-9) + 1e-12:
                    out.append(f"axis {j} {what} reaches {np.degrees(peaks[row, j]):.3g} {unit}; the envelope "
                               f"allows {np.degrees(lim[j]):.3g} {unit}")
        if key[1] is not None:
            self._cache[key] = tuple(out)
        return out

    def warn_if_outside(self, reference, T=None, *, what="reference", stacklevel=3):
        """Issue an :class:`EnvelopeWarning` if ``reference`` leaves the envelope; return the sentences."""
        msgs = self.check_reference(reference, T)
        if msgs:
            warnings.warn(f"the {what} leaves the controller's design envelope ({self.source}): " + "; ".join(msgs)
                          + ". Build the controller with envelope=Envelope.from_reference(...) to cover it.",
                          EnvelopeWarning, stacklevel=stacklevel)
        return msgs

    def describe(self):
        """JSON-friendly summary (angles in deg)."""
        return {"source": self.source, "q_max_deg": np.degrees(self.q_max).tolist(),
                "qdot_max_deg": np.degrees(self.qdot_max).tolist(),
                "qddot_max_deg": np.degrees(self.qddot_max).tolist(), "Ia_range": list(self.Ia_range),
                "Ip_range": list(self.Ip_range), "com_offset_max": self.com_offset_max,
                "friction_max": self.friction_max.tolist(), "e_max": self.e_max.tolist(),
                "torque_bound": self.torque_bound().tolist(), "uncertainty_bound": self.uncertainty_bound().tolist()}


# ---------------------------------------------------------------------- helpers

def _coefficients(p):
    return np.r_[p.Ia, p.Ip, p.friction, p.mass * p.g * p.com_offset]


def _vertices(lo, hi):
    """The vertices of the coefficient box ``[lo, hi]`` that matter for every axis' maximum.

    Friction ``f_j`` only enters ``tau_j`` (as ``f_j qdot_j``), so the three
    frictions move together (all at ``lo`` or all at ``hi``): 16 vertices, not 64.
    Degenerate coordinates are counted once.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    groups = [[0], [1], [2, 3, 4], [5]]
    axes = [(0,) if np.array_equal(lo[g], hi[g]) else (0, 1) for g in groups]
    out = []
    for pick in itertools.product(*axes):
        v = lo.copy()
        for g, s in zip(groups, pick):
            if s:
                v[g] = hi[g]
        out.append(v)
    return out


def _kernel_key(reference):
    """A hashable description of a reference kernel's numbers (None if it has non-numeric fields)."""
    k = getattr(reference, "kernel", None)
    if k is None or not dataclasses.is_dataclass(k):
        return None
    parts = [type(k).__name__]
    for f in dataclasses.fields(k):
        v = getattr(k, f.name)
        try:
            a = np.asarray(v, float)
        except (TypeError, ValueError):
            return None
        parts.append((f.name, a.shape, a.tobytes()))
    return tuple(parts)


def _default_horizon(reference):
    k = reference.kernel
    w = np.atleast_1d(np.asarray(getattr(k, "omega", 0.0), float))
    if w.size == 1 and w[0] > 0:
        return 2 * np.pi / float(w[0])
    f = np.atleast_1d(np.asarray(getattr(k, "frequency", 0.0), float))
    if np.any(f > 0):
        return 1.0 / float(f[f > 0].min())
    return 10.0


def _sample(reference, T=None, n=None):
    kern = getattr(reference, "kernel", None)
    if kern is None or not hasattr(kern, "evaluate"):
        raise TypeError("reference must be a spherectl reference block (with kernel.evaluate(t)), got "
                        f"{type(reference).__name__}")
    T = _default_horizon(reference) if T is None else check_positive(T, "T")
    n = max(2000, int(round(T * 1000)) + 1) if n is None else int(n)
    y = np.asarray(kern.evaluate(np.linspace(0.0, T, n)), float)
    if y.ndim != 2 or y.shape[1] != 9:
        raise ValueError(f"reference must give 9 outputs (qd, qd_dot, qd_ddot) per time, got shape {y.shape}")
    return y


def _box_max(q_max, qd_max, qdd_max, clo, chi, n_beta):
    """max over the motion box and the coefficient box of ``|tau_j|`` (module docstring)."""
    from ..motor.dynamics import _inverse

    beta = np.unique(np.r_[np.linspace(-q_max[1], q_max[1], int(n_beta)), 0.0])
    alpha = np.unique([-q_max[0], 0.0, q_max[0]])
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=6)))            # (64, 6)
    motion = signs * np.r_[qd_max, qdd_max]
    A, B, M = np.meshgrid(alpha, beta, np.arange(len(motion)), indexing="ij")
    q = np.stack([A.ravel(), B.ravel(), np.zeros(A.size)], -1)
    qd = motion[M.ravel(), :3]
    qdd = motion[M.ravel(), 3:]
    best = np.zeros(3)
    for v in _vertices(clo, chi):
        c = (v[0], v[1], v[2:5], v[5])
        best = np.maximum(best, np.abs(_inverse(q, qd, qdd, c)).max(0))
        # along alpha_dot: the vertex of the parabola through -m, 0, m (tau is quadratic in it)
        m = qd_max[0]
        if m > 0:
            lo_, mid, hi_ = (_inverse(q, np.c_[s * m + 0 * qd[:, 0], qd[:, 1:]], qdd, c) for s in (-1.0, 0.0, 1.0))
            a2 = (hi_ + lo_ - 2 * mid) / (2 * m * m)
            a1 = (hi_ - lo_) / (2 * m)
            with np.errstate(divide="ignore", invalid="ignore"):
                x = np.where(a2 != 0, -a1 / (2 * a2), 0.0)
            x = np.clip(x, -m, m)
            val = mid + a1 * x + a2 * x * x
            best = np.maximum(best, np.abs(val).max(0))
    return best
