"""Scaling of the fuzzy compensators from the operating envelope the loop is designed for.

A FIS lives on fixed universes (the paper: ``e`` in ``[-1, 1]``, ``edot`` in
``[-6, 6]``, output in ``[-85, 85]``). The scaling gains

    k_e = e_universe / e_max,   k_d = edot_universe / edot_max,   k_u = tau_max / out_universe

map the *design envelope* onto them: the error ``e_max`` (rad) and error rate
``edot_max`` (rad/s) the loop is designed to handle reach the universe edges,
and the FIS output edge becomes the torque ``tau_max`` (N m) the task needs.
:func:`reference_torque_bound` derives that torque from the nominal inverse
dynamics along the reference; a user may give a bound instead.

Because Table 1 is close to ``sat(e_n + edot_n)`` in normalised units, the
fixed FIS acts near the origin like a PD of stiffness ``~ tau_max / e_max`` and
damping ``~ tau_max / edot_max`` (the exact slopes are measured by
:func:`spherectl.analysis.linear.loop_transfer`); choosing
``edot_max = lam * e_max`` makes it a smooth function of ``S = edot + lam e``.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import as_vec3, check_positive

__all__ = ["FuzzyScaling", "fuzzy_scaling", "reference_torque_bound", "fis_ranges", "fis_slope", "sampling_damping_limit",
           "sampling_stiffness_limit", "SAMPLING_OMEGA_DT",
           "DESIGN_REFERENCE", "FUZZY_E_MAX", "SAMPLING_DAMPING_FRACTION"]

from .envelope import FUZZY_E_MAX  # noqa: E402  (the default tracking-error envelope, rad; defined with Envelope)

#: The reference the presets are scaled for: shaft-tip circle of 20 deg radius, period 4 s (the paper's scenario).
DESIGN_REFERENCE = {"radius_deg": 20.0, "period": 4.0}


def fis_ranges(fis):
    """Half-widths ``(e_u, edot_u, out_u)`` of a two-input FIS's input and output universes."""
    try:
        (e_lo, e_hi), (d_lo, d_hi) = fis.input_ranges
        o_lo, o_hi = fis.output_range
    except (AttributeError, TypeError, ValueError):
        raise TypeError("fis must be a two-input spherectl.fuzzy FIS (or lookup) with input_ranges "
                        "and output_range, callable as fis(e, edot)") from None
    return max(abs(e_lo), abs(e_hi)), max(abs(d_lo), abs(d_hi)), max(abs(o_lo), abs(o_hi))


#: Fraction of the sampled velocity loop's stability limit ``D dt < 2 lambda_min(H)`` that the fuzzy
#: compensators' damping may use (:func:`sampling_damping_limit`).
SAMPLING_DAMPING_FRACTION = 0.5
#: Natural frequency of the fuzzy compensators' stiffness on the envelope's smallest inertia, in radians
#: per sample (:func:`sampling_stiffness_limit`).
SAMPLING_OMEGA_DT = 0.25


def fis_slope(fis, delta=1e-4):
    """Largest normalised slope of a two-input FIS at the origin, along either input.

    ``(FIS(delta u, 0) - FIS(-delta u, 0)) / (2 delta o_u)`` (and the same along ``edot``), with ``u``
    and ``o_u`` the input and output half-universes: 1 for ``sat(e_n + edot_n)``; the paper's Table 1
    with centroid defuzzification gives 1.50 (1.44 at 1 % of the universes). Near the origin the compensator's damping is
    ``fis_slope * tau_max / edot_max`` and its stiffness ``fis_slope * tau_max / e_max``.

    Examples
    --------
    >>> from spherectl.fuzzy import paper_fis
    >>> round(fis_slope(paper_fis()), 3)
    1.499
    """
    e_u, d_u, o_u = fis_ranges(fis)
    de = (float(fis(delta * e_u, 0.0)) - float(fis(-delta * e_u, 0.0))) / (2 * delta * o_u)
    dd = (float(fis(0.0, delta * d_u)) - float(fis(0.0, -delta * d_u))) / (2 * delta * o_u)
    return max(abs(de), abs(dd))


def sampling_stiffness_limit(envelope, dt, omega_dt=SAMPLING_OMEGA_DT):
    """Largest position-feedback gain ``K`` (N m/rad) for a loop sampled every ``dt`` over the envelope.

    ``K = (omega_dt / dt)^2 lambda_min``: the undamped natural frequency ``sqrt(K / H)`` on the
    envelope's smallest inertia (:meth:`~spherectl.Envelope.inertia_floor`) stays at ``omega_dt``
    radians per sample (0.25: a twenty-fifth of the sample rate), where the hold's phase lag
    ``omega dt / 2`` is 7 deg. ``inf`` for a continuous loop.

    Examples
    --------
    >>> from spherectl.controllers import Envelope
    >>> env = Envelope.default()
    >>> k = sampling_stiffness_limit(env, 1e-3)
    >>> round(float((k / env.inertia_floor()) ** 0.5 * 1e-3), 6)
    0.25
    """
    dt = float(dt)
    if not dt > 0:
        return float("inf")
    return (check_positive(omega_dt, "omega_dt") / dt) ** 2 * envelope.inertia_floor()


