"""Coil drive: current-controlled amplifiers feeding the R-L coils of the PM spherical actuator.

Per coil ``j`` (``C`` coils of the :class:`~spherectl.motor.ActuatorLayout`)::

    L di_j/dt = v_j - R i_j - e_j,           e = K(q)^T w_s,   w_s = E_s(q) qdot          (back-EMF)
    v_j = clip(Kp (i_ref_j - i_j) + xi_j, -V_supply, V_supply)                             (current PI)
    xi_j+ = xi_j + Ki h_pi (i_ref_j - i_j)   (not while saturated outwards: clamping anti-windup)
    tau = E_s(q)^T K(q) i                                                                  (torque model)

The back-EMF uses the *same* coupling ``K(q)`` as the torque (reciprocity:
the flux linkage of coil ``j`` changes at ``K[:, j] . w_s`` per ampere), so
the electrical power that leaves the coils equals the mechanical power,
``e . i = tau . qdot``, and along any run::

    v . i = R |i|^2 + d/dt (L |i|^2 / 2) + tau . qdot.

The reference currents ``i_ref`` are the allocator's
(:class:`~spherectl.motor.torque_blocks.AllocatorKernel`, minimum-norm
currents scaled to the current limit ``i_max``, ``"scale"``) for the command
``tau_cmd`` at the *measured* orientation ``q_meas`` (the controller's
commutation); the torque and the back-EMF use the true ``q``, ``qdot``.

Sampled integration: each loop step ``dt`` is split into ``substeps``
intervals ``h``; on each the voltage and the back-EMF are held and the coil
equation is solved exactly, ``i+ = a i + (1 - a) (v - e) / R``,
``a = exp(-h R / L)``. The PI runs on every substep (``pi="substep"``) or
once per loop step with its voltage held (``pi="loop"``). ``q``, ``qdot``
are the plant's values at the sample (held over the step, as the plant
holds the torque).

Outputs: ``tau[0..2]`` (from the currents at the sample), ``i[0..C-1]`` (A),
``v[0..C-1]`` (the voltage applied on the last substep of the previous step,
V) and ``v_sat`` (the fraction of the previous step's PI updates in which some
coil's voltage was at the supply limit). States: ``i``, ``xi`` (the PI
integrators, V), the recorded ``v`` and ``v_sat``.

Default parameters (:data:`DRIVE_DEFAULTS`) are *assumptions* for a small PM
spherical actuator with air-core coils, of the size of those of Yan, Chen,
Lim, Yang & Lee ("Design and analysis of a permanent magnet spherical
actuator", IEEE/ASME Trans. Mechatronics 13(2), 2008, 24 coils and 8 rotor
poles like :meth:`~spherectl.motor.ActuatorLayout.default`); the values were
not verified against a data sheet: R = 4 ohm, L = 2 mH (electrical time
constant 0.5 ms), a 24 V supply, a 2 A current limit
(:data:`~spherectl.motor.allocation.DEFAULT_I_MAX`), and a current loop of
bandwidth ``0.2 / h_pi`` rad/s with pole-zero cancellation
(``Kp = L w_c``, ``Ki = R w_c``; 2000 rad/s on 10 substeps of a 1 ms step).
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validation import check_count, check_dt, check_positive
from ..blocks import Kernel, make_block, param, signal_names
from ..motor.allocation import DEFAULT_I_MAX, RCOND
from ..motor.kinematics import E_stator, rotation_matrix
from ..motor.torque_blocks import AllocatorKernel, TorqueModelKernel
from ..motor.torque_model import _k_from_rotation, _layout

__all__ = ["CoilDriveKernel", "coil_drive", "DRIVE_DEFAULTS", "pi_gains", "current_loop_radius"]

#: Default drive parameters (assumptions, see the module notes).
DRIVE_DEFAULTS = {"R": 4.0, "L": 2e-3, "V_supply": 24.0, "i_max": DEFAULT_I_MAX, "substeps": 10, "pi": "substep"}


def pi_gains(R, L, h_pi, bandwidth=None):
    """PI gains ``(Kp, Ki) = (L w_c, R w_c)`` (pole-zero cancellation) with ``w_c = bandwidth or 0.2 / h_pi``.

    Examples
    --------
    >>> pi_gains(4.0, 2e-3, 1e-4)
    (4.0, 8000.0)
    """
    wc = 0.2 / h_pi if bandwidth is None else check_positive(bandwidth, "bandwidth")
    return L * wc, R * wc


def current_loop_radius(R, L, Kp, Ki, dt, substeps, pi):
    """Spectral radius of the sampled current loop of one coil (no back-EMF, no saturation).

    One PI period ``h_pi`` (``dt / substeps`` for ``pi="substep"``, ``dt`` for
    ``"loop"``): ``i+ = a i + b v``, ``v = Kp (r - i) + xi``,
    ``xi+ = xi + Ki h_pi (r - i)``, ``a = exp(-h_pi R / L)``, ``b = (1 - a) / R``.
    The loop is stable when the radius is below 1.

    Examples
    --------
    >>> bool(current_loop_radius(4.0, 2e-3, 4.0, 8000.0, 1e-3, 10, "substep") < 1)
    True
    """
    h = dt / substeps if pi == "substep" else dt
    a = np.exp(-h * R / L)
    b = (1.0 - a) / R
    A = np.array([[a - b * Kp, b], [-Ki * h, 1.0]])
    return float(np.max(np.abs(np.linalg.eigvals(A))))


@dataclasses.dataclass(frozen=True)
class CoilDriveKernel(Kernel):
    """Math of :func:`coil_drive`: ``u = (tau_cmd, q_meas, q, qdot)``, ``x = (i, xi, v, v_sat)``.

    ``R``, ``L``, ``V_supply``, ``Kp``, ``Ki``, ``i_max`` are scalars (one per
    batch row when stacked, shape ``(N,)``); the layout, ``substeps``, ``pi``,
    ``dt`` and ``rcond`` are one value per batch.
    """
    twin = "spherectl.hardware._twin:TWIN_COIL_DRIVE"  # hand twin, loaded lazily

    layout: Any = param(structural=True, doc="ActuatorLayout (poles, coils, profile)")
    R: float = param(rule="positive", default=4.0, doc="coil resistance (ohm)")
    L: float = param(rule="positive", default=2e-3, doc="coil inductance (H)")
    V_supply: float = param(rule="positive", default=24.0, doc="supply voltage (V)")
    Kp: float = param(rule="nonnegative", default=4.0, doc="PI proportional gain (V/A)")
    Ki: float = param(rule="nonnegative", default=8000.0, doc="PI integral gain (V/(A s))")
    i_max: float = param(rule="positive_inf", default=DEFAULT_I_MAX, doc="current limit (A); inf: none")
    substeps: int = param(structural=True, default=10, doc="R-L substeps per loop step")
    pi: str = param(structural=True, default="substep", choices=("substep", "loop"), doc="where the PI runs")
    dt: float = param(rule="positive", static=True, default=1e-3, doc="loop sample time (s)")
    rcond: float = param(rule="positive", static=True, default=RCOND, doc="allocation singular-value cut-off")

    feedthrough = True  # the torque reads the plant's q at the same sample

    @property
    def n_coils(self):
        return self.layout.n_coils

    @property
    def nstates(self):
        return 3 * self.layout.n_coils + 1

    def _col(self, v):
        return np.asarray(v, dtype=float)[..., None]

    def reference_currents(self, tau_cmd, q_meas):
        """``i_ref``: the allocator's scaled minimum-norm currents for ``tau_cmd`` at ``q_meas``."""
        alloc = AllocatorKernel(self.layout, method="scale", i_max=self.i_max, rcond=self.rcond)
        return alloc.output(0.0, None, np.concatenate(np.broadcast_arrays(tau_cmd, q_meas), -1))

    def back_emf(self, q, qdot):
        """``e = K(q)^T E_s(q) qdot`` (V), shape ``(..., C)``."""
        K = _k_from_rotation(self.layout, rotation_matrix(q))
        w = np.einsum("...ab,...b->...a", E_stator(q), qdot)
        return np.einsum("...ac,...a->...c", K, w)

    def step(self, x, u):
        """One loop step: ``(x_next, v_sub, i_sub)`` with the voltages of every substep ``(n, ..., C)`` and
        the currents at the substep boundaries ``(n + 1, ..., C)`` (for energy checks)."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        C = self.n_coils
        tau_cmd, q_meas, q, qdot = u[..., 0:3], u[..., 3:6], u[..., 6:9], u[..., 9:12]
        i, xi = x[..., 0:C], x[..., C:2 * C]
        i_ref = self.reference_currents(tau_cmd, q_meas)
        e = self.back_emf(q, qdot)
        R, L, Vs, Kp, Ki = (self._col(v) for v in (self.R, self.L, self.V_supply, self.Kp, self.Ki))
        n = self.substeps
        h = self.dt / n
        a = np.exp(-h * R / L)
        on_sub = self.pi == "substep"
        h_pi = h if on_sub else self.dt
        v_sub, i_sub = [], [i]
        nsat = 0.0
        for s in range(n):
            if on_sub or s == 0:
                err = i_ref - i
                vu = Kp * err + xi
                v = np.clip(vu, -Vs, Vs)
                out = np.abs(vu) > Vs
                xi = xi + np.where(out & (err * vu > 0), 0.0, Ki * h_pi * err)
                nsat = nsat + np.any(out, -1)
            i = a * i + (1.0 - a) * ((v - e) / R)
            v_sub.append(v)
            i_sub.append(i)
        frac = nsat / (n if on_sub else 1)
        shape = np.broadcast_shapes(i.shape, v.shape)
        frac = np.broadcast_to(np.asarray(frac, float), shape[:-1])[..., None]
        xn = np.concatenate([np.broadcast_to(i, shape), np.broadcast_to(xi, shape), np.broadcast_to(v, shape), frac],
                            -1)
        return xn, np.stack(np.broadcast_arrays(*v_sub)), np.stack(np.broadcast_arrays(*i_sub))

    def update(self, t, x, u):
        return self.step(x, u)[0]

    def output(self, t, x, u):
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        C = self.n_coils
        i = x[..., 0:C]
        q = u[..., 6:9]
        tau = TorqueModelKernel(self.layout).output(t, None, np.concatenate(_bcast(i, q), -1))
        shape = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        return np.concatenate([np.broadcast_to(tau, shape + (3,)), np.broadcast_to(x, shape + (x.shape[-1],))[..., 0:C],
                               np.broadcast_to(x, shape + (x.shape[-1],))[..., 2 * C:]], -1)


def _bcast(a, b):
    shape = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    return np.broadcast_to(a, shape + a.shape[-1:]), np.broadcast_to(b, shape + b.shape[-1:])


def coil_drive(layout=None, *, R=None, L=None, V_supply=None, i_max=None, substeps=None, pi=None, Kp=None, Ki=None,
               bandwidth=None, dt, inputs=("tau_cmd", "q_meas", "q", "qdot"), name="drive", rcond=RCOND):
    """Coil drive block: allocator, current PI, supply saturation, R-L coils with back-EMF, torque model.

    See the module notes for the equations. Defaults: :data:`DRIVE_DEFAULTS`
    (assumptions for a small PM spherical actuator).

    Parameters
    ----------
    layout : ActuatorLayout, optional
        Default :meth:`~spherectl.motor.ActuatorLayout.default` (24 coils).
    R, L : float
        Coil resistance (ohm) and inductance (H).
    V_supply : float
        Supply voltage (V): ``|v_j| <= V_supply``.
    i_max : float
        Current limit of the reference currents (A), ``inf`` for none.
    substeps : int
        Integration substeps per loop step.
    pi : {"substep", "loop"}
        Where the current PI runs.
    Kp, Ki : float, optional
        PI gains (V/A, V/(A s)); default from ``bandwidth`` (:func:`pi_gains`).
    bandwidth : float, optional
        Current-loop bandwidth (rad/s), default ``0.2 / h_pi``.
    dt : float
        Loop sample time (> 0, keyword).
    inputs : 4 str
        Base names of the command, the measured orientation, the true
        orientation and rate (default ``tau_cmd``, ``q_meas``, ``q``, ``qdot``).
    name : str
    rcond : float
        Singular-value cut-off of the allocation.

    Returns
    -------
    KernelSystem
        Outputs ``tau[0..2]``, ``i[0..C-1]``, ``v[0..C-1]``, ``v_sat[0]``.

    Raises
    ------
    ValueError
        Bad parameters, or PI gains for which the sampled current loop is unstable.

    Examples
    --------
    >>> import numpy as np
    >>> drv = coil_drive(dt=1e-3)
    >>> drv.ninputs, drv.noutputs, drv.nstates
    (12, 52, 73)
    >>> x = np.zeros(73)
    >>> u = np.r_[[0.02, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]]
    >>> for _ in range(20):                      # 20 ms: the currents settle on the allocation
    ...     x = drv.kernel.update(0.0, x, u)
    >>> bool(np.allclose(drv.kernel.output(0.0, x, u)[:3], [0.02, 0.0, 0.0], atol=1e-6))
    True
    """
    lay = _layout(layout)
    d = DRIVE_DEFAULTS
    R = check_positive(d["R"] if R is None else R, "R")
    L = check_positive(d["L"] if L is None else L, "L")
    Vs = check_positive(d["V_supply"] if V_supply is None else V_supply, "V_supply")
    i_max = d["i_max"] if i_max is None else i_max
    if not (isinstance(i_max, (int, float, np.floating, np.integer)) and not isinstance(i_max, bool) and i_max > 0):
        raise ValueError(f"i_max must be > 0 (A; inf for no limit), got {i_max!r}")
    n = check_count(d["substeps"] if substeps is None else substeps, "substeps")
    pi = d["pi"] if pi is None else pi
    if pi not in ("substep", "loop"):
        raise ValueError(f"pi must be 'substep' or 'loop', got {pi!r}")
    dt = check_dt(dt)
    if not dt:
        raise ValueError("coil_drive needs the loop sample time dt > 0")
    h_pi = dt / n if pi == "substep" else dt
    kp0, ki0 = pi_gains(R, L, h_pi, bandwidth)
    Kp = kp0 if Kp is None else check_positive(Kp, "Kp")
    Ki = ki0 if Ki is None else float(Ki)
    if Ki < 0:
        raise ValueError(f"Ki must be >= 0, got {Ki}")
    rho = current_loop_radius(R, L, Kp, Ki, dt, n, pi)
    if not rho < 1:
        raise ValueError(f"the sampled current loop is unstable (spectral radius {rho:.3g} >= 1) with Kp={Kp:g}, "
                         f"Ki={Ki:g} at h_pi={h_pi:g} s; lower the bandwidth or run the PI on substeps")
    if not (isinstance(inputs, (tuple, list)) and len(inputs) == 4):
        raise ValueError(f"inputs must be 4 signal base names (command, measured q, true q, true qdot), got {inputs!r}")
    kern = CoilDriveKernel(lay, R=R, L=L, V_supply=Vs, Kp=float(Kp), Ki=Ki, i_max=float(i_max), substeps=n, pi=pi,
                           dt=dt, rcond=float(rcond))
    C = lay.n_coils
    states = signal_names("i", C) + signal_names("xi", C) + signal_names("v", C) + ["v_sat"]
    ins = [lab for base in inputs for lab in signal_names(base)]
    outs = signal_names("tau") + signal_names("i", C) + signal_names("v", C) + ["v_sat[0]"]
    return make_block(kern, inputs=ins, outputs=outs, states=states, name=name, dt=dt)
