"""The paper's fractional-order sliding mode controller, eqs. (28)-(36).

    e = X_d - X,   s = D^alpha e + Lambda e                               (28)-(29)
    v = M_eq_hat (Xdd_d + D^(1-alpha)(Lambda e_dot) + K sw(s)) + h_eq_hat  (33)-(35)

that is v = b_hat^-1 [Xdd_d - f_hat + D^(1-alpha) Lambda e_dot + K sw(s)] with
b_hat = M_eq_hat^-1 and f_hat = -M_eq_hat^-1 h_eq_hat (eqs. 18, 26). The Caputo derivatives
run online on the samples of e and Lambda e_dot. For alpha = 1 the operators are the
first difference and the identity, so the same code is the integer-order SMC of
eqs. (52)-(54): s = (e_k - e_(k-1))/dt + Lambda e_k and v = M_eq_hat(Xdd_d + Lambda e_dot + K sw(s)) + h_eq_hat.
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
from cdprlab.control.switching import SWITCHING, switch, switching_function
from cdprlab.core.component import M_HEQ, M_MEQ, Built
from cdprlab.core.kernels import JIT_INLINE
from cdprlab.errors import ConfigError
from cdprlab.fractional import Caputo
from cdprlab.fractional.methods import caputo_step2
from cdprlab.jit import Layout

# diagonal_Lambda / diagonal_K: 1.0 when that gain is diagonal (the presets' case), then multiplied per channel
SCALARS = Layout(switching=1, boundary_layer=1, diagonal_Lambda=1, diagonal_K=1)
_SWITCH = SCALARS.offset["switching"]
_WIDTH = SCALARS.offset["boundary_layer"]
_DIAG_LAMBDA = SCALARS.offset["diagonal_Lambda"]
_DIAG_K = SCALARS.offset["diagonal_K"]


@njit(**JIT_INLINE)
def fosmc_step(data, model, dt, e, edot, xdd_d, out, s):
    """s = D^alpha e + Lambda e; v = M_eq (Xdd_d + D^(1-alpha)(Lambda e_dot) + K sw(s)) + h_eq."""
    scalars, Lam, K, p1, s1, p2, s2, w1, w2, w3 = data
    n = e.shape[0]
    diag_lam = scalars[_DIAG_LAMBDA]
    gain_times(Lam, diag_lam, edot, w2)
    # both operators in one dispatcher call: w1 = D^alpha e, w3 = D^(1-alpha)(Lambda e_dot)
    caputo_step2(int(p1[0]), p1, s1, e, w1, int(p2[0]), p2, s2, w2, w3)
    gain_times(Lam, diag_lam, e, w2)
    for a in range(n):
        s[a] = w1[a] + w2[a]
    kind = int(scalars[_SWITCH])
    width = scalars[_WIDTH]
    for a in range(n):
        w1[a] = switch(kind, s[a], width)
    gain_times(K, scalars[_DIAG_K], w1, w2)
    for a in range(n):
        w1[a] = xdd_d[a] + w3[a] + w2[a]
    model_output(model[M_MEQ], model[M_HEQ], w1, out)


@dataclass(frozen=True)
class FractionalSMC:
    """Fractional-order sliding mode control (Ansari and Siavashi); alpha = 1 is the integer SMC."""

    type: str = "fosmc"
    alpha: float = field(0.8, check="unit", doc="fractional order of the sliding surface, 0 < alpha <= 1")
    Lambda: Any = field((10.0, 10.0, 10.0), check="positive", doc="surface gain Lambda (diagonal or 3x3 SPD) (1/s)")
    K: Any = field((4.0, 4.0, 3.0), check="positive", doc="switching gain K_sm (diagonal or 3x3 SPD) (m/s^2, rad/s^2)")
    switching: str = field("sign", doc=f"switching function sw(s): {', '.join(SWITCHING)} (sign is the paper's)")
    boundary_layer: float = field(0.02, check="positive", doc="width phi of sat(s/phi) or tanh(s/phi)")
    fractional_method: str = field("fast-l1", doc=FRACTIONAL_METHOD_DOC)
    fractional_options: Any = field({}, doc=FRACTIONAL_OPTIONS_DOC)
    tolerance: float = field(1e-10, check="positive", doc="tolerance of the fast-l1 exponential sum")
    jacobian: str = field("constant", doc='controller model: "constant" (paper, J at nominal_pose) or "full"')
    nominal_pose: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    allocates = True

    def check(self, source: str, n: int = 3) -> None:
        if not 0.0 < self.alpha <= 1.0:
            raise ConfigError(source, "controller.alpha", f"must lie in (0, 1], got {self.alpha}")
        parse_gain(self.Lambda, source, "controller.Lambda", n=n)
        parse_gain(self.K, source, "controller.K", n=n)
        try:
            switching_function(self.switching, self.boundary_layer)
        except ValueError as exc:
            key = "controller.boundary_layer" if self.switching in SWITCHING else "controller.switching"
            raise ConfigError(source, key, str(exc)) from None
        caputo_method(self.fractional_method, self.fractional_options, self.tolerance, source)
        check_jacobian(self.jacobian, source)

    def operators(self, dt: float, n_steps: int, n: int = 3) -> tuple[Caputo, Caputo]:
        """D^alpha and D^(1-alpha) on n channels."""
        method = caputo_method(self.fractional_method, self.fractional_options, self.tolerance)
        return fractional_operator(method, self.alpha, dt, n_steps, n), fractional_operator(
            method, 1.0 - self.alpha, dt, n_steps, n
        )

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        Lam = parse_gain(self.Lambda, "", "Lambda", n=n)
        K = parse_gain(self.K, "", "K", n=n)
        sw = switching_function(self.switching, self.boundary_layer)
        scalars = SCALARS.pack(
            switching=sw.code,
            boundary_layer=sw.boundary_layer,
            diagonal_Lambda=diagonal_flag(Lam),
            diagonal_K=diagonal_flag(K),
        )
        op1, op2 = self.operators(dt, n_steps, n)
        data = (scalars, Lam, K, op1.params, op1.state, op2.params, op2.state, *scratch(n))
        return Built({"control": f"{__name__}:fosmc_step"}, data, {"operators": (op1, op2)})

    def matignon(self, n: int = 3) -> dict[str, float | bool]:
        """Eq. (48) for n degrees of freedom: |arg(lambda_i(-Lambda))| > alpha pi / 2 for every eigenvalue."""
        eig = np.linalg.eigvals(-parse_gain(self.Lambda, "", "Lambda", n=n))
        margin = float(np.min(np.abs(np.angle(eig)))) - self.alpha * np.pi / 2
        return {
            "min_abs_arg": float(np.min(np.abs(np.angle(eig)))),
            "bound": self.alpha * np.pi / 2,
            "satisfied": bool(margin > 0),
        }
