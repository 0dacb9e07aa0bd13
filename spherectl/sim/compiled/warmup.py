"""``spherectl warmup``: build every preset's compiled loop steps once (for CI, Dask workers, test workers).

A compiled step is generated per loop *structure* and its machine code kept
in the cache directory (:func:`spherectl.sim.compiled.codegen.cache_dir`:
``$SPHERECTL_CACHE_DIR``, else ``$XDG_CACHE_HOME/spherectl/compiled``, else
``~/.cache/spherectl/compiled``). :func:`warmup` compiles the structures the
command line, :func:`spherectl.reproduce` and the scenario batches use: each
preset with the ideal actuator, with the coil chain (both with the noise block,
which the experiments' loops always have) and under the realistic sensing and
drive of :func:`spherectl.hardware.realistic`, and runs a few steps with the streaming metrics so their
kernels are built too. Afterwards a first simulation loads machine code
instead of compiling. Point Dask or test workers at the same directory
(``SPHERECTL_CACHE_DIR``) to share it. ``--clear`` deletes the directory
first (this is how to clear the cache).
"""
from __future__ import annotations

import os
import shutil
import time

__all__ = ["warmup", "warmup_structures", "add_warmup_command"]


def warmup_structures(presets=None):
    """The scenarios whose loop structures :func:`warmup` builds: ``(label, Case, hardware)``.

    ``hardware``: None, or ``"realistic"`` for :func:`spherectl.hardware.realistic`'s bundle.
    """
    from ...controllers.presets import PRESETS
    from ...experiments.scenario import Case

    names = PRESETS if presets is None else tuple(presets)
    unknown = [p for p in names if p not in PRESETS]
    if unknown:
        raise ValueError(f"unknown preset(s) {unknown}; choose from {', '.join(PRESETS)}")
    out = []
    for name in names:
        # one structure per actuator: the experiments' and the tuner's loops always have the noise block
        # (power 0 without noise; spherectl.experiments.scenario.build_loop); and the realistic condition
        for actuator in ("ideal", "coils"):
            out.append((f"{name} ({actuator})", Case(name, controller=name, actuator=actuator, T=0.01, t_start=0.0),
                        None))
        out.append((f"{name} (realistic)", Case(name, controller=name, T=0.01, t_start=0.0), "realistic"))
    return out


def warmup(presets=None, *, clear=False, report=print):
    """Compile (or load) the loop steps of every preset; returns ``{label: seconds}``.

    Parameters
    ----------
    presets : sequence of str, optional
        Controller presets (default: all of :data:`spherectl.controllers.presets.PRESETS`).
    clear : bool
        Delete the compiled-step cache directory first.
    report : callable or None
        Called with one line per structure.

    Examples
    --------
    >>> from spherectl.sim.compiled.warmup import warmup_structures
    >>> [label for label, _, _ in warmup_structures(["smc-bl"])]  # what warmup(["smc-bl"]) builds
    ['smc-bl (ideal)', 'smc-bl (coils)', 'smc-bl (realistic)']
    """
    import numpy as np

    from ..batch import run_batch
    from ...experiments.scenario import build_loop
    from ...hardware import realistic
    from .codegen import cache_dir

    if clear:
        d = cache_dir()
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d, exist_ok=True)
    times = {}
    for label, s, hw in warmup_structures(presets):
        t0 = time.perf_counter()
        loop = build_loop(s, hardware=realistic(s.dt) if hw == "realistic" else None)
        with np.errstate(all="ignore"):
            run_batch(loop, 5 * s.dt, n=1, progress=False)  # the step, the metric kernels
        times[label] = time.perf_counter() - t0
        if report is not None:
            report(f"{label}: {times[label]:.1f} s")
    return times


def add_warmup_command(subparsers):
    """Add the ``warmup`` sub-command to an ``argparse`` sub-parser collection."""
    import argparse

    w = subparsers.add_parser("warmup", help="compile every preset's loop steps once (CI, Dask and test workers)",
                              description=__doc__.split("\n\n")[1],
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    w.add_argument("--preset", action="append", default=None, metavar="NAME",
                   help="only this controller preset (repeatable; default: all)")
    w.add_argument("--clear", action="store_true", help="delete the compiled-step cache first")
    w.set_defaults(handler=_run_warmup)
    return w


def _run_warmup(args, parser):
    from .codegen import cache_dir

    try:
        print(f"compiled-step cache: {cache_dir()}")
        times = warmup(args.preset, clear=args.clear)
    except ValueError as exc:
        parser.error(str(exc))
    print(f"{len(times)} loop structures ready in {sum(times.values()):.1f} s")
    return 0
