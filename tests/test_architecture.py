"""Layout rules of the library source, checked on its syntax trees.

Every function of lmi_gimc (methods and nested functions included) fits in
``MAX_FUNCTION_LINES`` lines, counted from its ``def`` line to its last line
(docstring included, decorators not).
"""

from __future__ import annotations

import ast
from pathlib import Path

import lmi_gimc

MAX_FUNCTION_LINES = 80

PACKAGE = Path(lmi_gimc.__file__).parent


def _long_functions(path: Path, limit: int) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            if length > limit:
                rel = path.relative_to(PACKAGE.parent)
                out.append(f"{rel}:{node.lineno} {node.name} ({length} lines)")
    return out


def test_the_check_sees_the_package():
    files = sorted(PACKAGE.rglob("*.py"))
    assert PACKAGE / "synthesis" / "conic.py" in files
    # with a limit of one line every function is reported, methods included
    found = " ".join(_long_functions(PACKAGE / "synthesis" / "conic.py", 1))
    assert " unit_objective (" in found and " solve (" in found


def test_no_function_exceeds_the_limit():
    offenders = [f for path in sorted(PACKAGE.rglob("*.py"))
                 for f in _long_functions(path, MAX_FUNCTION_LINES)]
    assert not offenders, (f"functions over {MAX_FUNCTION_LINES} lines (split them into "
                           "stages, or trim the docstring):\n" + "\n".join(offenders))
