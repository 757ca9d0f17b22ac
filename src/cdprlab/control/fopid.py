"""Fractional PID (PI^lambda D^mu, Podlubny 1999) in task space on the nominal model.

    a = Xdd_d + Kp e + Ki I^lambda e + Kd D^mu e,    v = M_eq_hat a + h_eq_hat

with e = X_d - X, I^lambda the Riemann-Liouville integral of order lambda in (0, 1] and D^mu
the Caputo derivative of order mu in (0, 1], both online with the project's Caputo operators:
I^lambda e = D^(1 - lambda) of the running integral int_0^t e (trapezoid rule), which is exact
because the integral starts at 0 (so Caputo's and Riemann-Liouville's derivatives agree), and
D^mu e the operator of order mu on the samples of e (for mu = 1 the backward difference).
With an exact model the error then obeys e'' + Kd D^mu e + Kp e + Ki I^lambda e = 0 per channel:
the FOTF of :func:`cdprlab.fotf.fopid` in a loop with the double integrator 1/s^2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.control.base import (
    FRACTIONAL_METHOD_DOC,
    FRACTIONAL_OPTIONS_DOC,
    caputo_method,
    check_jacobian,
    diagonal_flag,
    fractional_operator,
    gain_times,
    model_output,
    parse_gain,
    scratch,
)
from cdprlab.core.component import M_HEQ, M_MEQ, Built
from cdprlab.core.kernels import JIT
from cdprlab.errors import ConfigError
from cdprlab.fractional.methods import caputo_step2


@njit(**JIT)
def fopid_step(data, model, dt, e, edot, xdd_d, out, s):
    """a = Xdd_d + Kp e + Ki I^lambda e + Kd D^mu e; v = M_eq a + h_eq; s records I^lambda e."""
    Kp, Ki, Kd, integral, e_prev, flags, p_int, s_int, p_der, s_der, w1, w2, w3 = data
    n = e.shape[0]
    for a in range(n):  # trapezoid rule for int_0^t e, zero at the first sample
        if flags[0] > 0.0:
            integral[a] += 0.5 * dt * (e[a] + e_prev[a])
        e_prev[a] = e[a]
    flags[0] = 1.0  # started; flags[1:4]: 1.0 where Kp, Ki, Kd are diagonal (gain_times multiplies per channel)
    # both operators in one dispatcher call: s = I^lambda e, w1 = D^mu e
    caputo_step2(int(p_int[0]), p_int, s_int, integral, s, int(p_der[0]), p_der, s_der, e, w1)
    gain_times(Kd, flags[3], w1, w2)
    gain_times(Ki, flags[2], s, w1)
    for a in range(n):
        w3[a] = xdd_d[a] + w1[a] + w2[a]
    gain_times(Kp, flags[1], e, w1)
    for a in range(n):
        w3[a] += w1[a]
    model_output(model[M_MEQ], model[M_HEQ], w3, out)


@dataclass(frozen=True)
class FractionalPID:
    """PI^lambda D^mu on the nominal equivalent model (computed-torque structure)."""

    type: str = "fopid"
    Kp: Any = field((100.0, 100.0, 100.0), doc="proportional gain (1/s^2)")
    Ki: Any = field((0.0, 0.0, 0.0), doc="gain of the fractional integral I^lambda e (1/s^(2+lambda))")
    Kd: Any = field((20.0, 20.0, 20.0), doc="gain of the fractional derivative D^mu e (1/s^(2-mu))")
    lam: float = field(1.0, check="unit", doc="order lambda of the integral, 0 < lambda <= 1")
    mu: float = field(1.0, check="unit", doc="order mu of the derivative, 0 < mu <= 1")
    fractional_method: str = field("fast-l1", doc=FRACTIONAL_METHOD_DOC)
    fractional_options: Any = field({}, doc=FRACTIONAL_OPTIONS_DOC)
    tolerance: float = field(1e-10, check="positive", doc="tolerance of the fast-l1 exponential sum")
    jacobian: str = field("constant", doc='controller model: "constant" (J at nominal_pose) or "full"')
    nominal_pose: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    allocates = True

    def check(self, source: str, n: int = 3) -> None:
        for key, order in (("lam", self.lam), ("mu", self.mu)):
            if not 0.0 < order <= 1.0:
                raise ConfigError(source, f"controller.{key}", f"must lie in (0, 1], got {order}")
        parse_gain(self.Kp, source, "controller.Kp", n=n)
        parse_gain(self.Kd, source, "controller.Kd", n=n)
        Ki = parse_gain(self.Ki, source, "controller.Ki", positive_definite=False, n=n)
        if np.linalg.eigvalsh(0.5 * (Ki + Ki.T)).min() < 0:
            raise ConfigError(source, "controller.Ki", "must be positive semi-definite")
        caputo_method(self.fractional_method, self.fractional_options, self.tolerance, source)
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        Kp, Ki, Kd = (parse_gain(g, "", "", positive_definite=False, n=n) for g in (self.Kp, self.Ki, self.Kd))
        method = caputo_method(self.fractional_method, self.fractional_options, self.tolerance)
        integral_op = fractional_operator(method, 1.0 - self.lam, dt, n_steps, n)
        derivative_op = fractional_operator(method, self.mu, dt, n_steps, n)
        data = (
            Kp,
            Ki,
            Kd,
            np.zeros(n),
            np.zeros(n),
            np.array([0.0, diagonal_flag(Kp), diagonal_flag(Ki), diagonal_flag(Kd)]),
            integral_op.params,
            integral_op.state,
            derivative_op.params,
            derivative_op.state,
            *scratch(n),
        )
        return Built({"control": f"{__name__}:fopid_step"}, data, {"operators": (integral_op, derivative_op)})
