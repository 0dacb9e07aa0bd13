"""Execute every example notebook in ``notebooks/`` and fail on any cell error.

The notebooks are committed without outputs. Each one runs in a fresh kernel
started from *this* interpreter (a temporary kernelspec pointing at
``sys.executable``), with the ``spherectl`` that this test process imports
first on the kernel's ``PYTHONPATH``, in a temporary working directory (files a
notebook writes land there) and with ``MPLBACKEND=Agg``.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

import spherectl  # noqa: E402  (the package under test; the kernel must import the same one)

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL_NAME = "spherectl-test"
CELL_TIMEOUT = 180  # s per cell; every notebook is meant to finish in well under a minute


@pytest.fixture(scope="module")
def jupyter_path(tmp_path_factory):
    """A data dir holding a kernelspec that launches ipykernel with this interpreter."""
    data = tmp_path_factory.mktemp("jupyter-data")
    spec_dir = data / "kernels" / KERNEL_NAME
    spec_dir.mkdir(parents=True)
    spec = {"argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
            "display_name": KERNEL_NAME, "language": "python"}
    (spec_dir / "kernel.json").write_text(json.dumps(spec))
    return data


def _kernel_env(monkeypatch, jupyter_path):
    pkg_root = str(Path(spherectl.__file__).resolve().parents[1])
    path = [pkg_root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and p != pkg_root]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(path))
    monkeypatch.setenv("JUPYTER_PATH", os.pathsep.join([str(jupyter_path), os.environ.get("JUPYTER_PATH", "")]))
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")


def test_notebooks_exist():
    assert NOTEBOOKS, f"no notebooks found in {NOTEBOOK_DIR}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_clean(path):
    """Committed without outputs, starting and ending with a markdown cell."""
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.cells[0].cell_type == "markdown", "the first cell must say what the notebook shows"
    assert nb.cells[-1].cell_type == "markdown", "the last cell must be a short 'what next'"
    dirty = [i for i, c in enumerate(nb.cells)
             if c.cell_type == "code" and (c.get("outputs") or c.get("execution_count") is not None)]
    assert not dirty, f"cells {dirty} have outputs or execution counts; commit notebooks without outputs"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path, monkeypatch, jupyter_path):
    _kernel_env(monkeypatch, jupyter_path)
    nb = nbformat.read(path, as_version=4)
    # last cell (added here, not in the file): which interpreter and package did the kernel use?
    nb.cells.append(nbformat.v4.new_code_cell("import sys, spherectl\nprint(sys.executable)\nprint(spherectl.__file__)"))
    client = nbclient.NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name=KERNEL_NAME,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError (with the failing cell and traceback) on any cell error
    text = "".join(o.get("text", "") for o in nb.cells[-1].outputs if o.get("output_type") == "stream")
    exe, pkg = text.strip().splitlines()[-2:]
    assert exe == sys.executable
    assert Path(pkg).resolve() == Path(spherectl.__file__).resolve()
