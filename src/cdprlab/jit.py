"""Numba settings shared by the compiled kernels, and the package stamp of their on-disk cache.

numba's cache checks only the source of the function's own file, while a cached function carries the machine
code of every function it calls, so editing one kernel left every cached caller in another file running the old
code (measured: a caller in a.py of an edited b.py kept b's old result). Importing this module makes the cache
stamp of every compiled function of this package also cover the source of every package file that uses numba
(:func:`install_package_stamp`): an edit of any kernel recompiles the package's cached functions. Every module
that compiles a function imports this module first (directly or through :mod:`cdprlab.core.kernels`);
tests/test_jit_cache.py checks both.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path
from typing import Any

from numba.core import caching

#: ``@njit(..., **NO_RUNTIME)``: compile without numba's runtime (its ``_nrt`` flag), so a kernel that
#: allocates nothing does no (atomic) reference counting on its array arguments.
NO_RUNTIME: dict[str, Any] = {"_nrt": False}


class Layout:
    """Named slices of a packed float64 parameter vector, declared once per component.

    ``Layout(alpha=1, Lambda=9)`` gives ``offset["alpha"] == 0``, ``offset["Lambda"] == 1``
    and ``size == 10``; a kernel module binds the offsets to module-level ints (numba reads
    them as compile-time constants) and the Python side fills the vector with :meth:`pack`,
    so the two sides cannot disagree on where a gain lives.
    """

    def __init__(self, **sizes: int) -> None:
        self.sizes = dict(sizes)
        self.offset: dict[str, int] = {}
        start = 0
        for name, size in sizes.items():
            self.offset[name] = start
            start += int(size)
        self.size = start

    def pack(self, **values: Any) -> Any:
        """The packed vector (C-contiguous float64) from one value (scalar or array) per name."""
        import numpy as np

        if set(values) != set(self.sizes):
            raise ValueError(f"expected values for {sorted(self.sizes)}, got {sorted(values)}")
        out = np.empty(self.size)
        for name, size in self.sizes.items():
            arr = np.asarray(values[name], float).ravel()
            if arr.size != size:
                raise ValueError(f"{name}: expected {size} values, got {arr.size}")
            out[self.offset[name] : self.offset[name] + size] = arr
        return out


@functools.cache
def source_fingerprint(root: Path) -> str:
    """sha256 of the path and content of every ``.py`` file under ``root`` that mentions numba."""
    files = []
    for folder, subfolders, names in os.walk(root):
        subfolders[:] = [name for name in subfolders if name != "__pycache__"]  # numba's cache files: thousands
        files += [Path(folder, name) for name in names if name.endswith(".py")]
    digest = hashlib.sha256()
    for path in sorted(files):
        text = path.read_bytes()
        if b"numba" in text:
            digest.update(path.relative_to(root).as_posix().encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def install_package_stamp(root: Path) -> None:
    """Make numba's cache stamp of every function defined under ``root`` (a package folder) its file's stamp and
    :func:`source_fingerprint` of ``root``: locators for numba's user-provided, in-tree and user-wide cache folders,
    put before numba's own, which take the functions defined elsewhere."""
    root = Path(root).resolve()
    locators = _numba("CacheImpl")._locator_classes
    if any(getattr(cls, "package_root", None) == root for cls in locators):
        return
    made = []
    for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator"):
        base = _numba(name)

        class PackageLocator(base):  # type: ignore[valid-type, misc]
            package_root = root

            def get_source_stamp(self):
                return (super().get_source_stamp(), source_fingerprint(self.package_root))

            @classmethod
            def from_function(cls, py_func, py_file):
                if not Path(py_file).resolve().is_relative_to(cls.package_root):
                    return None
                return super().from_function(py_func, py_file)

        PackageLocator.__name__ = PackageLocator.__qualname__ = f"Package{name}"
        made.append(PackageLocator)
    locators[:0] = made


def _numba(name: str) -> Any:
    """numba.core.caching's class ``name`` (numba < 0.61 named it with a leading underscore)."""
    return getattr(caching, name, None) or getattr(caching, f"_{name}")


install_package_stamp(Path(__file__).resolve().parent)
