"""The size of the path from stored batches to the verdict (issue 22's measure), per module.

The path is every module of ``mspsf.validate`` and ``mspsf.runs`` that the check job
(``mspsf.runs.validate_job``) imports, directly or through others, read from the source with the
import graph of ``tests/test_import_graph.py``; ``--with-update`` adds the reference update's job.
Prints each module's lines (all, code, docstrings, blank) and the totals. No pass/fail.

    .venv/bin/python benchmarks/path_size.py [--with-update]
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_import_graph import _closure, _graph, _modules

JOBS = {"check": "mspsf.runs.validate_job", "update": "mspsf.runs.reference_update"}


def docstring_lines(tree: ast.Module) -> set[int]:
    """Line numbers of every string statement (module, class, function and attribute docstrings)."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        for statement in body if isinstance(body, list) else []:  # a lambda's body is one expression
            if isinstance(statement, ast.Expr) and isinstance(statement.value, ast.Constant):
                if isinstance(statement.value.value, str):
                    lines.update(range(statement.lineno, statement.end_lineno + 1))
    return lines


def module_size(path: Path) -> tuple[int, int, int, int]:
    """(all, code, docstring, blank) lines of one source file: a blank line inside a docstring counts as
    docstring, a comment line as neither code nor docstring nor blank."""
    text = path.read_text()
    lines = text.splitlines()
    docs = docstring_lines(ast.parse(text))
    blank = sum(1 for i, line in enumerate(lines, 1) if not line.strip() and i not in docs)
    comments = sum(1 for i, line in enumerate(lines, 1) if line.strip().startswith("#") and i not in docs)
    return len(lines), len(lines) - blank - comments - len(docs), len(docs), blank


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--with-update", action="store_true", help="add the reference update's job")
    args = parser.parse_args()
    modules, graph = _modules(), _graph()
    jobs = [JOBS["check"], JOBS["update"]] if args.with_update else [JOBS["check"]]
    path = sorted(
        {
            name
            for job in jobs
            for name in _closure(job, graph)
            if name.startswith(("mspsf.validate", "mspsf.runs"))
        }
    )
    totals = [0, 0, 0, 0]
    print(f"{'module':40s} {'all':>6s} {'code':>6s} {'doc':>6s} {'blank':>6s}")
    for name in path:
        size = module_size(modules[name])
        totals = [t + s for t, s in zip(totals, size, strict=True)]
        print(f"{name:40s} " + " ".join(f"{s:6d}" for s in size))
    print(f"{f'{len(path)} modules':40s} " + " ".join(f"{t:6d}" for t in totals))


if __name__ == "__main__":
    main()
