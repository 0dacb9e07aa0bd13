"""Twins of the time-only source kernels: references (circle, step, ramp, sine) and disturbances
(band-limited noise, step, sine, sums of those).

Each evaluates one time point with the same scalar arithmetic, in the same
order, as the kernel's vectorised ``_compute`` (so results agree to rounding
of the transcendental functions). The noise twin draws the same splitmix64
words as :mod:`spherectl.signals.noise` (identical 64-bit integers; the
Box-Muller floats agree to ``log``/``cos`` rounding).
"""
from __future__ import annotations

import numba
import numpy as np

from spherectl.signals.disturbance import (SAMPLE_EPS, NoiseKernel, SineDisturbanceKernel, StepDisturbanceKernel)
from spherectl.sim.compiled.registry import Param, Twin

__all__ = ["reference_output", "REFERENCE_KINDS", "circle_output", "step_output", "ramp_output", "sine_output", "noise_output", "normal3",
           "splitmix", "step_disturbance_output", "sine_disturbance_output", "disturbance_sum_output"]


@numba.njit(cache=True)
def circle_output(t, x, u, y, r, w, spin, ph, sc):
    # sc: per-row work buffer [set, sin(r), cos(r)] (the radius is constant over a run)
    if sc[0] == 0.0:
        sc[1] = np.sin(r)
        sc[2] = np.cos(r)
        sc[0] = 1.0
    th = w * t + ph
    s = sc[1]
    c = sc[2]
    sth = np.sin(th)
    cth = np.cos(th)
    E = 1.0 - (s * cth) ** 2
    rE = np.sqrt(E)
    y[0] = np.arctan2(-s * sth, c)
    y[1] = np.arcsin(s * cth)
    y[2] = spin * t
    y[3] = -w * s * c * cth / E
    y[4] = -w * s * sth / rE
    y[5] = spin + 0.0
    y[6] = w ** 2 * s * c * sth * (1.0 + (s * cth) ** 2) / E ** 2
    y[7] = -(w ** 2) * s * c ** 2 * cth / (E * rE)
    y[8] = 0.0 * w


@numba.njit(cache=True)
def _smoothstep(t, t0, width):
    # (s, h, dh, ddh, w) as references._smoothstep
    if width <= 0:
        w = 1.0
        s = 1.0 if t >= t0 else 0.0
    else:
        w = width
        s = min(max((t - t0) / w, 0.0), 1.0)
    h = s ** 3.0 * (10.0 - 15.0 * s + 6.0 * s ** 2)
    dh = 30.0 * s ** 2 * (1.0 - s) ** 2 / w
    ddh = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / w ** 2
    return s, h, dh, ddh, w


@numba.njit(cache=True)
def step_output(t, x, u, y, amp, t0, rise, init):
    for i in range(3):
        s, h, dh, ddh, w = _smoothstep(t, t0[i], rise[i])
        y[i] = init[i] + amp[i] * h
        y[3 + i] = amp[i] * dh
        y[6 + i] = amp[i] * ddh


@numba.njit(cache=True)
def ramp_output(t, x, u, y, rate, t0, smooth, init):
    for i in range(3):
        s, h, dh, ddh, w = _smoothstep(t, t0[i], smooth[i])
        Ts = smooth[i] if smooth[i] > 0 else 0.0
        H = s ** 4.0 * (2.5 - 3.0 * s + s ** 2)
        dist = Ts * H + max(t - t0[i] - Ts, 0.0)
        y[i] = init[i] + rate[i] * dist
        y[3 + i] = rate[i] * h
        y[6 + i] = rate[i] * dh


@numba.njit(cache=True)
def sine_output(t, x, u, y, amp, freq, phase, offset):
    for i in range(3):
        w = 2.0 * np.pi * freq[i]
        th = w * t + phase[i]
        sn = np.sin(th)
        cs = np.cos(th)
        y[i] = offset[i] + amp[i] * sn
        y[3 + i] = amp[i] * w * cs
        y[6 + i] = -amp[i] * w ** 2 * sn


# the generator's constants: one source of truth in spherectl.signals.noise
from spherectl.signals.noise import _G, _H, _M1, _M2, _S11, _S27, _S30, _S31, _TWO_M53  # noqa: E402


