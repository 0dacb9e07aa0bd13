"""Coil-current allocation for the PM spherical actuator: ``u`` such that ``K(q) u = T``.

Three methods, all in the stator frame (physical torque ``T``, N m):

``"min_norm"``
    Minimum-norm right inverse ``u = K^T (K K^T)^-1 T`` (minimum copper
    loss), computed from the SVD ``K = U S V^T`` as ``u = V S^+ U^T T``;
    singular values below ``rcond * s_max`` are dropped, so at a rank-deficient
    orientation the result is the minimum-norm least-squares solution (the
    torque component outside the range of ``K`` is not produced) and no NaN
    appears. No current limit.
``"scale"``
    Fast, vectorised, direction-preserving limit: ``u = s * u_min_norm`` with
    ``s = min(1, i_max / max_j |u_min_norm_j|)``. The achieved torque is
    ``s * T`` (for a full-rank ``K``): its direction is kept, its magnitude is
    reduced until the largest coil current equals ``i_max``. It is not
    optimal (a bounded solver can usually reach a larger torque) but it is
    continuous, cheap and never changes the direction the controller asked for.
``"bounded"``
    Exact bounded least squares ``min ||K u - T||`` s.t. ``|u_j| <= i_max``.
    If the min-norm solution already respects the limits it is returned.
    Otherwise :func:`scipy.optimize.lsq_linear` (``method="bvls"``, an
    active-set method) finds the optimum; when ``T`` is reachable
    (residual ``<= feas_tol``) the currents are then refined to the
    *minimum-norm* reachable currents by a semismooth Newton iteration on the
    dual of ``min |u|^2/2 s.t. K u = T, |u|_inf <= i_max`` (optimum
    ``u = clip(K^T lam, -i_max, i_max)``), falling back to the bvls currents
    if that iteration does not converge. When ``T`` is not reachable the
    returned currents are a bounded least-squares optimum (the achieved
    torque, the point of the reachable zonotope nearest to ``T``, is unique;
    the currents need not be) and ``feasible`` is False. One solve per
    orientation (a Python loop over a batch).

Rank loss of ``K(q)`` is reported in :attr:`AllocationResult.rank` and, from
:func:`allocate_currents`, by a :class:`RankDeficientWarning`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from .torque_model import ActuatorLayout

import dataclasses
import warnings

import numpy as np
from scipy.optimize import lsq_linear

from .._validation import as_float_array, check_positive
from .kinematics import E_stator, stator_from_generalized_torque
from .torque_model import _layout, torque_matrix

__all__ = [
    "AllocationResult",
    "RankDeficientWarning",
    "allocate_currents",
    "allocate_for_matrix",
    "allocation_core",
    "condition_number",
    "torque_rank",
    "DEFAULT_I_MAX",
    "RCOND",
    "ALLOCATION_METHODS",
]

#: Default per-coil current limit (A) used where a limit is required; an assumption.
DEFAULT_I_MAX = 2.0

#: Relative singular-value cut-off: ``s_k <= RCOND * s_max`` counts as rank loss.
RCOND = 1e-9

ALLOCATION_METHODS = ("min_norm", "scale", "bounded")


class RankDeficientWarning(UserWarning):
    """``K(q)`` has rank < 3 at some orientation: not every torque direction can be produced."""


@dataclasses.dataclass(frozen=True)
class AllocationResult:
    """Result of a current allocation; every array has the batch shape of the request.

    Attributes
    ----------
    currents : ndarray, shape (..., n_coils)
        Coil currents ``u`` (A).
    torque : ndarray, shape (..., 3)
        Achieved stator-frame torque ``K(q) u`` (N m).
    tau : ndarray or None, shape (..., 3)
        Achieved generalised torque ``E_s(q)^T K(q) u`` (when ``q`` is known).
    residual : ndarray, shape (...)
        ``|K u - T|`` (N m), the stator-frame torque error.
    feasible : ndarray of bool, shape (...)
        The requested torque was produced (residual ``<= feas_tol``) within the
        current limit.
    rank : ndarray of int, shape (...)
        Numerical rank of ``K`` (``s_k > rcond * s_max``); 3 is full rank.
    condition : ndarray, shape (...)
        2-norm condition number ``s_max / s_min`` of ``K`` (``inf`` if ``s_min == 0``).
    method : str
        The allocation method used.
    """

    currents: np.ndarray
    torque: np.ndarray
    tau: np.ndarray | None
    residual: np.ndarray
    feasible: np.ndarray
    rank: np.ndarray
    condition: np.ndarray
    method: str

    @property
    def full_rank(self):
        """Boolean array: ``rank == 3``."""
        return self.rank == 3


def _svd_parts(K, rcond):
    U, s, Vt = np.linalg.svd(K, full_matrices=False)
    smax = s[..., :1]
    keep = (s > rcond * smax) & (s > 0)
    sinv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    rank = keep.sum(-1)
    smin = s[..., -1]
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(smin > 0, s[..., 0] / np.where(smin > 0, smin, 1.0), np.inf)
    return U, sinv, Vt, rank, cond


def _min_norm(K, T, rcond):
    U, sinv, Vt, rank, cond = _svd_parts(K, rcond)
    c = sinv * np.einsum("...ab,...a->...b", U, T)
    u = np.einsum("...kc,...k->...c", Vt, c)
    return u, rank, cond


def _norm(x, axis=-1):
    """Euclidean norm along ``axis`` that cannot overflow for finite ``x`` (scaled by the largest entry).

    ``np.linalg.norm`` squares first: ``|(1e200, 0, 0)|`` becomes ``inf``, and ``inf <= tol * inf`` would then
    call an impossible torque feasible.
    """
    x = np.asarray(x, dtype=float)
    m = np.max(np.abs(x), axis=axis, keepdims=True)
    if np.all(m < 1e150):  # the usual case: squares cannot overflow, no rescaling needed
        return np.linalg.norm(x, axis=axis)
    m = np.where(m > 0, m, 1.0)
    return np.squeeze(m * np.sqrt(np.sum((x / m) ** 2, axis=axis, keepdims=True)), axis=axis)


def _dual_min_norm(K, T, c, tol, maxiter=50):
    """Minimum-norm currents with ``K u = T``, ``|u| <= c`` (semismooth Newton on the dual).

    Returns ``u`` or ``None`` if the iteration did not converge to ``|K u - T| <= tol``.
    """
    m = K.shape[0]

    def dual(lam):  # concave dual objective: lam.T - sum Huber_c(K^T lam)
        s = K.T @ lam
        a = np.abs(s)
        hub = np.where(a <= c, 0.5 * s * s, c * a - 0.5 * c * c)
        return lam @ T - hub.sum()

    lam = np.linalg.lstsq(K @ K.T, T, rcond=None)[0]
    for _ in range(maxiter):
        s = K.T @ lam
        u = np.clip(s, -c, c)
        g = T - K @ u
        if _norm(g) <= tol:
            return u
        act = np.abs(s) < c
        Ka = K[:, act]
        H = Ka @ Ka.T + 1e-14 * np.trace(K @ K.T) * np.eye(m)
        d = np.linalg.lstsq(H, g, rcond=None)[0]
        f0, slope, step = dual(lam), g @ d, 1.0
        while step > 1e-12 and dual(lam + step * d) < f0 + 1e-4 * step * slope:
            step *= 0.5
        if step <= 1e-12:
            return None
        lam = lam + step * d
    u = np.clip(K.T @ lam, -c, c)
    return u if _norm(T - K @ u) <= tol else None


def _bounded_one(K, T, c, rcond, feas_tol):
    u, rank, cond = _min_norm(K, T, rcond)
    tol = feas_tol * max(1.0, float(_norm(T)))
    if np.max(np.abs(u), initial=0.0) <= c and _norm(K @ u - T) <= tol:
        return u
    res = lsq_linear(K, T, bounds=(-c, c), method="bvls", tol=1e-13)
    u_ls = np.clip(res.x, -c, c)
    if _norm(K @ u_ls - T) <= tol and rank == K.shape[0]:
        u_dual = _dual_min_norm(K, T, c, tol)
        if u_dual is not None:
            return u_dual
    return u_ls


def check_method(method, i_max, *, limited_default):
    """Validate an allocation ``method`` against the current limit ``i_max``.

    ``method=None`` picks ``"min_norm"`` without a limit and ``limited_default``
    with one. Returns ``(method, i_max)``.
    """
    if method is None:
        method = "min_norm" if i_max is None else limited_default
    if method not in ALLOCATION_METHODS:
        raise ValueError(f"method must be one of {ALLOCATION_METHODS}, got {method!r}")
    if method == "min_norm":
        if i_max is not None:
            raise ValueError("i_max must be None for method='min_norm' (use 'scale' or 'bounded' to limit currents)")
    else:
        if i_max is None:
            raise ValueError(f"method={method!r} needs a current limit i_max (A)")
        i_max = check_positive(i_max, "i_max")
    return method, i_max


def allocation_core(K, T, i_max, method, rcond, feas_tol=1e-9):
    """The allocation of :func:`allocate_for_matrix` for already validated arguments (no checks, no result object).

    ``K`` (..., 3, n) and ``T`` (..., 3) broadcast against each other;
    ``i_max`` is a float or an array over the batch shape (one limit per
    orientation, e.g. stacked over the scenarios of a batch), ignored for
    ``"min_norm"``. ``"min_norm"`` and ``"scale"`` are vectorised over the
    batch; ``"bounded"`` solves orientation by orientation.

    Returns
    -------
    (K, T, currents, rank, condition)
        ``K`` and ``T`` broadcast to the common batch shape.

    Examples
    --------
    >>> import numpy as np
    >>> K = np.array([[1.0, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1]])
    >>> u = allocation_core(K, [[3.0, 3, 3], [0.4, 0.4, 0.4]], np.array([1.0, 0.5]), "scale", RCOND)[2]
    >>> np.round(u, 6).tolist()
    [[0.333333, 0.333333, 0.333333, 1.0], [0.1, 0.1, 0.1, 0.3]]
    """
    K, T = np.asarray(K, dtype=float), np.asarray(T, dtype=float)
    batch = np.broadcast_shapes(K.shape[:-2], T.shape[:-1])
    K = np.broadcast_to(K, batch + K.shape[-2:])
    T = np.broadcast_to(T, batch + (3,))
    u, rank, cond = _min_norm(K, T, rcond)
    if method == "scale":
        peak = np.max(np.abs(u), axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(peak > i_max, i_max / np.where(peak > 0, peak, 1.0), 1.0)
        u = u * scale[..., None]
    elif method == "bounded":
        n = K.shape[-1]
        Kf, Tf = K.reshape(-1, 3, n), T.reshape(-1, 3)
        c = np.broadcast_to(np.asarray(i_max, dtype=float), batch).reshape(-1)
        u = np.stack([_bounded_one(Kf[k], Tf[k], float(c[k]), rcond, feas_tol) for k in range(Kf.shape[0])])
        u = u.reshape(batch + (n,))
    return K, T, u, rank, cond


def allocate_for_matrix(K, T, *, i_max=None, method=None, rcond=RCOND, feas_tol=1e-9):
    """Allocate currents for a given torque matrix: ``K u ~= T``.

    Parameters
    ----------
    K : array_like, shape (..., 3, n)
        Torque matrices (stator frame).
    T : array_like, shape (..., 3)
        Requested stator-frame torques (N m); broadcast against ``K``'s batch shape.
    i_max : float, optional
        Per-coil current limit (A), ``|u_j| <= i_max``. Required by
        ``"scale"`` and ``"bounded"``; ignored (must be None) for ``"min_norm"``.
    method : {"min_norm", "scale", "bounded"}, optional
        See the module notes. Default ``"min_norm"`` without ``i_max``,
        ``"bounded"`` with it.
    rcond : float
        Relative singular-value cut-off for the rank.
    feas_tol : float
        ``feasible`` means ``|K u - T| <= feas_tol * max(1, |T|)``.

    Returns
    -------
    AllocationResult
        With ``tau = None`` (no orientation known here).

    Examples
    --------
    >>> import numpy as np
    >>> K = np.array([[1.0, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1]])
    >>> r = allocate_for_matrix(K, [1.0, 1.0, 1.0])
    >>> np.round(r.currents, 6).tolist(), bool(r.feasible)
    ([0.25, 0.25, 0.25, 0.75], True)
    >>> r = allocate_for_matrix(K, [3.0, 3.0, 3.0], i_max=1.0)
    >>> np.round(r.torque, 6).tolist(), bool(r.feasible)
    ([2.0, 2.0, 2.0], False)
    """
    K = as_float_array(K, "K")
    if K.ndim < 2 or K.shape[-2] != 3 or K.shape[-1] < 1:
        raise ValueError(f"K must have shape (..., 3, n) with n >= 1, got shape {K.shape}")
    T = as_float_array(T, "T", shape_tail=(3,))
    method, i_max = check_method(method, i_max, limited_default="bounded")
    rcond = check_positive(rcond, "rcond")
    feas_tol = check_positive(feas_tol, "feas_tol")

    K, T, u, rank, cond = allocation_core(K, T, i_max, method, rcond, feas_tol)
    torque = np.einsum("...ac,...c->...a", K, u)
    residual = _norm(torque - T)
    feasible = residual <= feas_tol * np.maximum(1.0, _norm(T))
    return AllocationResult(currents=u, torque=torque, tau=None, residual=residual, feasible=feasible,
                            rank=rank, condition=cond, method=method)


def allocate_currents(q: np.typing.ArrayLike, torque: np.typing.ArrayLike, *, layout: ActuatorLayout | None = None, frame: str = "stator",
                      i_max: float | np.typing.ArrayLike | None = None, method: str | None = None, rcond: float = RCOND,
                      feas_tol: float = 1e-9, warn: bool = True) -> AllocationResult:
    """Coil currents producing a requested torque at orientation(s) ``q``.

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Orientations (rad).
    torque : array_like, shape (..., 3)
        Requested torque: stator-frame ``T`` (N m) if ``frame="stator"``, or
        generalised Euler torque ``tau`` if ``frame="generalized"``; the
        latter is converted by ``T = E_s(q)^-T tau`` (raises
        :class:`~spherectl.SingularOrientationError` near ``beta = +-90 deg``).
        The allocation itself always works on the physical torque ``T``.
    layout : ActuatorLayout, optional
        Default :meth:`ActuatorLayout.default`.
    frame : {"stator", "generalized"}
    i_max, method, rcond, feas_tol
        See :func:`allocate_for_matrix`.
    warn : bool
        Issue a :class:`RankDeficientWarning` if ``K(q)`` is rank-deficient
        at any orientation.

    Returns
    -------
    AllocationResult

    Examples
    --------
    >>> import numpy as np
    >>> q = np.array([0.2, -0.1, 0.4])
    >>> r = allocate_currents(q, [0.1, -0.05, 0.02])
    >>> bool(r.feasible), int(r.rank), r.currents.shape
    (True, 3, (24,))
    >>> r = allocate_currents(q, [5.0, 0.0, 0.0], i_max=2.0)
    >>> bool(r.feasible), bool(np.max(np.abs(r.currents)) <= 2.0)
    (False, True)
    """
    lay = _layout(layout)
    q = as_float_array(q, "q", shape_tail=(3,))
    torque = as_float_array(torque, "torque", shape_tail=(3,))
    if frame == "generalized":
        T = stator_from_generalized_torque(q, torque)
    elif frame == "stator":
        T = torque
    else:
        raise ValueError(f"frame must be 'stator' or 'generalized', got {frame!r}")
    with np.errstate(over="ignore", invalid="ignore"):
        res = allocate_for_matrix(torque_matrix(q, lay), T, i_max=i_max, method=method, rcond=rcond,
                                  feas_tol=feas_tol)
    if not np.all(np.isfinite(res.currents)):
        raise ValueError("allocate_currents: the currents overflow float64 for this torque; |torque| is too large")
    if warn and np.any(res.rank < 3):
        n_bad = int(np.sum(res.rank < 3))
        warnings.warn(
            f"K(q) is rank-deficient (rank {int(np.min(res.rank))} < 3) at {n_bad} orientation(s): the torque "
            "component outside its range cannot be produced; see AllocationResult.rank",
            RankDeficientWarning, stacklevel=2,
        )
    Es = E_stator(np.broadcast_to(q, res.torque.shape))
    tau = np.einsum("...ji,...j->...i", Es, res.torque)
    return dataclasses.replace(res, tau=tau)


def condition_number(q: np.typing.ArrayLike, layout: ActuatorLayout | None = None) -> np.ndarray:
    """2-norm condition number ``s_max / s_min`` of ``K(q)``, shape ``q.shape[:-1]``.

    ``inf`` where ``K(q)`` is exactly singular (never NaN). Large values mean
    some torque directions need much larger currents than others.

    Examples
    --------
    >>> import numpy as np
    >>> c = condition_number(np.zeros((4, 3)))
    >>> c.shape, bool(np.all(c >= 1))
    ((4,), True)
    """
    return _svd_parts(torque_matrix(q, layout), RCOND)[-1]


def torque_rank(q, layout=None, rcond=RCOND):
    """Numerical rank of ``K(q)`` (singular values ``> rcond * s_max``), shape ``q.shape[:-1]``.

    Examples
    --------
    >>> int(torque_rank([0.0, 0.0, 0.0]))
    3
    """
    return _svd_parts(torque_matrix(q, layout), check_positive(rcond, "rcond"))[3]
