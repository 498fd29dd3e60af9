"""The example controllers of docs/controllers.md, importable (``example_controllers:PythonR1``,
``example_controllers:QLearner``) by the tests and by Dask workers: the classes (and the
imports they need) are read from the page's Python blocks, so the tests run the code the page
shows, not a copy of it."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

PAGE = Path(__file__).resolve().parents[1] / "docs" / "controllers.md"
FENCE = "```python\n"


def _definitions(text: str) -> ast.Module:
    """The imports and class definitions of every runnable python block of the page."""
    body: list[ast.stmt] = []
    for chunk in text.split(FENCE)[1:]:
        code = chunk.split("```", 1)[0]
        tree = ast.parse(code)
        body += [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom | ast.ClassDef)]
    return ast.Module(body=body, type_ignores=[])


exec(compile(_definitions(PAGE.read_text(encoding="utf-8")), str(PAGE), "exec"), globals())

PythonR1: Any
QLearner: Any
