"""Closed-loop builders over ``control.interconnect``.

Blocks are wired *by signal name* (python-control's implicit interconnection):
the reference's ``qd`` feeds every block input called ``qd``, the plant's
``q`` every input called ``q``, and so on. Swapping a block therefore means
handing in another block with the same signal names; :func:`replace_block`
rebuilds a loop with one block exchanged.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only (not imported at run time)
    from collections.abc import Sequence

import control
import numpy as np

from ._validation import check_dt, check_name
from .blocks import params_checked
from .controllers import Controller, torque_saturation

__all__ = ["closed_loop", "replace_block", "loop_blocks", "check_wiring", "check_loop", "sample_time"]


def _unspecified(dt):
    """python-control's ``dt=True`` ("discrete, period unspecified"), told apart from ``dt == 1``."""
    return dt is True or isinstance(dt, np.bool_) and bool(dt)


def _dt_of(sys):
    dt = sys.dt
    if _unspecified(dt):
        return True
    return 0.0 if dt is None or dt == 0 else float(dt)


def sample_time(sys):
    """Sample time of a python-control system in seconds: ``0.0`` when it is continuous.

    ``dt = 0`` and ``dt = None`` are continuous; python-control's ``dt=True``
    (discrete with an unspecified period, which no spherectl kernel can step)
    also gives ``0.0``. Every other value is the period: ``dt = 1.0`` is a
    loop sampled once a second, although ``1.0 == True`` in Python (a test
    ``dt in (0, None, True)`` would take it for continuous).

    Examples
    --------
    >>> import numpy as np, spherectl as sc
    >>> sample_time(sc.spherical_motor(dt=1.0)), sample_time(sc.spherical_motor(dt=np.float64(1.0)))
    (1.0, 1.0)
    >>> sample_time(sc.spherical_motor())
    0.0
    """
    dt = _dt_of(sys)
    return 0.0 if dt is True else dt


def check_wiring(blocks):
    """Check that names are unique, every input is fed and no output name is driven twice.

    Raises
    ------
    ValueError
        Naming the block and signal at fault.
    """
    names = [b.name for b in blocks]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"block names must be unique; repeated: {dup}")
    producers = {}
    for b in blocks:
        for lab in b.output_labels:
            if lab in producers:
                raise ValueError(f"signal {lab!r} is an output of both {producers[lab]!r} and {b.name!r}; "
                                 "rename one (implicit interconnection would add them)")
            producers[lab] = b.name
    for b in blocks:
        missing = [lab for lab in b.input_labels if lab not in producers]
        if missing:
            raise ValueError(f"block {b.name!r} has unconnected input(s) {missing}; no block outputs them. "
                             f"Available signals: {sorted({s.split('[')[0] for s in producers})}")


#: Which block usually produces a signal (for the hint of an unfed input).
_PRODUCERS = {"tau": "an actuator (torque_saturation() passes tau_cmd through, or actuator_chain())",
              "tau_cmd": "a controller ending in tau_cmd (spherectl.controller(...))",
              "qd": "a reference (spherectl.references.*)", "qd_dot": "a reference (spherectl.references.*)",
              "qd_ddot": "a reference (spherectl.references.*)", "d": "a disturbance (spherectl.signals.*)",
              "q": "the plant (spherical_motor())", "qdot": "the plant (spherical_motor())",
              "e": "the error block of a controller", "edot": "the error block of a controller"}


def _leaves(sys):
    """The non-interconnected blocks of ``sys`` (nested interconnections flattened)."""
    if isinstance(sys, control.InterconnectedSystem):
        return [leaf for s in sys.syslist for leaf in _leaves(s)]
    return [sys]


def _discontinuous(sys):
    return [b.name for b in _leaves(sys) if getattr(getattr(b, "kernel", None), "discontinuous", False)]


def _continuous_sign_error(rough):
    return ValueError(f"block(s) {rough} use a discontinuous law (sign) in continuous time; adaptive solvers "
                      "cannot integrate it reliably. Use a sampled-data loop (every block with dt > 0, e.g. "
                      "dt=1e-3) or a boundary-layer law ('sat'/'tanh').")


