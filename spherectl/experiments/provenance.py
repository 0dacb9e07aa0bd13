"""Provenance of a run: package version, commit, dependency versions, runtime and machine.

:func:`provenance` collects the facts, :func:`provenance_markdown` formats them
as a report section (``spherectl reproduce`` appends it to ``report.md``).
Nothing here fails: a fact that cannot be found is reported as unknown.
"""
from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["provenance", "provenance_markdown", "DEPENDENCIES"]

#: Distributions whose versions are recorded (missing optional ones are reported as "not installed").
DEPENDENCIES = ("control", "numpy", "scipy", "matplotlib", "numba", "dask", "distributed", "tqdm", "pandas")


def _git(root, *args):
    try:
        out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def _commit(root):
    """``(hash, dirty)`` when ``root`` is inside a git checkout, else ``(None, None)``."""
    head = _git(root, "rev-parse", "HEAD")
    if not head:
        return None, None
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    return head, (None if status is None else bool(status))


def _version(dist):
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _cpu():
    name = platform.processor() or ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    name = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return name or platform.machine() or "unknown"


def _memory_gib():
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
    return pages * size / 2**30


def provenance(runtime_s=None, *, root=None):
    """Facts about this run, as a flat ``dict`` of JSON-friendly values.

    Parameters
    ----------
    runtime_s : float, optional
        Wall-clock duration of the run (s), recorded as ``runtime_s``.
    root : str or Path, optional
        Folder whose git checkout is reported (default: the folder that holds
        the installed ``spherectl`` package).

    Returns
    -------
    dict
        ``spherectl``, ``commit`` (None outside a git checkout), ``dirty``,
        ``python``, ``versions`` (``{distribution: version or None}``),
        ``backend`` (numba or numpy), ``platform``, ``machine``, ``cpu``,
        ``cpu_count``, ``memory_gib``, ``runtime_s``, ``date_utc``.

    Examples
    --------
    >>> p = provenance(1.5)
    >>> import spherectl
    >>> p["spherectl"] == spherectl.__version__ and p["runtime_s"] == 1.5
    True
    >>> import numpy
    >>> p["versions"]["numpy"] == numpy.__version__
    True
    """
    from .._version import __version__
    from .._backend import numba_available

    root = Path(root) if root is not None else Path(__file__).resolve().parents[2]
    commit, dirty = _commit(root)
    return {
        "spherectl": __version__,
        "commit": commit,
        "dirty": dirty,
        "python": platform.python_version(),
        "versions": {d: _version(d) for d in DEPENDENCIES},
        "backend": "numba" if numba_available() else "numpy",
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": _cpu(),
        "cpu_count": os.cpu_count(),
        "memory_gib": _memory_gib(),
        "runtime_s": None if runtime_s is None else float(runtime_s),
        "date_utc": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]) if sys.argv and sys.argv[0] else None,
    }


def provenance_markdown(runtime_s=None, *, root=None):
    """The provenance as a Markdown section (``## Provenance`` and a bullet list).

    Examples
    --------
    >>> text = provenance_markdown(12.0)
    >>> text.startswith("## Provenance") and "runtime: 12.0 s" in text
    True
    """
    p = provenance(runtime_s, root=root)
    commit = "not a git checkout" if p["commit"] is None else (
        p["commit"] + (" (with uncommitted changes)" if p["dirty"] else ""))
    deps = ", ".join(f"{d} {v}" for d, v in p["versions"].items() if v is not None)
    missing = [d for d, v in p["versions"].items() if v is None]
    mem = "unknown" if p["memory_gib"] is None else f"{p['memory_gib']:.1f} GiB"
    lines = [
        "## Provenance", "",
        f"- spherectl {p['spherectl']}, commit: {commit}",
        f"- Python {p['python']}; {deps}" + (f"; not installed: {', '.join(missing)}" if missing else ""),
        f"- compiled kernels: {p['backend']}",
        f"- machine: {p['cpu']}, {p['cpu_count']} logical CPUs, {mem} memory; {p['platform']}",
        f"- runtime: {'unknown' if p['runtime_s'] is None else format(p['runtime_s'], '.1f') + ' s'}, "
        f"finished {p['date_utc']}",
    ]
    if p["command"]:
        lines.append(f"- command: `{p['command']}`")
    return "\n".join(lines) + "\n"
