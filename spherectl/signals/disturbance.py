"""Torque-disturbance sources: band-limited white noise, steps, sinusoids and sums.

Every factory returns a python-control ``NonlinearIOSystem`` (a
:class:`~spherectl.blocks.KernelSystem`) with no inputs, no states and the
outputs ``d[0..2]``, to be wired to the plant's ``d`` input
(``spherical_motor(disturbance=True)``). Kernels are vectorised like the
references (``kernel.output`` and ``kernel.evaluate``, see
:class:`~spherectl.signals.references.SignalKernel`).

The noise is reproducible bit for bit: its value at sample ``k`` is a pure
function of ``(seed, k, axis)`` (:func:`~spherectl.signals.noise.standard_normal`),
independent of solver step sequence, batch composition and chunking. Give
distinct blocks (or scenarios) distinct seeds.
"""
from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

from .._validation import as_float_array, check_dt, check_nonnegative, check_positive
from ..blocks import make_block, param
from .noise import _normal_u64, as_seed
from .references import SignalKernel

__all__ = [
    "NoiseKernel",
    "StepDisturbanceKernel",
    "SineDisturbanceKernel",
    "SumKernel",
    "band_limited_white_noise",
    "noise_power_for_fraction",
    "step_disturbance",
    "sine_disturbance",
    "sum_disturbances",
    "DISTURBANCES",
    "make_disturbance",
    "SAMPLE_EPS",
]

#: Relative tolerance of the sample-index rule ``k = floor(t / Ts + SAMPLE_EPS)``,
#: so that ``t = k * Ts`` computed in floating point falls in sample ``k``.
SAMPLE_EPS = 1e-9


@dataclasses.dataclass(frozen=True)
class NoiseKernel(SignalKernel):
    """Zero-order-held Gaussian noise: ``d(t) = sqrt(power / Ts) * z(seed, k)``, ``k = floor(t/Ts + 1e-9)``.

    Fields: ``power`` per axis (batched ``(N, 3)``), ``sample_time`` (scalar),
    ``seed`` (an integer, batched as an integer array ``(N,)``).
    """
    twin = "spherectl.signals._twin:TWIN_NOISE"  # hand twin, loaded lazily

    power: Any = param(axis=True, rule="nonnegative", doc="noise power per axis (N^2 m^2 s)")
    sample_time: float = param(rule="positive", static=True, doc="hold time Ts of a sample (s)")
    seed: Any = param(default=0, doc="integer seed (an integer array (N,) when batched)")

    _axis_fields: ClassVar[tuple] = ("power",)
    _scalar_fields: ClassVar[tuple] = ("seed",)

    def batched(self, **fields):
        """Copy with ``seed`` (integer array ``(N,)``) and/or ``power`` (``(N, 3)``) stacked over scenarios.

        Row ``i`` of the batched output equals, bit for bit, the output of
        the unbatched block with ``seed[i]`` and ``power[i]``.
        """
        if "seed" in fields:
            fields["seed"] = as_seed(fields["seed"])
        if "power" in fields:
            pw = as_float_array(fields["power"], "power", shape_tail=(3,))
            if np.any(pw < 0):
                raise ValueError("power must be >= 0 on every axis")
            fields["power"] = pw
        if "sample_time" in fields:
            raise ValueError("sample_time cannot be batched: build one noise block per sample time")
        return super().batched(**fields)

    def sample_index(self, t):
        """Sample index ``floor(t / sample_time + SAMPLE_EPS)`` as int64."""
        return np.floor(np.asarray(t, dtype=float) / self.sample_time + SAMPLE_EPS).astype(np.int64)

    def _compute(self, t, p):
        k = self.sample_index(t)
        seed = np.asarray(p["seed"]).astype(np.uint64)
        scale = np.sqrt(np.asarray(p["power"], dtype=float) / self.sample_time)
        if k.ndim == 1 and k.size > 1:
            # held noise: draw each sample once, then repeat it over the time points it covers
            ku, inv = np.unique(k, return_inverse=True)
            return np.take(_normal_u64(seed, ku.astype(np.uint64), 3) * scale + 0.0, inv.reshape(-1), axis=-2)
        return _normal_u64(seed, k.astype(np.uint64), 3) * scale + 0.0

    def check_dt(self, dt):
        """Require ``sample_time`` to be an integer multiple of a loop sample time ``dt > 0``."""
        if dt:
            ratio = self.sample_time / dt
            m = round(ratio)
            if m < 1 or abs(ratio - m) > 1e-9 * max(1.0, ratio):
                raise ValueError(
                    f"sample_time ({self.sample_time:g} s) must be an integer multiple of the loop sample "
                    f"time dt ({dt:g} s) for a sampled (dt > 0) noise block; got sample_time / dt = {ratio:.12g}"
                )

    def breakpoints(self, t_start, t_end):
        """Sample instants ``k * sample_time`` in ``(t_start, t_end]``."""
        k0 = int(np.floor(t_start / self.sample_time + SAMPLE_EPS)) + 1
        k1 = int(np.floor(t_end / self.sample_time + SAMPLE_EPS))
        return np.arange(k0, k1 + 1) * self.sample_time


