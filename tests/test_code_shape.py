"""Code-shape rules of the house, checked over the whole package: no function in
``swimopt/`` longer than 120 lines (split it into named steps), and no library module
outside the app layer that picks a matplotlib backend."""

import ast
from pathlib import Path

import swimopt

PACKAGE = Path(swimopt.__file__).resolve().parent
MAX_LINES = 120


def _functions():
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield path.relative_to(PACKAGE.parent), node


def test_no_function_over_120_lines():
    long = [
        f"{path}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for path, node in _functions()
        if node.end_lineno - node.lineno + 1 > MAX_LINES
    ]
    assert not long, "split into named steps: " + "; ".join(long)


def test_only_the_app_layer_picks_a_matplotlib_backend():
    offenders = [
        str(path.relative_to(PACKAGE.parent))
        for path in PACKAGE.rglob("*.py")
        if "matplotlib.use(" in path.read_text(encoding="utf-8")
        and path.relative_to(PACKAGE).parts[0] != "app"
    ]
    assert not offenders
