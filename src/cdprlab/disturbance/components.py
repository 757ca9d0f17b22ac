"""The planar disturbance components: each a frozen dataclass with its own keys of ``[disturbance]``.

A component states ``name`` (its word in ``type``, joined by "+"), ``robots``, ``step`` (the compiled
step that evaluates it: the shared sum of :mod:`cdprlab.disturbance.sum`) and its description (the
first docstring line); ``check(source, base_dir)`` validates what the field rules cannot state and
returns the component to run; ``contribute(parts, seed)`` writes its part into the
:class:`~cdprlab.disturbance.sum.WrenchSum`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from cdprlab import config
from cdprlab.config import field
from cdprlab.disturbance.sum import STEP, WrenchSum
from cdprlab.errors import ConfigError

Vec3 = tuple[float, float, float]


class Component:
    """Shared defaults of the planar components."""

    name: ClassVar[str] = ""
    robots: ClassVar[tuple[str, ...]] = ("planar",)
    step: ClassVar[str] = STEP

    @classmethod
    def description(cls) -> str:
        """The first line of the class docstring."""
        return (cls.__doc__ or "").strip().splitlines()[0]

    def check(self, source: str, base_dir: Path | None = None) -> Any:
        """The component to run (ConfigError on a problem the field rules cannot state)."""
        return self

    def contribute(self, parts: WrenchSum, seed: np.random.SeedSequence) -> None:  # pragma: no cover
        """Write this component's part of w_d(t) into ``parts``."""
        raise NotImplementedError


@dataclass(frozen=True)
class Sinusoid(Component):
    """amplitude_k sin(2 pi frequency_k t + phase_k) per axis k (fx, fy, mz)."""

    amplitude: Vec3 = field((0.0, 0.0, 0.0), doc="sinusoid amplitude per axis (N, N, N m)")
    frequency: Vec3 = field((0.5, 0.5, 0.5), check="nonnegative", doc="sinusoid frequency per axis (Hz)")
    phase: Vec3 = field((0.0, 0.0, 0.0), doc="sinusoid phase per axis (rad)")

    name: ClassVar[str] = "sinusoid"

    def contribute(self, parts: WrenchSum, seed: np.random.SeedSequence) -> None:
        """Its amplitude, angular frequency and phase per axis."""
        parts.sines[:, 0] = self.amplitude
        parts.sines[:, 1] = 2 * np.pi * np.asarray(self.frequency)
        parts.sines[:, 2] = self.phase


@dataclass(frozen=True)
class Step(Component):
    """``step_value`` added from ``step_time`` on."""

    step_time: float = field(5.0, check="nonnegative", doc="time of the step (s)")
    step_value: Vec3 = field((0.0, 0.0, 0.0), doc="step size per axis (N, N, N m)")

    name: ClassVar[str] = "step"

    def contribute(self, parts: WrenchSum, seed: np.random.SeedSequence) -> None:
        """One step row."""
        parts.steps.append([self.step_time, *self.step_value])


@dataclass(frozen=True)
class RandomWrench(Component):
    """Band-limited Gaussian noise: white noise through a 4th-order Butterworth low-pass (zero-phase), per axis.

    Scaled to ``random_std`` per axis, seeded from the experiment's seed, sampled every 1 ms.
    """

    random_std: Vec3 = field((0.0, 0.0, 0.0), check="nonnegative", doc="standard deviation per axis")
    random_bandwidth: float = field(5.0, check="positive", doc="cut-off of the band-limited noise (Hz)")

    name: ClassVar[str] = "random"

    def contribute(self, parts: WrenchSum, seed: np.random.SeedSequence) -> None:
        """The filtered noise, tabulated over the run."""
        from scipy.signal import butter, sosfiltfilt

        from cdprlab.disturbance.sum import TABLE_DT

        n = parts.samples
        rng = np.random.default_rng(seed)
        white = rng.standard_normal((n + 2000, 3))
        sos = butter(4, self.random_bandwidth, fs=1.0 / TABLE_DT, output="sos")
        noise = sosfiltfilt(sos, white, axis=0)[1000 : 1000 + n]
        noise /= noise.std(axis=0)
        parts.add_table(noise * np.asarray(self.random_std))


@dataclass(frozen=True)
class CsvWrench(Component):
    """A table with columns t, fx, fy, mz, linearly interpolated, zero outside its times."""

    file: str = field("", doc="CSV with columns t, fx, fy, mz")

    name: ClassVar[str] = "csv"

    def check(self, source: str, base_dir: Path | None = None) -> CsvWrench:
        """The file read and checked now (not in the middle of a run); its path made absolute."""
        if not self.file:
            raise ConfigError(source, "disturbance.file", "type includes 'csv' but no file is given")
        path = Path(self.file)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        load_csv(path, source)
        return CsvWrench(file=str(path.resolve()))

    def contribute(self, parts: WrenchSum, seed: np.random.SeedSequence) -> None:
        """The file's wrench, tabulated over the run."""
        from cdprlab.disturbance.sum import TABLE_DT

        data = load_csv(Path(self.file), self.file)
        ts = np.arange(parts.samples) * TABLE_DT
        values = np.zeros((parts.samples, 3))
        for k in range(3):
            values[:, k] += np.interp(ts, data[:, 0], data[:, k + 1], left=0.0, right=0.0)
        parts.add_table(values)


def load_csv(path: Path, source: str) -> np.ndarray:
    """The CSV's rows (t, fx, fy, mz); ConfigError on bad input."""
    return config.read_time_table(path, source, "disturbance.file", ("t", "fx", "fy", "mz"), start_at_zero=False)
