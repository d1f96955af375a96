"""The shape of the package: imports only go down the layers, no private names cross a package,
no module grows past about 400 lines (docs/architecture.md)."""

import ast
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "exo_verify"
#: layer of each top-level part; the shared modules directly under exo_verify/ are layer 0
LAYERS = {"symbolic_model": 1, "simulate": 2, "lyapunov": 3, "synthesis": 4, "cli": 5}


def _modules():
    return sorted(p for p in PACKAGE.rglob("*.py"))


def _dotted(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _layer(dotted: str) -> int:
    parts = dotted.split(".")
    return LAYERS.get(parts[1], 0) if len(parts) > 1 else 0


def _imports(path: Path):
    """Absolute names of every exo_verify module imported by ``path`` (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    here = _dotted(path)
    package = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    for node in ast.walk(tree):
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
    tree = ast.parse(path.read_text())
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
