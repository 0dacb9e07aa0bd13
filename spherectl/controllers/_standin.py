"""Small-signal stand-ins of non-smooth controller blocks, for linear analysis.

The kernels' :meth:`~spherectl.blocks.Kernel.linear_standin` hooks build on these;
:func:`spherectl.analysis.smooth_part` asks each block's kernel for its stand-in, so the
analysis layer reads no kernel fields.
"""
from __future__ import annotations

import control
import numpy as np

__all__ = ["plane_fit", "plane_block"]


def plane_fit(kernel, universes, n_extra, *, fit=0.1, n=21):
    """Least-squares plane ``tau ~ Kp e + Kd edot`` of a fuzzy kernel's output around ``e = edot = 0``.

    Parameters
    ----------
    kernel : Kernel
        Inputs ``e, edot`` (then ``n_extra`` further inputs, held at 0), per-axis scalings ``k_e, k_d``.
    universes : ((e_lo, e_hi), (d_lo, d_hi))
        The FIS input universes.
    n_extra : int
        Number of further inputs after ``e, edot`` (held at 0).
    fit : float
        Half-width of the fitted square, as a fraction of the universes.
    n : int
        Grid points per input.

    Returns
    -------
    (Kp, Kd) : ndarray, shape (3,) each

    Examples
    --------
    >>> import dataclasses, numpy as np
    >>> from spherectl.blocks import Kernel
    >>> @dataclasses.dataclass(frozen=True)
    ... class Plane(Kernel):
    ...     k_e: np.ndarray
    ...     k_d: np.ndarray
    ...     def output(self, t, x, u):
    ...         return 2.0 * u[..., 0:3] + 0.5 * u[..., 3:6]
    >>> Kp, Kd = plane_fit(Plane(np.ones(3), np.ones(3)), ((-1, 1), (-1, 1)), 0)
    >>> np.round(Kp, 12).tolist(), np.round(Kd, 12).tolist()
    ([2.0, 2.0, 2.0], [0.5, 0.5, 0.5])
    """
    (e_lo, e_hi), (d_lo, d_hi) = universes
    g = np.linspace(-fit, fit, n)
    a, b = np.meshgrid(g, g, indexing="ij")
    xe = a.reshape(-1, 1) * max(abs(e_lo), abs(e_hi)) / kernel.k_e
    xd = b.reshape(-1, 1) * max(abs(d_lo), abs(d_hi)) / kernel.k_d
    u = np.concatenate([xe, xd, np.zeros((xe.shape[0], n_extra))], axis=1)
    x = np.broadcast_to(kernel.initial_state(), (u.shape[0], kernel.nstates))
    tau = kernel.output(0.0, x, u)
    Kp, Kd = np.zeros(3), np.zeros(3)
    for j in range(3):
        A = np.stack([xe[:, j], xd[:, j]], 1)
        Kp[j], Kd[j] = np.linalg.lstsq(A, tau[:, j], rcond=None)[0]
    return Kp, Kd


def plane_block(block, Kp, Kd, *, gamma=None, sigma=None):
    """LTI stand-in ``Kp e + Kd edot`` of ``block`` (same signal names and sample time).

    With ``gamma`` and ``sigma`` (the adaptive equivalent, third input ``S``): plus the
    centre-rule integrator ``theta_c' = gamma S - sigma theta_c``, whose state adds to the output.
    """
    dt = 0 if block.dt in (0, None) else block.dt
    ins, outs = list(block.input_labels), list(block.output_labels)
    D = np.hstack([np.diag(Kp), np.diag(Kd)])
    if gamma is None:
        return control.ss(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((3, 0)), D, dt=dt, inputs=ins,
                          outputs=outs, name=block.name)
    gam, sig = np.asarray(gamma, float), np.asarray(sigma, float)
    A = np.diag(-sig) if not dt else np.diag(1.0 - dt * sig)
    B = np.hstack([np.zeros((3, 6)), np.diag(gam if not dt else dt * gam)])
    return control.ss(A, B, np.eye(3), np.hstack([D, np.zeros((3, 3))]), dt=dt, inputs=ins, outputs=outs,
                      states=[f"theta_c[{j}]" for j in range(3)], name=block.name)
