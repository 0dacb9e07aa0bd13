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

import contextvars
import dataclasses

import control
import numpy as np

from ._validation import as_field, check_dt, check_field, check_name

__all__ = ["Kernel", "KernelSystem", "make_block", "signal_names", "kernel_param_fields", "param", "port", "Port",
           "ParamSpec", "resolve_key", "resolve_params", "check_one_source", "KernelLoop", "params_checked"]


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """What :func:`param` declares about a kernel field (kept in the dataclass field's metadata).

    Attributes
    ----------
    axis : bool
        Per-axis field: stored as shape ``(3,)`` (a scalar is broadcast), ``(N, 3)`` when batched.
    rule : str or None
        A rule of :func:`spherectl._validation.check_field` (``"positive"``, ``"nonnegative"``,
        ``"finite"``, ``"positive_inf"``, ``"dt"``), checked on every value the field takes.
    static : bool
        One value for a whole batch (a sample time): batches refuse per-row values.
    structural : bool
        Shapes the block (a law name, a count): neither batches nor ``params`` may change it.
    shared : str or None
        Loop-wide parameter name this field holds (``"lam"``), see :attr:`Kernel.shared`.
    table : bool
        An array of any shape (e.g. initial consequents ``(3, R)``), not a scalar.
    below : float or None
        Strict upper bound of every value (e.g. a circle's radius below the Euler singularity).
    choices : tuple or None
        Allowed values of a structural field.
    doc : str
    """

    axis: bool = False
    rule: str = None
    static: bool = False
    structural: bool = False
    shared: str = None
    choices: tuple = None
    doc: str = ""
    below: float = None
    table: bool = False


_META = "spherectl"
#: True while :meth:`Kernel.batched` / :meth:`Kernel.with_fields` build a copy (stacked values allowed).
_STACKING = contextvars.ContextVar("spherectl_stacking", default=False)


def param(*, axis=False, rule=None, default=dataclasses.MISSING, static=False, structural=False, shared=None,
          choices=None, doc="", below=None, table=False):
    """Declare a kernel field: a ``dataclasses.field`` carrying a :class:`ParamSpec`.

    The declaration is the one source of the field's validation: the kernel's
    constructor, :meth:`Kernel.batched`, :meth:`Kernel.with_fields` (python-control
    ``params``, :func:`spherectl.simulate` ``params``, batches, sweeps) all
    check values against it. Per-axis fields are coerced to shape ``(3,)``
    (``(N, 3)`` stacked over a batch), scalar fields to ``float``.

    Examples
    --------
    >>> import dataclasses, numpy as np
    >>> @dataclasses.dataclass(frozen=True)
    ... class Gain(Kernel):
    ...     k: np.ndarray = param(axis=True, rule="positive")
    ...     inputs, outputs = (port("e"),), (port("u"),)
    ...     @staticmethod
    ...     def law_output(e, k):
    ...         return k * e
    >>> Gain(2.0).k.tolist()
    [2.0, 2.0, 2.0]
    >>> Gain(-1.0)
    Traceback (most recent call last):
    ...
    ValueError: k must be > 0 (finite), got -1.0
    """
    spec = ParamSpec(bool(axis), rule, bool(static), bool(structural), shared,
                     tuple(choices) if choices is not None else None, doc, below, bool(table))
    if rule is not None and rule not in _validation_rules():
        raise ValueError(f"param rule must be one of {_validation_rules()}, got {rule!r}")
    kw = {"metadata": {_META: spec}}
    if default is not dataclasses.MISSING:
        kw["default"] = default
    return dataclasses.field(**kw)


def _validation_rules():
    from ._validation import FIELD_RULES

    return FIELD_RULES


@dataclasses.dataclass(frozen=True)
class Port:
    """A named, sized port of a kernel (see :func:`port`)."""

    name: str
    size: int = 3


