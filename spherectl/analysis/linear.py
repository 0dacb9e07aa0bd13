"""Linearised analysis of closed loops around chosen orientations.

All functions keep python-control's signal names (``copy_names=True``), so a
linearised loop can be indexed by ``"q[0]"``, ``"tau_cmd[1]"`` and so on.
Reference blocks are frozen at the time ``t`` of the operating point.
"""
from __future__ import annotations

import control
import numpy as np

from ..loops import check_loop, loop_blocks
from ..sim.initial import initial_state

__all__ = ["linearize_loop", "closed_loop_poles", "loop_transfer", "axis_margins", "pole_scan", "hold_reference",
           "smooth_part", "fuzzy_plane", "preset_margins", "DEFAULT_ORIENTATIONS"]

#: Orientations (Euler X-Y-Z, rad) at which preset margins are reported: upright, a moderate tilt, a large
#: tilt with spin (the grid of the pole-scan tests).
DEFAULT_ORIENTATIONS = ((0.0, 0.0, 0.0), (0.3, 0.4, 0.0), (-0.5, 0.9, 1.0))


def linearize_loop(loop, t=0.0, x0=None):
    """Linearise a closed loop at time ``t`` around the plant sitting on the reference.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A smooth loop (saturation/tanh within the layer, PID, CTC, fuzzy);
        a ``sign`` law has no linearisation.
    t : float
        Time of the operating point (selects the reference's orientation).
    x0 : array_like or dict, optional
        Operating-point state (default :func:`spherectl.sim.initial_state` at ``t``).

    Returns
    -------
    control.StateSpace
        With the loop's state and output names.
    """
    x = initial_state(check_loop(loop, linearize=True), x0, t0=t)
    return control.linearize(loop, x, [], t=t, copy_names=True)


def closed_loop_poles(loop, t=0.0, x0=None):
    """Eigenvalues of the linearised loop (continuous: rad/s; sampled: z-plane)."""
    return np.linalg.eigvals(linearize_loop(loop, t, x0).A)


def _broken_loop(plant, reference, controller, disturbance=None):
    """Interconnect with the plant input ``tau`` exposed as input and ``tau_cmd`` as output."""
    blocks = loop_blocks(plant, reference, controller, disturbance=disturbance, actuator=[])
    for b in blocks:
        if b is not plant and any(lab.startswith("tau[") for lab in b.output_labels):
            raise ValueError(f"block {b.name!r} drives 'tau'; loop_transfer expects the controller to end in 'tau_cmd'")
    inp = [f"{plant.name}.tau[{i}]" for i in range(3)]
    return control.interconnect(blocks, inplist=inp, inputs=[f"tau_in[{i}]" for i in range(3)],
                                outlist=[f"tau_cmd[{i}]" for i in range(3)], outputs=[f"tau_cmd[{i}]" for i in range(3)],
                                check_unused=False, name="broken_loop")


def loop_transfer(plant, reference, controller, t=0.0, *, disturbance=None):
    """Linearised transfer ``T`` from the plant input ``tau_in`` to the controller output ``tau_cmd``.

    Closing ``tau_in = tau_cmd`` gives the loop; the return ratio broken at
    the plant input is ``L = -T`` (3x3).

    Parameters
    ----------
    plant : KernelSystem
        The rotor block (:func:`spherectl.spherical_motor`), continuous or sampled.
    reference : control.NonlinearIOSystem
        The reference block; with :func:`hold_reference` the operating point is a fixed orientation.
    controller : Controller
        A preset or custom controller ending in ``tau_cmd`` (the actuator is left out).
    t : float
        Time of the operating point (the reference is frozen there).
    disturbance : control.NonlinearIOSystem, optional
        A disturbance block, as in :func:`spherectl.closed_loop`.

    Returns
    -------
    control.StateSpace
        Inputs ``tau_in[0..2]``, outputs ``tau_cmd[0..2]``.
    """
    broken = _broken_loop(plant, reference, controller, disturbance)
    # operating point: plant on the reference, input = the torque the controller then commands
    full = control.interconnect(loop_blocks(plant, reference, controller, disturbance=disturbance),
                                inplist=[], outlist=[], check_unused=False)
    x = initial_state(full, None, t0=t)
    # map states: both interconnects list the same blocks in the same order except the actuator
    names_full = [s.name for s in full.syslist]
    xb = np.concatenate([x[full.state_offset[names_full.index(s.name)]:
                           full.state_offset[names_full.index(s.name)] + s.nstates] for s in broken.syslist]) \
        if broken.nstates else np.zeros(0)
    u0 = np.zeros(3)
    for _ in range(3):  # fixed point: the commanded torque at the operating point
        u0 = broken.output(t, xb, u0)
    return control.linearize(broken, xb, u0, t=t, copy_names=True)


