"""The ``spherectl`` command line: reproduce the paper, simulate a loop, inspect a FIS, tune presets.

Output paths follow one policy in every command, checked before any work
starts (a violation is a usage error, exit code 2):

* a file named by an option (``simulate --csv/--plot``, ``fis plot/export
  --out``, ``tune --out``) must have the option's suffix, lie in an existing
  writable folder, and is not overwritten unless ``--force`` is given;
* an output folder (``reproduce --out``) is created if its parent folder
  exists (a missing parent is refused, nothing is created elsewhere) and is
  reused if it exists.

The paths printed are the paths written. ``python -m spherectl`` runs the same
command.
"""
from __future__ import annotations

import argparse
import sys

from .tuning.cli import add_tune_command

EPILOG = """examples:
  spherectl reproduce --out results
  spherectl simulate --controller proposed --noise 0.4 --uncertainty 0.3 --duration 8 --plot run.png --csv run.csv
  spherectl fis show
  spherectl tune --preset smc-bl --budget 200 --out gains.json
  spherectl COMMAND --help     (options and defaults of one command)

Output files are never overwritten without --force; a missing parent folder is a usage error.
"""

REPRODUCE_EPILOG = """examples:
  spherectl reproduce --out results
  spherectl reproduce --out /tmp/smoke --quick
  spherectl reproduce --out results --jobs 1 --no-tuned
  spherectl reproduce --out results --json     (the claims and their verdicts as JSON on stdout)
"""

SIMULATE_EPILOG = """examples:
  spherectl simulate --controller proposed --radius 20 --period 4 --noise 0.4 --uncertainty 0.3 \\
                     --duration 8 --plot run.png --csv run.csv
  spherectl simulate --controller smc --dt 0.001 --duration 2 --csv smc.csv --force
  spherectl simulate --controller smc-bl --gain lam=30 --gain K=0.01 --json

The CSV has one row per sample; its header names each column with its SI unit,
e.g. "t (s)", "q[0] (rad)", "tau[2] (N m)"; values have 7 significant digits.
"""

FIS_EPILOG = """examples:
  spherectl fis show
  spherectl fis show --table2
  spherectl fis plot --out fis.png
  spherectl fis export --out paper.fis [--force]
"""

#: Figure formats accepted by ``--plot`` / ``fis plot --out``.
FIGURE_FORMATS = (".png", ".svg", ".pdf")

#: SI unit of each signal base name written to the CSV header.
SIGNAL_UNITS = {
    "t": "s", "q": "rad", "qd": "rad", "e": "rad", "qdot": "rad/s", "qd_dot": "rad/s", "edot": "rad/s",
    "S": "rad/s", "qd_ddot": "rad/s^2", "tau": "N m", "tau_cmd": "N m", "tau_eq": "N m", "tau_sw": "N m",
    "d": "N m", "i": "A",
}

CSV_FORMAT = "%.7g"

#: Unit of each printed scenario metric (``spherectl simulate``), by name.
METRIC_UNITS = {"energy": "N^2 m^2 s", "chatter_tv": "N m/s", "chatter_hf": "(fraction of power above 20 Hz)",
                "max_tau": "N m", "rms_tau_eq": "N m", "rms_tau_ideal": "N m", "rms_tau_diff": "N m"}


def metric_unit(name):
    """Unit of a printed metric: from :data:`METRIC_UNITS`, else from its name (``*_deg``: deg, ``*_s``: s)."""
    if name in METRIC_UNITS:
        return METRIC_UNITS[name]
    if name.endswith("_deg"):
        return "deg"
    if name.endswith("_s") or name.startswith("t_"):
        return "s"
    if name.startswith("tau") or "_tau" in name:
        return "N m"
    return ""


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Shows each option's default (when it has a value) and keeps the examples' line breaks."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "%(default)" in text or not action.option_strings:
            return text
        if action.default is None or action.default is False or action.default == [] \
                or action.default is argparse.SUPPRESS or action.default is True or action.default == "":
            return text
        return f"{text} (default: %(default)s)"


