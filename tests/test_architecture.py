"""The shape of the package: imports only go down the layers, no import cycle between modules, no private
names cross a package, no private attributes of other libraries, no module grows past about 400 lines
(docs/architecture.md).

The import graph is the one the manual draws (``docs/_ext/import_graph.py``): every import statement,
those inside functions too."""

import ast
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "exo_verify"
_SPEC = importlib.util.spec_from_file_location("import_graph", ROOT / "docs" / "_ext" / "import_graph.py")
import_graph = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(import_graph)
#: every .py file the scans of private names read: the package, the tests, the benchmarks, the manual's
#: extensions and the examples
SCANNED = ("exo_verify", "tests", "benchmarks", "docs/_ext", "examples")
#: private attributes of other libraries that stay, (file, attribute): why
ALLOWED_PRIVATE = {
    ("exo_verify/cli/interrupt.py", "_exit"): "os._exit is a documented function of the standard library",
    ("tests/test_defaults.py", "_actions"): "argparse has no public list of a parser's options",
    ("docs/_ext/cli_parsers.py", "_actions"): "argparse has no public list of a parser's options "
                                              "(sphinx-argparse walks the same list)",
}


def _modules():
    return import_graph.module_files(PACKAGE)


def _dotted(path: Path) -> str:
    return import_graph.dotted(path, ROOT)


def _layer(dotted: str) -> int:
    return import_graph.layer(dotted)


def _imports(path: Path):
    """Absolute names of every exo_verify module imported by ``path`` (relative imports resolved)."""
    return import_graph.imported_names(path, ROOT)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_only_go_down(path):
    own = _layer(_dotted(path))
    for node, mod, _ in _imports(path):
        assert _layer(mod) <= own, f"{path.relative_to(ROOT)}:{node.lineno} imports {mod} (a higher layer)"


def _is_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _private_uses(path: Path):
    here = _dotted(path) if path.is_relative_to(PACKAGE) else ""
    own_package = ".".join(here.split(".")[:2])
    tree = import_graph.tree(path)
    aliases = {}
    for node, mod, name in _imports(path):
        foreign = not own_package or not mod.startswith(own_package)
        if name is not None and name.startswith("_") and not name.startswith("__") and foreign:
            yield f"{path.relative_to(ROOT)}:{node.lineno} imports {mod}.{name}"
        if name is not None and _is_module(f"{mod}.{name}") and foreign:
            aliases[name] = f"{mod}.{name}"
        for a in node.names:
            if a.asname and name is not None and _is_module(f"{mod}.{name}") and foreign:
                aliases[a.asname] = f"{mod}.{name}"
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases \
                and node.attr.startswith("_") and not node.attr.startswith("__"):
            yield f"{path.relative_to(ROOT)}:{node.lineno} uses {aliases[node.value.id]}.{node.attr}"