def _check_single_drivers(loop):
    """Refuse a block input that the interconnection feeds from several block outputs (python-control sums them)."""
    cmap = np.asarray(loop.connect_map)
    outs = [(sub.name, lab) for sub in loop.syslist for lab in sub.output_labels]
    ins = [(sub.name, lab) for sub in loop.syslist for lab in sub.input_labels]
    for row in np.flatnonzero(np.count_nonzero(cmap, axis=1) > 1):
        drivers = [outs[j] for j in np.flatnonzero(cmap[row])]
        blk, lab = ins[row]
        raise ValueError(f"input {lab!r} of block {blk!r} is driven by several outputs "
                         f"{[f'{b}.{s}' for b, s in drivers]}, which python-control would add; an output "
                         "may drive an input only alone: rename one of the signals (or sum them explicitly "
                         "with controllers.torque_sum)")


def check_loop(loop: control.InputOutputSystem, *, linearize: bool = False, inputs: bool = False) -> control.InputOutputSystem:
    """Check a closed loop before it is simulated or linearised; return it unchanged.

    :func:`closed_loop` and :func:`replace_block` run it on what they build,
    :func:`spherectl.simulate` and :func:`spherectl.analysis.linearize_loop`
    on what they are given, so a loop wired by hand with
    ``control.interconnect`` gets the same checks:

    * ``loop`` is a python-control IO system without external inputs (the
      simulators feed none: python-control would use zeros);
    * no block input is driven by two outputs (python-control would silently
      add them: two blocks that output ``tau_sw``);
    * every input of every block is driven by some block's output (python-control
      leaves an unconnected input at zero with only a generic "Unused input(s)"
      warning: a loop without an actuator block simulates with zero torque);
    * a continuous-time loop has no discontinuous law (``sign``): adaptive
      solvers stall on it (minutes per simulated second) or return a wrong
      trajectory; with ``linearize=True`` such a law is refused at any ``dt``
      (it has no linearisation).

    Parameters
    ----------
    loop : control.InputOutputSystem
        Usually a ``control.InterconnectedSystem``.
    linearize : bool
        Also refuse discontinuous laws in sampled loops.
    inputs : bool
        Allow external inputs (:func:`spherectl.simulate` feeds them from
        ``U``); a block input is then fed if a block output or an external
        input drives it.

    Returns
    -------
    loop

    Raises
    ------
    TypeError
        If ``loop`` is not a python-control IO system.
    ValueError
        Naming the block and signal at fault and what to add or change.

    Examples
    --------
    >>> import control, spherectl as sc
    >>> dt = 1e-3
    >>> ctrl = sc.controller("smc-bl", dt=dt)
    >>> blocks = [sc.references.circle(0.3, 4.0, dt=dt), *ctrl.blocks, sc.spherical_motor(dt=dt)]
    >>> raw = control.interconnect(blocks, inplist=[], outlist=["q[0]"], dt=dt, check_unused=False)
    >>> check_loop(raw)
    Traceback (most recent call last):
    ...
    ValueError: block 'motor' has input(s) ['tau[0]', 'tau[1]', 'tau[2]'] that no block drives (python-control would hold them at zero); add a block with output 'tau': an actuator (torque_saturation() passes tau_cmd through, or actuator_chain())
    """
    if not isinstance(loop, control.InputOutputSystem):
        raise TypeError(f"loop must be a python-control IO system (e.g. from spherectl.closed_loop), "
                        f"got {type(loop).__name__}")
    if loop.ninputs and not inputs:
        raise ValueError(f"loop has external input(s) {loop.input_labels[:6]}{'...' if loop.ninputs > 6 else ''}; "
                         "a closed loop must generate every signal itself (build it with inplist=[], and add "
                         "a block that outputs these signals)")
    if isinstance(loop, control.InterconnectedSystem):
        _check_single_drivers(loop)
        fed = np.asarray(loop.connect_map).any(axis=1)
        if inputs and loop.ninputs:
            fed = fed | np.asarray(loop.input_map).any(axis=1)
        start = 0
        for sub in loop.syslist:
            idx = np.flatnonzero(~fed[start:start + sub.ninputs])
            start += sub.ninputs
            if idx.size:
                labels = [sub.input_labels[i] for i in idx]
                base = labels[0].split("[")[0]
                hint = _PRODUCERS.get(base, "the block that produces it")
                raise ValueError(f"block {sub.name!r} has input(s) {labels} that no block drives (python-control "
                                 f"would hold them at zero); add a block with output {base!r}: {hint}")
    rough = _discontinuous(loop)
    if rough and linearize:
        raise ValueError(f"block(s) {rough} use a discontinuous law (sign), which has no linearisation; linearise "
                         "a boundary-layer version instead (controller('smc-bl') or law='sat'/'tanh')")
    if rough and not _dt_of(loop):
        raise _continuous_sign_error(rough)
    return loop


