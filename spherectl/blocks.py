"""Kernel-backed python-control blocks.

Every spherectl block is a :class:`KernelSystem`: a
``control.NonlinearIOSystem`` whose update and output functions are thin
wrappers around a *kernel*, a small frozen dataclass holding the block's
parameters and implementing its math once, vectorised over any leading batch
shape. python-control sees an ordinary nonlinear IO system (so
``interconnect``, ``linearize``, ``input_output_response`` work unchanged);
spherectl's fused and batch simulators call the same kernels directly on
whole batches (``x.shape == (N, nstates)``), with parameters stacked over
scenarios by :meth:`Kernel.batched`.

Kernel parameters are not stored in python-control's flat ``params``
namespace; ``params`` passed to python-control's simulators reach them under
spherectl's one naming (``"block.field"``, or a declared loop-wide name such
as ``"lam"``), so a controller's gain cannot silently override a plant
parameter of the same name (see :class:`KernelSystem`).
"""
from __future__ import annotations

import dataclasses

import control
import numpy as np

from ._validation import check_dt, check_field, check_name

__all__ = ["Kernel", "KernelSystem", "make_block", "signal_names", "kernel_param_fields"]


class Kernel:
    """Base class of block kernels (subclasses are frozen dataclasses).

    Attributes
    ----------
    nstates : int
        Number of states.
    feedthrough : bool
        Whether the output depends on the current input (used to order
        block evaluation in the fused simulator).
    discontinuous : bool
        True for laws such as ``sign`` that adaptive ODE solvers cannot
        integrate reliably; continuous-time loops containing them are refused.
    constraints : dict
        ``{field: rule}`` (rules of :func:`spherectl._validation.check_field`):
        what every value of a field must satisfy. Checked by :meth:`batched`
        and :meth:`with_fields`, so a batch or a ``params`` value is checked
        like the constructor's argument.
    unbatchable : tuple of str
        Fields that must be one value for the whole batch (sample time, integer
        settings): :meth:`batched` refuses per-row values.
    shared : dict
        ``{loop_parameter: field}``: the field holds a loop-wide parameter that
        other blocks may hold too (the SMC slope ``"lam"`` sits in the surface
        *and* the model equivalent). Batches and ``params`` set such a
        parameter once for every holder (see :mod:`spherectl.sim.scenarios`).
    derived_from : tuple of str
        Loop-wide parameters (of other blocks' :attr:`shared`) from which this
        kernel's fields were *derived* at construction (the fuzzy equivalents'
        ``k_d`` from ``edot_max = lam e_max``). A batch or ``params`` cannot
        re-derive them, so setting such a parameter is refused, naming the
        block (build the loops with their constructors and stack them with
        :func:`spherectl.stack_loops` instead).
    start_signals : tuple of str
        Base names of loop signals (e.g. ``("qd", "qd_dot")``) whose initial
        values, concatenated, are this block's default initial state when the
        loop has time-only sources of them (the plant starts on the reference).

    Methods
    -------
    output(t, x, u) -> y
        Outputs, arrays of shape ``(..., noutputs)``.
    update(t, x, u) -> dx
        State derivative (continuous blocks) or next state (``dt > 0``).
    update_checked(t, x, u) -> (x_next, bad)
        Sampled step that flags failing rows instead of raising.
    health(x, qdot_max, cos_margin) -> codes
        Per-row state check of the block (0: fine).
    check_value(field, value, label), optional
        Extra constructor-equivalent checks of a new field value (the plant checks a ``ParamBatch``).
    """

    nstates = 0
    feedthrough = True
    discontinuous = False
    constraints = {}
    unbatchable = ("dt",)
    shared = {}
    derived_from = ()
    start_signals = ()

    def output(self, t, x, u):  # pragma: no cover - abstract
        raise NotImplementedError

    def update(self, t, x, u):
        return np.zeros(np.shape(x))

    # ------------------------------------------------------------ parameters
    def field_names(self):
        """Names of the kernel's dataclass fields (its parameters)."""
        return [f.name for f in dataclasses.fields(self)] if dataclasses.is_dataclass(self) else []

    def check_fields(self, fields, *, where=None, batched=False):
        """Check new field values against :attr:`constraints` and :attr:`unbatchable`.

        ``where`` names the values in error messages (default the field name),
        e.g. ``"switching.K"``. Raises ``KeyError`` for unknown fields and
        ``ValueError`` for values that break a constraint.
        """
        names = self.field_names()
        for f, v in fields.items():
            label = f"{where}.{f}" if where else f
            if f not in names:
                raise KeyError(f"{label}: {type(self).__name__} has no field {f!r}; fields: {names}")
            if batched and (f in self.unbatchable or isinstance(getattr(self, f), (str, bool))):
                raise ValueError(f"{label} cannot vary over a batch (one value for every scenario); "
                                 f"build the loop with the {f} you need")
            rule = self.constraints.get(f)
            if rule is not None:
                check_field(v, label, rule)
            check = getattr(self, "check_value", None)
            if check is not None:
                check(f, v, label)

    def batched(self, **fields):
        """Copy with some fields replaced by arrays stacked over a batch axis.

        A per-axis gain of shape ``(3,)`` becomes ``(N, 3)``; a scalar field
        becomes ``(N,)``. Kernels are written so that such stacks broadcast
        against batched signals of shape ``(N, n)``. Values are checked like
        the constructors' arguments (:attr:`constraints`, :attr:`unbatchable`).
        """
        self.check_fields(fields, batched=True)
        return dataclasses.replace(self, **fields)

    def with_fields(self, where=None, **fields):
        """Copy with fields replaced by single (unbatched) values, checked like :meth:`batched`."""
        self.check_fields(fields, where=where)
        cur = {f: getattr(self, f) for f in fields}
        out = {}
        for f, v in fields.items():
            base = cur[f]
            if isinstance(base, np.ndarray):
                v = np.broadcast_to(np.asarray(v, float), base.shape).copy()
            out[f] = v
        return dataclasses.replace(self, **out)

    # ------------------------------------------------------------ simulation hooks
    def initial_state(self):
        """Default initial state, shape ``(nstates,)``."""
        return np.zeros(self.nstates)

    def start_state(self, values):
        """Initial state from the initial values of :attr:`start_signals` (in that order)."""
        return np.concatenate([np.asarray(v, float) for v in values], -1)

    #: Kernels that set ``settles = True`` implement :meth:`settled_state`.
    settles = False

    def settled_state(self, u):
        """State at rest for a constant input ``u`` (e.g. a derivative filter with zero output)."""
        raise NotImplementedError

    def health(self, x, qdot_max=np.inf, cos_margin=0.0):
        """Per-row failure codes of the state ``x`` (shape ``x.shape[:-1]``, int8; 0: fine).

        The engine itself flags non-finite states (code 1); kernels add their
        own limits (the plant: 2 ``|qdot| > qdot_max``, 3 ``|cos beta| < cos_margin``).
        Returns ``None`` when the kernel has nothing to check.
        """
        return None

    def health_detail(self, x, code):
        """Index (within this block's states) of the state at fault for a :meth:`health` code, for reports."""
        return 0

    def update_checked(self, t, x, u):
        """Sampled step ``(x_next, bad)`` that flags failing rows instead of raising.

        ``bad`` is a boolean array over the batch rows (or ``None``: no row
        failed). The default is :meth:`update` with no flags.
        """
        return self.update(t, x, u), None


