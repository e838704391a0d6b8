"""Every command the README and docs show runs as shown, from a fresh copy of the checkout's
root and from an unrelated folder (see :mod:`tests.docs.extract` for what counts and how a
page marks a block not to run).

Each page's commands run in order in one folder, so that a later command finds what an
earlier one wrote (``--save filter.npz`` then ``--state filter.npz``). The files a page
names as the user's own (``log.csv``, ``run.bag``, ...) are staged small in both places;
where a page runs many seeds the test runs fewer (:data:`SMALLER`). Commands of the checkout
itself (``make``, ``.venv/bin/python scripts/...``, a file of the checkout such as
``data/ros-laserscan/...``) run from the root only. Commands marked
``slow`` run with ``HABSOM_DOCS_SLOW=1``.
"""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from tests.checkout import checkout_files
from tests.docs.extract import Command, extract, pages

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
SLOW = os.environ.get("HABSOM_DOCS_SLOW") == "1"
TIMEOUT_S = 240

#: (pattern, replacement): the smaller run the test makes of a large one, and why.
SMALLER: list[tuple[re.Pattern[str], str, str]] = [
    (re.compile(r"^(time\s+)?habsom reproduce\b(.*?)(\s--seeds \d+)?(\s.*)?$"), r"\1habsom reproduce\2\4 --seeds 1", "one seed of every configuration"),
    (re.compile(r"--seeds \d+"), "--seeds 2", "two seeds instead of many"),
]  # fmt: skip


def _ranges_csv(path: Path, seed: int) -> None:
    R = np.random.default_rng(seed).uniform(0.2, 6.0, (80, 16))
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"sonar_{i}" for i in range(16)])
        w.writerows(R.round(3).tolist())


def _bag(path: Path, seed: int) -> None:
    from tests.io.bags import write_ranges

    rng = np.random.default_rng(seed)
    rings = rng.uniform(0.3, 5.0, (120, 16))
    xy = np.column_stack([np.linspace(0.0, 3.0, 120), np.zeros(120)])
    write_ranges(path, rings, ros="1", odom=xy)


#: The user's own files the pages name, made small.
INPUTS: dict[str, Callable[[Path, int], None]] = {
    "log.csv": _ranges_csv,
    "more.csv": _ranges_csv,
    "run.bag": _bag,
}


def _checkout_copy(dest: Path) -> Path:
    """The files a fresh clone would have (tracked, plus new files git does not ignore)."""
    for name in checkout_files(ROOT):
        src = ROOT / name
        if not src.exists() and not src.is_symlink():
            continue  # deleted in the working tree
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if src.is_symlink():
            target.symlink_to(os.readlink(src))
        else:
            shutil.copy2(src, target)
    return dest


def _smaller(text: str) -> tuple[str, list[str]]:
    for pattern, repl, reason in SMALLER:  # the first rule that applies
        new = pattern.sub(repl, text)
        if new != text:
            return new, [reason]
    return text, []


#: Commands that never run inside the tests, whatever their mark.
NEVER = {"make test": "the docs test is itself part of make test"}


def _of_checkout(cmd: Command) -> bool:
    """``make``, ``.venv/bin/...``, or a command that reads a file of the checkout by path."""
    if cmd.lang == "python":  # a quoted path to a file of the checkout
        quoted = re.findall(r"[\"']([^\"'\s]+/[^\"'\s]+)[\"']", cmd.text)
        return any((ROOT / q).is_file() for q in quoted)
    if re.match(r"(time\s+)?(make|\.venv/)", cmd.text):
        return True
    return any("/" in t and (ROOT / t).is_file() for t in cmd.text.split())


def _run(cmd: Command, cwd: Path, env: dict[str, str]) -> str | None:
    """``None`` if the command succeeded, else what went wrong."""
    if cmd.lang == "python":
        argv = [sys.executable, "-c", cmd.text]
        shown = cmd.text.splitlines()[0] + " ..."
    else:
        text, _ = _smaller(cmd.text)
        argv = ["bash", "-e", "-o", "pipefail", "-c", text]
        shown = text
    try:
        r = subprocess.run(
            argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT_S
        )
    except subprocess.TimeoutExpired:
        return f"{cmd.where}: `{shown}` ran past {TIMEOUT_S} s"
    if r.returncode != 0:
        tail = (r.stderr or r.stdout).strip().splitlines()[-6:]
        return f"{cmd.where}: `{shown}` exited {r.returncode}:\n    " + "\n    ".join(tail)
    if "Traceback (most recent call last)" in r.stderr:
        return f"{cmd.where}: `{shown}` printed a traceback"
    if re.search(r"^warning:", r.stderr, re.M):
        return f"{cmd.where}: `{shown}` warned: {r.stderr.strip().splitlines()[-1]}"
    return None