def axis_margins(T):
    """Loop-at-a-time gain/phase margins per axis from :func:`loop_transfer`.

    For axis ``j`` the other two loops stay closed; ``L_j = -T_jj^closed``.

    Returns
    -------
    list of dict
        Per axis: ``gm`` (absolute; the one closest to 1 in log scale), ``pm``
        (deg, the smallest), ``wcg``, ``wcp`` (rad/s), found on the frequency
        response (``exp(j w dt)`` for sampled loops, up to Nyquist) and refined
        by root finding, ignoring crossovers below 1e-3 rad/s; ``inf`` where a
        margin does not exist (its frequency is then NaN). Also ``gm_up``
        (smallest gain increase that destabilises, ``inf`` if none) and
        ``gm_down`` (largest gain *decrease* factor below 1 that destabilises,
        0 if none; loops with integral action on a double integrator are only
        conditionally stable).
        (``control.stability_margins`` was not used: on these sampled loops it
        reports spurious near-DC crossovers.)
    """
    out = []
    for j in range(3):
        K = np.diag([0.0 if k == j else 1.0 for k in range(3)])
        closed = control.feedback(T, control.ss([], [], [], K, dt=T.dt), sign=+1)
        Lj = -closed[j, j]
        out.append({"axis": j, **_margins(Lj)})
    return out


def _sample_time(L):
    """``L.dt`` as a float: 0 for continuous (``0``/``None``), 1.0 for an unspecified sampled ``True``.

    (``L.dt in (0, None, True)`` would take ``dt = 1.0`` for ``True``: ``1.0 == True``.)
    """
    if L.dt is None or L.dt is False:
        return 0.0
    if L.dt is True:
        return 1.0
    return float(L.dt)


def _freq(L, w):
    """Frequency response of a SISO system at ``w`` (rad/s): ``L(jw)`` or ``L(exp(jw dt))``.

    All frequencies at once: one batched ``(zI - A) X = B`` solve over the
    stacked frequencies (what ``control.frequency_response`` returns, without
    its per-point Python loop over a MIMO evaluation).
    """
    dt = _sample_time(L)
    A, B, C, D = (np.asarray(m, float) for m in (L.A, L.B, L.C, L.D))
    w = np.atleast_1d(np.asarray(w, float))
    z = np.exp(1j * w * dt) if dt else 1j * w
    n = A.shape[0]
    if n == 0:
        return np.full(w.shape, D[0, 0], complex)
    out = np.empty(w.shape, complex)
    step = max(1, 2 ** 22 // (16 * n * n))  # frequencies per batched solve (about 4 MB of matrices)
    for k in range(0, z.size, step):
        zk = z[k:k + step]
        M = zk[:, None, None] * np.eye(n) - A  # (m, n, n)
        X = np.linalg.solve(M, np.broadcast_to(B[:, :1], (zk.size, n, 1)))
        out[k:k + step] = (C[0] @ X[..., 0].T) + D[0, 0]
    return out


def _margins(L, w_min=1e-6, n=3000):
    """Smallest gain and phase margins of ``L``, from its frequency response on ``w >= w_min``.

    Gain crossovers (``|L| = 1``) and phase crossovers (``L`` real and negative)
    are bracketed on a log grid up to the Nyquist frequency (sampled) or
    ``1e6`` rad/s (continuous) and refined by root finding. A loop whose phase
    sits at -180 deg as ``w -> 0`` (e.g. computed torque: a double integrator
    times a PD) does not cross there, so it has no spurious DC crossover.
    Margins that do not exist are ``inf`` (frequency NaN).
    """
    from scipy.optimize import brentq

    dt = _sample_time(L)
    w_hi = np.pi / dt * (1 - 1e-9) if dt else 1e6
    w = np.geomspace(max(w_min, 1e-3), w_hi, n)
    H = _freq(L, w)
    fmag = lambda x: abs(_freq(L, x)[0]) - 1.0  # noqa: E731
    fim = lambda x: _freq(L, x)[0].imag  # noqa: E731
    pms, wps, gms, wgs = [], [], [], []
    mag = np.abs(H) - 1.0
    for i in np.nonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0)[0]:
        wc = brentq(fmag, w[i], w[i + 1], xtol=1e-12, rtol=1e-12)
        pms.append(180.0 + np.degrees(np.angle(_freq(L, wc)[0])))
        wps.append(wc)
    im = H.imag
    for i in np.nonzero((np.sign(im[:-1]) * np.sign(im[1:]) < 0) & (H.real[:-1] < 0) & (H.real[1:] < 0))[0]:
        wc = brentq(fim, w[i], w[i + 1], xtol=1e-12, rtol=1e-12)
        gms.append(1.0 / abs(_freq(L, wc)[0].real))
        wgs.append(wc)
    pms = [((p + 180.0) % 360.0) - 180.0 for p in pms]
    ip = int(np.argmin(pms)) if pms else None
    ig = int(np.argmin(np.abs(np.log(gms)))) if gms else None
    up, down = [g for g in gms if g > 1], [g for g in gms if g < 1]
    return {"gm": float(gms[ig]) if ig is not None else float("inf"),
            "gm_up": float(min(up)) if up else float("inf"), "gm_down": float(max(down)) if down else 0.0,
            "pm": float(pms[ip]) if ip is not None else float("inf"),
            "wcg": float(wgs[ig]) if ig is not None else float("nan"),
            "wcp": float(wps[ip]) if ip is not None else float("nan")}


