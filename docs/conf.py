"""Sphinx configuration of the spherectl documentation.

Build (from the repository root)::

    pip install -e ".[docs]"
    sphinx-build -W --keep-going -b html docs docs/_build/html

The API pages are generated at build time from each public subpackage's
``__all__`` (so a function exported by a subpackage is documented without
editing this folder), and the notebooks are copied in from ``notebooks/``.
Notebooks are committed without outputs and executed at build time through
myst-nb's cache (``docs/.jupyter_cache``, jupyter-cache): the first build runs
each notebook once (about 1.5 min on a quiet 2-core machine), later builds
reuse the stored outputs until a notebook changes, so the pages show their
figures. ``SPHERECTL_DOCS_EXECUTE=0`` renders them without outputs (fast, no
figures); ``SPHERECTL_DOCS_EXECUTE=1`` re-executes every notebook.
"""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

import spherectl  # noqa: E402

project = "spherectl"
author = "the spherectl developers"
copyright = "the spherectl developers, BSD-3-Clause"
release = spherectl.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "myst_nb",
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints", "_templates", ".jupyter_cache", "jupyter_execute"]
templates_path = ["_templates"]

# --- autodoc / autosummary / numpydoc ---------------------------------------------------
# Docstrings are being edited by several people at once: cross-references that do not
# resolve are not errors (nitpicky off), but every real warning (bad reST, a missing
# object, a broken toctree) fails the ``-W`` build in CI.
nitpicky = False
autosummary_generate = True
autosummary_imported_members = True
autosummary_ignore_module_all = False
autodoc_default_options = {"members": False}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()
# a name exported by two subpackages (e.g. ``spherectl.simulate`` and
# ``spherectl.sim.simulate``) makes a bare cross-reference ambiguous; Sphinx then
# picks the first, which is the same object
suppress_warnings = ["ref.python", "myst.header"]

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
    "numpy": ("https://numpy.org/doc/stable", None),
    "control": ("https://python-control.readthedocs.io/en/latest", None),
}
# CI has no network: intersphinx inventories are optional
intersphinx_timeout = 2
if os.environ.get("SPHERECTL_DOCS_OFFLINE", "1") == "1":
    intersphinx_mapping = {}

# --- notebooks (myst-nb) ----------------------------------------------------------------
nb_execution_mode = {"0": "off", "1": "force"}.get(os.environ.get("SPHERECTL_DOCS_EXECUTE", ""), "cache")
nb_execution_cache_path = str(Path(__file__).resolve().parent / ".jupyter_cache")
nb_execution_timeout = 300
nb_execution_in_temp = True
nb_execution_raise_on_error = True
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# --- HTML ---------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"spherectl {release}"
html_static_path = []

# --- generated sources: API pages from __all__, notebooks copied in ------------------
API_MODULES = {
    "spherectl": "Top level",
    "spherectl.motor": "Plant, kinematics and actuator",
    "spherectl.fuzzy": "Fuzzy inference",
    "spherectl.controllers": "Controller blocks and presets",
    "spherectl.signals": "References and disturbances",
    "spherectl.analysis": "Metrics and linear analysis",
    "spherectl.analysis.linear": "Linearisation at chosen orientations",
    "spherectl.sim": "Simulation, batches and studies",
    "spherectl.experiments": "The paper's experiments",
    "spherectl.plotting": "Figures",
    "spherectl.blocks": "Kernels and blocks (write your own)",
}


def _public(modname):
    import importlib
    import inspect

    mod = importlib.import_module(modname)
    names, constants = [], []
    for name in getattr(mod, "__all__", []):
        obj = getattr(mod, name, None)
        if obj is None or inspect.ismodule(obj):
            continue  # subpackages have their own page
        (names if callable(obj) else constants).append(name)
    return mod, names, constants


def write_api_pages(app=None):
    out = HERE / "api"
    if out.exists():
        shutil.rmtree(out)
    (out / "generated").mkdir(parents=True)
    index = ["API reference", "=============", "",
             "One page per public subpackage; each lists what the subpackage exports (its ``__all__``).", "",
             ".. toctree::", "   :maxdepth: 1", ""]
    for modname, title in API_MODULES.items():
        mod, names, constants = _public(modname)
        fname = modname.replace(".", "_")
        index.append(f"   {fname}")
        head = f"``{modname}``: {title}"
        lines = [head, "=" * len(head), "", f".. automodule:: {modname}", "   :no-members:", "",
                 f".. currentmodule:: {modname}", ""]
        if modname == "spherectl":
            # the top level re-exports functions documented on the subpackage pages
            lines += ["The top-level names are re-exports; they are documented on their subpackages' pages:", ""]
            lines += [", ".join(f"``{n}``" for n in names + constants), ""]
            constants = []
        else:
            lines += [".. autosummary::", "   :toctree: generated", "   :nosignatures:", ""]
            lines += [f"   {n}" for n in names]
        if constants:
            # data objects carry their type's docstring (tuple, dict, float), not their own
            lines += ["", "Constants: " + ", ".join(f"``{n}``" for n in constants) + ".", ""]
        (out / f"{fname}.rst").write_text("\n".join(lines) + "\n")
    (out / "index.rst").write_text("\n".join(index) + "\n")


def copy_notebooks(app=None):
    dst = HERE / "notebooks"
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir()
    nbs = sorted((ROOT / "notebooks").glob("*.ipynb"))
    for nb in nbs:
        shutil.copy2(nb, dst / nb.name)
    lines = ["Notebooks", "=========", "",
             "The notebooks in ``notebooks/`` of the repository, rendered here. "
             "Run them yourself with ``pip install -e \".[notebook]\"`` and ``jupyter lab notebooks/``.", "",
             ".. toctree::", "   :maxdepth: 1", ""] + [f"   {nb.stem}" for nb in nbs]
    (dst / "index.rst").write_text("\n".join(lines) + "\n")


write_api_pages()
copy_notebooks()
