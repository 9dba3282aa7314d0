"""multibody.optimize's place: what it may import, and who may import it (read from the source)."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src" / "multibody"
#: What the package may import of multibody (its __init__ docstring says so).
ALLOWED = ("multibody.equations", "multibody.codegen", "multibody.integrators",
           "multibody.results", "multibody.optimize")
#: Who may import it.
IMPORTERS = ("multibody.system", "multibody.cli", "multibody.optimize")


def _imports(path: Path, module: str) -> set[str]:
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                found.add(".".join(base + ([node.module] if node.module else [])))
            else:
                found.add(node.module or "")
    return {name for name in found if name.startswith("multibody")}


def _modules():
    for path in SRC.rglob("*.py"):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield path, ".".join(parts)


def _within(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_optimize_imports_only_equations_codegen_integrators_results():
    bad = [f"{module} -> {name}" for path, module in _modules()
           if _within(module, ("multibody.optimize",))
           for name in _imports(path, module) if not _within(name, ALLOWED)]
    assert not bad, "\n".join(bad)


def test_only_system_and_cli_import_optimize():
    bad = [f"{module} -> {name}" for path, module in _modules()
           if not _within(module, IMPORTERS)
           for name in _imports(path, module) if _within(name, ("multibody.optimize",))]
    assert not bad, "\n".join(bad)
