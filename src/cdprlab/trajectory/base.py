"""What every trajectory shares: the component protocol, the smooth start from rest, file paths.

A trajectory is a frozen dataclass whose fields are the keys of ``[trajectory]``; its class states
``robots`` (the robot kinds it is a path for), ``continuity`` (X_d(t) is C^k over the run with the
defaults), ``step`` (its compiled reference step, ``"module:function"``) and its description (the
first docstring line). ``check(source, base_dir)`` validates what the field rules cannot state and
returns the trajectory to run (a file path made absolute); ``arrays(duration, dt)`` builds the
tuple the step reads. :meth:`PathBase.build` makes it a loop component (role ``"reference"``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numba import njit

import cdprlab.jit  # noqa: F401  (the package's cache stamp, before any @njit of this module)
from cdprlab.core.component import Built
from cdprlab.errors import ConfigError

#: values in one reference row per robot kind: [X_d, X_d', X_d''] (planar 3 + 3 + 3; spatial 7 + 6 + 6)
ROW_SIZE = {"planar": 9, "spatial": 19}


class PathBase:
    """The shared methods of the trajectory dataclasses (docs/extending.md, "Add a trajectory")."""

    type: str
    robots: ClassVar[tuple[str, ...]] = ("planar",)
    continuity: ClassVar[int] = 2
    step: ClassVar[str] = ""

    @property
    def smoothness(self) -> str:
        """ "C<k>": X_d(t) and its first k derivatives are continuous over the run."""
        return f"C{self.continuity}"

    @classmethod
    def description(cls) -> str:
        """The first line of the class docstring."""
        return (cls.__doc__ or "").strip().splitlines()[0]

    @property
    def row_size(self) -> int:
        """Values in one reference row of this path (9 planar, 19 spatial)."""
        return ROW_SIZE[self.robots[0]]

    def check(self, source: str, base_dir: Path | None = None) -> Any:
        """The path to run (ConfigError naming ``source`` and the key on a problem the fields cannot state)."""
        return self

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:  # pragma: no cover
        """The arrays the compiled step reads (parameters, tables)."""
        raise NotImplementedError

    def build(self, duration: float, dt: float) -> Built:
        """The path as a loop component (role ``"reference"``) for a run of ``duration`` s sampled every ``dt`` s."""
        return Built({"reference": self.step}, self.arrays(duration, dt), {"trajectory": self.type})


def resolve_file(name: str, source: str, base_dir: Path | None, what: str) -> Path:
    """``name`` as a path (relative paths are relative to ``base_dir``); ConfigError when empty."""
    if not name:
        raise ConfigError(source, "trajectory.file", f"a {what} path needs a file")
    path = Path(name)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    return path


def unit_quaternion(q, source: str, key: str) -> np.ndarray:
    """``q`` normalised; ConfigError naming ``key`` when it is zero or not finite."""
    arr = np.asarray(q, float)
    norm = float(np.linalg.norm(arr))
    if not norm > 0.0 or not np.all(np.isfinite(arr)):
        raise ConfigError(source, key, f"the quaternion {list(arr)} must be finite and non-zero")
    return arr / norm


@njit(cache=True, error_model="numpy", inline="always")
def phase(t, omega, ramp):
    """theta, theta', theta'' of the smooth start: omega(t) ramps from 0 by a quintic smoothstep.

    A velocity jump at t = 0 feeds the Caputo memory of the fractional controller a slowly decaying
    bias (references, sec. 5), so paths that move start from rest; theta is C^3.
    """
    if ramp <= 0.0:
        return omega * t, omega, 0.0
    if t < ramp:
        s = t / ramp
        s2 = s * s
        S = s2 * s2 * (2.5 - 3.0 * s + s2)
        v = s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
        a = s2 * (30.0 - 60.0 * s + 30.0 * s2) / ramp
        return omega * ramp * S, omega * v, omega * a
    return omega * (0.5 * ramp + (t - ramp)), omega, 0.0


@njit(cache=True, error_model="numpy", inline="always")
def zero(out):
    """out[:] = 0 (the planar steps write only the entries their path moves)."""
    for k in range(out.shape[0]):
        out[k] = 0.0
