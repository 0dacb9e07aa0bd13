"""Closed-loop builders over ``control.interconnect``.

Blocks are wired *by signal name* (python-control's implicit interconnection):
the reference's ``qd`` feeds every block input called ``qd``, the plant's
``q`` every input called ``q``, and so on. Swapping a block therefore means
handing in another block with the same signal names; :func:`replace_block`
rebuilds a loop with one block exchanged.
"""
from __future__ import annotations

import control
import numpy as np

from ._validation import check_dt
from .blocks import params_checked
from .controllers import Controller, torque_saturation

__all__ = ["closed_loop", "replace_block", "loop_blocks", "check_wiring", "check_loop"]


def _dt_of(sys):
    return 0.0 if sys.dt in (0, None) else (True if sys.dt is True else float(sys.dt))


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


def check_loop(loop, *, linearize=False, inputs=False):
    """Check a closed loop before it is simulated or linearised; return it unchanged.

    :func:`closed_loop` and :func:`replace_block` run it on what they build,
    :func:`spherectl.simulate` and :func:`spherectl.analysis.linearize_loop`
    on what they are given, so a loop wired by hand with
    ``control.interconnect`` gets the same checks:

    * ``loop`` is a python-control IO system without external inputs (the
      simulators feed none: python-control would use zeros);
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


def closed_loop(plant, reference, controller, *, disturbance=None, actuator=None, dt=None, name="loop"):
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

    Returns
    -------
    control.InterconnectedSystem
        No external inputs; outputs are every block's outputs by name
        (``q``, ``qdot``, ``qd``, ``e``, ``edot``, ``S``, ``tau_cmd``,
        ``tau``, ...).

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
    blocks = loop_blocks(plant, reference, controller, disturbance=disturbance, actuator=actuator)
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
    return check_loop(params_checked(control.interconnect(blocks, inplist=[], outlist=outputs, outputs=outputs,
                                                          name=name, check_unused=False, dt=common_dt)))


def loop_blocks(plant, reference, controller, *, disturbance=None, actuator=None):
    """The flat list of blocks :func:`closed_loop` wires (reference first, plant after actuator)."""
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
    if actuator is None:
        actuator = [torque_saturation(dt=dt if dt is not True else 0)]
    elif isinstance(actuator, control.InputOutputSystem):
        actuator = [actuator]
    for arg, b in (("plant", plant), ("reference", reference), ("disturbance", disturbance)):
        if (b is not None or arg != "disturbance") and not isinstance(b, control.InputOutputSystem):
            raise TypeError(f"{arg} must be a python-control IO system (e.g. spherical_motor(), "
                            f"references.circle(...)), got {type(b).__name__}")
    blocks = [reference, *cblocks, *actuator, plant]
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


def replace_block(loop, new_block, name=None):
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
