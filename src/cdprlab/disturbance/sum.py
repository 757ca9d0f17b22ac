"""The compiled step of every planar disturbance: sinusoids + steps + one sampled table, summed.

The planar components (:mod:`cdprlab.disturbance`) each write their part into :class:`WrenchSum`
(sinusoid rows, step rows, or a table sampled every ``TABLE_DT`` seconds from t = 0), so any
combination of them is evaluated by one step, :func:`wrench_step`, and compiles one loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from cdprlab.core.kernels import JIT_INLINE

TABLE_DT = 1e-3  # spacing of the sampled table (s)
STEP = f"{__name__}:wrench_step"


@dataclass
class WrenchSum:
    """The parts the components fill before the run (planar: 3 axes fx, fy, mz)."""

    duration: float
    axes: int = 3
    sines: np.ndarray = field(init=False)  # (axes, 5): amplitude, angular frequency, phase, cos(phase), sin(phase)
    steps: list[list[float]] = field(default_factory=list)  # rows (time, value per axis)
    table: np.ndarray | None = None  # (samples, axes) from t = 0 every TABLE_DT, allocated by the first user

    def __post_init__(self) -> None:
        self.sines = np.zeros((self.axes, 5))

    @property
    def samples(self) -> int:
        """Rows of the sampled table: the run plus two."""
        return int(np.ceil(self.duration / TABLE_DT)) + 2

    def add_table(self, values: np.ndarray) -> None:
        """Add sampled values (samples, axes) to the table."""
        if self.table is None:
            self.table = np.zeros((self.samples, self.axes))
        self.table += values

    def arrays(self) -> tuple[np.ndarray, ...]:
        """(sines, steps (k, 1 + axes), table (one zero row when unused), [table dt]) for :func:`wrench_step`."""
        self.sines[:, 3] = np.cos(self.sines[:, 2])
        self.sines[:, 4] = np.sin(self.sines[:, 2])
        steps = np.array(self.steps, float).reshape(-1, 1 + self.axes)
        table = self.table if self.table is not None else np.zeros((1, self.axes))
        return self.sines, np.ascontiguousarray(steps), np.ascontiguousarray(table), np.array([TABLE_DT])


@njit(cache=True, error_model="numpy")
def disturbance_wrench(t, sines, steps, table, table_dt, out):
    """w_d(t): the external wrench on the platform (N, N, N m).

    The sinusoids are a_k sin(w_k t + p_k) = a_k (sin(w_k t) cos p_k + cos(w_k t) sin p_k)
    (``sines`` rows: a_k, w_k, p_k, cos p_k, sin p_k), so axes with one frequency share one
    sine and cosine (the paper's disturbance: one pair per evaluation instead of 3 sines).
    """
    w_last = np.nan
    sn = 0.0
    cs = 1.0
    for k in range(3):
        amplitude = sines[k, 0]
        if amplitude == 0.0:  # exactly 0, without a sine (most runs have no sinusoid)
            out[k] = 0.0
            continue
        omega = sines[k, 1]
        if omega != w_last:
            sn = np.sin(omega * t)
            cs = np.cos(omega * t)
            w_last = omega
        out[k] = amplitude * (sn * sines[k, 3] + cs * sines[k, 4])
    for j in range(steps.shape[0]):
        if t >= steps[j, 0]:
            out[0] += steps[j, 1]
            out[1] += steps[j, 2]
            out[2] += steps[j, 3]
    n = table.shape[0]
    if n > 1:
        x = t / table_dt
        i = int(x)
        if i < n - 1:
            f = x - i
            for k in range(3):
                out[k] += (1.0 - f) * table[i, k] + f * table[i + 1, k]


@njit(**JIT_INLINE)
def wrench_step(data, t, out):
    """Loop step: ``out`` = w_d(t) from the arrays of :meth:`WrenchSum.arrays`."""
    disturbance_wrench(t, data[0], data[1], data[2], data[3][0], out)
