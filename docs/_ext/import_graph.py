"""The import graph of the ``exo_verify`` package, read from the source with :mod:`ast` (nothing is imported).

Used by the ``import-graph`` directive of the manual (``docs/architecture.md``) and by
``tests/test_architecture.py`` (no import cycle between modules).  Every import statement counts,
those inside functions too.  ``from a.b import c`` is an import of the module ``a.b.c`` when that is a
module of the package, else of ``a.b`` (for a package, its ``__init__.py``).  Importing a submodule
does not count as importing its parent packages: an edge is the module that is named.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path
from typing import Dict, Iterator, List, Set, Tuple

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "exo_verify"
#: layer of each top-level part; the shared modules directly under exo_verify/ are layer 0 (imports only go
#: down the layers)
LAYERS = {"symbolic_model": 1, "simulate": 2, "lyapunov": 3, "synthesis": 4, "cli": 5}


def module_files(package: Path = PACKAGE) -> List[Path]:
    """Every ``.py`` file of the package, sorted."""
    return sorted(package.rglob("*.py"))


def dotted(path: Path, root: Path = ROOT) -> str:
    """``exo_verify/lyapunov/bracket.py`` -> ``exo_verify.lyapunov.bracket`` (a package: its folder)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def layer(name: str) -> int:
    """The layer of the module or package ``name`` (dotted)."""
    parts = name.split(".")
    return LAYERS.get(parts[1], 0) if len(parts) > 1 else 0


@functools.cache
def tree(path: Path) -> ast.Module:
    """The parsed source of ``path`` (read once per process)."""
    return ast.parse(path.read_text())


def imported_names(path: Path, root: Path = ROOT) -> Iterator[Tuple[ast.stmt, str, str | None]]:
    """``(node, module, name)`` of every import of ``exo_verify`` in ``path``, relative imports resolved;
    ``name`` is the imported name of ``from module import name``, ``None`` for ``import module``."""
    here = dotted(path, root)
    package = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    for node in ast.walk(tree(path)):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("exo_verify"):
                    yield node, a.name, None
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("exo_verify"):
                for a in node.names:
                    yield node, mod, a.name


def module_imports(path: Path, known: Set[str], root: Path = ROOT) -> Iterator[Tuple[int, str]]:
    """``(line, module)`` of every module of ``known`` that ``path`` imports (itself excepted)."""
    here = dotted(path, root)
    for node, mod, name in imported_names(path, root):
        target = f"{mod}.{name}" if name is not None and f"{mod}.{name}" in known else mod
        if target in known and target != here:
            yield node.lineno, target


def graph(package: Path = PACKAGE, root: Path = ROOT) -> Dict[str, Set[str]]:
    """Each module of the package -> the modules of the package it imports."""
    files = module_files(package)
    known = {dotted(p, root) for p in files}
    return {dotted(p, root): {m for _, m in module_imports(p, known, root)} for p in files}


def cycles(edges: Dict[str, Set[str]]) -> List[List[str]]:
    """The strongly connected components of more than one module (each sorted), by Tarjan's algorithm."""
    index: Dict[str, int] = {}
    low: Dict[str, int] = {}
    stack: List[str] = []
    on_stack: Set[str] = set()
    found: List[List[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return sorted(found)


def folder_of(name: str, packages: Set[str]) -> str:
    """The package (folder) a module belongs to; a package belongs to itself."""
    return name if name in packages else name.rsplit(".", 1)[0]


def folder_graph(package: Path = PACKAGE, root: Path = ROOT) -> Tuple[Dict[str, int], Dict[Tuple[str, str], int]]:
    """(modules per folder, number of module imports from one folder to another)."""
    files = module_files(package)
    packages = {dotted(p, root) for p in files if p.name == "__init__.py"}
    sizes: Dict[str, int] = {}
    for p in files:
        f = folder_of(dotted(p, root), packages)
        sizes[f] = sizes.get(f, 0) + 1
    counts: Dict[Tuple[str, str], int] = {}
    for mod, targets in graph(package, root).items():
        for target in targets:
            pair = (folder_of(mod, packages), folder_of(target, packages))
            if pair[0] != pair[1]:
                counts[pair] = counts.get(pair, 0) + 1
    return sizes, counts


def short(name: str) -> str:
    """``exo_verify.lyapunov.bracket`` -> ``lyapunov.bracket`` (the package itself keeps its name)."""
    return name.removeprefix("exo_verify.") if name != "exo_verify" else name


def module_rows(package: Path = PACKAGE, root: Path = ROOT) -> List[List[str]]:
    """One row per module of the package: its name, its layer and the modules of the package it imports."""
    edges = graph(package, root)
    return [[short(m), str(layer(m)), ", ".join(short(t) for t in sorted(edges[m])) or "-"] for m in sorted(edges)]