def _check_dt(blocks, dt):
    dts = {b.name: _dt_of(b) for b in blocks}
    concrete = {v for v in dts.values() if v is not True}
    if dt is not None:
        concrete.add(check_dt(dt))
    if len(concrete) > 1:
        raise ValueError(f"all blocks must share one sample time (dt); got {dts}"
                         + (f" and dt={dt}" if dt is not None else "")
                         + ". Build every block with the same dt=...")
    return concrete.pop() if concrete else 0.0


def closed_loop(plant: control.InputOutputSystem, reference: control.InputOutputSystem, controller: Controller | Sequence[control.InputOutputSystem], *,
                disturbance: control.InputOutputSystem | None = None, actuator: control.InputOutputSystem | Sequence[control.InputOutputSystem] | None = None,
                dt: float | None = None, name: str = "loop", sensor: control.InputOutputSystem | None = None,
                estimator: control.InputOutputSystem | None = None, delay: control.InputOutputSystem | None = None,
                drive: control.InputOutputSystem | None = None) -> control.InterconnectedSystem:
    """Interconnect reference, controller, actuator, plant (and disturbance) into one system.

    Parameters
    ----------
    plant : control.NonlinearIOSystem
        Usually :func:`spherectl.spherical_motor` (inputs ``tau`` (+ ``d``),
        outputs ``q``, ``qdot``).
    reference : control.NonlinearIOSystem
        Outputs ``qd``, ``qd_dot``, ``qd_ddot`` (see :mod:`spherectl.references`).
    controller : Controller or sequence of blocks
        Ends in ``tau_cmd``.
    disturbance : control.NonlinearIOSystem, optional
        Outputs ``d`` (needs ``spherical_motor(disturbance=True)``).
    actuator : block or sequence of blocks, optional
        From ``tau_cmd`` to ``tau``; default an ideal pass-through
        (:func:`~spherectl.controllers.torque_saturation` with no limit).
    dt : float, optional
        Expected common sample time; mismatches are refused.
    name : str
        Name of the interconnected system.
    sensor : block, optional
        Orientation sensor (:func:`spherectl.hardware.sensor`), ``q -> q_meas``.
        The controller's blocks then read ``q_meas`` where they read ``q``.
    estimator : block, optional
        Velocity estimator (:func:`spherectl.hardware.velocity_estimator`),
        ``q_meas -> qdot_est`` (fed by ``q`` when there is no sensor). The
        controller's blocks then read ``qdot_est`` where they read ``qdot``
        (so ``edot`` and the FIS input are estimated).
    delay : block, optional
        Transport delay (:func:`spherectl.hardware.transport_delay`),
        ``tau_cmd -> tau_delayed``; the actuator (or drive) reads the delayed command.
    drive : block, optional
        Coil drive (:func:`spherectl.hardware.coil_drive`) in place of the
        actuator (give one or the other): command, measured and true
        orientation, true rate in; ``tau``, coil currents ``i``, voltages ``v``,
        ``v_sat`` out. Without a sensor an ideal one (``q_meas = q``) feeds its
        commutation.

    Each of the four is optional; without them the loop is exactly the ideal
    one. Blocks given as ``actuator`` keep reading the true ``q`` (an
    allocator there commutates on the truth; the drive commutates on ``q_meas``). The plant's ``q``, ``qdot`` stay the true state (tracking metrics on
    ``qd - q``); the controller's ``e``, ``edot`` are then the *measured* errors.

    Returns
    -------
    control.InterconnectedSystem
        No external inputs; outputs are every block's outputs by name
        (``q``, ``qdot``, ``qd``, ``e``, ``edot``, ``S``, ``tau_cmd``,
        ``tau``, ...).

    Warns
    -----
    EnvelopeWarning
        When the reference leaves the design envelope of a
        :class:`~spherectl.Controller` (:meth:`Envelope.check_reference
        <spherectl.Envelope.check_reference>` says by how much).

    Raises
    ------
    ValueError
        On mismatched sample times, unconnected inputs, duplicate outputs, or
        a discontinuous law (``sign``) in a continuous-time loop (adaptive ODE
        solvers take minutes per simulated second there and can return a
        wrong trajectory while reporting success): build it with ``dt > 0``.

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("proposed", dt=dt))
    >>> "S[0]" in loop.output_labels and "tau[2]" in loop.output_labels
    True
    """
    check_name(name, "name")
    blocks = loop_blocks(plant, reference, controller, disturbance=disturbance, actuator=actuator, sensor=sensor,
                         estimator=estimator, delay=delay, drive=drive)
    env = getattr(controller, "envelope", None)
    if env is not None and hasattr(getattr(reference, "kernel", None), "evaluate"):
        env.warn_if_outside(reference, what=f"reference of this {getattr(controller, 'name', 'controller')!r} loop")  # EnvelopeWarning
    return _wire(blocks, name, dt)


