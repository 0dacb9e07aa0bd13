"""Discovery, provenance, Jupyter reprs and the docs' example code (issue 14)."""
import doctest
import html.parser
import importlib
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import spherectl as sc
from spherectl.controllers.presets import HAND_GAINS  # expected values derived for the hand-set gains

ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------------------- discovery
def test_analysis_linear_is_an_attribute_without_importing_it():
    code = "import spherectl as sc; print(sc.analysis.linear.__name__, sc.analysis.pole_scan is sc.analysis.linear.pole_scan)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["spherectl.analysis.linear", "True"]


def test_import_spherectl_references_gives_the_signals_objects():
    # a fresh interpreter: `import spherectl.references` works on its own, and every name is the signals object
    code = ("import spherectl.references as r, spherectl.signals.references as s, spherectl as sc, sys;"
            "print(sc.references is r, r.circle is s.circle, r.CircleKernel is s.CircleKernel,"
            " all(getattr(r, n) is getattr(s, n) for n in dir(s) if not n.startswith('__')),"
            " sys.modules['spherectl.references'] is r)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True"] * 5


def test_pole_scan_docstring_names_its_keys():
    from spherectl.analysis.linear import hold_reference, pole_scan

    doc = pole_scan.__doc__
    res = pole_scan(lambda q: sc.closed_loop(sc.spherical_motor(), hold_reference(q), sc.controller("ctc", **HAND_GAINS["ctc"])),
                    np.zeros((1, 3)))
    for key in res:
        assert f"``{key}``" in doc
    assert "max_real" not in doc
    # computed torque with an exact model: every pole at -omega = -20 (its default), so the slowest is -20
    assert res["spectral"][0] == pytest.approx(-20.0, rel=1e-6)


@pytest.mark.parametrize("func", ["spherectl.controllers.modified_pd_switching", "spherectl.controllers.model_equivalent",
                                  "spherectl.analysis.linear.loop_transfer", "spherectl.replace_block",
                                  "spherectl.analysis.linear.hold_reference"])
def test_public_functions_have_a_parameters_section_naming_every_argument(func):
    import inspect

    mod, name = func.rsplit(".", 1)
    f = getattr(importlib.import_module(mod), name)
    doc = inspect.getdoc(f)
    assert "Parameters\n----------" in doc
    params = doc.split("Parameters\n----------")[1]
    for arg in inspect.signature(f).parameters:
        assert re.search(rf"^{arg}\b", params, re.M), f"{func}: argument {arg!r} not documented"


# ------------------------------------------------------------------------------------- provenance
def test_provenance_reports_versions_commit_runtime_and_machine():
    from spherectl.experiments.provenance import provenance, provenance_markdown
    import numpy
    import scipy

    p = provenance(2.5)
    assert p["spherectl"] == sc.__version__ and p["runtime_s"] == 2.5
    assert p["versions"]["numpy"] == numpy.__version__ and p["versions"]["scipy"] == scipy.__version__
    assert p["versions"]["control"] == metadata.version("control")
    assert p["cpu_count"] >= 1 and p["python"] == ".".join(map(str, sys.version_info[:3]))
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode == 0:
        assert p["commit"] == head.stdout.strip()
    text = provenance_markdown(2.5)
    assert text.startswith("## Provenance") and f"numpy {numpy.__version__}" in text and "runtime: 2.5 s" in text


def test_provenance_outside_a_git_checkout(tmp_path):
    from spherectl.experiments.provenance import provenance, provenance_markdown

    assert provenance(root=tmp_path)["commit"] is None
    assert "not a git checkout" in provenance_markdown(root=tmp_path)


# ------------------------------------------------------------------------------------- HTML reprs
class _Cells(html.parser.HTMLParser):
    """Collects the text of each <td>/<th> of an HTML table (a real HTML parser, not regexes)."""

    def __init__(self):
        super().__init__()
        self.rows, self._cell = [], None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = ""

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append(self._cell)
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


def _cells(text):
    p = _Cells()
    p.feed(text)
    return p.rows