def port(name, size=3):
    """Declare an input, output or state port of a kernel: ``port("S", 3)``.

    Laws bind their arguments to ports by name; an elementwise law needs ports of width 3.
    """
    return Port(check_name(name, "port name"), int(size))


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
    health(x) -> codes
        Per-row state check of the block (0: fine), against the kernel's own limits.
    health_limits() -> (qdot_max, cos_margin) or None
        The limits :meth:`health` checks, for the compiled step (None: no check).
    check_value(field, value, label), optional
        Extra constructor-equivalent checks of a new field value (the plant checks a ``ParamBatch``).
    linear_standin(block, fit=0.1) -> system or None
        Small-signal stand-in of ``block`` for linear analysis (None: linearise the block itself).
    """

    nstates = 0
    feedthrough = True
    discontinuous = False
    constraints = {}
    unbatchable = ("dt",)
    shared = {}
    derived_from = ()
    start_signals = ()
    #: Declared ports (tuples of :class:`Port`); ``nstates`` derives from ``states``.
    inputs = outputs = states = None
    #: Lazy ``"module:name"`` reference of a hand-written numba twin (:class:`spherectl.sim.compiled.Twin`).
    twin = None
    #: ``{name: per_axis}`` of values the laws may use that are computed from fields by :meth:`derive`.
    derived = {}
    #: ``{field: ParamSpec}`` of the declared fields (set per class from :func:`param`).
    declared = {}

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        decl = {}
        for base in reversed(cls.__mro__[1:]):
            decl.update(getattr(base, "declared", {}) or {})
        for name, val in list(vars(cls).items()):
            if isinstance(val, dataclasses.Field) and _META in val.metadata:
                decl[name] = val.metadata[_META]
        if not decl:
            return
        cls.declared = decl
        if "constraints" not in vars(cls):
            cls.constraints = {f: s.rule for f, s in decl.items() if s.rule is not None}
        if "unbatchable" not in vars(cls):
            cls.unbatchable = tuple(f for f, s in decl.items() if s.static or s.structural)
        if "shared" not in vars(cls):
            sh = {s.shared: f for f, s in decl.items() if s.shared}
            if sh:
                cls.shared = sh
        if "states" in vars(cls) and cls.states is not None and "nstates" not in vars(cls):
            cls.nstates = sum(p.size for p in cls.states)

    def __post_init__(self):
        """Coerce and check the declared fields (one check for constructors, batches and ``params``)."""
        decl = type(self).declared
        if not decl:
            return
        stacked = _STACKING.get()
        for f, spec in decl.items():
            v = getattr(self, f)
            label = f
            if spec.structural:
                if spec.choices is not None and v not in spec.choices:
                    raise ValueError(f"{label} must be one of {spec.choices}, got {v!r}")
                continue
            v = as_field(v, label, spec.rule, axis=spec.axis) if not spec.table else \
                (check_field(v, label, spec.rule) if spec.rule else v)
            if (not stacked and not spec.table and (spec.axis or spec.rule is not None)
                    and np.ndim(v) > (1 if spec.axis else 0)):
                # one scenario's value (stacks over a batch come through Kernel.batched)
                if spec.axis:
                    raise ValueError(f"{label} must be a scalar or have 3 entries (one per axis), got shape "
                                     f"{np.shape(v)}")
                raise TypeError(f"{label} must be a real number, got an array of shape {np.shape(v)} (stack "
                                "values over scenarios with a batch)")
            object.__setattr__(self, f, v)
            self._check_bounds(f, spec, v, label)

    # ------------------------------------------------------------ elementwise laws
    def law_function(self, kind):
        """The law of ``kind`` (``"output"``, ``"update"``, ``"deriv"``) or None (override to pick by a field)."""
        return getattr(type(self), f"law_{kind}", None)

    def ports(self):
        """``(inputs, states, outputs)``: the declared ports (override when they depend on a structural field)."""
        return tuple(self.inputs or ()), tuple(self.states or ()), tuple(self.outputs or ())

    def derive(self):
        """``{name: value}`` of the :attr:`derived` values (computed once per kernel, in NumPy)."""
        return {}

    def is_law_kernel(self):
        """Whether ``output``/``update`` come from the declared laws (then the compiled twin is generated)."""
        cls = type(self)
        if self.law_function("output") is None:
            return False
        return cls.output is Kernel.output and cls.update is Kernel.update

    def _law_values(self, law, t, x, u):
        """Arguments of ``law`` for NumPy: ports as ``(..., 3)`` slices, fields broadcastable against them."""
        import inspect

        ins, sts, _ = self.ports()
        bind = {"t": t}
        off = 0
        for p in ins:
            bind[p.name] = u[..., off:off + p.size]
            off += p.size
        off = 0
        for p in sts:
            bind[p.name] = x[..., off:off + p.size]
            off += p.size
        decl = type(self).declared
        extra = self.derive()
        out = []
        for a in inspect.signature(law).parameters:
            if a in bind:
                out.append(bind[a])
                continue
            if a in extra:
                v, axis = extra[a], self.derived.get(a, False)
            elif a in decl:
                v, axis = getattr(self, a), decl[a].axis
            else:
                raise TypeError(f"{type(self).__name__}: law argument {a!r} is neither a port, a field nor 't'")
            if not axis and np.ndim(v):
                v = np.asarray(v)[..., None]   # a scalar field stacked over a batch: (N,) -> (N, 1)
            out.append(v)
        return out

    def _run_law(self, law, t, x, u, ports):
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        res = law(*self._law_values(law, t, x, u))
        res = res if isinstance(res, tuple) else (res,)
        if len(res) != len(ports):
            raise TypeError(f"{type(self).__name__}: law returns {len(res)} value(s) for {len(ports)} port(s)")
        batch = np.broadcast_shapes(u.shape[:-1], x.shape[:-1], *(np.shape(r)[:-1] for r in res))
        res = [r if np.shape(r) == batch + (p.size,) else np.broadcast_to(r, batch + (p.size,))
               for r, p in zip(res, ports)]
        return res[0] if len(res) == 1 and isinstance(res[0], np.ndarray) and res[0].flags.writeable \
            else np.concatenate(res, -1)

    def output(self, t, x, u):
        """Outputs from ``law_output`` (kernels with a hand-written law override this)."""
        law = self.law_function("output")
        if law is None:  # pragma: no cover - abstract
            raise NotImplementedError(f"{type(self).__name__} declares neither output() nor law_output")
        return self._run_law(law, t, x, u, self.ports()[2])

    def update(self, t, x, u):
        """Next state (``law_update``, ``dt > 0``) or derivative (``law_deriv``, ``dt == 0``)."""
        sts = self.ports()[1]
        if not sts or self.law_function("output") is None:
            return np.zeros(np.shape(x))
        dt = getattr(self, "dt", 0.0)
        law = self.law_function("update" if np.any(dt) else "deriv")
        if law is None:
            raise NotImplementedError(f"{type(self).__name__} has no law_{'update' if np.any(dt) else 'deriv'} "
                                      f"for dt = {dt}")
        return self._run_law(law, t, x, u, sts)

    # ------------------------------------------------------------ parameters
    def field_names(self):
        """Names of the kernel's dataclass fields (its parameters)."""
        return [f.name for f in dataclasses.fields(self)] if dataclasses.is_dataclass(self) else []

    def check_fields(self, fields, *, where=None, batched=False):
        """Check new field values against the declarations (:func:`param`), :attr:`constraints` and :attr:`unbatchable`.

        ``where`` names the values in error messages (default the field name),
        e.g. ``"switching.K"``. Structural fields and sample times (rule
        ``"dt"``) cannot be changed at all; static fields cannot vary over a
        batch. Raises ``KeyError`` for unknown fields and ``ValueError`` for
        values that break a declaration.
        """
        names = self.field_names()
        decl = type(self).declared
        for f, v in fields.items():
            label = f"{where}.{f}" if where else f
            if f not in names:
                raise KeyError(f"{label}: {type(self).__name__} has no field {f!r}; fields: {names}")
            spec = decl.get(f)
            if spec is not None and (spec.structural or spec.rule == "dt") and not batched:
                what = "the block's sample time" if spec.rule == "dt" else "a structural field (it shapes the block)"
                raise ValueError(f"{label} is {what}: params and batches cannot change it; build the block "
                                 f"with the {f} you need")
            if batched and (f in self.unbatchable or isinstance(getattr(self, f), (str, bool))):
                raise ValueError(f"{label} cannot vary over a batch (one value for every scenario); "
                                 f"build the loop with the {f} you need")
            if spec is not None:
                as_field(v, label, spec.rule, axis=spec.axis)
                self._check_bounds(f, spec, v, label)
            else:
                rule = self.constraints.get(f)
                if rule is not None:
                    check_field(v, label, rule)
            check = getattr(self, "check_value", None)
            if check is not None:
                check(f, v, label)

    @staticmethod
    def _check_bounds(f, spec, v, label):
        if spec.below is not None:
            arr = np.asarray(v, float)
            if np.any(~(arr < spec.below)):
                raise ValueError(f"{label} must be < {spec.below:.6g}" + (f" ({spec.doc})" if spec.doc else "")
                                 + f", got {arr[~(arr < spec.below)].flat[0]!r}")

    def batched(self, **fields):
        """Copy with some fields replaced by arrays stacked over a batch axis.

        A per-axis gain of shape ``(3,)`` becomes ``(N, 3)``; a scalar field
        becomes ``(N,)``. Kernels are written so that such stacks broadcast
        against batched signals of shape ``(N, n)``. Values are checked like
        the constructors' arguments (:attr:`constraints`, :attr:`unbatchable`).
        """
        self.check_fields(fields, batched=True)
        tok = _STACKING.set(True)
        try:
            return dataclasses.replace(self, **fields)
        finally:
            _STACKING.reset(tok)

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
        tok = _STACKING.set(True)  # the kernel itself may be stacked over a batch
        try:
            return dataclasses.replace(self, **out)
        finally:
            _STACKING.reset(tok)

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

    def health(self, x, qdot_max=None, cos_margin=None):
        """Per-row failure codes of the state ``x`` (shape ``x.shape[:-1]``, int8; 0: fine).

        The engine itself flags non-finite states (code 1); kernels add their
        own limits, held as their fields (the plant: 2 ``|qdot| > qdot_max``, 3
        ``|cos beta| < cos_margin``); ``qdot_max``/``cos_margin`` given here override
        them (the deprecated engine arguments). Returns ``None`` when the kernel has nothing to check.
        """
        return None

    def health_limits(self):
        """``(qdot_max, cos_margin)`` that :meth:`health` checks (what the compiled step passes to the
        twin's check), or None for a kernel without a health check."""
        return None

    def health_detail(self, x, code):
        """Index (within this block's states) of the state at fault for a :meth:`health` code, for reports."""
        return 0

    def linear_standin(self, block, *, fit=0.1):
        """The smooth system that linear analysis puts in place of ``block`` (whose kernel this is).

        :func:`spherectl.analysis.smooth_part` calls it for every block; ``None``
        (the default) keeps the block itself. Non-smooth kernels return a smooth
        block with the same signal names: the ``sign`` switching law its ``sat``
        form, a fuzzy equivalent its fitted plane (``fit``: the half-width of the
        fitted square, as a fraction of the FIS universes).
        """
        return None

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

    The one resolver (:func:`resolve_params`) applied to this block alone:
    keys are ``"block.field"`` or bare loop-wide names of :attr:`Kernel.shared`;
    keys for other blocks are ignored here (a loop built by
    :func:`spherectl.closed_loop` checks every key against all its blocks first).

    Examples
    --------
    >>> from spherectl.controllers import sliding_surface
    >>> kern = sliding_surface(10.0).kernel
    >>> sorted(kernel_param_fields(kern, "surface", {"lam": 5.0, "switching.K": 1.0}))
    ['lam']
    """
    return resolve_params([block], [kernel], params, partial=True).get(0, {})


def _holders(kernels):
    """``{loop_parameter: [(block index, field), ...]}`` from the kernels' ``shared`` declarations."""
    out = {}
    for i, k in enumerate(kernels):
        for name, field in getattr(k, "shared", {}).items():
            out.setdefault(name, []).append((i, field))
    return out


