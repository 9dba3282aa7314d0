"""The shape of the package: imports run one way, each package says what it owns.

The import graph is read from the source (every ``import``, at module level and inside
functions, since a lazy import is still a dependency), so these tests need no import of
multibody's heavy modules.
"""
import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"


def _modules() -> dict[str, tuple[Path, bool]]:
    modules = {}
    for path in (SRC / "multibody").rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        modules[".".join(parts)] = (path, is_package)
    return modules


MODULES = _modules()


def _resolve(name: str) -> str:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def _imports(module: str) -> set[str]:
    path, is_package = MODULES[module]
    package = module if is_package else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            names = [f"{source}.{alias.name}" if f"{source}.{alias.name}" in MODULES
                     else source for alias in node.names]
        else:
            continue
        found.update(r for r in map(_resolve, names) if r.startswith("multibody") and r != module)
    return found


GRAPH = {module: _imports(module) for module in MODULES}


def _cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(GRAPH[v]):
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
                components.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    return components


def test_no_import_runs_back_up():
    cycles = _cycles()
    described = ["; ".join(f"{a} -> {b}" for a in c for b in sorted(GRAPH[a] & set(c)))
                 for c in cycles]
    assert not cycles, "import cycles:\n" + "\n".join(described)


# What a layer may not import: the arrow goes from the user's objects down to the
# generated code, never back.
FORBIDDEN = {
    "multibody.codegen": ["multibody.integrators", "multibody.system", "multibody.analysis",
                          "multibody.ensemble", "multibody.viz", "multibody.plot",
                          "multibody.cli", "multibody.pydy_api"],
    "multibody.integrators": ["multibody.system", "multibody.analysis", "multibody.ensemble",
                              "multibody.viz", "multibody.plot", "multibody.cli"],
    "multibody.formulation": ["multibody.codegen", "multibody.integrators", "multibody.system"],
    "multibody.equations": ["multibody.formulation", "multibody.codegen", "multibody.system"],
    "multibody.viz": ["multibody.cli"],
    # What System hands its verbs and checks to takes the System as an argument.
    "multibody.analysis": ["multibody.system", "multibody.integrators", "multibody.ensemble",
                           "multibody.viz", "multibody.cli"],
    "multibody.ensemble": ["multibody.system", "multibody.viz", "multibody.cli"],
    "multibody.model_numbers": ["multibody.system", "multibody.integrators",
                                "multibody.analysis", "multibody.ensemble"],
    "multibody.system_state": ["multibody.system", "multibody.integrators",
                               "multibody.analysis", "multibody.ensemble"],
    # Design runs on the equations, the generated code and the integrators; the
    # System hands it the model.
    "multibody.optimize": ["multibody.system", "multibody.analysis", "multibody.ensemble",
                           "multibody.viz", "multibody.plot", "multibody.cli",
                           "multibody.pydy_api", "multibody.models"],
    # Contact is laws in the model's symbols (impulses, modes, compliant loads); the runs
    # (integrators.hybrid) and the System build on it.
    "multibody.contact": ["multibody.system", "multibody.codegen", "multibody.integrators",
                          "multibody.analysis", "multibody.ensemble", "multibody.viz",
                          "multibody.plot", "multibody.cli", "multibody.pydy_api",
                          "multibody.models", "multibody.optimize", "multibody.opty"],
    # opty's API is a front of the optimizer's, for the user alone.
    "multibody.opty": ["multibody.system", "multibody.analysis", "multibody.ensemble",
                       "multibody.viz", "multibody.plot", "multibody.cli",
                       "multibody.pydy_api", "multibody.models"],
}


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_a_layer_does_not_import_what_builds_on_it(layer):
    bad = sorted(f"{m} -> {t}" for m in GRAPH if m == layer or m.startswith(layer + ".")
                 for t in GRAPH[m]
                 if any(t == f or t.startswith(f + ".") for f in FORBIDDEN[layer]))
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("package", sorted(m for m, (_, pkg) in MODULES.items() if pkg))
def test_every_package_says_what_it_owns(package):
    path, _ = MODULES[package]
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))
    assert doc and len(doc.split()) >= 12, f"{path}: no docstring that says what it owns"


@pytest.mark.parametrize("module", sorted(m for m, (_, pkg) in MODULES.items() if not pkg))
def test_every_module_says_its_job(module):
    path, _ = MODULES[module]
    assert ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))), \
        f"{path}: no docstring that says its job"


#: Packages above the System's verbs: only who builds on them may import them.
IMPORTED_ONLY_BY = {
    # The models build Systems and their scenes: a module below the System that
    # imported one would close a loop through everything.
    "multibody.models": ("multibody.demos", "multibody.cli"),
    # Design is a verb of the System's (System.optimal_control) and of the command line;
    # the catalog's problems, the demos and opty's API build on it.
    "multibody.optimize": ("multibody.system", "multibody.cli", "multibody.models",
                           "multibody.demos", "multibody.opty"),
    # opty's API is for the user's scripts: nothing in multibody imports it.
    "multibody.opty": (),
}


@pytest.mark.parametrize("package", sorted(IMPORTED_ONLY_BY))
def test_a_package_above_the_system_is_imported_only_from_above(package):
    allowed = (package, *IMPORTED_ONLY_BY[package])
    bad = sorted(f"{m} -> {t}" for m in GRAPH for t in GRAPH[m]
                 if (t == package or t.startswith(package + "."))
                 and not any(m == a or m.startswith(a + ".") for a in allowed))
    assert not bad, "\n".join(bad)
