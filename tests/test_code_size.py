"""Functions that fit on a screen and files that can be read whole (docs/design.md, "Code size")."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "src" / "boxmap").rglob("*.py")) + sorted((ROOT / "data_pipeline").rglob("*.py"))
MAX_FILE_LINES = 450
MAX_FUNCTION_LINES = 80
EXPLAIN_OVER = 60


def _functions(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_files_and_functions_fit_on_a_screen(path):
    text = path.read_text()
    assert len(text.splitlines()) <= MAX_FILE_LINES, f"{path.name}: over {MAX_FILE_LINES} lines"
    for fn in _functions(ast.parse(text)):
        n = fn.end_lineno - fn.lineno + 1
        where = f"{path.name}:{fn.lineno} {fn.name} has {n} lines"
        assert n <= MAX_FUNCTION_LINES, f"{where} (limit {MAX_FUNCTION_LINES})"
        if n > EXPLAIN_OVER:
            doc = ast.get_docstring(fn) or ""
            assert "long because" in doc.lower(), (
                f"{where}: over {EXPLAIN_OVER} needs a reason in its docstring ('Long because ...')")
