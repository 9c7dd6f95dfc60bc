"""Issue 26's size limits, pinned: no module of ``symswim/`` over 1,500 lines, at most three
functions with more than 60 lines of code (docstring, comments and blank lines aside) and
none over 100 lines in all. Session 9 found ``dwell_guess`` at 108 lines after a docstring
grew; the limit is met by structure (a helper), never by trimming prose."""

import ast
import pathlib

import pytest

import symswim

PACKAGE = pathlib.Path(symswim.__file__).parent


def _functions(path: pathlib.Path, root: pathlib.Path = PACKAGE):
    """``(name, code lines, lines in all)`` of every function and method of one module."""
    src = path.read_text(encoding="utf-8")
    lines = src.splitlines()
    for node in ast.walk(ast.parse(src)):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        first = node.body[0]
        doc = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
            and isinstance(first.value.value, str)
        start = first.end_lineno + 1 if doc else first.lineno
        code = [t for t in lines[start - 1:node.end_lineno]
                if t.strip() and not t.strip().startswith("#")]
        yield f"{path.relative_to(root)}:{node.name}", len(code), \
            node.end_lineno - node.lineno + 1


@pytest.fixture(scope="module")
def modules():
    return sorted(PACKAGE.rglob("*.py"))


def test_no_module_over_1500_lines(modules):
    assert len(modules) > 40
    long = {str(p.relative_to(PACKAGE)): n for p in modules
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > 1500}
    assert not long


def test_function_lengths(modules):
    funcs = [f for p in modules for f in _functions(p)]
    assert len(funcs) > 1000
    over_60 = [f for f in funcs if f[1] > 60]
    assert len(over_60) <= 3, over_60
    assert not [f for f in funcs if f[2] > 100]


def test_the_length_reader_counts_code_apart_from_prose(tmp_path):
    # the check can fail: a function with a long docstring and comments is long in all,
    # short in code
    f = tmp_path / "m.py"
    body = "\n".join(f"    x{i} = {i}" for i in range(61))
    f.write_text('def f():\n    """Doc.\n\n    More.\n    """\n    # a comment\n\n' + body
                 + "\n", encoding="utf-8")
    assert list(_functions(f, tmp_path)) == [("m.py:f", 61, 68)]
