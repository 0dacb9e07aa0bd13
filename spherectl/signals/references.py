"""Reference trajectories ``q_d(t)`` with analytic first and second derivatives.

Every factory returns a python-control ``NonlinearIOSystem`` (a
:class:`~spherectl.blocks.KernelSystem`) with no inputs and no states and the
nine outputs ``qd[0..2]``, ``qd_dot[0..2]``, ``qd_ddot[0..2]`` in that order
(rad, rad/s, rad/s^2), ready for ``control.interconnect``. The derivatives
are closed-form (no finite differences), except in :func:`from_callable`
when the user supplies no derivative callables.

The math lives in frozen-dataclass kernels (``block.kernel``) that are
vectorised: ``kernel.output(t, x, u)`` accepts python-control's 1-D ``x, u``
and the batch simulator's ``(N, 0)`` arrays, and ``kernel.evaluate(t)``
precomputes a whole time grid, returning ``(n, 9)`` (or ``(N, n, 9)`` when a
field has been stacked over scenarios with :meth:`Kernel.batched`).
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, ClassVar, Optional

import numpy as np

from .._validation import as_float_array, check_dt, check_positive
from ..blocks import Kernel, make_block, param

__all__ = [
    "SignalKernel",
    "CircleKernel",
    "StepKernel",
    "RampKernel",
    "SineKernel",
    "CallableKernel",
    "circle",
    "step",
    "ramp",
    "sine",
    "from_callable",
    "REFERENCES",
    "make_reference",
    "CIRCLE_MARGIN",
    "REFERENCE_OUTPUTS",
]

#: Output base names of every reference block (each expands to ``name[0..2]``).
REFERENCE_OUTPUTS = ["qd", "qd_dot", "qd_ddot"]

#: Smallest allowed distance (rad) of a circle's cone angle from pi/2: the
#: circle reaches ``beta = radius``, and X-Y-Z Euler angles are singular at
#: ``beta = +-pi/2`` (where ``alpha_dot`` grows like ``tan(radius)``).
CIRCLE_MARGIN = np.deg2rad(5.0)


class SignalKernel(Kernel):
    """Base of time-only kernels (references and disturbances): no states, no inputs.

    Subclasses are frozen dataclasses that list their per-axis fields (shape
    ``(3,)``, batched ``(N, 3)``) in ``_axis_fields`` and their scalar fields
    (batched ``(N,)``) in ``_scalar_fields``, and implement
    ``_compute(t, p)``: ``t`` is an array of shape ``S``, ``p`` maps field
    names to arrays broadcastable to ``S`` (scalar fields) or ``S + (3,)``
    (per-axis fields); it returns shape ``S + (noutputs,)``.
    """

    nstates = 0
    feedthrough = False
    noutputs: ClassVar[int] = 3
    _axis_fields: ClassVar[tuple] = ()
    _scalar_fields: ClassVar[tuple] = ()

    def _params(self, expand):
        p = {}
        for f in self._axis_fields:
            a = np.asarray(getattr(self, f))
            p[f] = a[..., None, :] if expand and a.ndim >= 2 else a
        for f in self._scalar_fields:
            a = np.asarray(getattr(self, f))
            p[f] = a[..., None] if expand and a.ndim >= 1 else a
        return p

    def batch_shape(self):
        """Leading batch shape of the stacked fields (``()`` when unbatched)."""
        shapes = [np.shape(getattr(self, f))[:-1] for f in self._axis_fields]
        shapes += [np.shape(getattr(self, f)) for f in self._scalar_fields]
        return np.broadcast_shapes(*shapes) if shapes else ()

    def _compute(self, t, p):  # pragma: no cover - abstract
        raise NotImplementedError

    def output(self, t, x, u):
        """Outputs at the scalar time ``t``: shape ``(noutputs,)`` or ``(N, noutputs)`` when batched."""
        t = np.asarray(t, dtype=float)
        y = self._compute(t, self._params(False))
        return np.broadcast_to(y, self.batch_shape() + (self.noutputs,)).copy()

    def evaluate(self, t):
        """Outputs on a time grid.

        Parameters
        ----------
        t : array_like, shape (n,)
            Times in seconds (a scalar is treated as ``[t]``).

        Returns
        -------
        ndarray, shape ``(n, noutputs)``, or ``(N, n, noutputs)`` when batched.
        """
        t = as_float_array(t, "t")
        if t.ndim == 0:
            t = t[None]
        if t.ndim != 1:
            raise ValueError(f"t must be a 1-D array of times, got shape {t.shape}")
        y = self._compute(t, self._params(True))
        return np.broadcast_to(y, self.batch_shape() + t.shape + (self.noutputs,)).copy()

    def check_dt(self, dt):
        """Raise if the kernel cannot run in a loop sampled every ``dt`` seconds (default: any dt)."""

    def breakpoints(self, t_start, t_end):
        """Times in ``(t_start, t_end]`` where the output jumps (default: none).

        Integrators may restart there to keep accuracy with piecewise signals.
        """
        return np.empty(0)


def _stack9(q, qd, qdd):
    q, qd, qdd = np.broadcast_arrays(q, qd, qdd)
    return np.concatenate([q, qd, qdd], -1)


def _smoothstep(t, t0, width):
    """Quintic smoothstep ``h = 10 s^3 - 15 s^4 + 6 s^5``, ``s = clip((t - t0)/width, 0, 1)``.

    Returns ``(s, h, dh/dt, d2h/dt2, w)`` with ``w`` the width made safe for
    division; ``width == 0`` gives the hard step ``h = (t >= t0)`` with zero
    derivatives.
    """
    hard = width <= 0
    w = np.where(hard, 1.0, width)
    s = np.where(hard, (t >= t0).astype(float), np.clip((t - t0) / w, 0.0, 1.0))
    h = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    dh = 30.0 * s**2 * (1.0 - s) ** 2 / w
    ddh = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / w**2
    return s, h, dh, ddh, w


# --- circle ----------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class CircleKernel(SignalKernel):
    """Shaft tip on a circle of cone angle ``radius`` about the stator z axis.

    With ``theta = omega t + phase``, ``s = sin(radius)``, ``c = cos(radius)``
    and ``E = 1 - s^2 cos^2(theta) = cos^2(beta)``:

    * ``alpha = atan2(-s sin(theta), c)``,
      ``alpha_dot = -omega s c cos(theta) / E``,
      ``alpha_ddot = omega^2 s c sin(theta) (1 + s^2 cos^2(theta)) / E^2``;
    * ``beta = asin(s cos(theta))``,
      ``beta_dot = -omega s sin(theta) / sqrt(E)``,
      ``beta_ddot = -omega^2 s c^2 cos(theta) / E^(3/2)``;
    * ``gamma = spin_rate t``, ``gamma_dot = spin_rate``, ``gamma_ddot = 0``.
    """
    twin = "spherectl.signals._twin:TWIN_REFERENCE"  # hand twin (one for every reference), loaded lazily

    radius: Any = param(rule="positive", below=float(np.pi / 2 - CIRCLE_MARGIN),
                        doc="cone half-angle (rad), below pi/2 - CIRCLE_MARGIN: the circle reaches beta = radius "
                            "and the X-Y-Z Euler angles are singular at beta = +-90 deg")
    omega: Any = param(rule="positive", doc="angular rate of the tip (rad/s)")
    spin_rate: Any = param(rule="finite", default=0.0, doc="spin about the shaft (rad/s)")
    phase: Any = param(rule="finite", default=0.0, doc="initial azimuth (rad)")

    noutputs: ClassVar[int] = 9
    _scalar_fields: ClassVar[tuple] = ("radius", "omega", "spin_rate", "phase")

    def _compute(self, t, p):
        r, w, spin, ph = p["radius"], p["omega"], p["spin_rate"], p["phase"]
        th = w * t + ph
        s, c = np.sin(r), np.cos(r)
        sth, cth = np.sin(th), np.cos(th)
        E = 1.0 - (s * cth) ** 2
        rE = np.sqrt(E)
        alpha = np.arctan2(-s * sth, c)
        beta = np.arcsin(s * cth)
        gamma = spin * t
        da = -w * s * c * cth / E
        db = -w * s * sth / rE
        dda = w**2 * s * c * sth * (1.0 + (s * cth) ** 2) / E**2
        ddb = -(w**2) * s * c**2 * cth / (E * rE)
        z = np.zeros_like(gamma)
        q = np.stack(np.broadcast_arrays(alpha, beta, gamma), -1)
        qd = np.stack(np.broadcast_arrays(da, db, spin + z), -1)
        qdd = np.stack(np.broadcast_arrays(dda, ddb, 0.0 * (z + w)), -1)
        return _stack9(q, qd, qdd)


def circle(radius, period, *, spin_rate=0.0, phase=0.0, name="reference", dt=0):
    """Circular pointing trajectory: the shaft tip circles the stator z axis.

    The desired shaft direction is
    ``d(t) = (sin r cos(w t + phase), sin r sin(w t + phase), cos r)`` with
    ``r = radius`` and ``w = 2 pi / period``, and
    ``q_d = euler_from_pointing(d, spin=spin_rate * t)``, i.e.
    ``alpha = atan2(-d_y, d_z)``, ``beta = asin(d_x)``, ``gamma = spin_rate t``.
    The derivatives are closed-form (see :class:`CircleKernel`).

    Parameters
    ----------
    radius : float
        Cone half-angle of the circle, rad, ``0 < radius < pi/2 - CIRCLE_MARGIN``
        (the circle reaches ``beta = radius``; X-Y-Z Euler angles are singular
        at ``beta = 90 deg``).
    period : float
        Time for one revolution, s (> 0).
    spin_rate : float
        Spin ``gamma_dot`` about the shaft, rad/s.
    phase : float
        Initial azimuth of the tip, rad (0: tip on the stator +x side).
    name : str
        System name (default ``"reference"``).
    dt : float
        0 for a continuous block, or the sample time of a sampled loop.

    Returns
    -------
    KernelSystem
        No inputs; outputs ``qd[0..2], qd_dot[0..2], qd_ddot[0..2]``.

    Raises
    ------
    ValueError
        For ``radius <= 0``, ``radius >= pi/2 - CIRCLE_MARGIN``, ``period <= 0``
        or non-finite values.

    Examples
    --------
    >>> import numpy as np
    >>> from spherectl.motor.kinematics import shaft_direction
    >>> ref = circle(np.deg2rad(20), period=2.0)
    >>> ref.output_labels[:3]
    ['qd[0]', 'qd[1]', 'qd[2]']
    >>> y = ref.kernel.evaluate([0.0, 0.5])
    >>> d = shaft_direction(y[:, :3])
    >>> np.round(np.degrees(np.arccos(d[:, 2])), 9).tolist()
    [20.0, 20.0]
    """
    T = check_positive(period, "period")
    kernel = CircleKernel(radius=radius, omega=2.0 * np.pi / T, spin_rate=spin_rate, phase=phase)
    return make_block(kernel, inputs=[], outputs=REFERENCE_OUTPUTS, name=name, dt=check_dt(dt))


# --- step, ramp, sine ------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class StepKernel(SignalKernel):
    """``q_d = initial + amplitude * h((t - t0) / rise_time)``, ``h`` the quintic smoothstep."""
    twin = "spherectl.signals._twin:TWIN_REFERENCE"  # hand twin (one for every reference), loaded lazily

    amplitude: Any = param(axis=True, rule="finite")
    t0: Any = param(axis=True, rule="finite")
    rise_time: Any = param(axis=True, rule="nonnegative")
    initial: Any = param(axis=True, rule="finite")

    noutputs: ClassVar[int] = 9
    _axis_fields: ClassVar[tuple] = ("amplitude", "t0", "rise_time", "initial")

    def _compute(self, t, p):
        _, h, dh, ddh, _ = _smoothstep(t[..., None], p["t0"], p["rise_time"])
        A = p["amplitude"]
        return _stack9(p["initial"] + A * h, A * dh, A * ddh)


def step(amplitude, *, t0=0.0, rise_time=0.5, initial=0.0, name="reference", dt=0):
    """Smoothed per-axis step from ``initial`` to ``initial + amplitude``.

    ``q_d = initial + amplitude * (10 s^3 - 15 s^4 + 6 s^5)`` with
    ``s = clip((t - t0) / rise_time, 0, 1)``: the quintic smoothstep, whose
    first and second derivatives vanish at both ends, so ``qd_dot`` and
    ``qd_ddot`` are continuous. ``rise_time = 0`` gives an ideal step
    (``qd_dot = qd_ddot = 0``, the impulses are dropped).

    Parameters
    ----------
    amplitude : float or array_like, shape (3,)
        Step size per axis, rad.
    t0 : float or array_like, shape (3,)
        Start of the transition, s.
    rise_time : float or array_like, shape (3,)
        Transition duration, s (>= 0).
    initial : float or array_like, shape (3,)
        Value before the step, rad.
    name, dt
        System name and sample time (0: continuous).

    Examples
    --------
    >>> ref = step([0.2, -0.1, 0.0], t0=1.0, rise_time=0.5)
    >>> y = ref.kernel.evaluate([0.0, 1.25, 2.0])
    >>> y[:, 0].round(6).tolist(), float(y[1, 3].round(6))
    ([0.0, 0.1, 0.2], 0.75)
    """
    kernel = StepKernel(amplitude=amplitude, t0=t0, rise_time=rise_time, initial=initial)
    return make_block(kernel, inputs=[], outputs=REFERENCE_OUTPUTS, name=name, dt=check_dt(dt))


@dataclasses.dataclass(frozen=True)
class RampKernel(SignalKernel):
    """Ramp whose slope rises from 0 to ``rate`` along a quintic smoothstep of width ``smoothing``."""
    twin = "spherectl.signals._twin:TWIN_REFERENCE"  # hand twin (one for every reference), loaded lazily

    rate: Any = param(axis=True, rule="finite")
    t0: Any = param(axis=True, rule="finite")
    smoothing: Any = param(axis=True, rule="nonnegative")
    initial: Any = param(axis=True, rule="finite")

    noutputs: ClassVar[int] = 9
    _axis_fields: ClassVar[tuple] = ("rate", "t0", "smoothing", "initial")

    def _compute(self, t, p):
        t = t[..., None]
        s, h, dh, _, w = _smoothstep(t, p["t0"], p["smoothing"])
        Ts = np.where(p["smoothing"] > 0, p["smoothing"], 0.0)
        # integral of the smoothstep: H(s) = 5/2 s^4 - 3 s^5 + s^6 (H(1) = 1/2)
        H = s**4 * (2.5 - 3.0 * s + s**2)
        dist = Ts * H + np.maximum(t - p["t0"] - Ts, 0.0)
        rate = p["rate"]
        return _stack9(p["initial"] + rate * dist, rate * h, rate * dh)


def ramp(rate, *, t0=0.0, smoothing=0.0, initial=0.0, name="reference", dt=0):
    """Per-axis ramp of slope ``rate`` starting at ``t0``, optionally smoothed.

    With ``smoothing = 0``: ``q_d = initial + rate * max(t - t0, 0)`` (the
    velocity jumps at ``t0``). With ``smoothing = T > 0`` the velocity
    follows the quintic smoothstep ``qd_dot = rate * h((t - t0) / T)``, so
    ``qd_ddot`` is continuous; the position is its exact integral and, for
    ``t >= t0 + T``, equals ``initial + rate * (t - t0 - T / 2)``.

    Parameters
    ----------
    rate : float or array_like, shape (3,)
        Final slope per axis, rad/s.
    t0 : float or array_like, shape (3,)
        Start time, s.
    smoothing : float or array_like, shape (3,)
        Duration of the velocity transition, s (>= 0).
    initial : float or array_like, shape (3,)
        Value before ``t0``, rad.
    name, dt
        System name and sample time (0: continuous).

    Examples
    --------
    >>> ref = ramp(0.1, t0=1.0, smoothing=0.4)
    >>> y = ref.kernel.evaluate([0.0, 3.0])
    >>> y[:, 0].round(6).tolist(), y[:, 3].round(6).tolist()
    ([0.0, 0.18], [0.0, 0.1])
    """
    kernel = RampKernel(rate=rate, t0=t0, smoothing=smoothing, initial=initial)
    return make_block(kernel, inputs=[], outputs=REFERENCE_OUTPUTS, name=name, dt=check_dt(dt))


@dataclasses.dataclass(frozen=True)
class SineKernel(SignalKernel):
    """``q_d = offset + amplitude * sin(2 pi frequency t + phase)`` per axis."""
    twin = "spherectl.signals._twin:TWIN_REFERENCE"  # hand twin (one for every reference), loaded lazily

    amplitude: Any = param(axis=True, rule="finite")
    frequency: Any = param(axis=True, rule="nonnegative")
    phase: Any = param(axis=True, rule="finite")
    offset: Any = param(axis=True, rule="finite")

    noutputs: ClassVar[int] = 9
    _axis_fields: ClassVar[tuple] = ("amplitude", "frequency", "phase", "offset")

    def _compute(self, t, p):
        w = 2.0 * np.pi * p["frequency"]
        th = w * t[..., None] + p["phase"]
        A = p["amplitude"]
        sn, cs = np.sin(th), np.cos(th)
        return _stack9(p["offset"] + A * sn, A * w * cs, -A * w**2 * sn)


def sine(amplitude, frequency, *, phase=0.0, offset=0.0, name="reference", dt=0):
    """Per-axis sinusoid ``q_d = offset + amplitude sin(2 pi frequency t + phase)``.

    Parameters
    ----------
    amplitude : float or array_like, shape (3,)
        Amplitude per axis, rad.
    frequency : float or array_like, shape (3,)
        Frequency per axis in **Hz** (>= 0).
    phase : float or array_like, shape (3,)
        Phase per axis, rad.
    offset : float or array_like, shape (3,)
        Constant offset per axis, rad.
    name, dt
        System name and sample time (0: continuous).

    Examples
    --------
    >>> import numpy as np
    >>> ref = sine(0.3, 0.5, phase=[0.0, np.pi / 2, 0.0])
    >>> y = ref.kernel.evaluate([0.0])
    >>> y[0, :3].round(6).tolist(), float(y[0, 3].round(6))
    ([0.0, 0.3, 0.0], 0.942478)
    """
    kernel = SineKernel(amplitude=amplitude, frequency=frequency, phase=phase, offset=offset)
    return make_block(kernel, inputs=[], outputs=REFERENCE_OUTPUTS, name=name, dt=check_dt(dt))


# --- user callables --------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class CallableKernel(SignalKernel):
    """Reference from user callables; missing derivatives by central differences of step ``h``."""
    twin = False  # calls the user's Python functions: NumPy only, by design (no NoTwinWarning)

    f: Callable
    df: Optional[Callable] = None
    ddf: Optional[Callable] = None
    h: float = 1e-4

    noutputs: ClassVar[int] = 9

    def _call(self, fun, t, what):
        r = fun(float(t))
        try:
            v = as_float_array(r, f"{what}({float(t)!r})", allow_nonfinite=True)
        except TypeError as exc:
            raise TypeError(f"{exc}; {what} must return 3 real numbers") from None
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValueError(f"{what}({float(t)!r}) must return 3 finite values, got {v!r}")
        return v

    def _one(self, t):
        h = self.h
        q = self._call(self.f, t, "f")
        if self.df is not None:
            qd = self._call(self.df, t, "df")
        else:
            qd = (self._call(self.f, t + h, "f") - self._call(self.f, t - h, "f")) / (2.0 * h)
        if self.ddf is not None:
            qdd = self._call(self.ddf, t, "ddf")
        elif self.df is not None:
            qdd = (self._call(self.df, t + h, "df") - self._call(self.df, t - h, "df")) / (2.0 * h)
        else:
            qdd = (self._call(self.f, t + h, "f") - 2.0 * q + self._call(self.f, t - h, "f")) / h**2
        return np.concatenate([q, qd, qdd])

    def _compute(self, t, p):
        t = np.asarray(t, dtype=float)
        out = np.array([self._one(ti) for ti in t.ravel()]).reshape(t.shape + (9,))
        return out


def from_callable(f, *, df=None, ddf=None, h=1e-4, name="reference", dt=0):
    """Reference from a user function ``f(t) -> q_d`` (3 values).

    Parameters
    ----------
    f : callable
        ``f(t)`` with a float ``t`` (s), returning 3 angles (rad).
    df, ddf : callable, optional
        Analytic ``q_d_dot(t)`` and ``q_d_ddot(t)``; supply them whenever you
        can. If ``df`` is missing it is approximated by the central difference
        ``(f(t+h) - f(t-h)) / (2h)``; a missing ``ddf`` by
        ``(df(t+h) - df(t-h)) / (2h)`` when ``df`` is given, otherwise by
        ``(f(t+h) - 2 f(t) + f(t-h)) / h^2``. These are the only finite
        differences in spherectl's references: both are second-order
        accurate, ``O(h^2)`` truncation plus ``O(eps / h)`` resp.
        ``O(eps / h^2)`` rounding, so the default ``h = 1e-4`` s gives about
        8 significant digits for smooth, unit-scale ``f`` (and is wrong across
        kinks or jumps of ``f``). ``f`` is also called at ``t - h``, so it
        must be defined there (e.g. slightly before 0).
    h : float
        Finite-difference step in seconds (> 0).
    name, dt
        System name and sample time (0: continuous).

    Raises
    ------
    TypeError
        If ``f`` (or ``df``/``ddf``) is not callable.
    ValueError
        If ``f(0.0)`` does not return 3 finite values, or ``h <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> ref = from_callable(lambda t: [np.sin(t), 0.0, 0.0], df=lambda t: [np.cos(t), 0.0, 0.0])
    >>> y = ref.kernel.evaluate([0.0])
    >>> y[0, [0, 3, 6]].round(8).tolist()
    [0.0, 1.0, 0.0]
    """
    for fun, nm in ((f, "f"), (df, "df"), (ddf, "ddf")):
        if fun is not None and not callable(fun):
            raise TypeError(f"{nm} must be callable t -> 3 values, got {type(fun).__name__}")
    if f is None:
        raise TypeError("f must be callable t -> 3 values, got None")
    kernel = CallableKernel(f=f, df=df, ddf=ddf, h=check_positive(h, "h"))
    kernel._one(0.0)  # fail early with a clear message
    return make_block(kernel, inputs=[], outputs=REFERENCE_OUTPUTS, name=name, dt=check_dt(dt))


#: Reference factories by name (for the command line and configuration files).
REFERENCES = {"circle": circle, "step": step, "ramp": ramp, "sine": sine}


def make_reference(kind, **kwargs):
    """Build a reference block by name: ``make_reference("circle", radius=0.3, period=2.0)``.

    Parameters
    ----------
    kind : str
        One of ``REFERENCES``: ``"circle"``, ``"step"``, ``"ramp"``, ``"sine"``.
    **kwargs
        Arguments of that factory.

    Examples
    --------
    >>> make_reference("sine", amplitude=0.1, frequency=1.0).noutputs
    9
    """
    try:
        factory = REFERENCES[kind]
    except (KeyError, TypeError):
        raise ValueError(f"unknown reference {kind!r}; choose one of {sorted(REFERENCES)}") from None
    return factory(**kwargs)
