"""The spherical-motor plant as a python-control ``NonlinearIOSystem``."""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from ..blocks import KernelSystem

import dataclasses
import math
from typing import Any

import control
import numpy as np

from .._backend import use_numba
from .._validation import (SimulationError, SingularOrientationError, as_float_array, check_dt, check_field,
                           check_flag, check_health_limits)
from ..blocks import Kernel, make_block, param
from . import _numba_plant
from .dynamics import _forward
from .kinematics import SINGULAR_COS
from .params import MotorParams, ParamBatch, coefficients

__all__ = ["spherical_motor", "MotorKernel", "linearize_plant", "STATE_NAMES"]

#: Largest angle magnitude (rad) a plant state may hold: beyond it sin/cos lose accuracy (about 1e-10).
Q_MAX = 1e6
#: Default health limits of the plant (:func:`spherical_motor`): a run whose ``|qdot|`` exceeds
#: ``QDOT_MAX`` (rad/s) has diverged; one whose ``|cos beta|`` falls below ``COS_MARGIN`` met the singularity.
QDOT_MAX = 1e3
COS_MARGIN = 1e-2

STATE_NAMES = ["alpha", "beta", "gamma", "alpha_dot", "beta_dot", "gamma_dot"]


@dataclasses.dataclass(frozen=True)
class MotorKernel(Kernel):
    """Math of the plant block: ``x = (q, qdot)``, ``u = tau`` (or ``(tau, d)``).

    Continuous (``dt == 0``): ``update`` returns ``(qdot, qdd)``. Sampled
    (``dt > 0``): ``update`` returns the state after one zero-order-hold
    step of length ``dt``, integrated by ``substeps`` classical RK4 steps.
    ``qdot_max`` and ``cos_margin`` are the plant's health limits (:meth:`health`).
    """
    twin = "spherectl.motor._twin_plant:TWIN_MOTOR"  # hand twin, loaded lazily

    params: Any = param(doc="MotorParams or ParamBatch (checked by check_value)")
    dt: float = param(rule="dt", static=True, default=0.0, doc="sample time (s); 0: continuous")
    substeps: int = param(structural=True, default=1, doc="RK4 steps per sample")
    disturbance: bool = param(structural=True, default=False, doc="whether a disturbance input d is added")
    tol: float = param(rule="nonnegative", static=True, default=SINGULAR_COS,
                       doc="|cos beta| below which the rotor is singular")
    qdot_max: float = param(rule="positive_inf", static=True, default=QDOT_MAX,
                            doc="health limit: |qdot| above it (rad/s) is a diverged run")
    cos_margin: float = param(rule="nonnegative", static=True, default=COS_MARGIN,
                              doc="health limit: |cos beta| below it met the singularity")

    nstates = 6
    feedthrough = False
    start_signals = ("qd", "qd_dot")  # the plant starts on the reference

    def check_value(self, field, value, label):
        """Constructor-equivalent checks of a new ``params`` value (MotorParams or ParamBatch), health limit or
        ``substeps``."""
        if field == "substeps":
            check_substeps(value, label)
            return
        if field == "qdot_max":
            check_health_limits(value, 0.0)
        elif field == "cos_margin":
            check_health_limits(np.inf, value)
        if field != "params":
            return
        if isinstance(value, MotorParams):
            return  # validated by its constructor
        if not isinstance(value, ParamBatch):
            raise TypeError(f"{label} must be a MotorParams, a ParamBatch or a list of MotorParams, "
                            f"got {type(value).__name__}")
        Ia = check_field(value.Ia, f"{label}.Ia", "positive")
        Ip = check_field(value.Ip, f"{label}.Ip", "positive")
        check_field(value.friction, f"{label}.friction", "nonnegative")
        check_field(value.mgl, f"{label}.mgl", "finite")
        if np.any(Ip > 2 * Ia):
            raise ValueError(f"{label}: Ip must be <= 2*Ia for a rigid body in every row")

    def deriv(self, x, tau, tol=None):
        """``d/dt (q, qdot)`` for applied generalised torque ``tau``."""
        out = np.empty(np.broadcast_shapes(x.shape, tau.shape[:-1] + (6,)))
        out[..., :3] = x[..., 3:]
        out[..., 3:] = _forward(x[..., :3], x[..., 3:], tau, coefficients(self.params),
                                tol=self.tol if tol is None else tol)
        return out

    def torque(self, u):
        return u[..., :3] + u[..., 3:6] if self.disturbance else u[..., :3]

    def health_limits(self):
        """``(qdot_max, cos_margin)``: the limits :meth:`health` checks (the compiled step checks the same)."""
        return float(self.qdot_max), float(self.cos_margin)

    def health(self, x, qdot_max=None, cos_margin=None):
        """Codes 2 (``|qdot| > qdot_max``), 3 (``|cos beta| < cos_margin``), 5 (``|q| > Q_MAX``: angles
        so large that ``sin``/``cos`` lose their accuracy); 0 fine (None: every row fine). NaN rows are left
        to the engine (code 1). The limits are the kernel's fields unless given (a deprecated override)."""
        qdot_max = self.qdot_max if qdot_max is None else qdot_max
        cos_margin = self.cos_margin if cos_margin is None else cos_margin
        x = np.asarray(x, float)
        if x.ndim == 2 and x.shape[0] == 1:  # one scenario: plain floats are 10x cheaper than array ops
            r = x[0].tolist()
            if (max(abs(r[3]), abs(r[4]), abs(r[5])) <= qdot_max and abs(math.cos(r[1])) >= cos_margin
                    and max(abs(r[0]), abs(r[1]), abs(r[2])) <= Q_MAX):
                return None
        a = np.abs(x)
        far = a[..., :3].max(axis=-1) > Q_MAX
        fast = a[..., 3:6].max(axis=-1) > qdot_max
        sing = np.abs(np.cos(x[..., 1])) < cos_margin  # NaN rows are left to the engine (code 1)
        code = far.astype(np.int8) * 5
        if sing.any():
            code[sing] = 3
        if fast.any():
            code[fast] = 2
        return code

    def health_detail(self, x, code):
        """The state at fault: the fastest rate (code 2), beta (3), the largest angle (5)."""
        x = np.asarray(x, float)
        if code == 2:
            return 3 + int(np.nanargmax(np.abs(x[3:6])))
        if code == 5:
            return int(np.nanargmax(np.abs(x[:3])))
        return 1

    def update(self, t, x, u):
        tau = self.torque(u)
        if not np.all(np.isfinite(tau)):
            raise SimulationError(f"plant fed a non-finite torque at t={float(t):.6g} s: tau = "
                                  f"{np.asarray(tau).tolist()} (a controller or actuator diverged)",
                                  t=float(t), signal="tau", reason="non-finite input")
        if not self.dt:
            return self.deriv(x, tau)
        if use_numba():
            xn, bad = self.step_masked(x, tau)
            if np.any(bad):
                return self.update_numpy(t, x, u)  # raises SingularOrientationError with the reference message
            return xn
        return self.update_numpy(t, x, u)

    def update_checked(self, t, x, u):
        """Sampled step flagging rows that met the singularity (or were fed a non-finite torque)."""
        tau = self.torque(u)
        if not self.dt:
            return self.deriv(x, tau), None
        xn, bad = self.step_masked(x, tau)
        return xn, bad

    def step_masked(self, x, tau):
        """Sampled step of ``x`` under the applied torque ``tau``, without raising.

        Returns ``(x_next, bad)``; ``bad`` flags rows that met ``|cos(beta)| < tol``
        at some RK4 stage (their ``x_next`` is meaningless). Needs ``dt > 0``.
        Runs compiled (numba) when :func:`spherectl._backend.use_numba` says so
        at call time, else the NumPy reference arithmetic (same operations).
        """
        if not use_numba():
            return self._rk4_masked(x, tau)
        cache = self.__dict__.get("_nb_cache")  # not a field (frozen-dataclass safe, rebuilt by batched())
        if cache is None:
            c = coefficients(self.params)
            cache = self.__dict__["_nb_cache"] = (c, _numba_plant.coefficient_shape(c), {})
        c, cshape, rows = cache
        return _numba_plant.rk4_zoh(x, tau, c, float(self.dt / self.substeps), int(self.substeps), float(self.tol),
                                    rows=lambda s: rows[s] if s in rows else rows.setdefault(
                                        s, _numba_plant.coefficient_rows(c, s)), cshape=cshape)

    def _rk4(self, x, f):
        """``substeps`` classical RK4 steps of ``x' = f(x)`` over one sample (the one RK4 of the plant)."""
        h = self.dt / self.substeps
        for _ in range(self.substeps):
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def _rk4_masked(self, x, tau):
        """NumPy RK4 of :meth:`update_numpy` that flags singular rows instead of raising.

        Runs the reference arithmetic first (its stages check the singularity for the whole batch at
        once); only when a row met it, the step is redone with per-row flags.
        """
        try:
            with np.errstate(all="ignore"):
                return self._rk4(x, lambda z: self.deriv(z, tau)), None
        except SingularOrientationError:
            pass
        bad = np.zeros(np.broadcast_shapes(np.shape(x)[:-1], np.shape(tau)[:-1]), bool)

        def f(z):
            np.logical_or(bad, np.abs(np.cos(z[..., 1])) < self.tol, out=bad)
            return self.deriv(z, tau, tol=0.0)

        with np.errstate(all="ignore"):
            x = self._rk4(x, f)
        bad |= ~np.isfinite(tau).all(axis=-1)
        return x, bad

    def update_numpy(self, t, x, u):
        """The NumPy reference of :meth:`update` (next state for ``dt > 0``)."""
        tau = self.torque(u)
        if not self.dt:
            return self.deriv(x, tau)
        return self._rk4(x, lambda z: self.deriv(z, tau))

    def output(self, t, x, u):
        return np.array(x, dtype=float, copy=True)


