"""Tuning objectives: functions of the batch metrics of candidates x scenarios.

An objective is a callable ``objective(metrics) -> (n_candidates,)`` float
array (lower is better), where ``metrics`` is the dict returned by
:func:`spherectl.tuning.evaluate`: ``{name: (n_candidates, n_scenarios[, 3])}``
streaming metrics (:data:`spherectl.sim.METRIC_NAMES`) plus ``"ok"``. A
candidate with any failed or non-finite scenario must get a large finite
value (:data:`PENALTY`), never NaN.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import check_nonnegative, check_positive

__all__ = ["TrackingObjective", "ITAEObjective", "RobustObjective", "DEFAULT_TV_WEIGHT", "PENALTY", "infeasible",
           "lost_reference", "LOST_RMS_DEG", "LOST_MAX_DEG"]

#: Weight of the torque total variation in the default objective: deg of RMS error per N m/s.
#: An increase of 1 N m/s in the torque's total-variation rate (summed over the three axes)
#: costs as much as 0.01 deg of RMS tracking error (chattering SMC: ~20 N m/s; smooth laws: 0.03-0.3 N m/s).
DEFAULT_TV_WEIGHT = 0.01

#: Objective of an infeasible candidate (a failed, diverged or non-finite run in any scenario).
PENALTY = 1e6


def infeasible(metrics, names):
    """``(n_candidates,)`` bool: any scenario failed or has a non-finite value in ``names``."""
    bad = ~np.asarray(metrics["ok"], bool)
    for k in names:
        v = np.asarray(metrics[k], float)
        bad |= ~np.isfinite(v.reshape(v.shape[:2] + (-1,))).all(-1)
    return bad.any(axis=1)


@dataclasses.dataclass(frozen=True)
class TrackingObjective:
    """``mean_s[ RMS_deg(||e||) ] + tv_weight * mean_s[ sum_axes TV rate(tau) ]`` over the scenarios ``s``.

    ``RMS_deg(||e||)``: RMS of the error-vector norm over the metric window
    (``e_rms_total``, in degrees); ``TV rate``: total variation of the torque
    per second (``tau_tv``, N m/s). Infeasible candidates get :data:`PENALTY`.

    Examples
    --------
    >>> import numpy as np
    >>> m = {"e_rms_total": np.radians([[0.01, 0.03]]), "tau_tv": np.full((1, 2, 3), 0.5), "ok": np.ones((1, 2), bool)}
    >>> TrackingObjective(tv_weight=0.01)(m).round(6).tolist()
    [0.035]
    """

    tv_weight: float = DEFAULT_TV_WEIGHT
    penalty: float = PENALTY

    def __post_init__(self):
        check_nonnegative(self.tv_weight, "tv_weight")
        check_positive(self.penalty, "penalty")

    def terms(self, metrics):
        """``(rms_deg, tv)``, each ``(n_candidates,)`` (means over scenarios; NaN where infeasible)."""
        with np.errstate(invalid="ignore"):
            rms = np.degrees(np.asarray(metrics["e_rms_total"], float)).mean(axis=1)
            tv = np.asarray(metrics["tau_tv"], float).sum(axis=-1).mean(axis=1)
        return rms, tv

    def __call__(self, metrics):
        rms, tv = self.terms(metrics)
        bad = infeasible(metrics, ("e_rms_total", "tau_tv"))
        with np.errstate(invalid="ignore"):
            j = rms + self.tv_weight * tv
        return np.where(bad, self.penalty, j)

    def describe(self):
        return (f"mean over scenarios of RMS ||e|| (deg, t >= t_start) + {self.tv_weight} x torque total-variation "
                f"rate summed over axes (N m/s); failed run -> {self.penalty}")


@dataclasses.dataclass(frozen=True)
class ITAEObjective:
    """Mean over scenarios of the ITAE ``int (t - t_start) |e_j| dt`` summed over axes (rad s^2)."""

    penalty: float = PENALTY

    def __call__(self, metrics):
        j = np.asarray(metrics["e_itae"], float).sum(axis=-1).mean(axis=1)
        return np.where(infeasible(metrics, ("e_itae",)), self.penalty, j)

    def describe(self):
        return f"mean over scenarios of ITAE summed over axes; failed run -> {self.penalty}"


#: Losing the reference (a run that is then a failure): RMS of ``||e||`` above this (deg) ...
LOST_RMS_DEG = 1.0
#: ... or ``max ||e||`` over the metric window above the larger of this (deg) and the initial error.
LOST_MAX_DEG = 2.0


def lost_reference(metrics):
    """``(n_candidates, n_scenarios)`` bool: the run lost the reference, or failed.

    Losing it (issue 20's definition) means RMS ``||e||`` over the metric window above
    :data:`LOST_RMS_DEG` (1 deg), or ``max ||e||`` over the window above the larger of
    :data:`LOST_MAX_DEG` (2 deg) and the run's initial error ``||e(0)||`` (metric ``e0_deg``, which
    :func:`~spherectl.tuning.evaluate_sets` adds from each set's ``initial_offset_deg``; 0 if absent).

    Examples
    --------
    >>> import numpy as np
    >>> m = {"e_rms_total": np.radians([[0.5, 0.5, 1.5]]), "e_max_total": np.radians([[3.0, 3.0, 1.0]]),
    ...      "e0_deg": np.array([[0.0, 20.0, 0.0]]), "ok": np.ones((1, 3), bool)}
    >>> lost_reference(m).tolist()   # 3 deg after a 20 deg start is not lost; RMS 1.5 deg is
    [[True, False, True]]
    """
    with np.errstate(invalid="ignore"):
        rms = np.degrees(np.asarray(metrics["e_rms_total"], float))
        mx = np.degrees(np.asarray(metrics["e_max_total"], float))
        e0 = np.asarray(metrics.get("e0_deg", 0.0), float)
        lost = ~(rms <= LOST_RMS_DEG) | ~(mx <= np.maximum(LOST_MAX_DEG, e0))
    return lost | ~np.asarray(metrics["ok"], bool)


@dataclasses.dataclass(frozen=True)
class RobustObjective:
    """``mean_s c_s + cvar_weight * CVaR_alpha(c_s)``, ``c_s = RMS_deg(||e||) + tv_weight * TV rate``.

    ``CVaR_alpha`` is the mean of the worst ``1 - alpha`` of the per-scenario
    costs (at least one scenario). A candidate that fails or loses the
    reference (:func:`lost_reference`) in any scenario is infeasible
    (:data:`PENALTY`).

    Examples
    --------
    >>> import numpy as np
    >>> m = {"e_rms_total": np.radians([[0.01, 0.03, 0.02, 0.04]]), "e_max_total": np.radians([[0.1] * 4]),
    ...      "tau_tv": np.zeros((1, 4, 3)), "ok": np.ones((1, 4), bool)}
    >>> RobustObjective(tv_weight=0.0, alpha=0.75, cvar_weight=1.0)(m).round(6).tolist()   # 0.025 + 0.04
    [0.065]
    """

    tv_weight: float = DEFAULT_TV_WEIGHT
    alpha: float = 0.8
    cvar_weight: float = 1.0
    penalty: float = PENALTY

    def __post_init__(self):
        check_nonnegative(self.tv_weight, "tv_weight")
        check_nonnegative(self.cvar_weight, "cvar_weight")
        check_positive(self.penalty, "penalty")
        if not 0 <= self.alpha < 1:
            raise ValueError(f"alpha must be in [0, 1), got {self.alpha}")

    def costs(self, metrics):
        """Per-scenario costs ``(n_candidates, n_scenarios)``."""
        with np.errstate(invalid="ignore"):
            return (np.degrees(np.asarray(metrics["e_rms_total"], float))
                    + self.tv_weight * np.asarray(metrics["tau_tv"], float).sum(axis=-1))

    def terms(self, metrics):
        """``(rms_deg, tv)`` means over scenarios, as :meth:`TrackingObjective.terms`."""
        return TrackingObjective(self.tv_weight).terms(metrics)

    def __call__(self, metrics):
        c = self.costs(metrics)
        n = c.shape[1]
        k = max(1, int(np.ceil((1 - self.alpha) * n - 1e-9)))
        with np.errstate(invalid="ignore"):
            worst = -np.sort(-np.where(np.isfinite(c), c, np.inf), axis=1)[:, :k].mean(axis=1)
            j = c.mean(axis=1) + self.cvar_weight * worst
        bad = infeasible(metrics, ("e_rms_total", "tau_tv")) | lost_reference(metrics).any(axis=1)
        return np.where(bad | ~np.isfinite(j), self.penalty, j)

    def describe(self):
        return (f"mean + {self.cvar_weight} x CVaR_{self.alpha} over scenarios of [RMS ||e|| (deg, t >= t_start) + "
                f"{self.tv_weight} x torque total-variation rate summed over axes (N m/s)]; a failed run or one that "
                f"loses the reference (RMS > {LOST_RMS_DEG} deg or max > the larger of {LOST_MAX_DEG} deg and the "
                f"initial error) -> {self.penalty}")
