"""External disturbance wrenches w_d(t) on the platform (T_d = -w_d in the paper's eq. 2): one registry.

:data:`DISTURBANCES` is the one list of disturbance types, each a frozen dataclass with its keys of
``[disturbance]``, its metadata (description, robot kinds, the compiled step that evaluates it) and
its own checks. Two kinds:

* planar *components* (``sinusoid``, ``step``, ``random``, ``csv``: :mod:`cdprlab.disturbance.components`)
  combine: ``type = "sinusoid+step"`` sums them. Their keys together make the planar section
  :class:`Disturbance` (generated from the registry, so a new component's keys are accepted without a
  second edit); every combination is evaluated by one compiled step (:mod:`cdprlab.disturbance.sum`);
* a *standalone* type (``wrench``, the spatial robots' 6-D sinusoids plus a step,
  :class:`cdprlab.spatial_paths.SpatialWrench`) is its own section with its own step.

``none`` is no disturbance. Adding a component is one class plus one registry line
(docs/extending.md, "Add a disturbance").
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab import config
from cdprlab.core.component import Built
from cdprlab.disturbance.components import Component, CsvWrench, RandomWrench, Sinusoid, Step
from cdprlab.disturbance.sum import STEP, WrenchSum, disturbance_wrench
from cdprlab.errors import ConfigError
from cdprlab.spatial_paths import SpatialWrench

NONE = "none"
#: type name -> disturbance dataclass (the one registry; planar components combine with "+")
DISTURBANCES: dict[str, Any] = {
    "sinusoid": Sinusoid,
    "step": Step,
    "random": RandomWrench,
    "csv": CsvWrench,
    "wrench": SpatialWrench,
}


def components() -> dict[str, Any]:
    """The registered types that combine with "+" (the planar components)."""
    return {k: cls for k, cls in DISTURBANCES.items() if issubclass(cls, Component)}


def _build(self: Any, duration: float, seed: np.random.SeedSequence) -> Built:
    """The planar disturbance as a loop component (role ``"wrench"``): its components summed."""
    return disturbance_component(self, duration, seed)


def _section() -> type:
    """The planar [disturbance] section: ``type`` plus every component's keys (a key belongs to one component)."""
    fields: list[tuple[str, Any, Any]] = [
        ("type", str, config.field(NONE, doc=f'"{NONE}" or components joined by "+": {", ".join(components())}'))
    ]
    owner: dict[str, str] = {}
    for name, cls in components().items():
        hints = typing.get_type_hints(cls)  # the annotations are strings in the component's module
        for f in dataclasses.fields(cls):
            if f.name in owner:  # pragma: no cover (a programming error in a new component)
                raise TypeError(f"disturbance key {f.name!r} of {name!r} is already a key of {owner[f.name]!r}")
            owner[f.name] = name
            fields.append((f.name, hints[f.name], dataclasses.field(default=f.default, metadata=f.metadata)))

    def parts(self) -> tuple[str, ...]:
        return () if self.type == NONE else tuple(self.type.split("+"))

    cls = dataclasses.make_dataclass(
        "Disturbance",
        fields,
        frozen=True,
        namespace={"components": property(parts), "build": _build, "__module__": __name__},
    )
    cls.__doc__ = 'External wrench on the platform: components named in ``type`` ("none", or e.g. "sinusoid+step").'
    return cls


#: the planar section (fields: type + the components' keys)
Disturbance: Any = _section()


def _component(dist: Any, name: str) -> Any:
    """The component ``name`` with its keys taken from the section ``dist``."""
    cls = components()[name]
    return cls(**{f.name: getattr(dist, f.name) for f in dataclasses.fields(cls)})


def disturbance_from_mapping(data: dict, source: str, base_dir: Path | None = None) -> Any:
    """The ``[disturbance]`` table: a standalone type (``wrench``) or the planar section; ConfigError on bad input."""
    kind = data.get("type", NONE)
    if isinstance(kind, str) and kind in DISTURBANCES and not issubclass(DISTURBANCES[kind], Component):
        standalone: Any = config.build(DISTURBANCES[kind], data, source, "disturbance")
        return standalone.check(source, base_dir) if hasattr(standalone, "check") else standalone
    dist = config.build(Disturbance, data, source, "disturbance")
    changes: dict[str, Any] = {}
    for part in dist.components:
        if part not in components():
            standalone = [k for k in DISTURBANCES if k not in components()]
            raise ConfigError(
                source,
                "disturbance.type",
                f"unknown component {part!r} (known: {NONE}, {', '.join(components())}; "
                f"on their own: {', '.join(standalone)})",
            )
        checked = _component(dist, part).check(source, base_dir)
        changes.update({f.name: getattr(checked, f.name) for f in dataclasses.fields(checked)})
    return dataclasses.replace(dist, **changes) if changes else dist


def disturbance_component(dist: Any, duration: float, seed: np.random.SeedSequence) -> Built:
    """The planar disturbance as a loop component (role ``"wrench"``): its components summed."""
    parts = WrenchSum(duration)
    present = set(dist.components)
    for name in components():  # registry order: the table's terms are added in a fixed order
        if name in present:
            _component(dist, name).contribute(parts, seed)
    return Built({"wrench": STEP}, parts.arrays(), {"disturbance": dist.type})


def sample(dist: Any, times, seed: int = 0) -> np.ndarray:
    """w_d at the given times, shape (len(times), 3)."""
    ts = np.asarray(times, float)
    data = disturbance_component(dist, float(ts.max(initial=0.0)), np.random.SeedSequence(seed)).data
    out = np.empty((ts.size, 3))
    for k, t in enumerate(ts):
        disturbance_wrench(t, data[0], data[1], data[2], data[3][0], out[k])
    return out


def check_robot(dist: Any, robot_kind: str, source: str) -> None:
    """ConfigError when ``dist`` is not a disturbance for a ``robot_kind`` robot (listing the ones that are)."""
    if isinstance(dist, Disturbance):
        kinds = set.intersection(*(set(components()[p].robots) for p in dist.components)) if dist.components else None
    else:
        kinds = set(dist.robots)
    if kinds is not None and robot_kind not in kinds:
        usable = [k for k, cls in DISTURBANCES.items() if robot_kind in cls.robots]
        raise ConfigError(
            source,
            "disturbance.type",
            f"{dist.type!r} is not a disturbance for a {robot_kind} robot (its types: {NONE}, {', '.join(usable)})",
        )


def describe(cls: Any) -> dict[str, Any]:
    """A disturbance type's metadata: name, description, robots, compiled step, keys, whether it combines."""
    doc = (cls.__doc__ or "").strip().splitlines()[0]
    return {
        "type": next(k for k, v in DISTURBANCES.items() if v is cls),
        "description": doc,
        "robots": getattr(cls, "robots", ("planar",)),
        "step": cls.step,
        "keys": [f.name for f in dataclasses.fields(cls) if f.name != "type"],
        "combines": issubclass(cls, Component),
    }


__all__ = ["DISTURBANCES", "Disturbance", "check_robot", "components", "describe", "disturbance_component", "sample"]
