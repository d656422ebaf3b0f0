"""The package's imports run one way (docs/architecture.md): no module imports ``mspsf.cli``, and the
import graph of ``mspsf`` (every import statement, at module level or inside a function) has no
circle. Read from the source with ``ast``, so nothing is imported to check it."""

import ast
from pathlib import Path

import pytest

import mspsf

PACKAGE = Path(mspsf.__file__).parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that ``name`` imports (``from mspsf.x import y`` counts ``mspsf.x.y`` when
    that is a module, else ``mspsf.x``)."""
    found = set()
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(
                    [*package.split(".")[: len(package.split(".")) - node.level + 1], base]
                ).strip(".")
            targets = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names
            ]
        else:
            continue
        found.update(t for t in targets if t in modules and t != name)
    return found


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _circle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle of ``graph`` (its modules in order), or None. A package's ``__init__`` that
    imports its own submodules is not a circle with them."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for target in sorted(graph[node]):
            if node.startswith(target + "."):
                continue  # a submodule's import of its own package's names
            if state.get(target) == 1:
                return [*stack[stack.index(target) :], target]
            if target not in state and (found := visit(target)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_nothing_imports_the_cli():
    importers = sorted(name for name, targets in _graph().items() if "mspsf.cli" in targets)
    assert importers == [], f"modules importing mspsf.cli: {importers}"


def test_the_import_graph_has_no_circle():
    assert _circle(_graph()) is None, " -> ".join(_circle(_graph()))


@pytest.mark.parametrize(
    ("graph", "circle"),
    [
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, ["a", "b", "c", "a"]),
        ({"a": {"b"}, "b": set(), "c": {"a", "b"}}, None),
        ({"p": {"p.x"}, "p.x": {"p"}}, None),
    ],
)
def test_the_circle_finder(graph, circle):
    """The finder itself: a three-module circle is found, a tree is not, nor a package's own names."""
    assert _circle(graph) == circle


LOWER_LAYERS = ("mspsf.scene", "mspsf.model", "mspsf.mc", "mspsf.validate", "mspsf.reports", "mspsf.store")
"""Packages below ``mspsf.runs`` (the orchestration): none imports it."""


def test_nothing_below_the_orchestration_imports_it():
    graph = _graph()
    upward = sorted(
        f"{name} -> {target}"
        for name, targets in graph.items()
        if name.startswith(LOWER_LAYERS)
        for target in targets
        if target.startswith("mspsf.runs")
    )
    assert upward == [], f"imports up to mspsf.runs: {upward}"