def sampling_damping_limit(envelope, dt, fraction=SAMPLING_DAMPING_FRACTION):
    """Largest velocity-feedback gain ``D`` (N m s/rad) a loop sampled every ``dt`` holds over the envelope.

    A torque ``-D qdot`` held over a sample on an inertia ``H`` is stable for ``D dt < 2 H`` (the sampled
    damper ``v[k+1] = (1 - D dt / H) v[k]``); the limit is ``fraction * 2 * lambda_min / dt`` with
    ``lambda_min`` the envelope's :meth:`~spherectl.Envelope.inertia_floor`. ``inf`` for a continuous
    loop (``dt`` 0).

    Examples
    --------
    >>> from spherectl.controllers import Envelope
    >>> env = Envelope.default()
    >>> round(sampling_damping_limit(env, 1e-3) / (env.inertia_floor() / 1e-3), 6)   # 0.5 * 2
    1.0
    """
    dt = float(dt)
    if not dt > 0:
        return float("inf")
    return check_positive(fraction, "fraction") * 2.0 * envelope.inertia_floor() / dt


@dataclasses.dataclass(frozen=True)
class FuzzyScaling:
    """Input/output scalings of a fuzzy compensator and the envelope they come from.

    Attributes
    ----------
    k_e, k_d, k_u : ndarray, shape (3,)
        Gains: FIS inputs ``k_e e``, ``k_d edot``; torque ``k_u * FIS``.
    e_max, edot_max, tau_max : ndarray, shape (3,)
        The envelope (rad, rad/s, N m) mapped to the universe edges.
    source : str
        Where ``tau_max`` came from (``"envelope"``, ``"reference"`` or ``"user"``).
    """

    k_e: np.ndarray
    k_d: np.ndarray
    k_u: np.ndarray
    e_max: np.ndarray
    edot_max: np.ndarray
    tau_max: np.ndarray
    source: str

    def usage(self, e, edot):
        """Fraction of each input universe actually used: ``max|e| / e_max``, ``max|edot| / edot_max`` per axis.

        ``e``, ``edot``: arrays of shape ``(n, 3)`` (e.g. a simulated response).
        """
        e, edot = np.asarray(e, float), np.asarray(edot, float)
        return np.abs(e).max(0) / self.e_max, np.abs(edot).max(0) / self.edot_max


def reference_torque_bound(reference=None, params=None, *, margin=1.0, per_axis=False, floor=0.1, n=2000,
                           horizon=4.0):
    """Peak torque that a reference needs: ``margin * max_t |inverse_dynamics(q_d, qd_dot, qd_ddot)|``.

    By default the largest axis' peak is used on every axis: the axes of the
    rotor have similar inertias, so equal output scalings give them similar
    loop gains (a circle needs little ``gamma`` torque, but the ``gamma`` loop
    still has to reject errors). ``per_axis=True`` keeps each axis' own peak.

    Parameters
    ----------
    reference : block or callable, optional
        A spherectl reference block (its ``kernel.evaluate(t)`` gives
        ``qd, qd_dot, qd_ddot``), or ``None`` for :data:`DESIGN_REFERENCE`.
    params : MotorParams, optional
        The *nominal* model (default :meth:`MotorParams.default`).
    margin : float
        Factor on the peak (> 0).
    per_axis : bool
        Each axis its own peak (default False: the largest on every axis).
    floor : float
        With ``per_axis``, an axis that needs almost no torque still gets
        ``floor`` times the largest axis' bound, so its scaling stays finite.
    n : int
        Samples over one period of a circle (``2 pi / omega``), else over ``horizon`` seconds.
    horizon : float
        Time span sampled for references without a period (s).

    Returns
    -------
    ndarray, shape (3,)

    Examples
    --------
    >>> import numpy as np
    >>> b = reference_torque_bound()
    >>> b.shape, bool(np.all(b > 0))
    ((3,), True)
    """
    from ..motor import MotorParams, inverse_dynamics
    from ..signals.references import circle

    margin = check_positive(margin, "margin")
    floor = check_positive(floor, "floor")
    if reference is None:
        reference = circle(np.radians(DESIGN_REFERENCE["radius_deg"]), DESIGN_REFERENCE["period"])
    kern = getattr(reference, "kernel", None)
    if kern is None or not hasattr(kern, "evaluate"):
        raise TypeError("reference must be a spherectl reference block (with kernel.evaluate(t))")
    omega = np.asarray(getattr(kern, "omega", 0.0), float)
    period = 2 * np.pi / float(omega) if omega.ndim == 0 and omega > 0 else float(horizon)
    y = np.asarray(kern.evaluate(np.linspace(0.0, period, n, endpoint=False)), float)
    tau = inverse_dynamics(y[:, 0:3], y[:, 3:6], y[:, 6:9], params or MotorParams.default())
    peak = np.abs(tau).max(0)
    if not np.any(peak > 0):
        raise ValueError("the reference needs no torque (a set point?): give tau_max explicitly")
    if not per_axis:
        return np.full(3, margin * peak.max())
    return margin * np.maximum(peak, floor * peak.max())


