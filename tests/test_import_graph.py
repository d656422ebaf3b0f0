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


VALIDATION_JOBS = ("mspsf.runs.validate_job", "mspsf.runs.reference_update")
"""The command ``mspsf validate`` (the check, and ``--update-reference``): their imports within
``validate`` and ``runs`` are the path from stored batches to the verdict (issue 22)."""
MAX_PARAMETERS = 6
"""The most parameters a function on that path takes besides ``self``, ``cls`` and ``options`` (the
frozen options object that carries every setting)."""


def _closure(start: str, graph: dict[str, set[str]]) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(graph[name])
    return seen


def _passes_on_keywords(function: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Whether ``function`` hands its ``**kwargs`` to a call: a keyword chain, whatever its length."""
    kwarg = function.args.kwarg
    return kwarg is not None and any(
        isinstance(node, ast.Call)
        and any(
            k.arg is None and isinstance(k.value, ast.Name) and k.value.id == kwarg.arg for k in node.keywords
        )
        for node in ast.walk(function)
    )


def _long_signatures(path: Path) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            args = node.args
            names = [a.arg for a in [*args.posonlyargs, *args.args, *args.kwonlyargs]]
            named = [n for n in names if n not in ("self", "cls", "options")]
            where = f"{path.relative_to(PACKAGE.parent)}:{node.lineno} {node.name}"
            if len(named) > MAX_PARAMETERS:
                out.append(f"{where} ({len(named)})")
            if _passes_on_keywords(node):
                out.append(f"{where} (passes **{args.kwarg.arg} on)")
    return out


def test_no_function_on_the_validation_path_takes_more_than_six_parameters():
    """Settings travel in one options object, not in keyword chains (nor ``**kwargs`` handed on). Before
    issue 22's fix this failed on seven functions (fit_shift_factor 10, gaussian_fit 9, fit_attenuation
    9, saa_table 9, plane_tallies 9, saa_profiles 7, with_refit_intervals 7) and on
    on two that handed their ``**kwargs`` on (transport_fwhm_for_dataset, with_refit_intervals)."""
    modules, graph = _modules(), _graph()
    path = sorted(
        m
        for job in VALIDATION_JOBS
        for m in _closure(job, graph)
        if m.startswith(("mspsf.validate", "mspsf.runs"))
    )
    assert len(path) > 20 and {"mspsf.validate.shift_factor", "mspsf.validate.reference_making"} <= set(path)
    long = [line for name in path for line in _long_signatures(modules[name])]
    assert long == [], f"functions with more than {MAX_PARAMETERS} parameters: {long}"
