"""Scenario sets and parameters: one naming for batches, ``simulate(params=...)`` and python-control ``params``.

A *scenario set* maps keys to values stacked over scenarios (leading axis ``N``).
Keys, everywhere (batches, sweeps, studies, ``simulate(params=...)``,
python-control's ``params``):

* ``"block.field"``: a field of one block's kernel, e.g. ``"switching.K"``,
  ``"switching.phi"``, ``"disturbance.seed"``, ``"reference.radius"``,
  ``"motor.params"`` (a :class:`~spherectl.motor.params.ParamBatch` or a list of
  :class:`~spherectl.MotorParams` in batches); a per-axis field given as
  ``(N,)`` is broadcast to ``(N, 3)``;
* a bare *loop-wide* name that kernels declare in :attr:`Kernel.shared
  <spherectl.blocks.Kernel.shared>`: ``"lam"`` sets the sliding-surface slope in
  every block that holds it (the surface's ``lam`` and the SMC model
  equivalent's ``kd``), so the SMC stays consistent;
* ``"a.f+b.g"``: several fields set together;
* in batches, ``"x0"`` (``(N, nx)``) or ``"x0.<block>"`` (``(N, nstates)``):
  initial states.

One source of truth: when the holders of a loop-wide parameter agree in the
loop (as in every preset), setting only some of them (``"surface.lam"`` alone)
is refused with a message; name the loop-wide parameter or every holder.
Values are checked like the constructors' arguments
(:meth:`~spherectl.blocks.Kernel.batched`): a negative ``K``, ``lam <= 0``, a
``ParamBatch`` with ``Ia < 0``, a per-row ``motor.dt`` are refused with a
``ValueError`` naming the key.
"""
from __future__ import annotations

import numbers

import numpy as np

from ..blocks import check_one_source, resolve_key as _resolve_key, resolve_params
from ..motor.params import MotorParams, ParamBatch

__all__ = ["normalise_scenarios", "scenario_count", "take_scenarios", "resolve_key", "batched_kernels",
           "param_kernels", "is_state_key"]


def _is_param_list(v):
    return isinstance(v, (list, tuple)) and v and all(isinstance(p, MotorParams) for p in v)


def is_state_key(key):
    """Whether a scenario key sets initial states (``"x0"``, ``"x0.<block>"``)."""
    return key == "x0" or key.startswith("x0.")


def normalise_scenarios(scenarios):
    """Scenario set as ``{key: ndarray or ParamBatch}`` (lists of MotorParams stacked); keys checked for type."""
    if scenarios is None:
        return {}
    if not hasattr(scenarios, "items"):
        raise TypeError(f"scenarios must be a dict of 'block.field' keys to stacked values, got {type(scenarios).__name__}")
    out = {}
    for key, v in dict(scenarios).items():
        if not isinstance(key, str) or not key:
            raise TypeError(f"scenario keys must be 'block.field' strings, got {key!r}")
        if _is_param_list(v):
            v = MotorParams.stack(v)
        elif not isinstance(v, ParamBatch):
            v = np.asarray(v)
            if v.dtype.kind not in "biuf":
                raise TypeError(f"scenario {key!r}: values must be real numbers, got dtype {v.dtype}")
        out[key] = v
    return out


def _length(v):
    return len(v.Ia) if isinstance(v, ParamBatch) else (v.shape[0] if np.ndim(v) else None)


def _check_n(n):
    if n is None:
        return None
    if isinstance(n, bool) or not isinstance(n, (numbers.Integral, np.integer)):
        raise TypeError(f"n must be a positive integer (number of scenarios), got {n!r}")
    if n < 1:
        raise ValueError(f"n must be a positive integer (number of scenarios), got {n}")
    return int(n)


def scenario_count(scenarios, n=None):
    """Number of scenarios ``N`` of a scenario set (all values must agree; ``n`` when the set is empty)."""
    n = _check_n(n)
    lens = {k: _length(v) for k, v in normalise_scenarios(scenarios).items()}
    bad = [k for k, v in lens.items() if v is None]
    if bad:
        raise ValueError(f"scenario values must be stacked over scenarios (leading axis N); {bad} are scalars")
    vals = set(lens.values())
    if n is not None:
        vals.add(n)
    if len(vals) > 1:
        raise ValueError(f"scenario values have different lengths: {lens}" + (f" and n={n}" if n is not None else ""))
    if not vals:
        raise ValueError("give scenario values or n")
    N = vals.pop()
    if N < 1:
        raise ValueError("scenario values are empty (N = 0): give at least one scenario")
    return N