def hold_reference(q, *, dt=0, name="reference"):
    """A constant reference block holding orientation ``q`` (zero rate and acceleration).

    Parameters
    ----------
    q : array_like of 3
        Euler angles ``(alpha, beta, gamma)`` (rad) to hold.
    dt : float
        Sample time (s); 0 for continuous time (needed for a continuous linearisation).
    name : str
        Block name (``"reference"``, like the other reference blocks).

    Returns
    -------
    KernelSystem
        Outputs ``qd = q``, ``qd_dot = 0``, ``qd_ddot = 0``.

    Examples
    --------
    >>> import numpy as np
    >>> ref = hold_reference([0.1, -0.2, 0.0])
    >>> ref.output(5.0, [], []).tolist()[:3]
    [0.1, -0.2, 0.0]
    """
    from ..signals.references import from_callable

    q = np.asarray(q, float)
    zero = np.zeros(3)
    return from_callable(lambda t: q, df=lambda t: zero, ddf=lambda t: zero, name=name, dt=dt)


def pole_scan(make_loop, orientations):
    """Closed-loop poles at each orientation of a grid.

    Parameters
    ----------
    make_loop : callable
        ``make_loop(q) -> loop``, building the loop around a set point ``q``
        (e.g. with ``hold_reference(q, dt=dt)`` as its reference).
    orientations : array_like, shape (n, 3)
        Euler angles of the operating points.

    Returns
    -------
    dict
        ``orientations`` (n, 3), the grid as given;
        ``poles`` (n, nstates) complex, sorted by real part;
        ``spectral`` (n,): the slowest pole's real part (continuous loops,
        stable if < 0) or the largest pole modulus, the spectral radius
        (sampled loops, stable if < 1).
    """
    qs = np.asarray(orientations, float)
    if qs.ndim != 2 or qs.shape[1] != 3:
        raise ValueError(f"orientations must have shape (n, 3), got {qs.shape}")
    poles = []
    dt = None
    for q in qs:
        loop = make_loop(q)
        dt = loop.dt
        p = closed_loop_poles(loop)
        poles.append(p[np.argsort(p.real)])
    poles = np.array(poles)
    spectral = np.abs(poles).max(1) if dt not in (0, None) else poles.real.max(1)
    return {"orientations": qs, "poles": poles, "spectral": spectral}


