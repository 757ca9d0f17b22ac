"""The import structure: no two modules, and no two folders, import each other (directly or in a loop).

Every import in ``src/cdprlab`` is read from the source (module level, inside functions, under
``TYPE_CHECKING``: the lazy ones tie the modules just the same). A folder (``control/``, ``models/``,
...) is one node as well as its files, so a lower folder that reaches back into a higher one fails
even when no two files form a loop. ``from cdprlab import config`` names the module ``config``, not
the package's face ``cdprlab/__init__.py``.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

import cdprlab

ROOT = Path(cdprlab.__file__).resolve().parent


def _module_file(name: str) -> Path | None:
    base = ROOT.parent.joinpath(*name.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.exists():
            return path
    return None


def _imports(path: Path) -> set[Path]:
    """The cdprlab files that ``path`` imports."""
    found: set[Path] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            subs = [f"{node.module}.{a.name}" for a in node.names]
            named = [s for s in subs if _module_file(s)]
            names = named if len(named) == len(subs) else [node.module, *named]
        for name in names:
            if name.split(".")[0] == "cdprlab" and (target := _module_file(name)) and target != path:
                found.add(target)
    return found


def _node(path: Path, folders: bool) -> str:
    rel = path.relative_to(ROOT)
    if folders and len(rel.parts) > 1:
        return rel.parts[0] + "/"
    return str(rel)


def _cycles(folders: bool) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan's algorithm)."""
    graph: dict[str, set[str]] = {}
    for path in ROOT.rglob("*.py"):
        src = _node(path, folders)
        graph.setdefault(src, set())
        graph[src] |= {_node(t, folders) for t in _imports(path)} - {src}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


@pytest.mark.parametrize("folders", [False, True], ids=["files", "folders"])
def test_no_import_loops(folders):
    assert _cycles(folders) == []


def test_the_reader_sees_a_loop(tmp_path, monkeypatch):
    """The check itself: two files that import each other (one lazily) form a loop."""
    pkg = tmp_path / "cdprlab"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "low.py").write_text("def f():\n    from cdprlab.sub import high\n")
    (pkg / "sub" / "high.py").write_text("from cdprlab import low\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", pkg)
    assert _cycles(folders=False) == [["low.py", "sub/high.py"]]
    assert _cycles(folders=True) == [["low.py", "sub/"]]