def test_no_private_names_cross_a_package():
    files = _modules() + sorted((ROOT / "tests").rglob("*.py")) + sorted((ROOT / "benchmarks").glob("*.py"))
    found = [use for f in files for use in _private_uses(f)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_modules_stay_small(path):
    assert len(path.read_text().splitlines()) <= 400, f"{path.relative_to(ROOT)}: split it by what it holds"


def test_the_independent_checker_imports_nothing_of_the_prover():
    """exo_verify.lyapunov.independent may import only its own modules (and libraries): not the
    prover, the controller laws, the exact algebra or the float interval arithmetic."""
    folder = PACKAGE / "lyapunov" / "independent"
    for path in sorted(folder.glob("*.py")):
        for node, mod, _ in _imports(path):
            assert mod.startswith("exo_verify.lyapunov.independent"), \
                f"{path.relative_to(ROOT)}:{node.lineno} imports {mod}"


def test_no_import_cycle_between_modules():
    """No module imports itself back through others (imports inside functions count too)."""
    cycles = import_graph.cycles(import_graph.graph(PACKAGE, ROOT))
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_a_cycle_held_apart_by_an_import_inside_a_function_is_found(tmp_path):
    pkg = tmp_path / "exo_verify"
    (pkg / "sub").mkdir(parents=True)
    for init in (pkg / "__init__.py", pkg / "sub" / "__init__.py"):
        init.write_text("")
    (pkg / "sub" / "a.py").write_text("from .b import B\n")
    (pkg / "sub" / "b.py").write_text("B = 1\n\n\ndef late():\n    from exo_verify.sub import a\n    return a\n")
    (pkg / "c.py").write_text("from .sub.a import B\n")
    assert import_graph.cycles(import_graph.graph(pkg, tmp_path)) == [["exo_verify.sub.a", "exo_verify.sub.b"]]


def _scanned_files():
    return sorted(f for folder in SCANNED for f in (ROOT / folder).rglob("*.py"))


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


_ACCESSORS = ("getattr", "hasattr", "setattr", "delattr")


def _private_names(tree: ast.Module):
    """(defined, used) private names of ``tree``: defined, its functions, classes, assigned names,
    attributes assigned on ``self`` / ``cls``, parameters, keywords and import aliases; used, (line, name)
    of each ``x._name`` and each ``getattr`` / ``hasattr`` / ``setattr`` / ``delattr`` (also
    ``monkeypatch.setattr``) given ``"_name"``."""
    defined, used = set(), []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, ast.Attribute):
            on_own = isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")
            if isinstance(node.ctx, ast.Store) and on_own:
                defined.add(node.attr)
            used.append((node.lineno, node.attr))
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            defined.add(node.id)
        elif isinstance(node, ast.arg):
            defined.add(node.arg)
        elif isinstance(node, ast.keyword) and node.arg:
            defined.add(node.arg)
        elif isinstance(node, ast.alias):
            defined.add(node.asname or node.name.split(".")[0])
        elif isinstance(node, ast.Call) and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant) \
                and isinstance(node.args[1].value, str):
            func = node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", "")
            if func in _ACCESSORS:
                used.append((node.lineno, node.args[1].value))
    return {n for n in defined if _is_private(n)}, [(line, n) for line, n in used if _is_private(n)]


def test_no_private_attributes_of_other_libraries():
    """A private attribute that no scanned code defines belongs to another library: it may change in any
    release, so it is not used (except the few of :data:`ALLOWED_PRIVATE`, each with its reason)."""
    scans = {f: _private_names(import_graph.tree(f)) for f in _scanned_files()}
    own = set().union(*(defined for defined, _ in scans.values()))
    foreign = [(str(f.relative_to(ROOT)), line, name) for f, (_, used) in scans.items() for line, name in used
               if name not in own]
    found = [f"{f}:{line} uses {name}" for f, line, name in foreign if (f, name) not in ALLOWED_PRIVATE]
    assert not found, "\n".join(found)
    stale = set(ALLOWED_PRIVATE) - {(f, name) for f, _, name in foreign}
    assert not stale, f"ALLOWED_PRIVATE entries no longer needed: {sorted(stale)}"


def test_the_private_attribute_scan_finds_a_pool_s_processes():
    defined, used = _private_names(ast.parse(
        "def stop(pool):\n    procs = getattr(pool, '_processes', None)\n    pool._shutdown_thread = 1\n"
        "    self._own = 2\n    return pool._processes, self._own\n"))
    assert defined == {"_own"}
    assert sorted(used) == [(2, "_processes"), (3, "_shutdown_thread"), (4, "_own"), (5, "_own"), (5, "_processes")]


def test_the_architecture_page_draws_the_imports_and_names_every_module():
    """docs/architecture.md holds the generated diagram, which lists every module of the package."""
    page = (ROOT / "docs" / "architecture.md").read_text()
    assert "```{import-graph}" in page
    listed = {row[0] for row in import_graph.module_rows(PACKAGE, ROOT)}
    assert listed == {import_graph.short(_dotted(p)) for p in _modules()}