def _wire(blocks, name, dt=None):
    """Check sample times, continuous-time discontinuities and wiring, then interconnect by name."""
    common_dt = _check_dt(blocks, dt)
    if not common_dt:
        rough = [n for b in blocks for n in _discontinuous(b)]
        if rough:  # before interconnecting (check_loop says the same on the result)
            raise _continuous_sign_error(rough)
    check_wiring(blocks)
    outputs = [lab for b in blocks for lab in b.output_labels]
    loop = check_loop(params_checked(control.interconnect(blocks, inplist=[], outlist=outputs, outputs=outputs,
                                                          name=name, check_unused=False, dt=common_dt)))
    loop.params = loop_params(blocks)
    return loop


def loop_params(blocks):
    """Read-only listing of a loop's numeric kernel fields under python-control's ``params`` names.

    ``"block.field"`` (e.g. ``"switching.K"``, ``"surface.lam"``; static and structural fields such as
    ``dt`` are left out). :func:`closed_loop` sets it as the loop's ``params``, so ``loop.params`` shows
    the gains; python-control passes it back to each block on every run, which sets each field to the
    value it already has (block by block: a loop-wide name such as ``"lam"`` is not listed, since its
    holders may hold derived values, e.g. computed torque's ``kd``). Change a gain with ``params=`` of a
    call (or build a new loop), not by editing this mapping (it is read-only).

    Examples
    --------
    >>> import spherectl as sc
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=1e-3), sc.references.circle(0.35, 4.0, dt=1e-3),
    ...                       sc.controller("smc-bl", dt=1e-3, K=0.01))
    >>> float(loop.params["switching.K"][0]), "surface.lam" in loop.params
    (0.01, True)
    """
    import numbers
    import types

    out = {}
    for b in blocks:
        k = getattr(b, "kernel", None)
        if k is None:
            continue
        fixed = set(getattr(k, "unbatchable", ()))  # static / structural fields (dt, substeps, sizes): no gains
        for f in k.field_names():
            v = getattr(k, f, None)
            if f in fixed or isinstance(v, (bool, np.bool_)) or v is None:
                continue
            if isinstance(v, numbers.Real):
                pass
            elif isinstance(v, np.ndarray) and v.dtype.kind in "fiu":
                v = v.copy()
                v.setflags(write=False)
            else:
                continue
            out[f"{b.name}.{f}"] = v
    return types.MappingProxyType(out)


def _base(block, which, k=0):
    labels = block.input_labels if which == "in" else block.output_labels
    bases = list(dict.fromkeys(lab.split("[")[0] for lab in labels))
    return bases[k] if len(bases) > k else None


def _hardware_blocks(cblocks, actuator, dt, *, sensor, estimator, delay, drive):
    """Relabel the controller/actuator for the hardware blocks; the blocks in wiring order (before, after)."""
    from .hardware.bundle import measured_block

    for arg, b in (("sensor", sensor), ("estimator", estimator), ("delay", delay), ("drive", drive)):
        if b is not None and not isinstance(b, control.InputOutputSystem):
            raise TypeError(f"{arg} must be a python-control IO system (see spherectl.hardware.{arg if arg != 'drive' else 'coil_drive'}), "
                            f"got {type(b).__name__}")
    if drive is not None and actuator is not None:
        raise ValueError("give either actuator=... or drive=... (the coil drive is the actuator), not both")
    ctrl_map = {}
    before = []
    q_meas = None
    if sensor is not None:
        q_meas = _base(sensor, "out")
        ctrl_map["q"] = q_meas
        before.append(sensor)
    if estimator is not None:
        est_in = _base(estimator, "in")
        estimator = measured_block(estimator, {est_in: q_meas or "q"})
        ctrl_map["qdot"] = _base(estimator, "out")
        before.append(estimator)
    cblocks = [measured_block(b, ctrl_map) for b in cblocks] if ctrl_map else cblocks
    after = []
    act_map = {}
    if delay is not None:
        act_map[_base(delay, "in")] = _base(delay, "out")
        after.append(delay)
    if drive is not None:
        act = [measured_block(drive, act_map)]
        if q_meas is None:  # an ideal sensor feeds the drive's commutation
            from .hardware.sensor import sensor as make_sensor

            meas = _base(drive, "in", 1)
            before.insert(0, make_sensor(dt=dt if dt else _dt_of(drive), outputs=meas))
    else:
        act = [measured_block(b, act_map) for b in actuator] if act_map else actuator
    return before, cblocks, after + act


