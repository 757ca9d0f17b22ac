"""Registries whose entries are imported on first lookup.

A registry maps a name to an object given as ``"module:attribute"``; listing its names, checking
membership and writing the names into an error message import nothing, so ``cdprlab run`` of a planar
experiment does not import (and decorate the compiled kernels of) the spatial and cable modules
(docs/performance-log.md, "Start-up"). An entry may also be set to the object itself (tests do).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, MutableMapping
from typing import Any


class LazyRegistry(MutableMapping[str, Any]):
    """name -> object; entries given as ``"module:attribute"`` strings are imported when first looked up."""

    def __init__(self, entries: dict[str, str]) -> None:
        self._specs: dict[str, Any] = dict(entries)
        self._loaded: dict[str, Any] = {}

    def __getitem__(self, name: str) -> Any:
        if name not in self._loaded:
            spec = self._specs[name]
            if isinstance(spec, str):
                module, attribute = spec.split(":")
                spec = getattr(importlib.import_module(module), attribute)
            self._loaded[name] = spec
        return self._loaded[name]

    def __setitem__(self, name: str, value: Any) -> None:
        self._specs[name] = value
        self._loaded.pop(name, None)

    def __delitem__(self, name: str) -> None:
        del self._specs[name]
        self._loaded.pop(name, None)

    def __iter__(self) -> Iterator[str]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def attribute(self, attribute: str) -> Any:
        """The entry whose object is named ``attribute`` (a module's lazy ``__getattr__``)."""
        for name, spec in self._specs.items():
            if isinstance(spec, str) and spec.endswith(f":{attribute}"):
                return self[name]
        raise AttributeError(attribute)
