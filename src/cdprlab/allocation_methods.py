"""Allocation objectives and fallbacks: the ``method`` and ``fallback`` keys of ``[allocation]``.

Within the admissible tensions lo <= tau <= hi with J^T u = v, an *objective* picks one point: the
compiled allocators (:mod:`cdprlab.tension`: closed form for one degree of redundancy, the QP / LP
for more) take it as data, the tension vector ``target`` the least-distance problem
min ||tau - target||_2 aims at and whether to first shrink the set to its Chebyshev centres
(``centered``). A *fallback* says what an infeasible step does (the admissible set is empty; the
step is counted and recorded as an event either way): ``holds`` keeps the previous internal force,
else the allocator returns the least largest bound violation; ``stops`` ends the run.

Each is a frozen dataclass carrying its metadata (its objective or behaviour in words, the robot
kinds it exists for); :data:`OBJECTIVES` and :data:`FALLBACKS` are the one list of each, read by the
experiment parser, the allocators and the docs. A spatial robot's allocator (:mod:`cdprlab.allocation`)
computes the least 2-norm tensions only, and on an infeasible step goes on with the least-norm exact
tensions (leaving their bounds, recorded) unless the fallback stops.
Adding an objective or a fallback is one class plus one registry line (docs/extending.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from cdprlab.errors import ConfigError


@dataclass(frozen=True)
class MinTension:
    """The smallest tensions: least ||tau||_2 (for one degree of redundancy one cable sits at lo)."""

    name: ClassVar[str] = "min-tension"
    objective: ClassVar[str] = "minimise ||tau||_2 subject to the bounds"
    robots: ClassVar[tuple[str, ...]] = ("planar", "spatial")
    centered: ClassVar[bool] = False

    def target(self, lo: float, hi: float) -> float:
        """The tension (N, every cable) the least-distance problem aims at."""
        return 0.0


@dataclass(frozen=True)
class ClosedForm:
    """Pott's (2009) closed form: tensions nearest the middle of the bounds, projected into the admissible set."""

    name: ClassVar[str] = "closed-form"
    objective: ClassVar[str] = "minimise ||tau - (lo + hi)/2||_2 subject to the bounds"
    robots: ClassVar[tuple[str, ...]] = ("planar",)
    centered: ClassVar[bool] = False

    def target(self, lo: float, hi: float) -> float:
        """The middle of the bounds (N)."""
        return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Centered:
    """The centre of the admissible set: furthest from every bound (in null-space coordinates)."""

    name: ClassVar[str] = "centered"
    objective: ClassVar[str] = (
        "the Chebyshev centre of the admissible set in null-space coordinates (r = 1: the middle of the "
        "lambda interval); of several centres the one nearest (lo + hi)/2"
    )
    robots: ClassVar[tuple[str, ...]] = ("planar",)
    centered: ClassVar[bool] = True

    def target(self, lo: float, hi: float) -> float:
        """The middle of the bounds (N): the tie-break among centres, and the aim when the set is unbounded."""
        return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Closest:
    """Least largest violation: the allocation whose worst bound violation is smallest, then the objective's."""

    name: ClassVar[str] = "closest"
    behaviour: ClassVar[str] = (
        "go on with the allocation of least largest bound violation (spatial: the least-norm exact tensions)"
    )
    robots: ClassVar[tuple[str, ...]] = ("planar", "spatial")
    holds: ClassVar[bool] = False
    stops: ClassVar[bool] = False


@dataclass(frozen=True)
class Hold:
    """Keep the previous internal force (projected onto the current null space)."""

    name: ClassVar[str] = "hold"
    behaviour: ClassVar[str] = "go on with the previous step's internal force"
    robots: ClassVar[tuple[str, ...]] = ("planar",)
    holds: ClassVar[bool] = True
    stops: ClassVar[bool] = False


@dataclass(frozen=True)
class Stop:
    """End the run at the first infeasible step (its allocation is that of ``closest``)."""

    name: ClassVar[str] = "stop"
    behaviour: ClassVar[str] = "end the run (status stopped-infeasible)"
    robots: ClassVar[tuple[str, ...]] = ("planar", "spatial")
    holds: ClassVar[bool] = False
    stops: ClassVar[bool] = True


#: method name -> objective dataclass (the one list of allocation objectives)
OBJECTIVES: dict[str, Any] = {"min-tension": MinTension, "centered": Centered, "closed-form": ClosedForm}
#: fallback name -> fallback dataclass (the one list of infeasible-step behaviours)
FALLBACKS: dict[str, Any] = {"closest": Closest, "hold": Hold, "stop": Stop}
#: either registry's entries (frozen dataclasses with the ClassVars above)
Objective = Any
Fallback = Any


def objective(name: str, source: str = "", key: str = "allocation.method") -> Objective:
    """The objective called ``name``; ConfigError listing the registered ones otherwise."""
    return _pick(OBJECTIVES, name, source, key)


def fallback(name: str, source: str = "", key: str = "allocation.fallback") -> Fallback:
    """The fallback called ``name``; ConfigError listing the registered ones otherwise."""
    return _pick(FALLBACKS, name, source, key)


def _pick(registry: dict[str, Any], name: str, source: str, key: str) -> Any:
    if not isinstance(name, str) or name not in registry:
        raise ConfigError(source, key, f"unknown {name!r} (known: {', '.join(registry)})")
    return registry[name]()


def check_robot(strategy: Any, robot_kind: str, source: str, key: str) -> None:
    """ConfigError when ``strategy`` (an objective or a fallback) does not exist for ``robot_kind`` robots."""
    if robot_kind not in strategy.robots:
        registry = OBJECTIVES if key.endswith("method") else FALLBACKS
        usable = [k for k, cls in registry.items() if robot_kind in cls.robots]
        raise ConfigError(
            source, key, f"{strategy.name!r} is not available for a {robot_kind} robot (use: {', '.join(usable)})"
        )


def kernel_args(obj: Objective, lo: float, hi: float) -> tuple[bool, float]:
    """(centered, target) as the compiled allocators take them."""
    return bool(obj.centered), float(obj.target(lo, hi))
