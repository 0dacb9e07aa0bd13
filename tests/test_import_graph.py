"""spherectl's module import graph has no cycle, counting function-local imports (issue 22).

The graph is built from the source (the AST of every module), not from what an import run happens to
touch, so an import inside a function body (run late, e.g. only on some call) counts like one at the
top of the module. Exactly:

* A **node** is a module of the package: ``spherectl/a/b.py`` is ``spherectl.a.b``, and a package's
  ``__init__.py`` is the package itself (``spherectl.a``).
* An **edge** ``m -> n`` is any ``import`` or ``from ... import`` statement anywhere in ``m``'s source:
  at module level, in functions, methods, classes, ``try``/``except`` and ``if`` branches. The one
  exception is an ``if TYPE_CHECKING:`` block, which never runs (annotations only).
* ``import a.b.c`` is an edge to ``a.b.c``. The parent packages ``a`` and ``a.b`` that Python runs
  first are not counted: every module would otherwise depend on its own package face, and a parent
  package is always initialised before its children anyway.
* ``from a.b import x`` is an edge to ``a.b.x`` when that is a module (a submodule import), else to
  ``a.b``: the name is a **re-export of the package's** ``__init__``, which is then what runs.
  So a submodule that takes a name from its own package face (``from .. import __version__`` in
  ``spherectl.tuning.tune``) closes a cycle with an ``__init__`` that imports it, and is refused.
* Relative imports are resolved against the importing module's package; imports of other
  distributions are ignored; a module importing itself is no edge.
"""
from __future__ import annotations

import ast
import pathlib

import pytest

PKG = pathlib.Path(__file__).resolve().parents[1] / "spherectl"


def _modules(root):
    """``{dotted name: (path, is_package)}`` of every ``.py`` file under the package directory ``root``."""
    out = {}
    for p in sorted(root.rglob("*.py")):
        parts = list(p.relative_to(root.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (p, is_pkg)
    return out


def _is_type_checking(test):
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or \
        (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_nodes(tree):
    """Every Import/ImportFrom node of ``tree`` except those under ``if TYPE_CHECKING:``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        children = list(ast.iter_child_nodes(node))
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            children = list(node.orelse)  # the body never runs
        stack.extend(children)


def import_graph(root):
    """``{module: {imported module: line}}`` of the package at ``root`` (see the module docstring)."""
    mods = _modules(root)
    top = root.name

    def owner(name):  # the longest prefix of ``name`` that is a module of the package
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for name, (path, is_pkg) in mods.items():
        package = name if is_pkg else name.rpartition(".")[0]
        edges = graph.setdefault(name, {})
        for node in _import_nodes(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - node.level + 1]
                    base = ".".join(base + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                if t == top or t.startswith(top + "."):
                    n = owner(t)
                    if n is not None and n != name:
                        edges.setdefault(n, node.lineno)
    return graph


def find_cycle(graph):
    """One cycle ``[m0, m1, ..., m0]`` of the directed graph, or None (iterative depth-first search)."""
    state = {}
    for start in sorted(graph):
        if state.get(start):
            continue
        path, iters = [start], [iter(sorted(graph.get(start, ())))]
        state[start] = 1  # on the current path
        while iters:
            nxt = next(iters[-1], None)
            if nxt is None:
                state[path.pop()] = 2  # done
                iters.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                iters.append(iter(sorted(graph.get(nxt, ()))))
    return None


def _describe(graph, cycle):
    return " -> ".join(f"{a} (line {graph[a][b]})" for a, b in zip(cycle, cycle[1:])) + f" -> {cycle[-1]}"


# The one cycle left while the built-in numba twins register by import side effect: registry.twin_for imports
# the package spherectl.sim.compiled.twins, whose modules import the registry. Issue 22 moves the hand twins
# beside their kernels (lazy "module:name" references) and deletes that package; from then on this exemption
# no longer applies (it is tied to the package's file) and the full graph must be acyclic. Only this one edge
# is exempt, so any other cycle still fails.
_TWINS_PACKAGE = PKG / "sim" / "compiled" / "twins" / "__init__.py"
_EXEMPT = {("spherectl.sim.compiled.registry", "spherectl.sim.compiled.twins")} if _TWINS_PACKAGE.exists() else set()


def test_spherectl_has_no_import_cycle():
    graph = import_graph(PKG)
    assert len(graph) > 50 and "spherectl.sim.engine" in graph["spherectl.sim.simulate"]
    for a, b in _EXEMPT:
        assert b in graph[a], f"{a} no longer imports {b}: drop the exemption"
        del graph[a][b]
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + _describe(graph, cycle)


def _write(root, files):
    for rel, src in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(src)


@pytest.mark.parametrize("files,cycle", [
    # a function-local import closes the cycle
    ({"a.py": "import spherectl.b\n", "b.py": "def f():\n    from . import a\n"}, True),
    # a submodule taking a name from its package face, whose __init__ imports it
    ({"__init__.py": "from .sub import x\n", "sub.py": "def f():\n    from . import VERSION\n"}, True),
    # the same name from a leaf module instead: no cycle
    ({"__init__.py": "from .sub import x\nfrom ._v import VERSION\n", "_v.py": "VERSION = 1\n",
      "sub.py": "from ._v import VERSION\n"}, False),
    # relative imports two levels up, through try/except
    ({"p/__init__.py": "", "p/q.py": "try:\n    from ..r import g\nexcept ImportError:\n    pass\n",
      "r.py": "from .p import q\n"}, True),
    # TYPE_CHECKING-only imports never run: not an edge
    ({"a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .b import B\n",
      "b.py": "from .a import A\n"}, False),
    # importing a parent package's submodule by absolute path; other distributions ignored
    ({"a.py": "import numpy\nimport spherectl.c.d\n", "c/__init__.py": "", "c/d.py": "import os\nfrom spherectl import a\n"},
     True),
])
def test_the_graph_builder_finds_the_cycles_it_should(tmp_path, files, cycle):
    root = tmp_path / "spherectl"
    _write(root, {"__init__.py": "", **files})
    found = find_cycle(import_graph(root))
    assert (found is not None) == cycle, found
    if found:
        assert found[0] == found[-1] and len(found) >= 3
