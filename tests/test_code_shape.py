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


# -- issue 20, item 7: at most 20 `# fmt: skip` markers, no function with more than 6
# positional parameters (self/cls not counted). At the end of issue 20: 0 markers, 0 such
# functions (before: 228 markers, 63 functions).
MAX_FMT_SKIP = 20
MAX_POSITIONAL = 6


def _fmt_skips(source: str) -> int:
    """The ``# fmt: skip`` comments of ``source`` (comments only: not a docstring's mention)."""
    import io
    import tokenize

    tokens = tokenize.generate_tokens(io.StringIO(source).readline)
    return sum(
        1
        for tok in tokens
        if tok.type == tokenize.COMMENT and tok.string.lstrip("#").strip() == "fmt: skip"
    )


def _positional(node: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
    """The positional parameters of ``node`` (``self``/``cls`` not counted)."""
    args = node.args.posonlyargs + node.args.args
    return [a.arg for a in args if a.arg not in ("self", "cls")]


def test_the_counters_of_the_shape_rules_count_what_they_say():
    # the two rules below hold the tree to these counters: check them on known sources
    src = 'x = (1,  2)  # fmt: skip\n"""# fmt: skip in a docstring"""\ny = 3  #fmt: skip\n'
    assert _fmt_skips(src) == 2
    tree = ast.parse(
        "def f(a, b, c, d, e, f, g, *, h): pass\n"
        "class C:\n    def m(self, a, b, c, d, e, f): pass\n"
        "def g(a, /, b, *args, c=1, **kw): pass\n"
    )
    funcs = {n.name: n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
    assert len(_positional(funcs["f"])) == 7
    assert len(_positional(funcs["m"])) == 6
    assert _positional(funcs["g"]) == ["a", "b"]


def test_at_most_20_fmt_skip_markers():
    counts = {
        str(path.relative_to(PACKAGE.parent)): n
        for path in sorted(PACKAGE.rglob("*.py"))
        if (n := _fmt_skips(path.read_text(encoding="utf-8")))
    }
    total = sum(counts.values())
    worst = sorted(counts.items(), key=lambda kv: -kv[1])[:5]
    assert total <= MAX_FMT_SKIP, f"{total} '# fmt: skip' markers (most: {worst})"


def test_no_function_with_more_than_6_positional_parameters():
    many = [
        f"{path}:{node.lineno} {node.name} ({len(_positional(node))})"
        for path, node in _functions()
        if len(_positional(node)) > MAX_POSITIONAL
    ]
    assert not many, "make the rest keyword-only or bundle them: " + "; ".join(many)


def test_test_modules_have_unique_names():
    """pytest imports test modules by basename (no packages under tests/): two files of one
    name make the whole run fail at collection."""
    root = PACKAGE.parent / "tests"
    names = [p.name for p in root.rglob("test_*.py")]
    assert sorted({n for n in names if names.count(n) > 1}) == []
