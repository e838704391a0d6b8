"""The docs' parameter tables, generated from each model's table (``core/params.py``).

``python -m tests.models.param_docs`` rewrites the block between ``<!-- parameters: NAME -->``
and ``<!-- /parameters -->`` in each page of :data:`PAGES`; ``test_param_docs.py`` checks that
the pages hold what this would write.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path
from typing import Any

from habsom.core.params import markdown
from habsom.models.registry import model_class

ROOT = Path(__file__).resolve().parents[2]
#: The page that documents each model's parameters.
PAGES = {"som": ROOT / "docs" / "filter.md", "gwr": ROOT / "docs" / "gwr.md"}


def table(name: str) -> str:
    """The Markdown table of model ``name``: its table, defaults from its constructor and
    parameter dataclass."""
    cls: Any = model_class(name)
    sig = inspect.signature(cls.__init__).parameters
    d = {k: p.default for k, p in sig.items() if p.default is not inspect.Parameter.empty}
    given = cls(1, seed=0).params.to_dict()
    return markdown(cls.PARAMS, {**d, **given})


def pattern(name: str) -> re.Pattern[str]:
    """The generated block of ``name`` in its page."""
    return re.compile(
        rf"(<!-- parameters: {re.escape(name)} -->\n)(.*?)(<!-- /parameters -->)", re.DOTALL
    )


def block(name: str) -> str:
    """What the page holds now between the markers (``""`` when it has none)."""
    m = pattern(name).search(PAGES[name].read_text(encoding="utf-8"))
    return m.group(2) if m else ""


def write() -> None:
    """Rewrite each page's generated block."""
    for name, page in PAGES.items():
        text = page.read_text(encoding="utf-8")
        rows = table(name)

        def fill(m: re.Match[str], rows: str = rows) -> str:
            return m.group(1) + rows + m.group(3)

        new, n = pattern(name).subn(fill, text)
        if n != 1:
            raise SystemExit(f"{page}: no <!-- parameters: {name} --> block")
        page.write_text(new, encoding="utf-8")


if __name__ == "__main__":
    write()
