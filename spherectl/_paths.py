"""Output-path checks of the command line (a leaf module: :mod:`spherectl.cli` and :mod:`spherectl.tuning.cli`
both use it, and neither imports the other for it)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["check_output_file", "check_output_dir"]


def _probe_dir(d):
    """Whether a file can be created in the existing directory ``d`` (tries it: root ignores mode bits)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".spherectl-probe-", dir=d)
    except OSError:
        return False
    os.close(fd)
    os.unlink(tmp)
    return True


def check_output_file(path, option, suffixes=None, *, force=True):
    """Check that ``path`` can be written as a file; returns it as a :class:`Path`.

    Raises
    ------
    ValueError
        Naming ``option`` and why: empty, a directory, a missing or
        unwritable parent folder, a suffix not in ``suffixes``, or an
        existing file when ``force`` is false.
    """
    if path is None:
        return None
    if not str(path).strip():
        raise ValueError(f"{option} must be a file name, got an empty string")
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{option} {path!r} is a directory; give a file name, e.g. {str(p / ('out' + (suffixes or ('.csv',))[0]))!r}")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise ValueError(f"{option} {path!r}: the file name must end in one of {', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"{option} {path!r}: folder {str(parent)!r} does not exist")
    if not _probe_dir(parent) or (p.exists() and not os.access(p, os.W_OK)):
        raise ValueError(f"{option} {path!r}: cannot write in folder {str(parent)!r}")
    if p.exists() and not force:
        raise ValueError(f"{option} {str(p)!r} exists; pass --force to overwrite it")
    return p


def check_output_dir(path, option):
    """Check that ``path`` is a writable folder, or can be created in an existing one; returns a :class:`Path`.

    Only the last component is created (by the command, later): a missing parent folder is refused, so a
    typo never creates a tree of folders somewhere.
    """
    if not str(path).strip():
        raise ValueError(f"{option} must be a folder name, got an empty string (use '.' for the current folder)")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{option} {path!r} exists and is not a folder")
    target = p if p.exists() else (p.parent if str(p.parent) else Path("."))
    if not target.exists():
        raise ValueError(f"{option} {path!r}: folder {str(target)!r} does not exist (create it first; only the "
                         f"last folder of the path is created)")
    if not target.is_dir():
        raise ValueError(f"{option} {path!r}: {str(target)!r} is not a folder")
    if not _probe_dir(target):
        raise ValueError(f"{option} {path!r}: cannot write in folder {str(target)!r}")
    return p
