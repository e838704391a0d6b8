"""The command line's errors: habsom's own and file errors are one line with exit code 2, a
bug keeps its traceback, and the library's parameter names are shown as the command's flags."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path
from typing import Annotated

import pytest
import typer
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

import habsom
import habsom.datasets
from habsom.cli._common import Flag, OptionError, as_flags, user_errors
from habsom.cli.app import app
from habsom.errors import HabsomError, InputError, MissingExtraError

runner = CliRunner()
SRC = Path(habsom.__file__).parent


def _one_line(output: str) -> str:
    """The one ``error:`` line, the last of the output (notes may come before it)."""
    lines = output.strip().splitlines()
    errors = [s for s in lines if s.startswith("error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0], output
    assert "Traceback" not in output
    return errors[0]


def _toy(exc: BaseException) -> typer.Typer:
    """A command with the shapes of the real ones' parameters, raising ``exc`` in the body."""
    toy = typer.Typer(add_completion=False, pretty_exceptions_enable=False)

    @toy.command()
    def run(
        log: Annotated[Path, typer.Argument(metavar="LOG")],
        every_m: Annotated[float | None, typer.Option("--every-m")] = None,
        max_range_m: Annotated[float | None, typer.Option("--max-range-m")] = None,
        max_range_alias: Annotated[float | None, typer.Option("--max-range", hidden=True)] = None,
        learn: Annotated[bool, typer.Option("--learn/--no-learn")] = True,
        fmt: Annotated[str, typer.Option("--format")] = "auto",
    ) -> None:
        with user_errors():
            raise exc

    @toy.command()
    def other() -> None:  # a second command, so that ``run`` is called by name
        """Nothing."""

    return toy


def test_a_bug_like_value_error_keeps_its_traceback() -> None:
    r = runner.invoke(_toy(ValueError("a bug: index 3 of 2")), ["run", "x.log"])
    assert r.exit_code not in (0, 2)
    assert isinstance(r.exception, ValueError) and "a bug" in str(r.exception)


@pytest.mark.parametrize("bug", [TypeError("bug"), KeyError("bug"), RuntimeError("bug")])
def test_other_bugs_keep_their_traceback(bug: Exception) -> None:
    r = runner.invoke(_toy(bug), ["run", "x.log"])
    assert r.exit_code not in (0, 2) and r.exception is bug


def test_a_real_command_does_not_swallow_a_value_error(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(name: str) -> Path:
        raise ValueError(f"a bug while looking up {name}")

    monkeypatch.setattr(habsom.datasets, "dataset_path", broken)
    r = runner.invoke(app, ["datasets", "uci-24"])
    assert r.exit_code not in (0, 2) and isinstance(r.exception, ValueError)
    assert "error:" not in r.output


def test_a_habsom_error_is_one_line_with_exit_code_2() -> None:
    r = runner.invoke(app, ["datasets", "nope"])
    assert r.exit_code == 2
    assert "no data set 'nope'" in _one_line(r.output)


@pytest.mark.parametrize(
    "exc",
    [
        InputError("the log holds no scans"),
        OptionError("--save: a fleet run keeps no per-log model"),
        MissingExtraError.of("dask", "Dask is needed"),
        FileNotFoundError("x.log: no such file"),
        HabsomError("any error of habsom's own"),
    ],
)
def test_habsom_and_file_errors_are_one_line(exc: Exception) -> None:
    r = runner.invoke(_toy(exc), ["run", "x.log"])
    assert r.exit_code == 2
    assert _one_line(r.output) == f"error: {exc}"


def test_a_missing_third_party_module_is_one_line_but_a_missing_habsom_module_is_a_bug() -> None:
    missing = ModuleNotFoundError("No module named 'websockets'", name="websockets")
    r = runner.invoke(_toy(missing), ["run", "x.log"])
    assert r.exit_code == 2 and "No module named 'websockets'" in _one_line(r.output)
    ours = ModuleNotFoundError("No module named 'habsom.nope'", name="habsom.nope")
    r = runner.invoke(_toy(ours), ["run", "x.log"])
    assert r.exit_code not in (0, 2) and r.exception is ours


def test_parameter_names_are_shown_as_the_commands_flags() -> None:
    exc = InputError(
        "`every_m` needs odometry; max_range=-1.0 must be positive; learn=False; "
        "`log` is empty; fmt='x' is unknown; `every_k` and seed=3 are not this command's"
    )
    r = runner.invoke(_toy(exc), ["run", "x.log"])
    assert r.exit_code == 2
    assert _one_line(r.output) == (
        "error: --every-m needs odometry; --max-range-m -1.0 must be positive; --no-learn; "
        "LOG is empty; --format 'x' is unknown; `every_k` and seed=3 are not this command's"
    )


def test_only_habsom_errors_are_rewritten() -> None:
    r = runner.invoke(_toy(FileNotFoundError("`every_m`/max_range=1: no such file")), ["run", "a"])
    assert _one_line(r.output) == "error: `every_m`/max_range=1: no such file"


def test_names_inside_words_and_paths_are_left_alone() -> None:
    table = {"ring": Flag("--ring"), "every_m": Flag("--every-m")}
    text = "data/ring=3.csv: spring=2, every_ms=1, `every_mx`, `ring`s, ring=4"
    assert (
        as_flags(text, table)
        == "data/ring=3.csv: spring=2, every_ms=1, `every_mx`, --rings, --ring 4"
    )


@given(st.text(alphabet=st.characters(blacklist_characters="`=")))
def test_a_message_naming_no_parameter_is_unchanged(text: str) -> None:
    table = {"ring": Flag("--ring"), "ranges": Flag("--ranges", on="--ranges", off="--inputs")}
    assert as_flags(text, table) == text


def test_the_real_commands_map_the_library_names(tmp_path: Path) -> None:
    uci = str(habsom.datasets.dataset_path("uci-24"))
    out = tmp_path / "never.csv"
    r = runner.invoke(app, ["score", uci, "--out", str(out), "--max-range-m", "-1"])
    assert r.exit_code == 2 and not out.exists()
    line = _one_line(r.output)
    assert "--max-range-m -1.0 must be above 0" in line and "max_range=" not in line


def _error_classes() -> list[tuple[str, str]]:
    found = []
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            if isinstance(node, ast.ClassDef) and node.name.endswith(("Error", "Exception")):
                module = ".".join(path.relative_to(SRC.parent).with_suffix("").parts)
                found.append((module.removesuffix(".__init__"), node.name))
    return found


def test_the_error_classes_are_found() -> None:
    names = {name for _, name in _error_classes()}
    assert {"HabsomError", "InputError", "EvaluationError", "TransportError"} <= names


@pytest.mark.parametrize(("module", "name"), _error_classes())
def test_every_error_class_of_habsom_is_a_habsom_error(module: str, name: str) -> None:
    cls = getattr(importlib.import_module(module), name)
    assert issubclass(cls, HabsomError), f"{module}.{name} does not derive from HabsomError"


@pytest.mark.parametrize(("given", "shown"), [("ranges", "--ranges"), ("inputs", "--inputs")])
def test_a_value_spelled_as_a_flag_is_shown_as_that_flag(given: str, shown: str) -> None:
    table = {"ranges": Flag("--ranges", on="--ranges", off="--inputs")}
    assert as_flags(f"read them as {given}: kind='{given}'", table) == (
        f"read them as {given}: {shown}"
    )
    assert as_flags(f"kind='{given}'", {}) == f"kind='{given}'"