def band_limited_white_noise(power, sample_time, *, seed=0, name="disturbance", dt=0):
    """Band-limited white noise with Simulink's semantics, per axis.

    The output is piecewise constant on ``[k Ts, (k+1) Ts)`` (sample index
    ``k = floor(t / Ts + 1e-9)``, ``Ts = sample_time``); each held value is
    an independent ``N(0, power / Ts)`` draw. As in Simulink's
    Band-Limited White Noise block, ``power`` ("noise power") is the height
    of the (two-sided) power spectral density of the white noise being
    approximated, so the sample variance is ``power / Ts`` and the
    low-frequency PSD of the held signal is ``power`` whatever ``Ts``.
    Choose ``Ts`` well below the fastest time constant of the loop.

    Parameters
    ----------
    power : float or array_like, shape (3,)
        Noise power (PSD height) per axis, (N m)^2 s; >= 0.
    sample_time : float
        Correlation (hold) time ``Ts``, s (> 0). With ``dt > 0`` it must be a
        multiple of ``dt``.
    seed : int
        Non-negative integer; equal seeds give identical noise, different
        seeds independent noise. Use distinct seeds for distinct blocks.
    name : str
        System name (default ``"disturbance"``).
    dt : float
        0 for a continuous block, or the loop sample time.

    Returns
    -------
    KernelSystem
        No inputs; outputs ``d[0..2]``.

    Raises
    ------
    ValueError
        Negative or non-finite ``power``, ``sample_time <= 0``, a negative
        seed, or ``sample_time`` not a multiple of ``dt``.
    TypeError
        Non-numeric ``power``/``sample_time`` or a non-integer seed.

    Examples
    --------
    >>> import numpy as np
    >>> w = band_limited_white_noise(1e-4, 0.01, seed=3)
    >>> y = w.kernel.evaluate(np.arange(0, 200, 0.01))
    >>> y.shape
    (20000, 3)
    >>> bool(np.all(np.abs(y.var(0) / (1e-4 / 0.01) - 1) < 0.05))
    True
    """
    kernel = NoiseKernel(power=power, sample_time=sample_time, seed=_scalar_seed(seed))
    dt = check_dt(dt)
    kernel.check_dt(dt)
    return make_block(kernel, inputs=[], outputs=["d"], name=name, dt=dt)


def _scalar_seed(seed):
    s = as_seed(seed)
    if s.ndim != 0:
        raise ValueError(
            f"seed must be a single integer here, got shape {s.shape}; stack seeds over scenarios with "
            "block.kernel.batched(seed=np.array([...]))"
        )
    return int(s)