def check_substeps(value, name="substeps"):
    """Return a number of RK4 steps per sample: an integer ``>= 1`` (``TypeError``/``ValueError`` naming ``name``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be a positive integer (RK4 steps per sample), got {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be a positive integer (RK4 steps per sample), got {value!r}")
    return int(value)


def spherical_motor(params: MotorParams | ParamBatch | None = None, *, name: str = "motor", disturbance: bool = False,
                    dt: float = 0, substeps: int | None = None, qdot_max: float = QDOT_MAX,
                    cos_margin: float = COS_MARGIN) -> KernelSystem:
    """Spherical-motor rotor as a python-control ``NonlinearIOSystem``.

    States ``alpha, beta, gamma, alpha_dot, beta_dot, gamma_dot``; inputs
    ``tau[0..2]`` (generalised Euler torque, N m) plus ``d[0..2]`` (a torque
    disturbance added to ``tau``) when ``disturbance=True``; outputs
    ``q[0..2]`` (rad) and ``qdot[0..2]`` (rad/s).

    Parameters
    ----------
    params : MotorParams, optional
        Rotor parameters (default :meth:`MotorParams.default`). They are held
        by the block's kernel, not in python-control's ``params`` namespace.
    name : str
        System name used by ``interconnect``.
    disturbance : bool
        Add the ``d[0..2]`` input.
    dt : float
        0 for continuous time; ``dt > 0`` gives the same plant discretised
        for sampled-data loops (zero-order hold on the input over one
        sample, ``substeps`` RK4 steps).
    substeps : int, optional
        RK4 steps per sample when ``dt > 0``; default ``ceil(dt / 1 ms)``, so
        each RK4 step spans at most 1 ms (at ``dt = 1 ms`` a torque-free
        rotor then keeps its energy to about 1e-12 over 10 s).
    qdot_max : float
        Health limit (rad/s, ``> 0``, ``inf`` for none): a sampled run whose ``|qdot|``
        exceeds it has diverged (status ``"failed"``, reason ``"qdot limit"``).
    cos_margin : float
        Health limit in ``[0, 1)``: a run whose ``|cos beta|`` falls below it met the
        Euler singularity (reason ``"singular"``). Both are checked on every state
        before the plant steps, by the NumPy and the compiled engine alike (they were
        ``simulate``/``run_batch`` arguments; those still work, deprecated).

    Examples
    --------
    >>> import numpy as np, control
    >>> from spherectl import spherical_motor
    >>> plant = spherical_motor()
    >>> plant.input_labels
    ['tau[0]', 'tau[1]', 'tau[2]']
    >>> resp = control.input_output_response(plant, [0, 0.1], U=0, X0=[0, 0, 0, 1, 0, 0])
    >>> float(resp.outputs[0, -1]) > 0
    True
    """
    if params is None:
        params = MotorParams.default()
    if not isinstance(params, (MotorParams, ParamBatch)):
        raise TypeError(f"params must be a MotorParams, got {type(params).__name__}")
    dt = check_dt(dt)
    if substeps is None:
        if dt > 1e3:  # ceil(dt / 1 ms) RK4 steps per sample: > 1e6, and inf (OverflowError) for dt near 1e306
            raise ValueError(f"dt={dt!r} s would need {dt / 1e-3:.3g} RK4 substeps of 1 ms per sample; "
                             "use a sample time <= 1000 s or pass substeps= explicitly")
        substeps = max(1, int(np.ceil(dt / 1e-3 - 1e-9))) if dt else 1
    substeps = check_substeps(substeps, "substeps")
    disturbance = check_flag(disturbance, "disturbance")
    qdot_max, cos_margin = check_health_limits(qdot_max, cos_margin)
    kernel = MotorKernel(params=params, dt=float(dt), substeps=substeps, disturbance=disturbance,
                         qdot_max=qdot_max, cos_margin=cos_margin)
    inputs = ["tau", "d"] if disturbance else ["tau"]
    return make_block(kernel, inputs=inputs, outputs=["q", "qdot"], states=list(STATE_NAMES), name=name, dt=dt)


def linearize_plant(plant: KernelSystem, q0: np.typing.ArrayLike, qdot0: np.typing.ArrayLike = (0.0, 0.0, 0.0), tau0: np.typing.ArrayLike | None = None, *,
                    name: str | None = None) -> control.StateSpace:
    """Linearise the plant about an orientation and rate, keeping signal names.

    By default ``tau0`` is the torque that holds the operating point
    (zero acceleration, from the inverse dynamics), so ``(x0, u0)`` is an
    equilibrium of the state trajectory tangent: for ``qdot0 != 0`` the
    linearisation is about a moving point and ``A x0 + B u0 != 0`` in general.

    Returns
    -------
    control.StateSpace
        With states, inputs and outputs named as in the plant.

    Examples
    --------
    >>> from spherectl import spherical_motor
    >>> lin = linearize_plant(spherical_motor(), [0.2, 0.1, 0.0])
    >>> lin.nstates, lin.input_labels[0]
    (6, 'tau[0]')
    """
    from .dynamics import inverse_dynamics

    kern = getattr(plant, "kernel", None)
    if not isinstance(kern, MotorKernel):
        raise TypeError("plant must be a block made by spherical_motor()")
    if kern.dt:
        raise ValueError("linearize_plant needs the continuous plant (dt=0)")
    q0 = as_float_array(q0, "q0")
    qdot0 = as_float_array(qdot0, "qdot0")
    if q0.shape != (3,) or qdot0.shape != (3,):
        raise ValueError(f"q0 and qdot0 must have 3 entries each, got shapes {q0.shape} and {qdot0.shape}")
    if tau0 is None:
        tau0 = inverse_dynamics(q0, qdot0, np.zeros(3), kern.params)
    else:
        tau0 = as_float_array(tau0, "tau0")
        if tau0.shape != (3,):
            raise ValueError(f"tau0 must have 3 entries, got shape {tau0.shape}")
    u0 = np.concatenate([tau0, np.zeros(3)]) if kern.disturbance else tau0
    x0 = np.concatenate([q0, qdot0])
    return control.linearize(plant, x0, u0, name=name or f"{plant.name}_lin", copy_names=True)
