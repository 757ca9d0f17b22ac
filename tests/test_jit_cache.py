"""The package stamp of numba's cache (cdprlab.jit): an edited kernel reaches its cached callers in other files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cdprlab
import cdprlab.jit

CALLER = "from numba import njit\nfrom stalepkg.b import g\n\n\n@njit(cache=True)\ndef f(x):\n    return g(x) * 2.0\n"
CALLEE = "from numba import njit\n\n\n@njit(cache=True)\ndef g(x):\n    return x + {}\n"
RUN = """
import sys
from pathlib import Path
if sys.argv[1] == "stamped":
    from cdprlab.jit import install_package_stamp
    install_package_stamp(Path.cwd() / "stalepkg")
from stalepkg.a import f
print(f(1.0))
"""


def _run(folder: Path, mode: str) -> float:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # the in-tree cache, in tmp_path
    env["PYTHONPATH"] = str(folder)
    done = subprocess.run(
        [sys.executable, "-c", RUN, mode], cwd=folder, env=env, capture_output=True, text=True, check=True
    )
    return float(done.stdout.strip())


def _package(folder: Path, increment: float) -> None:
    pkg = folder / "stalepkg"
    pkg.mkdir(exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text(CALLER)
    (pkg / "b.py").write_text(CALLEE.format(increment))


def test_an_edited_callee_reaches_its_cached_caller(tmp_path):
    """f in a.py calls g in b.py; both cached. Edit b and run again: numba alone keeps f's old machine code (the
    control, in its own folder), the package stamp recompiles f."""
    for mode in ("numba", "stamped"):
        folder = tmp_path / mode
        folder.mkdir()
        _package(folder, 1.0)
        assert _run(folder, mode) == 4.0
        _package(folder, 10.0)
        got = _run(folder, mode)
        if mode == "numba":
            assert got == 4.0, "numba now invalidates a cached caller itself: cdprlab.jit's package stamp can go"
        else:
            assert got == 22.0
            assert _run(folder, mode) == 22.0  # and the recompiled f is cached again (loaded, same result)


CHECK = """
import importlib, json, multiprocessing, sys
import numba  # shared by the forked children; no cdprlab module is imported here
from numba.core.registry import CPUDispatcher

def unstamped(name):
    module = importlib.import_module(name)
    out = []
    for attr, value in vars(module).items():
        if isinstance(value, CPUDispatcher) and value._cache is not None and value.__module__ == name:
            if getattr(type(value._cache._impl._locator), "package_root", None) is None:
                out.append(f"{name}.{attr}")
    return out


with multiprocessing.get_context("fork").Pool(1, maxtasksperchild=1) as pool:
    print(json.dumps(sum(pool.map(unstamped, sys.argv[1:], chunksize=1), [])))
"""


def test_every_cached_kernel_of_the_package_carries_the_stamp():
    """Each module that compiles a cached function, imported first in a fresh process (a child forked from one that
    imported numba only), gets the package stamp: it imports cdprlab.jit (or a module that does) before decorating."""
    root = Path(cdprlab.__file__).resolve().parent
    names = sorted(
        ".".join(("cdprlab", *path.relative_to(root).with_suffix("").parts)).removesuffix(".__init__")
        for path in root.rglob("*.py")
        if "__pycache__" not in path.parts and "njit" in path.read_text()
    )
    assert len(names) > 20
    done = subprocess.run([sys.executable, "-c", CHECK, *names], capture_output=True, text=True, check=True)
    assert json.loads(done.stdout) == []


def test_the_fingerprint_follows_the_source(tmp_path):
    _package(tmp_path, 1.0)
    before = cdprlab.jit.source_fingerprint.__wrapped__(tmp_path / "stalepkg")
    (tmp_path / "stalepkg" / "notes.py").write_text("x = 1\n")  # no numba: not part of the stamp
    assert cdprlab.jit.source_fingerprint.__wrapped__(tmp_path / "stalepkg") == before
    _package(tmp_path, 2.0)
    assert cdprlab.jit.source_fingerprint.__wrapped__(tmp_path / "stalepkg") != before


def test_every_compiled_module_a_generated_loop_can_reach_keys_its_file():
    """A generated loop's file is keyed by the sources of the kernel folders and files (core.loop._KERNEL_MODULES,
    _KERNEL_FILES): a compiled top-level module that a kernel file imports (transitively) but that is not in the
    key would leave the cached loop linked to its old machine code after an edit."""
    import ast
    from pathlib import Path

    from cdprlab.core import loop

    root = Path(loop.__file__).resolve().parent.parent
    keyed = {root / name for name in loop._KERNEL_FILES}
    for folder in loop._KERNEL_MODULES:
        keyed |= set((root / folder).glob("*.py"))

    def imported(path: Path) -> set[Path]:
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                parts = name.split(".")
                if parts[0] == "cdprlab" and len(parts) >= 2 and (root / f"{parts[1]}.py").is_file():
                    out.add(root / f"{parts[1]}.py")
        return out

    seen, todo = set(), list(keyed)
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        todo.extend(imported(path) - seen)
    compiled = {p for p in seen if "@njit" in p.read_text() or "@intrinsic" in p.read_text()}
    missing = sorted(p.name for p in compiled - keyed)
    assert not missing, missing
