"""Numba settings shared by the compiled kernels."""

from __future__ import annotations

from typing import Any

#: ``@njit(..., **NO_RUNTIME)``: compile without numba's runtime (NRT), so the kernel does no
#: reference counting on its array arguments. Only for kernels that allocate nothing (they
#: work on scratch arrays their caller passes). numba's pruning of the counts fails around
#: calls and early returns; with the runtime, such a kernel paid two atomic operations per
#: array argument per call (docs/performance.md, round 5). ``_nrt`` is numba's flag.
NO_RUNTIME: dict[str, Any] = {"_nrt": False}