def _linked(kernels, holders):
    """Whether the holders of one loop-wide parameter hold equal values (then they are one parameter)."""
    vals = [np.asarray(getattr(kernels[i], f), float) for i, f in holders]
    return len(vals) > 1 and all(v.shape == vals[0].shape and np.array_equal(v, vals[0]) for v in vals[1:])


def resolve_key(names, kernels, key, *, partial=False):
    """``[(block index, field), ...]`` set by one parameter key, in a loop of blocks ``names``/``kernels``.

    Keys: ``"block.field"``; a bare loop-wide name declared in :attr:`Kernel.shared`
    (``"lam"``: every holder); ``"a.f+b.g"``: several at once. A loop-wide
    name is refused where another block *derived* fields from it at
    construction (:attr:`Kernel.derived_from`). With ``partial`` (one block
    seen alone) keys of other blocks and unknown bare names are skipped
    instead of refused.

    Raises
    ------
    KeyError
        Unknown block, field or bare name (the message lists what exists).
    ValueError
        A loop-wide name that a block derived fields from.
    """
    if not isinstance(key, str) or not key:
        raise TypeError(f"params keys must be 'block.field' strings or loop-wide names, got {key!r}")
    shared = _holders(kernels)
    out = []
    for path in key.split("+"):
        path = path.strip()
        block, dot, field = path.partition(".")
        if not dot:
            if path in shared:
                derived = [names[i] for i, k in enumerate(kernels) if path in getattr(k, "derived_from", ())]
                if derived:
                    raise ValueError(f"{path!r} also set fields of block(s) {derived} at construction (e.g. a fuzzy "
                                     f"scaling derived from it), which a batch cannot re-derive; build one loop per "
                                     f"value with the constructors and batch them with spherectl.stack_loops(loops)")
                out.extend(shared[path])
                continue
            owners = [names[i] for i, k in enumerate(kernels) if path in k.field_names()]
            if partial and not owners:
                continue
            hint = f"; blocks with a field {path!r}: {owners} (use e.g. {owners[0] + '.' + path!r})" if owners else ""
            raise KeyError(f"key {path!r} must be 'block.field' or a loop-wide name "
                           f"({sorted(shared) or 'none in this loop'}){hint}")
        if block not in names:
            if partial:
                continue
            raise KeyError(f"key {path!r}: no block {block!r} in the loop; blocks: {list(names)}")
        i = list(names).index(block)
        k = kernels[i]
        if field not in k.field_names():
            raise KeyError(f"key {path!r}: block {block!r} ({type(k).__name__}) has no field {field!r}; "
                           f"fields: {k.field_names()}")
        out.append((i, field))
    return out