@numba.njit(cache=True)
def splitmix(z):
    """The splitmix64 finaliser on one uint64 word (wrapping arithmetic)."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@numba.njit(cache=True)
def _uniform(ctr, j):
    w = splitmix(ctr + np.uint64(j) * _H)
    return (np.float64(w >> _S11) + 0.5) * _TWO_M53


@numba.njit(cache=True)
def normal3(seed, k, z):
    """Channels 0..2 of :func:`spherectl.signals.noise.standard_normal` at ``(seed, k)`` into ``z``."""
    ctr = splitmix(splitmix(seed + _G) + np.uint64(k) * _G)
    for p in range(2):
        u0 = _uniform(ctr, 2 * p + 1)
        u1 = _uniform(ctr, 2 * p + 2)
        r = np.sqrt(-2.0 * np.log(u0))
        phi = 2.0 * np.pi * u1
        z[2 * p] = r * np.cos(phi)
        if p == 0:
            z[1] = r * np.sin(phi)


@numba.njit(cache=True)
def noise_output(t, x, u, y, power, seed, Ts, z):
    # z: per-row work buffer [z0, z1, z2, k + 0.5 of the held sample] (a sample is held for Ts / dt steps)
    k = np.int64(np.floor(t / Ts + SAMPLE_EPS))
    key = k + 0.5
    if z[3] != key or abs(k) > 2 ** 50:
        normal3(seed, k, z)
        z[3] = key
    for i in range(3):
        y[i] = z[i] * np.sqrt(power[i] / Ts) + 0.0


@numba.njit(cache=True)
def step_disturbance_output(t, x, u, y, amp, t0):
    for i in range(3):
        y[i] = (amp[i] if t >= t0[i] else 0.0) + 0.0 * amp[i]


@numba.njit(cache=True)
def sine_disturbance_output(t, x, u, y, amp, freq, phase, offset):
    for i in range(3):
        th = 2.0 * np.pi * freq[i] * t + phase[i]
        y[i] = offset[i] + amp[i] * np.sin(th)


def _axis(k, names):
    return [Param(getattr(k, f), tail=(3,)) for f in names]


def _fields(names, tail):
    return lambda k, n: [Param(getattr(k, f), tail=tail) for f in names]


# ---------------------------------------------------------------- one twin for every reference

#: reference kinds of :func:`reference_output`: kernel class name -> (code, fields, tail of each field)
REFERENCE_KINDS = {
    "CircleKernel": (0, ("radius", "omega", "spin_rate", "phase"), ()),
    "StepKernel": (1, ("amplitude", "t0", "rise_time", "initial"), (3,)),
    "RampKernel": (2, ("rate", "t0", "smoothing", "initial"), (3,)),
    "SineKernel": (3, ("amplitude", "frequency", "phase", "offset"), (3,)),
}
#: length of the packed field vector of :func:`reference_output`
REFERENCE_FIELDS = 12


@numba.njit(cache=True)
def reference_output(t, x, u, y, kind, F, sc):
    """Any reference (circle, step, ramp, sine: ``kind`` 0..3) from its fields packed in ``F``.

    One twin for the four kinds: a loop's compiled step does not depend on which reference it
    follows, so the circle, sine and step families of a study share one compiled step. The kind's
    own function is called with the same values, so its numbers are unchanged.
    """
    if kind == 0:
        circle_output(t, x, u, y, F[0], F[1], F[2], F[3], sc)
    elif kind == 1:
        step_output(t, x, u, y, F[0:3], F[3:6], F[6:9], F[9:12])
    elif kind == 2:
        ramp_output(t, x, u, y, F[0:3], F[3:6], F[6:9], F[9:12])
    else:
        sine_output(t, x, u, y, F[0:3], F[3:6], F[6:9], F[9:12])


def _reference_params(k, n):
    kind, fields, tail = REFERENCE_KINDS[type(k).__name__]
    vals = [np.asarray(getattr(k, f), dtype=float) for f in fields]
    rows = {v.shape[0] for v in vals if v.ndim > len(tail)}  # fields stacked over scenarios
    if not rows:
        F = np.concatenate([v.reshape(-1) for v in vals])
        F = np.concatenate([F, np.zeros(REFERENCE_FIELDS - F.size)])
    else:
        m = max(rows)
        F = np.zeros((m, REFERENCE_FIELDS))
        j = 0
        for v in vals:
            w = np.broadcast_to(v, (m,) + tail).reshape(m, -1)
            F[:, j:j + w.shape[1]] = w
            j += w.shape[1]
    return [Param(np.int64(kind), dtype=np.int64), Param(F, tail=(REFERENCE_FIELDS,)), Param.scratch((3,))]


#: the twin of :class:`~spherectl.signals.references.CircleKernel`, ``StepKernel``, ``RampKernel``, ``SineKernel``
TWIN_REFERENCE = Twin(functions=lambda k: (reference_output, None), params=_reference_params)
TWIN_NOISE = Twin(
    functions=lambda k: (noise_output, None),
    params=lambda k, n: [Param(k.power, tail=(3,)), Param(k.seed, dtype=np.uint64), Param(float(k.sample_time)),
                         Param.scratch((4,))])
TWIN_STEP_DISTURBANCE = Twin(functions=lambda k: (step_disturbance_output, None),
                                          params=_fields(("amplitude", "t0"), (3,)))
TWIN_SINE_DISTURBANCE = Twin(functions=lambda k: (sine_disturbance_output, None),
                                          params=_fields(("amplitude", "frequency", "phase", "offset"), (3,)))


# ---------------------------------------------------------------- sums of disturbances

_KIND_NOISE, _KIND_STEP, _KIND_SINE = 0, 1, 2


@numba.njit(cache=True)
def disturbance_sum_output(t, x, u, y, kinds, F, S, Ts, z, tmp):
    """``d = d_0 + d_1 + ...`` over the parts (noise / step / sine), summed in order as ``sum(...)`` does."""
    for p in range(kinds.shape[0]):
        k = kinds[p]
        if k == 0:
            noise_output(t, x, u, tmp, F[p, 0:3], S[p], Ts[p], z[p])
        elif k == 1:
            step_disturbance_output(t, x, u, tmp, F[p, 0:3], F[p, 3:6])
        else:
            sine_disturbance_output(t, x, u, tmp, F[p, 0:3], F[p, 3:6], F[p, 6:9], F[p, 9:12])
        for i in range(3):
            y[i] = tmp[i] if p == 0 else y[i] + tmp[i]


def _sum_parts(k):
    kinds = []
    for part in k.parts:
        if type(part) is NoiseKernel:
            kinds.append(_KIND_NOISE)
        elif type(part) is StepDisturbanceKernel:
            kinds.append(_KIND_STEP)
        elif type(part) is SineDisturbanceKernel:
            kinds.append(_KIND_SINE)
        else:
            return None, f"part {type(part).__name__} has no compiled path (noise, step and sine parts only)"
    return kinds, None


def _sum_params(k, n):
    kinds, _ = _sum_parts(k)
    P = len(kinds)
    sizes = {np.shape(getattr(p, f))[0] for p in k.parts for f in getattr(p, "_axis_fields", ())
             if np.ndim(getattr(p, f)) == 2}
    sizes |= {np.shape(p.seed)[0] for p in k.parts if isinstance(p, NoiseKernel) and np.ndim(p.seed) == 1}
    m = max(sizes | {n}) if sizes - {1} else n
    F = np.zeros((m, P, 12))
    S = np.zeros((m, P), np.uint64)
    Ts = np.ones(P)
    for j, (kind, part) in enumerate(zip(kinds, k.parts)):
        fields = {0: ("power",), 1: ("amplitude", "t0"), 2: ("amplitude", "frequency", "phase", "offset")}[kind]
        for q, f in enumerate(fields):
            F[:, j, 3 * q:3 * q + 3] = np.broadcast_to(np.asarray(getattr(part, f), float), (m, 3))
        if kind == 0:
            S[:, j] = np.broadcast_to(np.asarray(part.seed).astype(np.uint64), (m,))
            Ts[j] = part.sample_time
    return [Param.static(np.array(kinds, np.int64), np.int64), Param(F, tail=(P, 12)),
            Param(S, tail=(P,), dtype=np.uint64), Param.static(Ts), Param.scratch((P, 4)), Param.scratch((3,))]


TWIN_DISTURBANCE_SUM = Twin(functions=lambda k: (disturbance_sum_output, None), params=_sum_params,
                                         supported=lambda k: _sum_parts(k)[1])
