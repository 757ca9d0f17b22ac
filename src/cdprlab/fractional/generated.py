"""Modules generated from a registry (the Caputo and switching dispatchers), under a stable module name.

The loop generator (:mod:`cdprlab.core.loop`) names each generated loop after its hash, which is right for a loop
nobody else calls. A dispatcher is called from other cached functions (a controller's step, a user's ``@njit``
loop); numba's cache of such a caller refers to the dispatcher by module name, so that name must not change when
the registry does: the module is always ``name``, its file (and so numba's cache of it) is keyed by the hash of
its source and of the modules it imports.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType


def _module_source(module: str) -> bytes:
    spec = importlib.util.find_spec(module)
    origin = spec.origin if spec is not None else None
    return Path(origin).read_bytes() if origin and origin.endswith(".py") else module.encode()


def generated_module(name: str, template: str, steps: dict[str, str], depends: tuple[str, ...] = ()) -> ModuleType:
    """The module ``name``: ``template`` with ``from <module> import <function> as <role>`` per entry of ``steps``
    in place of ``{imports}``, written once to the loop cache folder and imported (numba caches beside it)."""
    import numba

    from cdprlab.core.loop import cache_folder, import_generated

    lines = [f"from {m} import {f} as {role}" for role, (m, _, f) in ((r, s.partition(":")) for r, s in steps.items())]
    source = template.format(imports="\n".join(lines))
    digest = hashlib.sha256(f"numba {numba.__version__} python {sys.version}\n{source}".encode())
    for dep in sorted({s.partition(":")[0] for s in steps.values()} | set(depends)):
        digest.update(dep.encode())
        digest.update(_module_source(dep))
    return import_generated(name, cache_folder() / f"{name}_{digest.hexdigest()[:20]}.py", source)