def check_one_source(names, kernels, targets):
    """Refuse setting only some holders of a linked loop-wide parameter (``targets``: set of (block, field))."""
    for name, holders in _holders(kernels).items():
        if not _linked(kernels, holders):
            continue
        hit = [h for h in holders if h in targets]
        if hit and len(hit) < len(holders):
            given = [f"{names[i]}.{f}" for i, f in hit]
            every = "+".join(f"{names[i]}.{f}" for i, f in holders)
            raise ValueError(f"{given} set only part of the loop-wide parameter {name!r}, which is also held by "
                             f"{[f'{names[i]}.{f}' for i, f in holders if (i, f) not in hit]}: the blocks would "
                             f"disagree. Use the key {name!r} (or {every!r}) to set it once for every holder")


def resolve_params(names, kernels, params, *, partial=False, check=True):
    """``{block index: {field: value}}`` set by an (unbatched) ``params`` mapping: the one resolver.

    Used by python-control's ``params`` (``input_output_response``,
    ``linearize``: a loop from :func:`spherectl.closed_loop` checks the whole
    dict against all its blocks before python-control hands it to them),
    :func:`spherectl.simulate`, batches and sweeps (:mod:`spherectl.sim.scenarios`).
    Keys as :func:`resolve_key`; setting one holder of a linked loop-wide
    parameter is refused; with ``check`` every value is checked against its
    field's declaration (:meth:`Kernel.check_fields`), the message naming the key.

    Examples
    --------
    >>> import spherectl as sc
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=1e-3), sc.references.circle(0.3, 4.0, dt=1e-3),
    ...                       sc.controller("smc", dt=1e-3))
    >>> names = [s.name for s in loop.syslist]
    >>> kernels = [s.kernel for s in loop.syslist]
    >>> {names[i]: sorted(f) for i, f in resolve_params(names, kernels, {"lam": 5.0}).items()}
    {'surface': ['lam'], 'equivalent': ['kd']}
    >>> resolve_params(names, kernels, {"swtching.K": 1.0})
    Traceback (most recent call last):
    ...
    KeyError: "params key 'swtching.K': no block 'swtching' in the loop; blocks: ['reference', 'error', \
'surface', 'equivalent', 'switching', 'sum', 'actuator', 'motor']"
    """
    if not params:
        return {}
    if not hasattr(params, "items"):
        raise TypeError(f"params must be a dict ('block.field' or loop-wide names to values), got "
                        f"{type(params).__name__}")
    fields, targets, keys = {}, set(), {}
    for key, v in dict(params).items():
        if isinstance(key, str) and (key == "x0" or key.startswith("x0.")):
            raise KeyError(f"params key {key!r}: initial states go in x0=, not params")
        try:
            hits = resolve_key(names, kernels, key, partial=partial)
        except KeyError as exc:
            raise KeyError(f"params key {exc.args[0][4:] if exc.args[0].startswith('key ') else exc.args[0]}") \
                from None
        for i, field in hits:
            fields.setdefault(i, {})[field] = v
            targets.add((i, field))
            keys[(i, field)] = key
    if not partial:
        check_one_source(names, kernels, targets)
    if check:
        for i, fs in fields.items():
            try:
                kernels[i].check_fields(fs, where=names[i])
            except (ValueError, TypeError, KeyError) as exc:
                given = sorted({keys[(i, f)] for f in fs})
                msg = exc.args[0] if exc.args else str(exc)
                raise type(exc)(f"params {given}: {msg}") from None
    return fields


