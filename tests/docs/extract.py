"""Find the commands a Markdown page shows, in reading order, for the docs test.

What counts as a command:

- every line of a fenced block whose language is ``bash``, ``sh``, ``shell`` or ``console``
  (``\\`` continues a line; a ``$ `` prompt is dropped; ``#`` comments stay, bash ignores them);
- every fenced ``python`` block, run whole as a script;
- an inline code span in the prose that starts with ``habsom``, ``make``, ``time habsom`` or
  ``.venv/bin/python`` and has an argument (``habsom --help``, not the bare name
  ``habsom reproduce`` used as a noun). A span with a placeholder in capitals (``ENV``,
  ``IN``) is a synopsis, not a command, and is reported as such.

A page marks what must not run, with a reason, in an HTML comment just before the block or
in the paragraph before the span; the marker applies to the next block or span only::

    <!-- docs-test: skip needs a robot on the network -->
    <!-- docs-test: slow runs the whole reproduction (about a minute) -->

``skip`` never runs; ``slow`` runs only in the docs tests marked ``slow`` (``make test-all``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

__all__ = ["Command", "extract", "pages"]

Lang = Literal["bash", "python"]
Mark = Literal["run", "skip", "slow", "synopsis"]

_FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*([\w+-]*)")
_DIRECTIVE = re.compile(r"<!--\s*docs-test:\s*(skip|slow)\b\s*(.*?)\s*-->")
_INLINE = re.compile(r"`([^`\n]+)`")
_CMD_START = re.compile(r"^(time\s+)?(habsom|make|\.venv/bin/python)\s+\S")
_PLACEHOLDER = re.compile(r"(?<![\w-])[A-Z]{2,}(?![\w])|-[A-Z]{2,}\b")
_SHELL = {"bash", "sh", "shell", "console"}


@dataclass(frozen=True)
class Command:
    """One runnable piece of a page."""

    page: str
    line: int
    lang: Lang
    text: str
    mark: Mark = "run"
    reason: str = ""

    @property
    def where(self) -> str:
        return f"{self.page}:{self.line}"


def _is_command(span: str) -> bool:
    if not _CMD_START.match(span):
        return False
    tokens = span.split()
    if tokens[0] == "time":
        tokens = tokens[1:]
    if tokens[0] == "habsom":  # `habsom reproduce` alone names the command
        return len(tokens) >= 3 or any(t.startswith("-") for t in tokens[1:])
    return True


def _shell_lines(body: list[tuple[int, str]]) -> list[tuple[int, str]]:
    out: list[tuple[int, str]] = []
    pending: tuple[int, str] | None = None
    for no, raw in body:
        line = raw.rstrip()
        if pending is None and line.lstrip().startswith("$ "):
            line = line.lstrip()[2:]
        if pending is not None:
            pending = (pending[0], pending[1] + " " + line.strip())
        elif line.strip() and not line.lstrip().startswith("#"):
            pending = (no, line.strip())
        if pending is not None and pending[1].endswith("\\"):
            pending = (pending[0], pending[1][:-1].rstrip())
            continue
        if pending is not None:
            out.append(pending)
            pending = None
    if pending is not None:
        out.append(pending)
    return out


def extract(path: Path, root: Path) -> list[Command]:
    """The commands of one Markdown page, in reading order (see the module docstring)."""
    page = path.relative_to(root).as_posix()
    lines = path.read_text(encoding="utf-8").splitlines()
    found: list[Command] = []
    directive: tuple[Mark, str] | None = None
    i = 0
    while i < len(lines):
        text = lines[i]
        if _DIRECTIVE.fullmatch(text.strip()):
            m = _DIRECTIVE.search(text)
            assert m is not None
            directive = (m.group(1), m.group(2))  # type: ignore[assignment]
            i += 1
            continue
        if m := _FENCE.match(text):
            fence, lang = m.group(2), m.group(3).lower()
            body: list[tuple[int, str]] = []
            i += 1
            while i < len(lines) and not lines[i].strip().startswith(fence):
                body.append((i + 1, lines[i]))
                i += 1
            mark, reason = directive or ("run", "")
            directive = None
            if lang in _SHELL:
                for no, cmd in _shell_lines(body):
                    found.append(Command(page, no, "bash", cmd, mark, reason))
            elif lang == "python" and body:
                code = "\n".join(b for _, b in body)
                found.append(Command(page, body[0][0], "python", code, mark, reason))
            i += 1
            continue
        events = [(m.start(), "mark", m) for m in _DIRECTIVE.finditer(text)]
        events += [(m.start(), "span", m) for m in _INLINE.finditer(text)]
        for _, kind, m in sorted(events, key=lambda e: e[0]):
            if kind == "mark":
                directive = (m.group(1), m.group(2))  # type: ignore[assignment]
                continue
            span = m.group(1).strip()
            if not _is_command(span):
                continue
            if _PLACEHOLDER.search(span):
                found.append(Command(page, i + 1, "bash", span, "synopsis", "placeholder"))
                continue
            mark, reason = directive or ("run", "")
            directive = None
            found.append(Command(page, i + 1, "bash", span, mark, reason))
        i += 1
    return found


def pages(root: Path) -> list[Path]:
    """The README, every page under ``docs/`` and the data sets' notes under ``data/``."""
    found = [root / "README.md"]
    for folder in ("docs", "data"):
        found += sorted((root / folder).rglob("*.md"))
    return [p for p in found if p.is_file() and not p.is_symlink()]
