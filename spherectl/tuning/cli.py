"""``spherectl tune``: tune presets with one budget and seed, write a gains file with provenance.

Registered in :mod:`spherectl.cli` by :func:`add_tune_command`; the handler
is stored as the parser default ``handler``. The final tuning run of the
project (after the compensator presets are merged) is one command::

    spherectl tune --preset all --budget 1000 --seed 0 --out spherectl/data/tuned_gains.json

Every preset gets the same budget, seed and training set; entries are
written ``"final"`` (they become the presets' defaults) unless
``--provisional`` is given.
"""
from __future__ import annotations

import argparse
import sys
import time

__all__ = ["add_tune_command", "run_tune"]


def _int_at_least(lo, what):
    """argparse type: an integer ``>= lo``."""
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"{what} must be >= {lo}, got {v}")
        return v
    return conv


DESCRIPTION = """Tune controller presets with one budget and seed (differential evolution on the batch
engine) and write a gains file with provenance. Every preset gets the same budget, seed and
training set; entries are written "final" (they become the presets' defaults when the file is
spherectl/data/tuned_gains.json) unless --provisional is given."""

EPILOG = """examples:
  spherectl tune --preset smc-bl --budget 200 --out gains.json
  spherectl tune --preset smc-bl,sta --budget 60 --train-scenarios 2 --horizon 2 --out quick.json --force
  spherectl tune --preset all --budget 1000 --seed 0 --out spherectl/data/tuned_gains.json --force
                                     (the project's final tuning run)

The output file is not overwritten unless --force is given.
"""


def add_tune_command(subparsers, formatter_class=argparse.RawDescriptionHelpFormatter):
    """Add the ``tune`` sub-command to an ``argparse`` sub-parser collection.

    ``formatter_class``: the help formatter of the other commands (:mod:`spherectl.cli` passes its own, which
    appends ``(default: ...)`` to every option).
    """
    t = subparsers.add_parser("tune", help="tune controller presets (equal budget) and write a gains file",
                              description=DESCRIPTION, epilog=EPILOG, formatter_class=formatter_class)
    t.add_argument("--preset", default="all",
                   help="'all' (every preset with default bounds) or comma-separated preset names")
    t.add_argument("--budget", type=_int_at_least(10, "budget"), default=1000,
                   help="candidates per preset")
    t.add_argument("--seed", type=_int_at_least(0, "seed"), default=0, help="search seed")
    t.add_argument("--out", default="tuned_gains.json", help="output gains file (.json)")
    t.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    t.add_argument("--json", action="store_true", help="print the tuned gains and objectives as JSON")
    t.add_argument("--provisional", action="store_true",
                   help="mark the result provisional (it will not become the presets' defaults)")
    t.add_argument("--note", default="", help="free text stored in the provenance")
    t.add_argument("--scheduler", default=None, help="Dask scheduler address to run the batches on")
    t.add_argument("--train", choices=("families", "circle"), default="families",
                   help="training set: 'families' (default: family_training_sets, 16 scenarios over four reference "
                        "families and the envelope's plant box) or 'circle' (the paper's circle, training_sets; "
                        "--train-scenarios, --offset-scenarios and --horizon apply to it)")
    t.add_argument("--train-scenarios", type=_int_at_least(1, "train-scenarios"), default=8,
                   help="training scenarios (fewer only for quick checks)")
    t.add_argument("--offset-scenarios", type=_int_at_least(0, "offset-scenarios"), default=4,
                   help="training scenarios that start 10 deg off the reference (0: none)")
    t.add_argument("--horizon", type=float, default=8.0,
                   help="training horizon in s (metrics from min(2, horizon/2) s)")
    t.set_defaults(handler=run_tune, parser=t)
    return t


def run_tune(args, parser):
    """Handler of ``spherectl tune`` (returns the exit status)."""
    from ..controllers import DEFAULT_GAINS
    from .scenarios import training_sets
    from .space import PRESET_BOUNDS
    from .tune import tune_presets, write_gains

    if args.preset == "all":
        presets = [p for p in DEFAULT_GAINS if p in PRESET_BOUNDS]
    else:
        presets = [p.strip() for p in args.preset.split(",") if p.strip()]
        unknown = [p for p in presets if p not in DEFAULT_GAINS]
        if unknown or not presets:
            parser.error(f"--preset: unknown preset(s) {unknown}; choose 'all' or from {list(DEFAULT_GAINS)}")
        missing = [p for p in presets if p not in PRESET_BOUNDS]
        if missing:
            parser.error(f"--preset: no default search bounds for {missing} (see spherectl.tuning.PRESET_BOUNDS)")
    if not args.horizon > 0:
        parser.error(f"--horizon must be > 0, got {args.horizon}")
    from .._paths import check_output_file

    try:
        out = check_output_file(args.out, "--out", (".json",), force=args.force)
    except ValueError as exc:
        parser.error(str(exc))
    train = None if getattr(args, "train", "families") == "families" else training_sets(
        args.train_scenarios, T=args.horizon, t_start=min(2.0, args.horizon / 2), n_offset=args.offset_scenarios)
    client = None
    if args.scheduler:
        from distributed import Client

        client = Client(args.scheduler)
    t0 = time.perf_counter()
    try:
        doc = tune_presets(presets, budget=args.budget, seed=args.seed, train=train, client=client,
                           progress=bool(getattr(sys.stderr, "isatty", lambda: False)()),
                           status="provisional" if args.provisional else "final", note=args.note)
    finally:
        if client is not None:
            client.close()
    write_gains(doc, out)
    if args.json:
        import json

        print(json.dumps({"out": str(out), "budget": args.budget, "seed": args.seed,
                          "presets": {p: {"objective": e["objective"], "gains": e["gains"],
                                          "at_bound": e["provenance"].get("at_bound") or {}}
                                      for p, e in doc["presets"].items()}}, indent=2, default=str))
        return 0
    for p, e in doc["presets"].items():
        gains = ", ".join(f"{k}={v:.4g}" for k, v in e["gains"].items())
        edge = e["provenance"].get("at_bound") or {}
        warn = ("   AT BOUND: " + ", ".join(f"{k} ({v})" for k, v in edge.items())) if edge else ""
        print(f"{p:18s} objective {e['objective']:.5g}   {gains}{warn}")
    print(f"wrote {out} ({len(presets)} presets x {args.budget} candidates, {time.perf_counter() - t0:.0f} s)")
    return 0