class KernelSystem(control.NonlinearIOSystem):
    """A ``NonlinearIOSystem`` evaluated through a vectorised :class:`Kernel`.

    Use it like any python-control system; ``sys.kernel`` is the math.

    python-control's ``params`` (``input_output_response(..., params=...)``,
    ``linearize(..., params=...)``) reach the kernel under one naming, the
    same as batches and :func:`spherectl.simulate`: ``"block.field"`` (e.g.
    ``"switching.K"``) sets that field of the block of that name; a bare name
    that a kernel declares loop-wide in :attr:`Kernel.shared` (``"lam"``) sets
    it in every block that holds it. A bare field name that is not loop-wide
    (``"K"``) is refused: in python-control's flat namespace it would silently
    reach every block with a field of that name. Values are checked like the
    constructor's arguments.
    """

    def __init__(self, kernel, *, inputs, outputs, states=None, name=None, dt=0):
        if not isinstance(kernel, Kernel):
            raise TypeError(f"kernel must be a spherectl Kernel, got {type(kernel).__name__}")
        self.kernel = kernel
        self._pcache = (None, kernel)
        nx = kernel.nstates
        if nx == 0:
            states = None  # python-control: no update function means no states
        elif states is None:
            states = nx
        upd = (lambda t, x, u, params: self.kernel_for(params).update(t, x, u)) if nx else None
        out = lambda t, x, u, params: self.kernel_for(params).output(t, x, u)  # noqa: E731
        super().__init__(upd, out, inputs=inputs, outputs=outputs, states=states, name=name, dt=dt, params={})

    def param_fields(self, params):
        """``{field: value}`` of this block set by a python-control ``params`` dict (see the class docstring)."""
        return kernel_param_fields(self.kernel, self.name, params)

    def kernel_for(self, params):
        """The kernel with python-control ``params`` applied (cached per ``params`` dict)."""
        if not params:
            return self.kernel
        cached, kern = self._pcache
        if cached is params:
            return kern
        fields = self.param_fields(params)
        kern = self.kernel.with_fields(self.name, **fields) if fields else self.kernel
        self._pcache = (params, kern)
        return kern


