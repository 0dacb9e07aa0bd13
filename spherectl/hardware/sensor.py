"""Orientation sensor block: per-axis quantisation, additive white noise, latency.

The measured orientation at sample ``k`` (time ``t_k = k dt``) is::

    m_k = Q(q(t_k) + sigma * z(seed, k)),      Q(y) = r * floor(y / r + 1/2)   (per axis; r = 0: no quantiser)
    q_meas(t_k) = m_{k - latency}

``z`` is the project's counter-based standard normal
(:func:`spherectl.signals.noise.standard_normal`, channels 0..2): the noise at
sample ``k`` is a pure function of ``(seed, k)``, so runs are reproducible bit
for bit whatever the batch or chunking. ``Q`` is a mid-tread (rounding)
quantiser, so without noise ``|Q(y) - y| <= r / 2``. The sample index is
``k = floor(t / dt + SAMPLE_EPS)``, as for the disturbance noise.

The resolution is given in rad or as a number of bits over a span (an
absolute encoder of ``bits`` bits per ``span`` rad has ``r = span / 2**bits``).
Noise is added *before* quantisation (an analog read-out digitised by the
converter); latency delays the digitised values by whole samples.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._validation import as_vec3, check_count, check_dt, check_positive
from ..blocks import Kernel, make_block, param
from ..signals.disturbance import SAMPLE_EPS
from ..signals.noise import _normal_u64, as_seed

__all__ = ["SensorKernel", "sensor", "resolution_from_bits", "quantize"]


def resolution_from_bits(bits, span=2.0 * math.pi):
    """Quantisation step ``span / 2**bits`` (rad) of a ``bits``-bit converter over ``span`` rad.

    Examples
    --------
    >>> round(resolution_from_bits(12), 9)   # a 12-bit absolute encoder: 4096 counts per turn
    0.001533981
    """
    bits = check_count(bits, "bits", minimum=1)
    if bits > 52:
        raise ValueError(f"bits must be at most 52 (float64 resolution), got {bits}")
    return check_positive(span, "span") / 2.0 ** bits


def quantize(y, resolution):
    """Mid-tread quantiser ``r * floor(y / r + 1/2)`` per axis (``r = 0``: ``y`` unchanged).

    Examples
    --------
    >>> quantize([0.26, -0.26, 0.1], [0.5, 0.5, 0.0]).tolist()
    [0.5, -0.5, 0.1]
    """
    y = np.asarray(y, dtype=float)
    r = np.asarray(resolution, dtype=float)
    rs = np.where(r > 0, r, 1.0)
    return np.where(r > 0, rs * np.floor(y / rs + 0.5), y) + 0.0


@dataclasses.dataclass(frozen=True)
class SensorKernel(Kernel):
    """Math of :func:`sensor`: ``u = q`` (3) -> ``q_meas`` (3); states: the last ``latency`` readings.

    State layout: ``x = (m_{k-1}, m_{k-2}, ..., m_{k-latency})`` (3 each); the
    output is the oldest, ``m_{k-latency}`` (the current reading when
    ``latency == 0``). ``resolution`` and ``noise`` are per axis (batched
    ``(N, 3)``), ``seed`` an integer (batched ``(N,)``); ``latency`` and ``dt``
    are one value per batch.
    """
    twin = "spherectl.hardware._twin:TWIN_SENSOR"  # hand twin, loaded lazily

    resolution: np.ndarray = param(axis=True, rule="nonnegative", doc="quantisation step (rad); 0: none")
    noise: np.ndarray = param(axis=True, rule="nonnegative", doc="white-noise standard deviation (rad)")
    seed: Any = 0
    latency: int = param(structural=True, default=0, doc="whole samples between reading and output")
    dt: float = param(rule="positive", static=True, default=1e-3, doc="sample time (s)")

    start_signals = ("qd",)  # the buffer starts on the reference, as the plant does

    @property
    def nstates(self):
        return 3 * self.latency

    @property
    def feedthrough(self):
        return self.latency == 0

    def batched(self, **fields):
        """Copy with ``seed`` (integer array ``(N,)``), ``resolution``/``noise`` (``(N, 3)``) stacked."""
        if "seed" in fields:
            fields["seed"] = as_seed(fields["seed"])
        return super().batched(**fields)

    def sample_index(self, t):
        """``floor(t / dt + SAMPLE_EPS)`` as int64 (the noise counter)."""
        return np.floor(np.asarray(t, dtype=float) / self.dt + SAMPLE_EPS).astype(np.int64)

    def reading(self, t, q):
        """The digitised reading ``Q(q + noise)`` taken at time ``t`` (shape of ``q``)."""
        q = np.asarray(q, dtype=float)
        noise = np.asarray(self.noise, dtype=float)
        if np.any(noise != 0):
            seed = np.asarray(self.seed).astype(np.uint64)
            k = self.sample_index(t).astype(np.uint64)
            z = _normal_u64(seed, k, 3)
            q = q + noise * z
        return quantize(q, self.resolution)

    def start_state(self, values):
        return np.tile(quantize(np.asarray(values[0], float), self.resolution), self.latency)

    def initial_state(self):
        return np.zeros(self.nstates)

    def output(self, t, x, u):
        if self.latency == 0:
            return self.reading(t, np.asarray(u, dtype=float))
        x = np.asarray(x, dtype=float)
        return x[..., 3 * (self.latency - 1):3 * self.latency].copy()

    def update(self, t, x, u):
        x = np.asarray(x, dtype=float)
        if self.latency == 0:
            return np.zeros(x.shape)
        m = self.reading(t, np.asarray(u, dtype=float))
        shape = np.broadcast_shapes(x.shape[:-1], m.shape[:-1])
        return np.concatenate([np.broadcast_to(m, shape + (3,)), np.broadcast_to(x[..., :-3], shape + (x.shape[-1] - 3,))],
                              -1)


def sensor(resolution=None, *, bits=None, span=2.0 * math.pi, noise=0.0, latency=0, seed=0, dt,
           inputs="q", outputs="q_meas", name="sensor"):
    """Orientation sensor (encoder) block: quantisation, white noise, latency (see the module notes).

    Parameters
    ----------
    resolution : float or array_like (3,), optional
        Quantisation step per axis (rad); 0 for none. Give either this or ``bits``.
    bits : int, optional
        Converter bits over ``span``: ``resolution = span / 2**bits``.
    span : float
        Range the ``bits`` cover (rad), default ``2 pi`` (one turn).
    noise : float or array_like (3,)
        Standard deviation of the additive white noise per axis (rad), >= 0.
    latency : int
        Whole samples between reading and output (>= 0).
    seed : int
        Noise seed (counter-based: equal seeds, equal noise). Use a seed distinct
        from the disturbance's.
    dt : float
        Sample time (> 0, keyword): the sensor is a sampled device.
    inputs, outputs : str
        Signal base names (default ``q`` in, ``q_meas`` out).
    name : str
        Block name.

    Returns
    -------
    KernelSystem
        Inputs ``q[0..2]``, outputs ``q_meas[0..2]``, ``3 * latency`` states.

    Raises
    ------
    ValueError
        Both or a bad ``resolution``/``bits``, negative noise or latency, ``dt <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> s = sensor(bits=10, dt=1e-3)
    >>> r = 2 * np.pi / 1024
    >>> y = s.output(0.0, [], [0.1, 0.2, 0.3])
    >>> bool(np.all(np.abs(y - [0.1, 0.2, 0.3]) <= r / 2)), bool(np.allclose(y / r, np.round(y / r)))
    (True, True)
    """
    if resolution is not None and bits is not None:
        raise ValueError("give the sensor resolution in rad (resolution=...) or in bits (bits=...), not both")
    if bits is not None:
        res = np.full(3, resolution_from_bits(bits, span))
    else:
        res = as_vec3(0.0 if resolution is None else resolution, "resolution", nonnegative=True)
    sig = as_vec3(noise, "noise", nonnegative=True)
    lat = check_count(latency, "latency", minimum=0)
    dt = check_dt(dt)
    if not dt:
        raise ValueError("sensor needs a sample time dt > 0 (it is a sampled device)")
    s = as_seed(seed, "seed")
    if s.ndim:
        raise ValueError("seed must be one integer here; stack seeds with block.kernel.batched(seed=...)")
    kern = SensorKernel(resolution=res, noise=sig, seed=int(s), latency=lat, dt=dt)
    states = [f"m{j}[{i}]" for j in range(lat) for i in range(3)] or None
    return make_block(kern, inputs=[inputs], outputs=[outputs], states=states, name=name, dt=dt)
