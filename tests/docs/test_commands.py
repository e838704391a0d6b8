"""Every command the README and docs show runs as shown (see :mod:`tests.docs.extract` for
what counts and how a page marks a block not to run).

Each page's commands run once, in order, in a fresh copy of the checkout's root, so that a
later command finds what an earlier one wrote (``--save filter.npz`` then ``--state
filter.npz``). The files a page names as the user's own (``log.csv``, ``run.bag``, ...) are
staged small; where a page runs many seeds the test runs fewer (:data:`SMALLER`). Python
blocks run with ``-P``: the folder is not on ``sys.path``, so a block that imported from the
checkout (``tests``, ``benchmarks``) would fail here as it would for a user elsewhere.

Commands also work from any folder, not only the checkout's root. A command that does not
name the checkout (:func:`_of_checkout`) reads the user's files and what habsom ships inside
its install, none of which depends on the folder; what does is a path under a folder the
checkout happens to have (``--out results/uci``: at the root ``results/`` exists, elsewhere
the command must make it) and a data set habsom must find from its install (``habsom
datasets``). Those commands, with the earlier ones of their page that name the same files,
run a second time from an unrelated folder (:func:`away_from_checkout`).

Commands marked ``slow`` run in tests marked ``slow`` (``make test-all``): each page that has
some runs again, whole, with them. ``make test`` runs the pages a user meets first
(:data:`FIRST_PAGES`); every other page's commands are what the command-line tests cover in
smaller runs, so they run, whole, in ``make test-all`` (which CI runs).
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
TIMEOUT_S = 240
SLOW_TIMEOUT_S = 1800  # a whole benchmark or reproduction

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
NEVER = {
    "make test": "the docs test is itself part of make test",
    "make test-all": "the docs test is itself part of make test-all",
    # `pip install -e` from the test's copy would point the environment the tests run in at
    # a temporary folder; what they run after installing runs on its own: `habsom reproduce
    # --out results` (docs/reproduction.md), `benchmarks/bench_filter.py` (docs/filter.md)
    "make run": "reinstalls habsom from the copy into the running environment",
    "make bench": "reinstalls habsom from the copy into the running environment",
}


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
    if cmd.lang == "python":  # -P: the folder is not importable (see the module docstring)
        argv = [sys.executable, "-P", "-c", cmd.text]
        shown = cmd.text.splitlines()[0] + " ..."
    else:
        text, _ = _smaller(cmd.text)
        argv = ["bash", "-e", "-o", "pipefail", "-c", text]
        shown = text
    limit = SLOW_TIMEOUT_S if cmd.mark == "slow" else TIMEOUT_S
    try:
        r = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired:
        return f"{cmd.where}: `{shown}` ran past {limit} s"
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


#: The first part of every path in the checkout: ``results``, ``data``, ``README.md``, ...
TOP = {name.split("/")[0] for name in checkout_files(ROOT)}

_WORD = re.compile(r"""[^\s'"=]+""")
_QUOTED = re.compile(r"""["']([^"'\s]+)["']""")


def _paths(cmd: Command) -> set[str]:
    """The relative paths ``cmd`` names: words with a ``/`` or a file extension."""
    words = _QUOTED.findall(cmd.text) if cmd.lang == "python" else _WORD.findall(cmd.text)
    return {
        w.rstrip(";,)")
        for w in words
        if not w.startswith(("-", "/", "$", "#")) and re.search(r"/|\.[A-Za-z]\w*$", w)
    }


def _depends_on_the_folder(cmd: Command) -> bool:
    """Names a path under a part of the checkout's root (``results/uci``), or a data set
    habsom ships (``habsom datasets``): see the module docstring."""
    under_top = any("/" in p and p.split("/")[0] in TOP for p in _paths(cmd))
    return under_top or (cmd.lang == "bash" and "habsom datasets" in cmd.text)


def away_from_checkout(commands: list[Command]) -> list[Command]:
    """Those of ``commands`` (a page's, in order, none of the checkout) that run a second time
    from an unrelated folder: the ones that depend on the folder, and every earlier one that
    names a path one of those names (``--save f.npz`` before ``--state f.npz``)."""
    keep = [_depends_on_the_folder(c) for c in commands]
    named: set[str] = set()
    for i in reversed(range(len(commands))):
        if not keep[i] and _paths(commands[i]) & named:
            keep[i] = True
        if keep[i]:
            named |= _paths(commands[i])
    return [c for c, k in zip(commands, keep, strict=True) if k]


def _key(c: Command) -> str:
    """What makes two commands the same run: the text, without a comment or a ``time``."""
    shown = c.text.split(" #")[0].strip() if c.lang == "bash" else c.text
    return re.sub(r"^time\s+", "", shown)


def _commands(page: str, where: str, slow: bool) -> list[Command]:
    found = [
        c
        for c in extract(ROOT / page, ROOT)
        if (c.mark == "run" or (c.mark == "slow" and slow))
        and c.text.split("#")[0].strip() not in NEVER
        and not (where == "elsewhere" and _of_checkout(c))
    ]
    once: dict[str, Command] = {}  # `time habsom reproduce --out results` once is enough
    for c in found:
        once.setdefault(_key(c), c)
    commands = list(once.values())
    return away_from_checkout(commands) if where == "elsewhere" else commands


def runnable(page: str, where: str, slow: bool = False) -> list[Command]:
    """The commands of ``page`` that this run executes ``where``, in order, each once;
    ``slow``: with those marked slow, but for a slow command an earlier page runs the same
    (the full benchmark, shown on two pages), unless a later command names what it writes."""
    commands = _commands(page, where, slow)
    if not slow:
        return commands
    earlier = {
        _key(c)
        for other in PAGES[: PAGES.index(page)]
        for c in _commands(other, where, slow=True)
        if c.mark == "slow"
    }
    kept: list[Command] = []
    named: set[str] = set()  # by the commands after
    for c in reversed(commands):
        if c.mark == "slow" and _key(c) in earlier and not _paths(c) & named:
            continue
        kept.append(c)
        named |= _paths(c)
    return kept[::-1]


#: The pages whose commands ``make test`` runs; the others run in ``make test-all``.
FIRST_PAGES = ("README.md",)


def _cases() -> list[tuple[str, str, bool]]:
    """``(page, where, slow)``: the runs of each page, ``slow`` where ``make test`` leaves it out."""
    cases = []
    for page in PAGES:
        for where in ("root", "elsewhere"):
            fast, full = runnable(page, where), runnable(page, where, slow=True)
            if page not in FIRST_PAGES:  # the whole page, once, in make test-all
                cases += [(page, where, True)] * bool(full)
                continue
            cases += [(page, where, False)] * bool(fast) + [(page, where, True)] * (full != fast)
    return cases


CASES = _cases()


def test_the_pages_show_commands() -> None:
    assert ("README.md", "root", False) in CASES and ("README.md", "elsewhere", False) in CASES
    assert len({page for page, _, _ in CASES}) >= 8  # every other page, in make test-all


@pytest.mark.parametrize(
    ("page", "where", "slow"),
    [
        pytest.param(*c, id=f"{c[0]}-{c[1]}" + "-slow" * c[2], marks=[pytest.mark.slow] * c[2])
        for c in CASES
    ],
)
def test_page_commands_run_as_shown(page: str, where: str, slow: bool, tmp_path: Path) -> None:
    commands = runnable(page, where, slow)
    if where == "root":
        cwd = _checkout_copy(tmp_path / "habsom")
        if sys.prefix != sys.base_prefix:  # `make`, `.venv/bin/...`: the running environment
            (cwd / ".venv").symlink_to(sys.prefix)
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


def test_elsewhere_runs_what_depends_on_the_folder_and_what_it_reads() -> None:
    def bash(text: str) -> Command:
        return Command("p.md", 1, "bash", text)

    page = [
        bash("habsom score log.csv --out n.csv --save f.npz"),
        bash("habsom curves --out fig1.png"),
        bash("habsom score more.csv --out m.csv --state f.npz --no-learn"),
        bash("habsom uci --out results/uci --seeds 2"),
        bash("habsom sim trial A --out mine/trial.csv"),
        bash('habsom score "$(habsom datasets uci-24)" --out m.csv --state f.npz'),
    ]
    assert "results" in TOP and "mine" not in TOP
    assert away_from_checkout(page) == [page[0], page[2], page[3], page[5]]
    assert _paths(Command("p.md", 1, "python", 'f.save("results/f.npz"); x = "a b"')) == {
        "results/f.npz"
    }