def loop_blocks(plant, reference, controller, *, disturbance=None, actuator=None, sensor=None, estimator=None,
                delay=None, drive=None):
    """The flat list of blocks :func:`closed_loop` wires (reference first, plant after actuator).

    With hardware blocks: reference, sensor, estimator, controller, delay,
    actuator or drive, plant (see :func:`closed_loop`).
    """
    if isinstance(controller, Controller):
        cblocks = list(controller.blocks)
        dt = controller.dt
    elif isinstance(controller, (list, tuple)):
        cblocks = list(controller)
        dt = _dt_of(cblocks[0]) if cblocks else 0.0
    elif isinstance(controller, control.InputOutputSystem):
        cblocks = [controller]
        dt = _dt_of(controller)
    else:
        raise TypeError(f"controller must be a Controller, an IO system or a list of them, got {type(controller).__name__}")
    hardware = any(b is not None for b in (sensor, estimator, delay, drive))
    if hardware and drive is not None and actuator is not None:
        raise ValueError("give either actuator=... or drive=... (the coil drive is the actuator), not both")
    if actuator is None and drive is None:
        actuator = [torque_saturation(dt=dt if dt is not True else 0)]
    elif isinstance(actuator, control.InputOutputSystem):
        actuator = [actuator]
    before = []
    if hardware:
        before, cblocks, actuator = _hardware_blocks(cblocks, actuator, dt, sensor=sensor, estimator=estimator,
                                                     delay=delay, drive=drive)
    for arg, b in (("plant", plant), ("reference", reference), ("disturbance", disturbance)):
        if (b is not None or arg != "disturbance") and not isinstance(b, control.InputOutputSystem):
            raise TypeError(f"{arg} must be a python-control IO system (e.g. spherical_motor(), "
                            f"references.circle(...)), got {type(b).__name__}")
    blocks = [reference, *before, *cblocks, *actuator, plant]
    has_d = any(lab.startswith("d[") for lab in plant.input_labels)
    if disturbance is not None:
        if not has_d:
            raise ValueError("a disturbance was given but the plant has no 'd' input: build it with "
                             "spherical_motor(disturbance=True)")
        blocks.append(disturbance)
    elif has_d:
        raise ValueError("the plant has a 'd' input but no disturbance block was given (pass disturbance=...)")
    for b in blocks:
        if not isinstance(b, control.InputOutputSystem):
            raise TypeError(f"every block must be a python-control IO system, got {type(b).__name__}")
    return blocks


def replace_block(loop: control.InterconnectedSystem, new_block: control.InputOutputSystem, name: str | None = None) -> control.InterconnectedSystem:
    """Rebuild ``loop`` with block ``name`` (default ``new_block.name``) replaced.

    Every other block is reused unchanged; signals keep their names.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop from :func:`closed_loop` or ``control.interconnect``.
    new_block : control.NonlinearIOSystem
        The replacement; it must use the signal names of the block it replaces.
    name : str, optional
        Name of the block to replace (default ``new_block.name``).

    Returns
    -------
    control.InterconnectedSystem
        A new loop with the same name; ``loop`` is unchanged.

    Raises
    ------
    KeyError
        If the loop has no block called ``name``.

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.35, 4.0, dt=dt),
    ...                       sc.controller("smc-bl", dt=dt))
    >>> fuzzy = sc.controllers.fuzzy_equivalent(dt=dt)          # same name "equivalent", output tau_eq
    >>> loop2 = sc.replace_block(loop, fuzzy)
    >>> [type(s.kernel).__name__ for s in loop2.syslist if s.name == "equivalent"]
    ['FuzzyEquivalentKernel']
    """
    if not isinstance(loop, control.InterconnectedSystem):
        raise TypeError(f"loop must be an interconnected loop (closed_loop or control.interconnect), "
                        f"got {type(loop).__name__}")
    if not isinstance(new_block, control.InputOutputSystem):
        raise TypeError(f"new_block must be a python-control IO system, got {type(new_block).__name__}")
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name must be a block name (str), got {type(name).__name__}")
    target = name or new_block.name
    names = [s.name for s in loop.syslist]
    if target not in names:
        raise KeyError(f"no block named {target!r} in the loop; blocks are {names}")
    blocks = [new_block if s.name == target else s for s in loop.syslist]
    return _wire(blocks, loop.name)