def fuzzy_plane(block, *, fit=0.1, n=21):
    """Least-squares plane ``tau_eq ~ Kp e + Kd edot`` of a fuzzy equivalent block around ``e = edot = 0``.

    A Mamdani (min/max) or normalised min-AND surface has kinks at the rule
    peaks, so its Jacobian at the origin does not exist (the directional
    slopes do not add: for the paper's FIS ``f(h, h) != f(h, 0) + f(0, h)``).
    The plane fitted over ``|k_e e| <= fit * e_universe``, ``|k_d edot| <=
    fit * edot_universe`` is its small-signal gain.

    Parameters
    ----------
    block : KernelSystem
        A fixed (:func:`~spherectl.controllers.fuzzy_equivalent`) or adaptive
        (:func:`~spherectl.controllers.adaptive_fuzzy_equivalent`, at its initial
        ``theta``) fuzzy equivalent.
    fit : float
        Half-width of the fitted square, as a fraction of the universes.
    n : int
        Grid points per input.

    Returns
    -------
    (Kp, Kd) : ndarray, shape (3,) each
        N m/rad and N m s/rad.
    """
    plane = getattr(getattr(block, "kernel", None), "small_signal_plane", None)
    if plane is None:
        raise TypeError(f"block must be a fuzzy equivalent block (its kernel has small_signal_plane), got "
                        f"{type(block).__name__} {getattr(block, 'name', '')!r}")
    return plane(fit=fit, n=n)


def smooth_part(controller, *, fit=0.1):
    """The controller with its non-smooth pieces replaced by their small-signal equivalents.

    ``sign`` switching laws become ``sat`` with the same ``K`` and ``phi``; fuzzy
    equivalent blocks become their fitted plane (:func:`fuzzy_plane`), the adaptive
    one plus its centre-rule integrator ``theta_c' = gamma S`` (at ``e = edot = 0``
    only the Z/Z rule fires, so the other 48 consequents of each axis do not move
    in the linearisation). The result is what :func:`loop_transfer` can linearise.
    Each block's kernel says what stands in for it
    (:meth:`spherectl.blocks.Kernel.linear_standin`; None keeps the block), so a
    new non-smooth block gives its own stand-in without an edit here.

    Returns
    -------
    Controller
    """
    from ..controllers import Controller

    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be a Controller, got {type(controller).__name__}")
    blocks = []
    for b in controller.blocks:
        k = getattr(b, "kernel", None)  # each kernel says what stands in for its block (Kernel.linear_standin)
        standin = k.linear_standin(b, fit=fit) if k is not None else None
        blocks.append(b if standin is None else standin)
    return Controller(f"smooth part of {controller.name}", tuple(blocks), {}, controller.dt)


def preset_margins(name, orientations=DEFAULT_ORIENTATIONS, *, nominal_params=None, plant_params=None, dt=1e-3,
                   fit=0.1, **gains):
    """Loop-at-a-time margins of a preset's smooth part at set points, broken at the plant input.

    Parameters
    ----------
    name : str
        Preset name (:func:`spherectl.controller`).
    orientations : array_like, shape (n, 3)
        Set points (default :data:`DEFAULT_ORIENTATIONS`).
    nominal_params, plant_params : MotorParams, optional
        Controller model and plant (default both :meth:`MotorParams.default`).
    dt : float
        Sample time (the margins are those of the sampled loop; 0: continuous).
    fit : float
        See :func:`fuzzy_plane`.
    **gains
        Preset gain overrides.

    Returns
    -------
    dict
        ``rows``: one dict per orientation and axis (``q``, ``axis``, ``gm``,
        ``pm``, ``wcp``, ``gm_up``, ``gm_down``); ``min_pm`` (deg), ``min_gm_up``,
        ``max_gm_down`` (absolute), ``max_radius``
        (the largest closed-loop pole modulus, sampled; largest real part, continuous).
    """
    from ..controllers import controller
    from ..motor import spherical_motor

    rows, spectral = [], []
    for q in np.asarray(orientations, float):
        ctrl = smooth_part(controller(name, nominal_params, dt=dt, **gains), fit=fit)
        plant = spherical_motor(plant_params, dt=dt)
        T = loop_transfer(plant, hold_reference(q, dt=dt), ctrl)
        closed = control.feedback(T, np.eye(3), sign=+1)
        p = np.linalg.eigvals(closed.A)
        spectral.append(np.abs(p).max() if dt else p.real.max())
        rows += [{"q": tuple(float(v) for v in q), **m} for m in axis_margins(T)]
    return {"rows": rows, "min_pm": float(min(r["pm"] for r in rows)),
            "min_gm_up": float(min(r["gm_up"] for r in rows)), "max_gm_down": float(max(r["gm_down"] for r in rows)),
            "max_radius": float(max(spectral))}