def kernel_param_fields(kernel, block, params):
    """Fields of ``kernel`` (in the block called ``block``) set by a ``params`` mapping.

    Keys are ``"block.field"`` or bare loop-wide names of :attr:`Kernel.shared`;
    keys for other blocks are ignored; a bare key naming one of this kernel's
    fields but not declared loop-wide raises ``ValueError``.

    Examples
    --------
    >>> from spherectl.controllers import sliding_surface
    >>> kern = sliding_surface(10.0).kernel
    >>> sorted(kernel_param_fields(kern, "surface", {"lam": 5.0, "switching.K": 1.0}))
    ['lam']
    """
    names = kernel.field_names()
    out = {}
    for key, v in dict(params).items():
        if not isinstance(key, str):
            raise TypeError(f"params keys must be strings ('block.field' or a loop-wide name), got {key!r}")
        blk, dot, field = key.partition(".")
        if dot:
            if blk == block:
                if field not in names:
                    raise KeyError(f"params key {key!r}: block {block!r} ({type(kernel).__name__}) has no field "
                                   f"{field!r}; fields: {names}")
                out[field] = v
        elif key in kernel.shared:
            out[kernel.shared[key]] = v
        elif key in names:
            raise ValueError(f"params key {key!r} is ambiguous: name the block, e.g. {block + '.' + key!r} "
                             "(only loop-wide names such as 'lam' may be given bare)")
    return out


def signal_names(base, n=3):
    """``['base[0]', 'base[1]', ...]``: python-control's vector-signal naming."""
    return [f"{base}[{i}]" for i in range(n)]


def make_block(kernel, *, inputs, outputs, states=None, name, dt=0):
    """Build a :class:`KernelSystem` from base signal names of width 3.

    ``inputs``/``outputs`` are lists of base names (``["e", "edot"]``) or
    explicit lists of labels; base names expand to ``name[0..2]``.
    """
    def expand(names):
        out = []
        for s in names:
            s = check_name(s, "signal name")
            out.extend([s] if "[" in s else signal_names(s))
        dup = sorted({s for s in out if out.count(s) > 1})
        if dup:  # python-control would merge repeated labels into one port, and the kernel would see too few
            raise ValueError(f"block {name!r}: signal names must be distinct, {list(names)} repeats {dup}")
        return out

    return KernelSystem(kernel, inputs=expand(inputs), outputs=expand(outputs), states=states,
                        name=check_name(name), dt=check_dt(dt))