def noise_power_for_fraction(signal, fraction=0.4, *, sample_time):
    """Noise power giving a noise of ``fraction`` times the power of a signal, per axis.

    The paper's "band limited white noise with 40 % of the power of the
    input signal" is read as: per axis, the variance of the held noise
    samples equals ``fraction`` times the mean square (average power,
    ``mean(x^2)``, DC included) of the signal over the given samples. Since
    the sample variance of :func:`band_limited_white_noise` is
    ``power / Ts``, the returned noise power is
    ``fraction * mean(signal**2, axis=-2) * sample_time``. An axis on which
    the signal is identically 0 gets no noise. (Use the signal's variance
    instead by passing ``signal - signal.mean(0)``.)

    Parameters
    ----------
    signal : array_like, shape (n, 3) or (..., n, 3)
        Samples of the reference signal on a (uniform) time grid, e.g.
        ``ref.kernel.evaluate(t)[:, :3]``.
    fraction : float
        Power ratio noise / signal (>= 0); 0.4 for the paper's 40 %.
    sample_time : float
        The noise block's ``sample_time`` (> 0), keyword only.

    Returns
    -------
    ndarray, shape (3,) or (..., 3)
        Noise power per axis for :func:`band_limited_white_noise`.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 10 * np.pi, 10000, endpoint=False)    # whole periods
    >>> sig = np.stack([np.sin(t), 2 * np.sin(t), 0 * t], -1)   # mean squares 0.5, 2, 0
    >>> p = noise_power_for_fraction(sig, 0.4, sample_time=0.01)
    >>> (p / 0.01 / 0.4).round(2).tolist()
    [0.5, 2.0, 0.0]
    """
    x = as_float_array(signal, "signal")
    if x.ndim < 2 or x.shape[-1] != 3 or x.shape[-2] < 1:
        raise ValueError(f"signal must have shape (n, 3) with n >= 1 samples per axis, got shape {x.shape}")
    frac = check_nonnegative(fraction, "fraction")
    Ts = check_positive(sample_time, "sample_time")
    return frac * np.mean(x**2, axis=-2) * Ts


@dataclasses.dataclass(frozen=True)
class StepDisturbanceKernel(SignalKernel):
    """``d(t) = amplitude`` for ``t >= t0``, else 0 (per axis)."""
    twin = "spherectl.signals._twin:TWIN_STEP_DISTURBANCE"  # hand twin, loaded lazily

    amplitude: Any = param(axis=True, rule="finite")
    t0: Any = param(axis=True, rule="finite")

    _axis_fields: ClassVar[tuple] = ("amplitude", "t0")

    def _compute(self, t, p):
        return np.where(t[..., None] >= p["t0"], p["amplitude"], 0.0) + 0.0 * p["amplitude"]

    def breakpoints(self, t_start, t_end):
        t0 = np.unique(np.asarray(self.t0, dtype=float))
        return t0[(t0 > t_start) & (t0 <= t_end)]


def step_disturbance(amplitude, t0=0.0, *, name="disturbance", dt=0):
    """Step torque disturbance: ``d = amplitude`` from ``t0`` on (per axis).

    Parameters
    ----------
    amplitude : float or array_like, shape (3,)
        Step size per axis, N m.
    t0 : float or array_like, shape (3,)
        Switching time(s), s.
    name, dt
        System name and sample time (0: continuous).

    Examples
    --------
    >>> step_disturbance([0.0, 0.01, 0.0], t0=1.0).kernel.evaluate([0.5, 1.0])[:, 1].tolist()
    [0.0, 0.01]
    """
    kernel = StepDisturbanceKernel(amplitude=amplitude, t0=t0)
    return make_block(kernel, inputs=[], outputs=["d"], name=name, dt=check_dt(dt))


@dataclasses.dataclass(frozen=True)
class SineDisturbanceKernel(SignalKernel):
    """``d(t) = offset + amplitude * sin(2 pi frequency t + phase)`` per axis."""
    twin = "spherectl.signals._twin:TWIN_SINE_DISTURBANCE"  # hand twin, loaded lazily

    amplitude: Any = param(axis=True, rule="finite")
    frequency: Any = param(axis=True, rule="nonnegative")
    phase: Any = param(axis=True, rule="finite")
    offset: Any = param(axis=True, rule="finite")

    _axis_fields: ClassVar[tuple] = ("amplitude", "frequency", "phase", "offset")

    def _compute(self, t, p):
        th = 2.0 * np.pi * p["frequency"] * t[..., None] + p["phase"]
        return p["offset"] + p["amplitude"] * np.sin(th)


