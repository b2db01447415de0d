"""The package's import graph has no cycle (issue 23: one seam per concern).

What is compared: every ``import agclab...`` and ``from agclab... import ...`` statement of
``src/agclab`` -- at module level and inside functions, since a function-level import that
closes a loop hides a circle rather than removing it -- read with :mod:`ast` (nothing is
imported), resolved to the module it names (``from agclab.tuning import study`` names
``agclab.tuning.study``; ``from agclab.tuning.base import X`` names ``agclab.tuning.base``;
a package's ``__init__`` is a module of its own).  The graph's strongly connected components
(Tarjan) must all be single modules.  This is exact (no tolerance): one import that closes a
loop fails, and the message names the modules of the loop.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted((SRC / "agclab").rglob("*.py")):
        parts = list(p.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the agclab modules it imports (anywhere in its body)."""
    mods = _modules()

    def resolve(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    edges: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        pkg = m if p.name == "__init__.py" else m.rpartition(".")[0]
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            targets: list[str | None] = []
            if isinstance(node, ast.Import):
                targets = [resolve(a.name) for a in node.names if a.name.split(".")[0] == "agclab"]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from . import x, from ..y import z
                    up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                if base.split(".")[0] != "agclab":
                    continue
                targets = [resolve(f"{base}.{a.name}") if f"{base}.{a.name}" in mods else resolve(base)
                           for a in node.names]
            edges[m].update(t for t in targets if t and t != m)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(edges) + 100))
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_the_package_has_no_import_cycle():
    found = cycles(import_graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_reader_sees_function_level_imports_and_finds_a_cycle():
    # the checker itself: a loop closed inside a function is found (the kind of circle the
    # tuning package had before it was split: result -> optimizer -> driver -> result)
    edges = import_graph()
    assert "agclab.tuning.result" in edges["agclab.tuning.driver"]  # a module-level import
    assert "agclab.simulate" in edges["agclab.tuning.problem"]  # an import inside a method
    looped = {k: set(v) for k, v in edges.items()}
    looped["agclab.tuning.result"].add("agclab.tuning.driver")
    assert ["agclab.tuning.driver", "agclab.tuning.result"] in cycles(looped)


def private_imports() -> list[str]:
    """``from M import _name`` where ``M`` is in another package than the importing module
    (absolute or relative: ``from ..tuning.bounds import _x`` in ``agclab.cli`` counts).

    A module's package is its parent (``agclab.tuning.study`` -> ``agclab.tuning``; a
    package's ``__init__`` is in that package).  The root package's private utility
    modules (``agclab._io``, ``agclab._procs``, ``agclab._resources``, ``agclab._jit``) are
    the package's own plumbing and may be imported by name from anywhere inside it; their
    public functions are public to agclab.
    """
    mods = _modules()
    out = []
    for m, p in mods.items():
        mine = m if p.name == "__init__.py" else m.rpartition(".")[0]
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            src = node.module or ""
            if node.level:  # relative (from ..tuning.bounds import x): the same module written shorter
                up = mine.split(".")[: len(mine.split(".")) - node.level + 1]
                src = ".".join(up + ([src] if src else []))
            if src.split(".")[0] != "agclab":
                continue
            theirs = src if mods.get(src) is not None and mods[src].name == "__init__.py" else src.rpartition(".")[0]
            for a in node.names:
                dunder = a.name.startswith("__") and a.name.endswith("__")  # __version__ is public
                if not a.name.startswith("_") or dunder or theirs == mine:
                    continue
                if src == "agclab" and f"agclab.{a.name}" in mods:  # a root utility module
                    continue
                out.append(f"{m} imports {src}.{a.name}")
    return out


def test_no_private_name_is_imported_across_packages():
    found = private_imports()
    assert not found, "; ".join(found)


#: What the kernel package may import: itself and what it is built on (the components'
#: equations and expressions, the errors, the objectives' indices).  The compiled system is
#: an argument, never an import: the compiler imports the kernel's graph to trace a new
#: system, so an import back would close a loop one layer up.
KERNEL_BELOW = ("agclab.kernel", "agclab.components", "agclab.errors", "agclab.objectives")


def kernel_imports_above() -> list[str]:
    edges = import_graph()
    return sorted(f"{m} imports {t}" for m, ts in edges.items() if m.split(".")[:2] == ["agclab", "kernel"]
                  for t in ts if not any(t == b or t.startswith(b + ".") for b in KERNEL_BELOW))


def test_the_kernel_package_imports_nothing_above_it():
    found = kernel_imports_above()
    assert not found, "; ".join(found)


def test_the_kernel_layer_check_sees_an_import_up(monkeypatch):
    # the checker itself: an import of the compiler from the kernel package is found
    edges = import_graph()
    assert "agclab.kernel.graph" in edges["agclab.compiled"]
    up = {k: set(v) for k, v in edges.items()}
    up["agclab.kernel.rk4"].add("agclab.compiled")
    monkeypatch.setattr(sys.modules[__name__], "import_graph", lambda: up)
    assert kernel_imports_above() == ["agclab.kernel.rk4 imports agclab.compiled"]
