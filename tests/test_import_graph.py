"""The package's import graph: every module imports on its own, and no module-level cycle.

Edges are the imports a module runs when it is imported (module level, not under
``TYPE_CHECKING``, not inside functions); ``from habsom.io import x`` counts as an edge to
``habsom.io.x`` when ``x`` is a submodule, else to ``habsom.io``. The implicit import of a
parent package is not an edge.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import habsom

ROOT = Path(habsom.__file__).parent


def _module_name(path: Path) -> str:
    parts = ("habsom", *path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _top_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    found: list[ast.Import | ast.ImportFrom] = []
    todo: list[ast.stmt] = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append(node)
        elif isinstance(node, ast.If) and not _is_type_checking(node):
            todo.extend(node.body + node.orelse)
        elif isinstance(node, ast.Try):
            todo.extend(node.body + node.orelse + node.finalbody)
            for h in node.handlers:
                todo.extend(h.body)
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports when it is imported."""
    graph: dict[str, set[str]] = {}
    for name, path in MODULES.items():
        is_pkg = path.name == "__init__.py"
        edges: set[str] = set()
        for node in _top_level_imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                edges.update(a.name for a in node.names if a.name in MODULES)
                continue
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            if target not in MODULES:
                continue
            subs = {f"{target}.{a.name}" for a in node.names} & MODULES.keys()
            edges.update(subs or {target})
            if len(subs) < len(node.names):
                edges.add(target)
        edges.discard(name)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first == last), or ``None``."""
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return [*stack[stack.index(m) :], m]
            if m not in state and (c := visit(m)):
                return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (c := visit(n)):
            return c
    return None


def test_cycle_finder_finds_a_planted_cycle() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_graph_sees_relative_and_submodule_imports() -> None:
    graph = import_graph()
    assert "habsom.cli.curves" in graph["habsom.cli.app"]
    assert "habsom.models.som" in graph["habsom"]


def test_no_import_cycle() -> None:
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_every_module_imports_alone() -> None:
    """Each module imported first, in a fresh interpreter state for the package.

    Importing ``habsom.a.b`` first imports ``habsom.a`` first; where that import has loaded
    ``habsom.a.b`` already, importing ``habsom.a.b`` first runs exactly the same code, checked
    with ``habsom.a`` (names sort parents first), and is not run again."""
    code = (
        "import importlib, sys\n"
        "failed = []\n"
        "loaded = {}  # module -> the package's modules loaded by importing it first\n"
        f"for name in {sorted(MODULES)!r}:\n"
        "    parent = name.rpartition('.')[0]\n"
        "    if name in loaded.get(parent, ()):\n"
        "        loaded[name] = loaded[parent]\n"
        "        continue\n"
        "    for m in [m for m in sys.modules if m == 'habsom' or m.startswith('habsom.')]:\n"
        "        del sys.modules[m]\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except ImportError as exc:\n"
        "        if 'partially initialized' in str(exc) or exc.name in (None, name) "
        "or (exc.name or '').startswith('habsom'):\n"
        "            failed.append(f'{name}: {exc}')\n"
        "        continue\n"
        "    loaded[name] = {m for m in sys.modules if m == 'habsom' or m.startswith('habsom.')}\n"
        "print('\\n'.join(failed))\n"
        "sys.exit(1 if failed else 0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
