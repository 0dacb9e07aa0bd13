"""The torque a plant needs along the trajectory it moved, and a compensator's share of it (issue 20).

Used to judge whether a fuzzy (equivalent) part carries the torque: on a
noise-free run with an ideal actuator, the needed torque along the actual
trajectory is the applied torque (Newton), so ``share`` close to 1 and a small
``mismatch`` mean the equivalent part, not the switching part, does the work.
"""
from __future__ import annotations

import numpy as np

from . import metrics as M

__all__ = ["needed_torque", "share_of"]


def needed_torque(t, q, qdot, params):
    """The torque the true plant needs to move along the trajectory it actually moved, ``(n - 1, 3)``.

    Over each sample interval ``[t_k, t_k+1)`` (the held torque ``tau_k``): the
    inverse dynamics of ``params`` at the interval's midpoint state with the
    interval's mean acceleration ``(qdot_k+1 - qdot_k) / (t_k+1 - t_k)``; on a
    noise-free run this is the applied torque to ``O(dt^2)``.
    """
    t, q, qdot = np.asarray(t, float), np.asarray(q, float), np.asarray(qdot, float)
    h = np.diff(t)[:, None]
    from ..motor import inverse_dynamics

    return inverse_dynamics(0.5 * (q[1:] + q[:-1]), 0.5 * (qdot[1:] + qdot[:-1]), np.diff(qdot, axis=0) / h, params)


def share_of(t, tau_eq, need, t_start):
    """``(share, mismatch)`` of an equivalent torque against the needed torque over ``t >= t_start``:
    ``RMS(tau_eq) / RMS(need)`` and ``RMS(tau_eq - need) / RMS(need)`` (norms over the axes).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 101); need = np.c_[np.sin(6 * t), np.cos(6 * t), 0 * t]
    >>> [round(v, 6) for v in share_of(t, 0.9 * need, need, 0.0)]
    [0.9, 0.1]
    """
    t = np.asarray(t, float)
    n = min(len(t), len(tau_eq), len(need))
    t, tau_eq, need = t[:n], np.asarray(tau_eq, float)[:n], np.asarray(need, float)[:n]
    r = [float(M.rms(t, x, t_start, axis_total=True)) for x in (tau_eq, need, tau_eq - need)]
    return r[0] / r[1], r[2] / r[1]
