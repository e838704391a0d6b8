"""Hostile TOML environments nested through dotted keys (``a.a.a... = 1``), which the
parser walks part by part for each key: refused before parsing, fast, in one line naming
the limit, however the parts are written (bare, quoted, spaced, in a table header, in an
inline table)."""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.sim.environment import MAX_DEPTH, SHIPPED, load_environment, parse_environment
from habsom.sim.errors import EnvironmentFileError

runner = CliRunner()
DEEP = f"nested deeper than {MAX_DEPTH} levels"


def _key(parts: int, part: str = "a", sep: str = ".") -> str:
    return sep.join([part] * parts)


FORMS = {
    "bare": lambda n: f"{_key(n)} = 1\n",
    "quoted": lambda n: f"{_key(n, chr(34) + 'a' + chr(34))} = 1\n",
    "spaced": lambda n: f"{_key(n, sep=' . ')} = 1\n",
    "header": lambda n: f"[{_key(n)}]\nx = 1\n",
    "array header": lambda n: f"[[{_key(n)}]]\nx = 1\n",
    "inline table": lambda n: f"t = {{ {_key(n)} = 1 }}\n",
}


def test_a_100000_level_dotted_key_is_refused_fast(tmp_path: Path) -> None:
    deep = tmp_path / "deep.toml"
    deep.write_text(_key(100_000) + " = 1\n")
    assert 190_000 < deep.stat().st_size < 210_000
    t0 = time.perf_counter()
    with pytest.raises(EnvironmentFileError, match=f"line 1: .*{DEEP}"):
        load_environment(deep)
    assert time.perf_counter() - t0 < 1.0
    r = runner.invoke(app, ["sim", "trial", str(deep), "--out", str(tmp_path / "t.csv")])
    assert r.exit_code == 2 and DEEP in " ".join(r.output.split()), r.output
    assert "Traceback" not in r.output and not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("form", FORMS)
def test_every_way_of_writing_a_deep_key_is_refused(form: str) -> None:
    with pytest.raises(EnvironmentFileError, match=DEEP):
        parse_environment(FORMS[form](MAX_DEPTH + 2))


@settings(max_examples=30, deadline=None)
@given(form=st.sampled_from(sorted(FORMS)), parts=st.integers(1, 3 * MAX_DEPTH))
def test_a_key_within_the_limit_gets_past_the_depth_rule(form: str, parts: int) -> None:
    """A key of ``parts`` parts nests ``parts - 1`` tables below where it stands (one more in
    a header's or an inline table's brackets): refused for depth exactly when that is over."""
    text = FORMS[form](parts)
    levels = parts - 1 + (form != "bare" and form != "quoted" and form != "spaced")
    levels += form == "array header"
    with pytest.raises(EnvironmentFileError) as info:
        parse_environment(text)  # never a whole environment: refused for depth or content
    assert (DEEP in str(info.value)) == (levels > MAX_DEPTH), str(info.value)


def test_dots_inside_strings_and_comments_do_not_count() -> None:
    text = resources.files("habsom.sim.environments").joinpath("A.toml").read_text("utf-8")
    dotted = "." * (10 * MAX_DEPTH)
    text = text.replace('name = "A"', f'name = "a{dotted}b"  # c{dotted}d')
    assert parse_environment(text).name == f"a{dotted}b"
    for name in SHIPPED:
        assert load_environment(name).name