PAGES = [p.relative_to(ROOT).as_posix() for p in pages(ROOT)]


def _env(home: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    env["MPLBACKEND"] = "Agg"
    env["HOME"] = str(home)
    env.pop("PYTHONPATH", None)
    return env


def runnable(page: str, where: str) -> list[Command]:
    """The commands of ``page`` that this run executes ``where``, in order, each once."""
    found = [
        c
        for c in extract(ROOT / page, ROOT)
        if (c.mark == "run" or (c.mark == "slow" and SLOW))
        and c.text.split("#")[0].strip() not in NEVER
        and not (where == "elsewhere" and _of_checkout(c))
    ]
    once: dict[str, Command] = {}  # `time habsom reproduce --out results` once is enough
    for c in found:
        once.setdefault(re.sub(r"^time\s+", "", c.text), c)
    return list(once.values())


CASES = [(p, w) for p in PAGES for w in ("root", "elsewhere") if runnable(p, w)]


def test_the_pages_show_commands() -> None:
    assert ("README.md", "root") in CASES and ("README.md", "elsewhere") in CASES
    assert len(CASES) >= 8


@pytest.mark.parametrize(("page", "where"), CASES)
def test_page_commands_run_as_shown(page: str, where: str, tmp_path: Path) -> None:
    commands = runnable(page, where)
    if where == "root":
        cwd = _checkout_copy(tmp_path / "habsom")
        venv = ROOT / ".venv"
        if venv.is_dir():  # `make` and `.venv/bin/...` find the installed environment
            (cwd / ".venv").symlink_to(venv)
    else:
        cwd = tmp_path / "elsewhere" / "work"
        cwd.mkdir(parents=True)
    for seed, (name, make) in enumerate(INPUTS.items()):
        if re.search(rf"(?<![\w/.-]){re.escape(name)}\b", (ROOT / page).read_text()):
            make(cwd / name, seed)
    env = _env(tmp_path)
    failures = [f for c in commands if (f := _run(c, cwd, env)) is not None]
    assert not failures, f"{len(failures)} of {len(commands)} commands failed:\n" + "\n".join(
        failures
    )


def test_every_mark_has_a_reason() -> None:
    for page in PAGES:
        for c in extract(ROOT / page, ROOT):
            if c.mark in ("skip", "slow"):
                assert c.reason, f"{c.where}: a {c.mark} mark needs a reason"


def test_extractor_reads_blocks_spans_marks_and_continuations(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text(
        "Run `habsom curves --out a.png` or see `habsom reproduce` and `habsom score IN`.\n\n"
        "```bash\n$ habsom score a.csv \\\n    --out b.csv   # note\n# a comment\n```\n\n"
        "<!-- docs-test: skip needs a robot -->\n```sh\nhabsom live --dds\n```\n\n"
        "```python\nimport habsom\nprint(habsom)\n```\n\n```toml\nx = 1\n```\n",
        encoding="utf-8",
    )
    got = [(c.line, c.lang, c.mark, c.text) for c in extract(page, tmp_path)]
    assert got == [
        (1, "bash", "run", "habsom curves --out a.png"),
        (1, "bash", "synopsis", "habsom score IN"),
        (4, "bash", "run", "habsom score a.csv --out b.csv   # note"),
        (11, "bash", "skip", "habsom live --dds"),
        (15, "python", "run", "import habsom\nprint(habsom)"),
    ]
    assert _smaller("habsom uci --seeds 20 --out u")[0] == "habsom uci --seeds 2 --out u"
    assert _smaller("time habsom reproduce --out r")[0] == "time habsom reproduce --out r --seeds 1"
    assert (
        _smaller("habsom reproduce --seeds 20 --out r")[0] == "habsom reproduce --out r --seeds 1"
    )


def test_python_reading_a_checkout_file_runs_only_from_the_checkout() -> None:
    bag = "data/ros-laserscan/scan_tools_demo_big.bag"
    assert (ROOT / bag).is_file()
    reads = Command("p.md", 1, "python", f'import habsom\nlog = habsom.io.read_log("{bag}")\n')
    own = Command("p.md", 1, "python", 'open("mine/log.csv")\n')
    assert _of_checkout(reads)
    assert not _of_checkout(own)
