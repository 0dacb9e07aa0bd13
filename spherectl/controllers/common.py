"""Small shared pieces of the controller blocks: signal splitting and per-axis filters."""
from __future__ import annotations

import numpy as np

__all__ = ["split", "lowpass_next", "lowpass_rate", "derivative_filter_output", "lowpass_pole", "DEFAULT_LAM",
           "check_signal_name"]

#: Sliding-surface slope (1/s) used by every block factory and preset that holds ``lam`` (one default).
DEFAULT_LAM = 20.0


def check_signal_name(value, name):
    """A block's configurable signal name: a non-empty str without brackets."""
    if not isinstance(value, str) or not value or "[" in value:
        raise TypeError(f"{name} must be a signal base name such as 'S' or 'edot_f', got {value!r}")
    return value


def split(u, *widths):
    """Split the last axis of ``u`` into consecutive pieces of the given widths."""
    out, i = [], 0
    for w in widths:
        out.append(u[..., i:i + w])
        i += w
    return out


def lowpass_pole(tau_f, dt):
    """Discrete pole ``a = exp(-dt / tau_f)`` of the first-order low pass (ZOH), or None for dt = 0."""
    return np.exp(-dt / tau_f) if dt else None


# The filtered derivative s / (tau_f s + 1) = (1 - 1/(tau_f s + 1)) / tau_f is realised with the
# low-pass state x:  x' = (e - x) / tau_f,  y = (e - x) / tau_f.  Sampled (ZOH, exact):
# x[k+1] = a x[k] + (1 - a) e[k],  a = exp(-dt / tau_f).  Used by the filtered-derivative block
# and by the PID's derivative term: this is the only place the filter is written.

def lowpass_next(x, e, a):
    """Next low-pass state ``a x + (1 - a) e`` (an elementwise law: the filter's sampled update)."""
    return a * x + (1.0 - a) * e


def lowpass_rate(x, e, tau_f):
    """Low-pass state derivative ``(e - x) / tau_f`` (an elementwise law)."""
    return (e - x) / tau_f


def derivative_filter_output(x, e, tau_f):
    """Output ``y = (e - x) / tau_f`` of the filtered-derivative realisation (an elementwise law)."""
    return (e - x) / tau_f
