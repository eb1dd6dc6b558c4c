"""The package layout, checked from the code's own imports (every import, lazy ones included).

- The top level holds only the core modules, the pipeline and the CLI.
- A stage imports the core and earlier stages only; the core imports no stage.
- No import cycles between modules.
- No private name is imported from another module.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "foldmesh"
TOP_LEVEL = {"__init__", "cli", "pipeline", "model", "errors", "tol", "datatypes"}
CORE = ("geometry", "datatypes", "errors", "tol", "model")
STAGES = ("io", "boundary", "unfold", "surface", "plc", "volume", "report")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(module imported, names imported from it, line) for every import in the file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _module_name(path) if path.name == "__init__.py" else _module_name(path).rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((alias.name, [], node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            out.append((module, [alias.name for alias in node.names], node.lineno))
    return out


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _resolve(module: str, names: list[str], known: dict[str, Path]) -> list[str]:
    """The foldmesh modules an import statement depends on (``from foldmesh import io`` -> foldmesh.io)."""
    if not module.startswith("foldmesh") or (module == "foldmesh" and names == ["__version__"]):
        return []  # the version string is not a dependency on the package's lazy API
    targets = [f"{module}.{n}" for n in names if f"{module}.{n}" in known]
    if module in known and len(targets) < len(names):
        targets.append(module)
    return targets or ([module] if module in known else [])


@functools.lru_cache(maxsize=1)  # parsed once per session, not once per parametrized module (read-only)
def _graph() -> dict[str, set[str]]:
    known = _modules()
    graph: dict[str, set[str]] = {m: set() for m in known}
    for module, path in known.items():
        for target, names, _ in _imports(path):
            graph[module].update(t for t in _resolve(target, names, known) if t != module)
    return graph


def _area(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_top_level_holds_only_core_pipeline_and_cli():
    loose = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem not in TOP_LEVEL)
    assert not loose, f"modules at the package root that belong in a stage or the core: {loose}"


#: Areas that may import any stage: the pipeline, the CLI, the batch runner (many runs on Dask), the package's
#: lazy ``__init__``.  Nothing in the core or a stage imports them (the test below allows no such import).
ORCHESTRATION = ("pipeline", "cli", "batch", "__init__")


@pytest.mark.parametrize("module", sorted(m for m in _modules() if _area(m) not in ORCHESTRATION))
def test_stage_imports_only_core_and_earlier_stages(module):
    area = _area(module)
    assert area in STAGES + ("geometry", "datatypes", "errors", "tol", "model", "datasets"), (
        f"{module}: area {area!r} is neither the core, a stage, the datasets nor orchestration; add it to a list above")
    if area in STAGES:
        allowed = set(CORE) | set(STAGES[: STAGES.index(area) + 1])
    elif area == "datasets":
        allowed = set(CORE) | {"datasets"}
    else:  # the core imports only the core
        allowed = set(CORE) - ({"model"} if area != "model" else set())
        allowed.add(area)
    bad = sorted(t for t in _graph()[module] if _area(t) not in allowed)
    assert not bad, f"{module} ({area}) imports {bad}, outside {sorted(allowed)}"


def test_no_import_cycles():
    graph = _graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    assert not cycles, f"import cycles: {[' -> '.join(c) for c in cycles]}"


def test_no_private_names_imported_across_modules():
    known = _modules()
    bad = []
    for module, path in known.items():
        for target, names, line in _imports(path):
            if target.startswith("foldmesh") and target != module:
                bad += [f"{module}:{line} imports {n} from {target}" for n in names if n.startswith("_")
                        and not n.startswith("__")]
                bad += [f"{module}:{line} imports the private module {target}" for part in target.split(".")
                        if part.startswith("_") and not part.startswith("__")]
    assert not bad, "\n".join(bad)


#: Longest function body (lines of code, the docstring not counted) allowed without a reason in its docstring.
MAX_FUNCTION_LINES = 80


def test_functions_are_short_or_say_why():
    long = []
    for module, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                doc = ast.get_docstring(node) or ""
                body = node.body[1:] if doc and len(node.body) > 1 else node.body
                lines = node.end_lineno - body[0].lineno + 1
                if lines > MAX_FUNCTION_LINES and "long because" not in doc.lower():
                    long.append(f"{module}.{node.name}: {lines} lines")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines with no reason in their docstring: {long}"
