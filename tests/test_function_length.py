"""Short functions: none in ``src/`` over 100 lines, none in the command line over 60
(a function's lines from its ``def`` to its last, decorators left out)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "habsom"
LIMITS = {"": 100, "cli": 60}  # a folder under src/habsom -> its longest function


def _lengths(root: Path) -> list[tuple[int, str]]:
    out = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                assert node.end_lineno is not None
                where = f"{path.relative_to(SRC.parent)}:{node.lineno} {node.name}"
                out.append((node.end_lineno - node.lineno + 1, where))
    return out


def test_no_function_is_longer_than_its_folder_allows() -> None:
    for folder, limit in LIMITS.items():
        found = _lengths(SRC / folder)
        assert len(found) > 50  # it read the code
        longer = sorted((n, w) for n, w in found if n > limit)
        assert not longer, f"over {limit} lines: {longer}"
