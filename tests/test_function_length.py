"""Lint guard: no function in core/ or coordasm_wb/ is longer than 100 lines (issue #13, "Stages as steps").

A function's length runs from its `def` line to its last line (docstring and comments included), as
Python's ast reports them.  PENDING lists the long functions another branch is cutting into steps; the
test also fails when one of them is short already, so the list cannot go stale.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIMIT = 100
# (file, function) still being split on branch `typed` (issue #13 item 1); remove each when it lands
PENDING: set[tuple[str, str]] = set()  # design() and load_shape() are steps now (branch typed)


def long_functions(source: str, limit: int = LIMIT) -> list[tuple[str, int, int]]:
    """(name, first line, length in lines) of every function or method in `source` longer than `limit`."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            if length > limit:
                out.append((node.name, node.lineno, length))
    return out


def _offenders() -> dict[tuple[str, str], str]:
    found = {}
    for folder in ("core", "coordasm_wb"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            for name, line, length in long_functions(path.read_text(encoding="utf-8")):
                found[(rel, name)] = f"{rel}:{line} {name}() is {length} lines"
    return found


def test_no_function_is_longer_than_100_lines():
    offenders = _offenders()
    new = [why for key, why in offenders.items() if key not in PENDING]
    assert not new, f"functions longer than {LIMIT} lines (cut them into steps): " + "; ".join(new)
    stale = sorted(f"{f} {n}()" for f, n in PENDING - set(offenders))
    assert not stale, f"no longer long, remove from PENDING: {', '.join(stale)}"


def test_the_measure_counts_lines_from_def_to_end():
    """Hand-made sources: 100 lines pass, 101 fail, a nested function is measured on its own."""
    body = "".join(f"    x{i} = {i}\n" for i in range(99))
    assert long_functions("def ok():\n" + body) == []
    assert long_functions("def long():\n" + body + "    return 0\n") == [("long", 1, 101)]
    nested = (
        "def outer():\n    def inner():\n" + "".join(f"        y{i} = {i}\n" for i in range(100)) + "    return 1\n"
    )
    assert long_functions(nested) == [("outer", 1, 103), ("inner", 2, 101)]