def sine_disturbance(amplitude, frequency, phase=0.0, *, offset=0.0, name="disturbance", dt=0):
    """Sinusoidal torque disturbance ``d = offset + amplitude sin(2 pi frequency t + phase)``.

    Parameters
    ----------
    amplitude : float or array_like, shape (3,)
        Amplitude per axis, N m.
    frequency : float or array_like, shape (3,)
        Frequency per axis, Hz (>= 0).
    phase : float or array_like, shape (3,)
        Phase per axis, rad.
    offset : float or array_like, shape (3,)
        Constant bias per axis, N m.
    name, dt
        System name and sample time (0: continuous).

    Examples
    --------
    >>> d = sine_disturbance(0.02, 1.0)
    >>> d.kernel.evaluate([0.25])[0].round(6).tolist()
    [0.02, 0.02, 0.02]
    """
    kernel = SineDisturbanceKernel(amplitude=amplitude, frequency=frequency, phase=phase, offset=offset)
    return make_block(kernel, inputs=[], outputs=["d"], name=name, dt=check_dt(dt))


@dataclasses.dataclass(frozen=True)
class SumKernel(SignalKernel):
    """Sum of the outputs of several disturbance kernels (all with 3 outputs)."""
    twin = "spherectl.signals._twin:TWIN_DISTURBANCE_SUM"  # hand twin, loaded lazily

    parts: tuple

    def batch_shape(self):
        return np.broadcast_shapes(*[k.batch_shape() for k in self.parts])

    def output(self, t, x, u):
        y = sum(np.asarray(k.output(t, x, u), dtype=float) for k in self.parts)
        return np.broadcast_to(y, self.batch_shape() + (3,)).copy()

    def evaluate(self, t):
        return sum(k.evaluate(t) for k in self.parts)

    def check_dt(self, dt):
        for k in self.parts:
            k.check_dt(dt)

    def breakpoints(self, t_start, t_end):
        bp = [k.breakpoints(t_start, t_end) for k in self.parts]
        return np.unique(np.concatenate(bp)) if bp else np.empty(0)


def sum_disturbances(*parts, name="disturbance", dt=None):
    """One disturbance block adding several: ``d = d_1 + d_2 + ...``.

    Parameters
    ----------
    *parts : KernelSystem or SignalKernel
        Disturbance blocks (or their kernels) with 3 outputs each.
    name : str
        System name of the sum (default ``"disturbance"``).
    dt : float, optional
        Sample time of the sum; by default the common ``dt`` of the blocks
        given (0 when only kernels are given). Blocks with different ``dt``
        are refused.

    Examples
    --------
    >>> d = sum_disturbances(step_disturbance(0.01, t0=1.0), sine_disturbance(0.005, 2.0))
    >>> d.output_labels
    ['d[0]', 'd[1]', 'd[2]']
    >>> round(float(d.kernel.evaluate([2.0])[0, 0]), 9)
    0.01
    """
    if not parts:
        raise ValueError("sum_disturbances needs at least one disturbance block")
    kernels, dts = [], set()
    for i, p in enumerate(parts):
        k = getattr(p, "kernel", p)
        if not isinstance(k, SignalKernel) or k.noutputs != 3:
            raise TypeError(
                f"parts[{i}] must be a disturbance block (3 outputs, no inputs) or its kernel, "
                f"got {type(p).__name__}"
            )
        if hasattr(p, "kernel"):
            dts.add(float(p.dt))
        kernels.append(k)
    if dt is None:
        if len(dts) > 1:
            raise ValueError(f"the blocks have different sample times dt = {sorted(dts)}; pass dt explicitly")
        dt = dts.pop() if dts else 0.0
    dt = check_dt(dt)
    kernel = SumKernel(parts=tuple(kernels))
    kernel.check_dt(dt)
    return make_block(kernel, inputs=[], outputs=["d"], name=name, dt=dt)


#: Disturbance factories by name (for the command line and configuration files).
DISTURBANCES = {"noise": band_limited_white_noise, "step": step_disturbance, "sine": sine_disturbance}


def make_disturbance(kind, **kwargs):
    """Build a disturbance block by name (``"noise"``, ``"step"``, ``"sine"``).

    Examples
    --------
    >>> make_disturbance("noise", power=1e-6, sample_time=0.001, seed=1).output_labels[0]
    'd[0]'
    """
    try:
        factory = DISTURBANCES[kind]
    except (KeyError, TypeError):
        raise ValueError(f"unknown disturbance {kind!r}; choose one of {sorted(DISTURBANCES)}") from None
    return factory(**kwargs)
