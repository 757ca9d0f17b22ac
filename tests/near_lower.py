"""A newcomer's allocation objective (docs/extending.md, "Add an allocation method"): least excess tension.

minimise ||tau - t_lo||_2 over the admissible tensions: the tensions closest to the lower bound in the
least-squares sense (min-tension measures from 0; the two differ unless the null space sums to zero).
The compiled allocators take it as data (its target); registered by one line in the test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class NearLower:
    """Least squares excess over the lower bound: least ||tau - lo||_2."""

    name: ClassVar[str] = "near-lower"
    objective: ClassVar[str] = "minimise ||tau - lo||_2 subject to the bounds"
    robots: ClassVar[tuple[str, ...]] = ("planar",)
    centered: ClassVar[bool] = False

    def target(self, lo: float, hi: float) -> float:
        return lo