def fuzzy_scaling(fis=None, *, e_max, edot_max=None, lam=None, tau_max=None, reference=None, params=None,
                  margin=1.0, envelope=None, stiffness_max=None, damping_max=None):
    """Scaling gains of a fuzzy compensator from its design envelope.

    Parameters
    ----------
    fis : FIS, optional
        Two-input FIS (default :func:`spherectl.fuzzy.paper_fis`); only its
        universes are read.
    e_max : float or array_like of 3
        Tracking-error envelope (rad) mapped to the edge of the ``e`` universe.
    edot_max : float or array_like of 3, optional
        Error-rate envelope (rad/s); default ``lam * e_max`` (then the FIS
        sees ``e`` and ``edot`` in the proportion of the sliding surface).
    lam : float or array_like of 3, optional
        Surface slope, needed when ``edot_max`` is not given.
    tau_max : float or array_like of 3, optional
        Output bound (N m). Default: ``margin`` times the needed-torque bound
        of ``envelope`` (:meth:`spherectl.Envelope.tau_max`) when one is
        given, else :func:`reference_torque_bound` of ``reference`` under the
        nominal ``params`` times ``margin``.
    reference, params, margin
        See :func:`reference_torque_bound`.
    envelope : Envelope, optional
        The design envelope (motion and plant box) the output edge is read from.
    stiffness_max : float, optional
        Largest stiffness (N m/rad) the FIS may have near the origin (the presets pass
        :func:`sampling_stiffness_limit`): ``e_max`` becomes ``max(e_max, fis_slope * tau_max /
        stiffness_max)``, so a larger output edge widens the error universe instead of stiffening
        the loop past what its sample rate holds.
    damping_max : float, optional
        Largest damping (N m s/rad) the FIS may add near the origin (the presets pass
        :func:`sampling_damping_limit`). When ``edot_max`` is not given it becomes
        ``max(lam * e_max, fis_slope * tau_max / damping_max)``: the rate universe widens until the
        damping ``fis_slope * tau_max / edot_max`` is within the limit.

    Returns
    -------
    FuzzyScaling

    Examples
    --------
    >>> import numpy as np
    >>> s = fuzzy_scaling(e_max=0.01, lam=20.0, tau_max=0.002)
    >>> s.k_e.tolist(), s.k_d.tolist(), bool(np.allclose(s.k_u, 0.002 / 85))
    ([100.0, 100.0, 100.0], [30.0, 30.0, 30.0], True)
    """
    if fis is None:
        from ..fuzzy import paper_fis

        fis = paper_fis()
    e_u, d_u, o_u = fis_ranges(fis)
    e_max = as_vec3(e_max, "e_max", positive=True)
    if edot_max is None and lam is None:
        raise ValueError("give edot_max or lam (edot_max defaults to lam * e_max)")
    if edot_max is not None:
        edot_max = as_vec3(edot_max, "edot_max", positive=True)
        damping_max = None  # a given edot_max is the user's choice
    if tau_max is None and envelope is not None:
        tau_max, source = envelope.tau_max(margin), "envelope"
    elif tau_max is None:
        tau_max, source = reference_torque_bound(reference, params, margin=margin), "reference"
    else:
        tau_max, source = as_vec3(tau_max, "tau_max", positive=True), "user"
    slope = fis_slope(fis) if (stiffness_max is not None or damping_max is not None) else 1.0
    if stiffness_max is not None:
        e_max = np.maximum(e_max, slope * tau_max / check_positive(stiffness_max, "stiffness_max"))
    if edot_max is None:
        edot_max = as_vec3(lam, "lam", positive=True) * e_max
    if damping_max is not None:
        edot_max = np.maximum(edot_max, slope * tau_max / check_positive(damping_max, "damping_max"))
    with np.errstate(over="ignore"):
        k_e, k_d, k_u = e_u / e_max, d_u / edot_max, tau_max / o_u
    for name, k, arg in (("k_e", k_e, e_max), ("k_d", k_d, edot_max), ("k_u", k_u, tau_max)):
        if not np.all(np.isfinite(k)) or not np.all(k > 0):
            which = {"k_e": "e_max", "k_d": "edot_max", "k_u": "tau_max"}[name]
            raise ValueError(f"{which}={arg.tolist()} gives a non-finite or zero FIS scaling {name}={k.tolist()}: "
                             f"the {which} is too small or too large for float64")
    return FuzzyScaling(k_e, k_d, k_u, e_max, edot_max, tau_max, source)
