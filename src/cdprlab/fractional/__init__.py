"""Fractional calculus for cdprlab: online Caputo derivatives with constant cost per step.

Public API:

* :class:`Caputo` - online operator (``step``, ``reset``, ``copy``; ``code``/``params``/
  ``state`` for compiled loops), methods ``fast-l1`` (default), ``l1``, ``gl``,
  ``gl-short``, ``oustaloup``.
* :func:`caputo` - the same operator over a whole array.
* :func:`caputo_step`, :func:`caputo_reset`, :func:`caputo_run` - the numba kernels.
* :func:`mittag_leffler` - ``E_{a,b}(z)`` for real ``z``.
* :func:`solve_fode` - implicit fast-L1 solver for ``D^alpha y = f(t, y)``.
* :func:`soe_kernel` - the sum-of-exponentials construction behind fast-l1.

See ``docs/fractional.md``.
"""

from cdprlab.fractional.exponentials import DEFAULT_HORIZON, SumOfExponentials, soe_kernel
from cdprlab.fractional.fode import solve_fode
from cdprlab.fractional.mittag_leffler import mittag_leffler
from cdprlab.fractional.operators import (
    DEFAULT_L1_CAPACITY,
    FAST_L1,
    GL,
    GL_SHORT,
    L1,
    METHOD_CODES,
    OUSTALOUP,
    Caputo,
    caputo,
    caputo_reset,
    caputo_run,
    caputo_step,
)

__all__ = [
    "Caputo",
    "caputo",
    "caputo_step",
    "caputo_reset",
    "caputo_run",
    "mittag_leffler",
    "solve_fode",
    "soe_kernel",
    "SumOfExponentials",
    "METHOD_CODES",
    "FAST_L1",
    "L1",
    "GL",
    "GL_SHORT",
    "OUSTALOUP",
    "DEFAULT_HORIZON",
    "DEFAULT_L1_CAPACITY",
]