def _positive(kind=float):
    def conv(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not v > 0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
        return v
    return conv


def _nonneg(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return v


def _version():
    import control

    from ._version import __version__

    return f"spherectl {__version__} (python-control {control.__version__}, Python {sys.version.split()[0]})"


def build_parser():
    """The ``argparse`` parser of the ``spherectl`` command (subcommands reproduce, simulate, fis)."""
    from .controllers.presets import PRESETS

    p = argparse.ArgumentParser(prog="spherectl", description="Spherical-motor modelling and robust / fuzzy control.",
                                epilog=EPILOG, formatter_class=_Formatter)
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = sub.add_parser("reproduce", help="run the paper's experiments: figures, results.csv, report.md",
                       description="Run the paper's experiments and write figures (PNG, SVG), results.csv\n"
                                   "and report.md into a folder.",
                       epilog=REPRODUCE_EPILOG, formatter_class=_Formatter)
    r.add_argument("--out", default="results",
                   help="output folder (created if its parent folder exists; an existing folder is reused)")
    r.add_argument("--quick", action="store_true", help="short horizons (smoke test; numbers are not the published ones)")
    r.add_argument("--no-actuator", action="store_true", help="skip the coil-current experiment")
    t = r.add_mutually_exclusive_group()
    t.add_argument("--tuned", dest="tuned", action="store_const", const=True, default=True,
                   help="run the tuned comparison of every preset (the default: the complete job)")
    t.add_argument("--no-tuned", dest="tuned", action="store_const", const=False,
                   help="skip the tuned comparison (on the NumPy engine it is about two thirds of the time)")
    h = r.add_mutually_exclusive_group()
    h.add_argument("--realistic", dest="realistic", action="store_const", const=True, default="auto",
                   help="run every preset again under realistic sensing and coil drive (default: with numba and "
                        "without --quick; on NumPy the coil drive costs milliseconds per step)")
    h.add_argument("--no-realistic", dest="realistic", action="store_const", const=False,
                   help="skip the realistic condition")
    r.add_argument("--jobs", type=_jobs, default="auto",
                   help="worker processes ('auto': one per CPU; 1: everything in this process); "
                        "the numbers do not depend on it")
    r.add_argument("--json", action="store_true", help="print the claims, verdicts and files written as JSON")
    r.set_defaults(parser=r)

    s = sub.add_parser("simulate", help="simulate one closed loop on the circle reference",
                       description="Simulate one closed loop (sampled data) with the shaft tip on a circle,\n"
                                   "print its metrics, optionally write a figure and the time series.",
                       epilog=SIMULATE_EPILOG, formatter_class=_Formatter)
    s.add_argument("--controller", default="proposed", choices=PRESETS, metavar="NAME",
                   help="controller preset, one of: " + ", ".join(PRESETS))
    s.add_argument("--radius", type=_positive(), default=20.0, help="circle radius (deg)")
    s.add_argument("--period", type=_positive(), default=4.0, help="circle period (s)")
    s.add_argument("--noise", type=_nonneg, default=0.0,
                   help="noise power as a fraction of the ideal input torque power (paper: 0.4)")
    s.add_argument("--uncertainty", type=float, default=0.0, help="relative plant inertia error (e.g. 0.3)")
    s.add_argument("--seed", type=int, default=1, help="noise seed")
    s.add_argument("--dt", type=_positive(), default=1e-3, help="sample time (s)")
    s.add_argument("--duration", type=_positive(), default=8.0, help="simulated time (s)")
    s.add_argument("--T", dest="duration", type=_positive(), help=argparse.SUPPRESS)  # 0.2 spelling, kept
    s.add_argument("--t-start", type=_nonneg, default=None, help="metrics from this time on (s); default duration/2")
    s.add_argument("--gain", action="append", default=[], metavar="NAME=VALUE",
                   help="override a preset gain, e.g. --gain lam=30 (repeatable)")
    s.add_argument("--plot", metavar="FILE", help="write the tracking figure (" + ", ".join(FIGURE_FORMATS) + ")")
    s.add_argument("--csv", metavar="FILE", help="write the time series as CSV (.csv; SI units in the header)")
    s.add_argument("--force", action="store_true", help="overwrite existing --csv / --plot files")
    s.add_argument("--json", action="store_true", help="print the metrics (with units) and files written as JSON")
    s.set_defaults(parser=s)

    f = sub.add_parser("fis", help="show, plot or export the paper's fuzzy inference system",
                       description="Show, plot or export the paper's fuzzy inference system (Table 1 rule\n"
                                   "base) or its printed Table 2 lookup.",
                       epilog=FIS_EPILOG, formatter_class=_Formatter)
    f.add_argument("action", choices=("show", "plot", "export"), help="what to do")
    f.add_argument("--table2", action="store_true", help="use the printed Table 2 lookup instead of Table 1")
    f.add_argument("--out", metavar="FILE",
                   help="output file (plot: " + ", ".join(FIGURE_FORMATS) + ", default fis_surface.png; "
                        "export: .fis, default paper.fis)")
    f.add_argument("--force", action="store_true", help="plot, export: overwrite an existing file")
    f.set_defaults(parser=f)
    add_tune_command(sub, _Formatter)  # `spherectl tune` (issue 11): parser and handler live in spherectl/tuning/cli.py
    from .sim.compiled.warmup import add_warmup_command

    add_warmup_command(sub)  # `spherectl warmup` (issue 26): in spherectl/sim/compiled/warmup.py
    return p


# ------------------------------------------------------------------------------ output paths
from ._paths import _probe_dir, check_output_dir, check_output_file  # noqa: E402,F401  (defined in a leaf module)


# ------------------------------------------------------------------------------ commands
def _parse_gains(items, parser):
    import json

    gains = {}
    for item in items:
        if "=" not in item:
            parser.error(f"--gain expects NAME=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        try:
            gains[k.strip()] = json.loads(v)
        except json.JSONDecodeError:
            gains[k.strip()] = v
    return gains


def csv_header(labels):
    """CSV column names with SI units: ``["t (s)", "q[0] (rad)", ...]`` (no unit for unknown signals)."""
    out = []
    for lab in ["t", *labels]:
        unit = SIGNAL_UNITS.get(lab.split("[")[0])
        out.append(f"{lab} ({unit})" if unit else lab)
    return out


def write_csv(resp, path):
    """Write a response's time series: header with units, values to 7 significant digits."""
    import numpy as np

    np.savetxt(path, np.column_stack([resp.time, resp.outputs.T]), delimiter=",",
               header=",".join(csv_header(resp.output_labels)), comments="", fmt=CSV_FORMAT)


def _simulate(args, parser):
    try:
        csv_path = check_output_file(args.csv, "--csv", (".csv",), force=args.force)
        plot_path = check_output_file(args.plot, "--plot", FIGURE_FORMATS, force=args.force)
    except ValueError as exc:
        parser.error(str(exc))
    if not args.json:
        _say(f"simulating {args.controller} for {args.duration:g} s (the first run of a loop structure compiles "
             "its step; later runs start at once)")
    from .experiments.scenario import Case, run

    T = args.duration
    t_start = T / 2 if args.t_start is None else args.t_start
    try:
        sc = Case("cli", args.controller, gains=_parse_gains(args.gain, parser), uncertainty=args.uncertainty,
                      noise_fraction=args.noise, seed=args.seed, radius_deg=args.radius, period=args.period,
                      dt=args.dt, T=T, t_start=t_start)
        res = run(sc)
    except (ValueError, TypeError) as exc:
        parser.error(str(exc))
    written = []
    if res.response is not None and csv_path:
        write_csv(res.response, csv_path)
        written.append(str(csv_path))
    if res.response is not None and plot_path:
        from .plotting import plot_tracking

        title = (f"{args.controller} on a {args.radius:g} deg circle (period {args.period:g} s), "
                 f"uncertainty {args.uncertainty:g}, noise {args.noise:g}")
        plot_tracking(res.response, title=title).savefig(plot_path, dpi=130)
        written.append(str(plot_path))
    if args.json:
        import json

        metrics = {k: (v if not isinstance(v, float) or np_isfinite(v) else str(v)) for k, v in res.metrics.items()}
        print(json.dumps({"controller": args.controller, "duration_s": T, "metrics": metrics,
                          "units": {k: metric_unit(k) for k in res.metrics if metric_unit(k)},
                          "files": written}, indent=2))
    else:
        for k, v in res.metrics.items():
            unit = metric_unit(k) if isinstance(v, float) else ""
            print(f"{k:12s} {v:.6g} {unit}".rstrip() if isinstance(v, float) else f"{k:12s} {v}")
        for f in written:
            print(f"wrote {f}")
    return 1 if res.response is None else 0


def np_isfinite(v):
    """``math.isfinite`` for the JSON output (inf/NaN are written as strings: JSON has no such numbers)."""
    import math

    return math.isfinite(v)


def _say(msg):
    """A progress line on stderr, flushed at once (stdout stays for results)."""
    print(msg, file=sys.stderr, flush=True)


def table2_text(lut):
    """The Table 2 lookup as a text grid: rows ``e``, columns ``edot``."""
    e_ax, d_ax = lut.axes
    width = 7
    head = f"{lut.input_names[0]} \\ {lut.input_names[1]}".ljust(9) + "".join(f"{d:>{width}g}" for d in d_ax)
    lines = [f"{lut.name}: {lut.output_name} on a {lut.shape[0]} x {lut.shape[1]} grid "
             f"(bilinear between nodes, output range {lut.output_range[0]:g} .. {lut.output_range[1]:g})", "",
             head, "-" * len(head)]
    for i, e in enumerate(e_ax):
        lines.append(f"{e:>8g} " + "".join(f"{v:>{width}.4g}" for v in lut.values[i]))
    return "\n".join(lines)


def _fis(args, parser):
    from . import fuzzy

    try:
        if args.action == "plot":
            out = check_output_file(args.out or "fis_surface.png", "--out", FIGURE_FORMATS, force=args.force)
        elif args.action == "export":
            if args.table2:
                parser.error("export writes MATLAB .fis files of Mamdani systems; the Table 2 lookup has none")
            out = check_output_file(args.out or "paper.fis", "--out", (".fis",), force=args.force)
    except ValueError as exc:
        parser.error(str(exc))
    fis = fuzzy.paper_table2() if args.table2 else fuzzy.paper_fis()
    if args.action == "show":
        if args.table2:
            print(table2_text(fis))
        else:
            print(repr(fis))
            d = fuzzy.table2_discrepancy(fis)
            print(f"\nTable 2 vs this FIS: max |diff| = {d['max_abs']:.4g}, RMS = {d['rms']:.4g}")
        return 0
    if args.action == "plot":
        fig = fuzzy.plot_surface(fis, kind="3d")
        fig = fig if hasattr(fig, "savefig") else fig.figure
        from .experiments.reproduce_tasks import label_fis_surface

        label_fis_surface(fig.axes[0], "paper FIS (Table 1): control surface tau(e, edot)" if not args.table2 else
                          "printed Table 2 lookup: tau(e, edot), bilinear between nodes")
        fig.savefig(out, dpi=130)
        print(f"wrote {out}")
        return 0
    fuzzy.write_fis(fis, out)
    print(f"wrote {out}")
    return 0


def _jobs(text):
    """``--jobs``: a positive int or ``auto``."""
    if text == "auto":
        return text
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer or 'auto', got {text!r}")
    return n


def _reproduce(args, parser):
    try:
        out = check_output_dir(args.out, "--out")
    except ValueError as exc:
        parser.error(str(exc))
    _say(f"spherectl reproduce: writing into {out}/ (loading the experiments)")
    from .experiments.reproduce import reproduce

    log = (lambda *a: print(*a, file=sys.stderr, flush=True)) if args.json else (lambda *a: print(*a, flush=True))
    res = reproduce(out, quick=args.quick, actuator=not args.no_actuator, tuned=args.tuned, jobs=args.jobs, log=log,
                    realistic=getattr(args, "realistic", "auto"))
    if args.json:
        import json

        print(json.dumps({"out": str(out), "claims": [{"claim": c["claim"], "verdict": c["verdict"]}
                                                      for c in res["claims"]],
                          "files": res["files"], "report": str(out / "report.md")}, indent=2, default=str))
        return 0
    print()
    for c in res["claims"]:
        print(f"claim {c['claim']}: {c['verdict']}")
    print(f"\nreport: {out / 'report.md'}")
    return 0


def main(argv=None):
    """Entry point of the ``spherectl`` console script; returns the exit code."""
    import matplotlib

    matplotlib.use("Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "handler", None) is not None:  # sub-commands registered with a handler (spherectl tune)
        return args.handler(args, getattr(args, "parser", parser))
    sub = args.parser  # usage errors after parsing show the subcommand's usage
    if args.command == "reproduce":
        return _reproduce(args, sub)
    if args.command == "simulate":
        return _simulate(args, sub)
    return _fis(args, sub)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