class KernelLoop(control.InterconnectedSystem):
    """A ``control.InterconnectedSystem`` of spherectl blocks that checks python-control ``params``.

    python-control hands one flat ``params`` dict to every subsystem, each
    reading what it knows, so a misspelt key (``"swtching.K"``), a key no
    block declares (``"lamda"``) or one holder of a loop-wide gain
    (``"surface.lam"``) would be ignored without a word. This loop resolves
    the whole dict with :func:`resolve_params` (the same resolver as
    :func:`spherectl.simulate`, batches and sweeps) before python-control
    splits it. :func:`spherectl.closed_loop` returns loops of this class.
    """

    def _update_params(self, params):
        if params and params is not getattr(self, "_checked", None):
            own = self.params  # the loop's listing of its current fields (loops.loop_params): not the user's keys
            given = {k: v for k, v in params.items() if not (k in own and own[k] is v)}
            kern = [s for s in self.syslist if isinstance(s, KernelSystem)]
            others = [s for s in self.syslist if not isinstance(s, (KernelSystem, control.StateSpace))]
            resolve_params([s.name for s in kern], [s.kernel for s in kern], given, partial=bool(others))
            self._checked = params  # python-control passes the same dict at every evaluation of a run
        super()._update_params(params)


def params_checked(loop):
    """``loop`` (a ``control.InterconnectedSystem``) as a :class:`KernelLoop`, which checks ``params`` keys."""
    if isinstance(loop, control.InterconnectedSystem) and not isinstance(loop, KernelLoop):
        loop.__class__ = KernelLoop
    return loop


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
