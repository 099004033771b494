"""Limits that keep the package readable: no module in paper_repro/ (or proofs/, shipped as
paper_repro.proofs) over MAX_MODULE_LINES lines, no
function over MAX_FUNCTION_LINES lines of code (docstrings, comments and blank lines not counted),
no ``assert`` in library code (checks that must survive ``python -O`` raise typed errors), and
imports at the top of each module: none inside a function or class, except in the CLI (paper_repro/cli/),
whose commands import the heavy modules only when they run."""

from __future__ import annotations

import ast
import io
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "paper_repro"
PROOFS = ROOT / "proofs"  # the package paper_repro.proofs (pyproject.toml's package-dir)
MAX_MODULE_LINES = 700
MAX_FUNCTION_LINES = 80


def code_lines(source: str) -> set[int]:
    """Line numbers holding code: not blank, not only a comment, not part of a docstring."""
    lines = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
                            tokenize.ENDMARKER):
            lines.update(range(tok.start[0], tok.end[0] + 1))
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body and \
                isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and \
                isinstance(body[0].value.value, str):
            lines -= set(range(body[0].lineno, body[0].end_lineno + 1))
    return lines


def long_functions(source: str, name: str) -> list[str]:
    """'name:line function (k lines)' for every function with more than MAX_FUNCTION_LINES code lines."""
    code, out = code_lines(source), []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno] + [d.lineno for d in node.decorator_list])
            k = len(code & set(range(first, node.end_lineno + 1)))
            if k > MAX_FUNCTION_LINES:
                out.append(f"{name}:{node.lineno} {node.name} ({k} lines of code)")
    return out


def modules():
    return sorted(p for root in (PACKAGE, PROOFS) for p in root.rglob("*.py") if "__pycache__" not in p.parts)


def test_no_module_is_over_the_limit():
    over = [f"{p.relative_to(PACKAGE.parent)} ({n} lines)" for p in modules()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES]
    assert not over, f"modules over {MAX_MODULE_LINES} lines: {over}"


def test_no_function_is_over_the_limit():
    over = [f for p in modules() for f in long_functions(p.read_text(encoding="utf-8"), str(p.relative_to(PACKAGE.parent)))]
    assert not over, f"functions over {MAX_FUNCTION_LINES} lines of code: {over}"


def test_no_assert_in_library_code():
    found = [f"{p.relative_to(PACKAGE.parent)}:{n.lineno}" for p in modules()
             for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))) if isinstance(n, ast.Assert)]
    assert not found, f"assert in library code (use a typed error): {found}"


def nested_imports(source: str, name: str) -> list[str]:
    """'name:line' for every import statement inside a function or a class body."""
    lines = {inner.lineno for node in ast.walk(ast.parse(source))
             if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
             for inner in ast.walk(node) if isinstance(inner, (ast.Import, ast.ImportFrom))}
    return [f"{name}:{line}" for line in sorted(lines)]


def test_imports_at_the_top_of_library_modules():
    found = [f for p in modules() if "cli" not in p.relative_to(ROOT).parts[1:-1]
             for f in nested_imports(p.read_text(encoding="utf-8"), str(p.relative_to(PACKAGE.parent)))]
    assert not found, f"imports inside functions (move them to the top of the module): {found}"
    nested = "import os\nclass C:\n    def f(self):\n        if True:\n            from . import x\n"
    assert nested_imports(nested, "m") == ["m:5"]


def test_the_counter_counts_code_only():
    """The def line and MAX_FUNCTION_LINES - 1 statements are at the limit, whatever the docstring,
    comments and blank lines around them; two more lines of code go over it."""
    body = "\n".join(f"    x{i} = {i}  # comment" for i in range(MAX_FUNCTION_LINES - 1))
    padding = '    """A docstring\n\n    over lines."""\n    # a comment\n\n'
    assert long_functions(f"def f():\n{padding}{body}\n", "m") == []
    over = f"def f():\n{padding}{body}\n    return (1,\n            2)\n"
    assert long_functions(over, "m") == [f"m:1 f ({MAX_FUNCTION_LINES + 2} lines of code)"]