def test_controller_html_lists_every_block_and_gain():
    ctrl = sc.controller("smc-bl", dt=1e-3, lam=12.0)
    text = ctrl._repr_html_()
    rows = _cells(text)
    blocks = [r[0] for r in rows if len(r) == 5][1:]
    assert blocks == ctrl.block_names
    gains = {r[0]: r[1] for r in rows if len(r) == 2}
    assert gains["lam"] == "12"
    assert "dt = 0.001 s" in text


def test_table_html_shows_rows_escaped_and_elided():
    from spherectl.sim import Table

    n = 50
    t = Table({"status": np.array(["ok"] * (n - 1) + ["<failed>"]), "e_rms_total": np.linspace(0, 1, n)})
    text = t._repr_html_()
    assert "<failed>" not in text and "&lt;failed&gt;" in text
    rows = _cells(text)
    body = rows[1:]
    assert len(body) == 21 and body[10][0] == "..."            # 10 first, an ellipsis, 10 last
    assert body[0][1:] == ["ok", "0"] and body[-1][1:] == ["<failed>", "1"]
    assert "50 rows" in text


def test_repr_doctests():
    from spherectl import _repr
    from spherectl.experiments import provenance

    for mod in (_repr, provenance):
        res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert res.failed == 0 and res.attempted > 0


# ------------------------------------------------------------------------------------- progress in Jupyter
def test_tqdm_auto_uses_widgets_when_ipywidgets_is_installed():
    """With the ``notebook`` extra, tqdm.auto has what it needs for widget bars (no IProgress warning)."""
    pytest.importorskip("ipywidgets")
    import warnings

    from tqdm.notebook import tqdm as tqdm_nb

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bar = tqdm_nb(total=3, disable=False)
        bar.update(3)
        bar.close()


# ------------------------------------------------------------------------------------- docs examples
DOC_PAGES = ["quickstart.md", "guide/interconnect.md", "guide/custom_block.md", "guide/jupyter.md"]


@pytest.mark.parametrize("page", DOC_PAGES)
def test_docs_page_examples_run(page, tmp_path, monkeypatch):
    """Every ```python block of a user-guide page runs, in order, in one namespace."""
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    src = (ROOT / "docs" / page).read_text()
    blocks = re.findall(r"```python\n(.*?)```", src, re.S)
    assert blocks, f"{page} has no python examples"
    ns = {}
    import linecache

    for i, block in enumerate(blocks):
        name = f"{page}[{i}]"
        linecache.cache[name] = (len(block), None, block.splitlines(True), name)  # as a notebook cell: laws'
        exec(compile(block, name, "exec"), ns)                                     # source stays readable


def test_benchmark_example_in_docs_is_collected_and_runs(tmp_path):
    """The pytest-benchmark example of the guide, placed next to the repository's benchmark conftest."""
    src = (ROOT / "docs" / "guide" / "benchmarks.md").read_text()
    (code,) = [b for b in re.findall(r"```python\n(.*?)```", src, re.S) if "benchmark" in b]
    bench = tmp_path / "benchmarks"
    bench.mkdir()
    (bench / "conftest.py").write_text((ROOT / "benchmarks" / "conftest.py").read_text())
    (bench / "bench_mine.py").write_text(code.replace("T = 1.0", "T = 0.05").replace("rounds=3", "rounds=1"))
    import os

    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST_XDIST", "PYTEST_ADDOPTS"))}
    env.pop("PYTEST_CURRENT_TEST", None)  # an xdist worker's variables would make pytest-benchmark disable itself
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "benchmarks",
                          "--benchmark-only", "--benchmark-json", "b.json"], cwd=tmp_path, capture_output=True,
                         text=True, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    import json

    data = json.loads((tmp_path / "b.json").read_text())
    assert {b["name"] for b in data["benchmarks"]} == {"test_controller[proposed]", "test_controller[smc-bl]"}
    assert all(b["options"]["warmup"] for b in data["benchmarks"])     # warm-up on by default
