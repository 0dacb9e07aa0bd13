"""The paper's parallel fuzzy compensator: a per-axis FIS replacing the model-based equivalent part.

``tau_eq_j = k_u_j * FIS(k_e_j * e_j, k_d_j * edot_j)`` for each axis ``j``:
input scaling gains map the errors into the FIS universes (paper: ``e`` in
``[-1, 1]``, ``edot`` in ``[-6, 6]``) and an output gain maps the FIS output
(paper: ``[-85, 85]``) to torque. Inputs outside a universe are clipped by
the FIS (its documented default), so the compensator saturates gracefully.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..blocks import Kernel, param, make_block
from .common import DEFAULT_LAM, check_signal_name, split
from .fuzzy_scaling import FUZZY_E_MAX, FuzzyScaling, fis_ranges, fuzzy_scaling

__all__ = ["fuzzy_equivalent", "FuzzyEquivalentKernel", "fuzzy_gains"]


@dataclasses.dataclass(frozen=True)
class FuzzyEquivalentKernel(Kernel):
    """``tau_eq = k_u * fis(k_e * e, k_d * edot)``; inputs ``e, edot``."""
    twin = "spherectl.controllers._twin_fuzzy:TWIN_FUZZY_EQUIVALENT"  # hand twin, loaded lazily

    fis: Any = param(structural=True, doc="the FIS (MamdaniFIS or a lookup table)")
    k_e: np.ndarray = param(axis=True, rule="positive", doc="input scaling of e (1/rad)")
    k_d: np.ndarray = param(axis=True, rule="positive", doc="input scaling of edot (s/rad)")
    k_u: np.ndarray = param(axis=True, rule="positive", doc="output scaling (N m)")
    derived_from = ("lam",)  # k_d from edot_max = lam e_max (fuzzy_scaling)

    def output(self, t, x, u):
        e, edot = split(u, 3, 3)
        return self.k_u * np.asarray(self.fis(self.k_e * e, self.k_d * edot), dtype=float)

    def small_signal_plane(self, *, fit=0.1, n=21):
        """``(Kp, Kd)``: the least-squares plane of the output over the FIS universes (see ``analysis.fuzzy_plane``)."""
        from ._standin import plane_fit

        return plane_fit(self, self.fis.input_ranges, 0, fit=fit, n=n)

    def linear_standin(self, block, *, fit=0.1):
        """The fitted plane ``Kp e + Kd edot`` (a static ``control.StateSpace``)."""
        from ._standin import plane_block

        return plane_block(block, *self.small_signal_plane(fit=fit))


def fuzzy_gains(fis, e_max, edot_max, tau_max):
    """Scaling gains that map ``|e| = e_max``, ``|edot| = edot_max`` to the FIS universe edges
    and the FIS output edge to ``tau_max`` (see :func:`~spherectl.controllers.fuzzy_scaling`,
    which also derives ``tau_max`` from the reference).

    Returns
    -------
    (k_e, k_d, k_u) : tuple of ndarray, shape (3,)

    Examples
    --------
    >>> from spherectl.fuzzy import paper_fis
    >>> [g.tolist()[0] for g in fuzzy_gains(paper_fis(), 0.1, 1.0, 0.85)]
    [10.0, 6.0, 0.01]
    """
    s = fuzzy_scaling(fis, e_max=e_max, edot_max=edot_max, tau_max=tau_max)
    return s.k_e, s.k_d, s.k_u


def fuzzy_equivalent(fis=None, *, scaling=None, e_max=FUZZY_E_MAX, edot_max=None, lam=DEFAULT_LAM, tau_max=None,
                     edot="edot", name="equivalent", dt=0):
    """Fuzzy equivalent estimator block (the fixed Table-1 compensator): inputs ``e, edot``, output ``tau_eq``.

    Parameters
    ----------
    fis : callable, optional
        Two-input FIS ``fis(e, edot)`` from :mod:`spherectl.fuzzy`
        (exact Mamdani, compiled lookup, or Table-2 lookup); default the
        paper's 7x7 FIS :func:`spherectl.fuzzy.paper_fis`.
    scaling : FuzzyScaling, optional
        Scalings from :func:`~spherectl.controllers.fuzzy_scaling`; when given,
        ``e_max``, ``edot_max``, ``lam`` and ``tau_max`` are not used.
    e_max, edot_max : float or array_like of 3
        Error (rad) and error rate (rad/s) that map to the edges of the FIS
        input universes (larger values are clipped); ``edot_max`` defaults to
        ``lam * e_max``.
    lam : float or array_like of 3
        Surface slope used for the default ``edot_max``.
    tau_max : float or array_like of 3, optional
        Torque (N m) that the edge of ``fis.output_range`` maps to; default the
        peak nominal inverse-dynamics torque along the design reference
        (:func:`~spherectl.controllers.reference_torque_bound`). Note that
        a FIS read back from a MATLAB ``.fis`` file written by
        :func:`spherectl.fuzzy.write_fis` may declare a wider output range
        (the format cannot say "integrate over the full support"), which
        changes this scaling: pass ``tau_max`` scaled accordingly, or use the
        in-memory FIS.
    edot : str
        Error-rate input: ``"edot"`` (measured ``qd_dot - qdot``, the paper's
        definition, text before Table 1) or ``"edot_f"`` (the filtered derivative).
    name, dt
        Block name and sample time (0: continuous).

    Examples
    --------
    >>> import numpy as np
    >>> blk = fuzzy_equivalent(e_max=0.2, edot_max=2.0, tau_max=0.02)
    >>> tau = blk.output(0, [], np.r_[[0.2, 0.0, -0.2], [2.0, 0.0, -2.0]])
    >>> bool(np.isclose(tau[0], 0.02) and abs(tau[1]) < 1e-12 and np.isclose(tau[2], -tau[0]))
    True
    """
    if fis is None:
        from ..fuzzy import paper_fis

        fis = paper_fis()
    if scaling is None:
        scaling = fuzzy_scaling(fis, e_max=e_max, edot_max=edot_max, lam=lam, tau_max=tau_max)
    elif not isinstance(scaling, FuzzyScaling):
        raise TypeError(f"scaling must be a FuzzyScaling, got {type(scaling).__name__}")
    else:
        fis_ranges(fis)
    kern = FuzzyEquivalentKernel(fis, scaling.k_e, scaling.k_d, scaling.k_u)
    return make_block(kern, inputs=["e", check_signal_name(edot, "edot")], outputs=["tau_eq"], name=name, dt=dt)