def take_scenarios(scenarios, idx):
    """The scenario set restricted to the scenario indices ``idx`` (keeps the batch axis)."""
    idx = np.asarray(idx, np.int64)
    out = {}
    for k, v in normalise_scenarios(scenarios).items():
        out[k] = ParamBatch(*(np.asarray(f)[idx] for f in v)) if isinstance(v, ParamBatch) else v[idx]
    return out


# ---------------------------------------------------------------- key resolution

def resolve_key(fl, key):
    """``[(block index, field), ...]`` set by one key (see the module docstring; :func:`spherectl.blocks.resolve_key`).

    Examples
    --------
    >>> import spherectl as sc
    >>> dt = 1e-3
    >>> loop = sc.closed_loop(sc.spherical_motor(dt=dt), sc.references.circle(0.3, 4.0, dt=dt),
    ...                       sc.controller("smc", dt=dt))
    >>> fl = sc.sim.FusedLoop(loop)
    >>> [(fl.names[i], f) for i, f in resolve_key(fl, "lam")]       # one parameter, two holders
    [('surface', 'lam'), ('equivalent', 'kd')]
    >>> [(fl.names[i], f) for i, f in resolve_key(fl, "switching.K")]
    [('switching', 'K')]
    """
    return _resolve_key(list(fl.names), list(fl.kernels), key)


def _check_one_source(fl, targets):
    check_one_source(list(fl.names), list(fl.kernels), targets)


def _fit_field(kernel, field, value, n, key):
    """Shape ``value`` (stacked over ``n`` scenarios) like ``(n,) + shape(kernel.field)``."""
    if isinstance(value, ParamBatch):
        return value
    base = getattr(kernel, field)
    if isinstance(base, (MotorParams, ParamBatch)):
        raise TypeError(f"{key}: field {field!r} holds MotorParams: pass a ParamBatch or a list of MotorParams")
    target = (n,) + np.shape(base)
    v = np.asarray(value)
    if v.shape == target:
        return v
    if v.ndim < len(target):
        v = v.reshape(v.shape + (1,) * (len(target) - v.ndim))
    try:
        return np.ascontiguousarray(np.broadcast_to(v, target))
    except ValueError:
        raise ValueError(f"scenario {key!r}: values of shape {np.shape(value)} do not fit {field!r} of shape "
                         f"{np.shape(base)} stacked over {n} scenarios") from None


def batched_kernels(fused_or_loop, scenarios, n=None):
    """``{block_name: batched kernel}`` for a scenario set (``x0`` keys are ignored).

    Raises ``KeyError`` for unknown blocks/fields, ``ValueError`` for values
    the constructors would refuse, or for setting one holder of a loop-wide
    parameter only.
    """
    from .fused import FusedLoop

    fl = fused_or_loop if isinstance(fused_or_loop, FusedLoop) else FusedLoop(fused_or_loop)
    scen = normalise_scenarios(scenarios)
    n = scenario_count(scen, n)
    fields, targets = {}, set()
    for key, v in scen.items():
        if is_state_key(key):
            continue
        for i, field in resolve_key(fl, key):
            k = fl.kernels[i]
            fields.setdefault(i, {})[field] = (_fit_field(k, field, v, n, key), key)
            targets.add((i, field))
    _check_one_source(fl, targets)
    out = {}
    for i, fs in fields.items():
        k = fl.kernels[i]
        for field, (v, key) in fs.items():
            _check_batched(k, field, v, fl.names[i], key)
        out[fl.names[i]] = k.batched(**{f: v for f, (v, _) in fs.items()})
    return out


def _check_batched(kernel, field, value, block, key):
    """Constructor-equivalent checks of one batched field, naming the key in the message."""
    try:
        kernel.check_fields({field: value}, where=block, batched=True)
    except (ValueError, TypeError) as exc:
        via = "" if key == f"{block}.{field}" else f" (set by key {key!r})"
        raise type(exc)(f"scenario {exc}{via}") from None


def param_kernels(fl, params):
    """``{block_name: kernel}`` with the (unbatched) ``params`` of :func:`spherectl.simulate` applied.

    Same keys as scenario sets (without the batch axis), resolved and checked
    by :func:`spherectl.blocks.resolve_params`, the resolver python-control's
    ``params`` go through too; every key must set something in the loop.
    """
    fields = resolve_params(list(fl.names), list(fl.kernels), params)
    return {fl.names[i]: fl.kernels[i].with_fields(fl.names[i], **fs) for i, fs in fields.items()}
