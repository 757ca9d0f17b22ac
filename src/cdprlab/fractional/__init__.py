"""Fractional calculus for cdprlab: online Caputo derivatives with constant cost per step.

Public API:

* :class:`Caputo` - online operator (``step``, ``reset``, ``copy``; ``code``/``params``/
  ``state`` for compiled loops), on any method of :data:`METHODS` (``fast-l1`` by default).
* :data:`METHODS` - the one registry of Caputo methods (frozen dataclasses with their options,
  arrays, compiled step and metadata); :func:`method_spec`, :func:`method_table`.
* :func:`caputo` - the same operator over a whole array.
* :func:`caputo_step`, :func:`caputo_reset`, :func:`caputo_run` - the numba kernels.
* :func:`mittag_leffler` - ``E_{a,b}(z)`` for real ``z``.
* :func:`solve_fode` - implicit fast-L1 solver for ``D^alpha y = f(t, y)``.
* :func:`soe_kernel` - the sum-of-exponentials construction behind fast-l1.

See ``docs/fractional.md``.
"""

import cdprlab.jit  # noqa: F401  (the package's cache stamp, before the methods' @njit)
from cdprlab.fractional.exponentials import DEFAULT_HORIZON, SumOfExponentials, soe_kernel
from cdprlab.fractional.fode import solve_fode
from cdprlab.fractional.method import CaputoMethod, OptionError
from cdprlab.fractional.methods import METHOD_CODES, METHODS, method_spec, method_table
from cdprlab.fractional.mittag_leffler import mittag_leffler
from cdprlab.fractional.operators import (
    DEFAULT_L1_CAPACITY,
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
    "METHODS",
    "METHOD_CODES",
    "CaputoMethod",
    "OptionError",
    "method_spec",
    "method_table",
    "DEFAULT_HORIZON",
    "DEFAULT_L1_CAPACITY",
]
