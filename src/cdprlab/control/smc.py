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

from cdprlab.config import field
from cdprlab.control.base import FOSMC, SWITCHING, ControllerKernel, parse_gain
from cdprlab.errors import ConfigError
from cdprlab.fractional import DEFAULT_HORIZON, Caputo

FRACTIONAL_METHODS = ("fast-l1", "l1", "gl", "gl-short", "oustaloup")


@dataclass(frozen=True)
class FractionalSMC:
    """Fractional-order sliding mode control (Ansari and Siavashi); alpha = 1 is the integer SMC."""

    type: str = "fosmc"
    alpha: float = field(0.8, doc="fractional order of the sliding surface, 0 < alpha <= 1")
    Lambda: Any = field((10.0, 10.0, 10.0), doc="surface gain Lambda (diagonal or 3x3 SPD) (1/s)")
    K: Any = field((4.0, 4.0, 3.0), doc="switching gain K_sm (diagonal or 3x3 SPD) (m/s^2, rad/s^2)")
    switching: str = field("sign", doc='switching function: "sign" (the paper), "sat", "tanh"')
    boundary_layer: float = field(0.02, check="positive", doc="width phi of sat(s/phi) or tanh(s/phi)")
    fractional_method: str = field("fast-l1", doc="Caputo method: fast-l1, l1, gl, gl-short, oustaloup")
    tolerance: float = field(1e-10, check="positive", doc="tolerance of the fast-l1 exponential sum")
    jacobian: str = field("constant", doc='controller model: "constant" (paper, J at nominal_pose) or "full"')
    nominal_pose: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    def check(self, source: str) -> None:
        if not 0.0 < self.alpha <= 1.0:
            raise ConfigError(source, "controller.alpha", f"must lie in (0, 1], got {self.alpha}")
        parse_gain(self.Lambda, source, "controller.Lambda")
        parse_gain(self.K, source, "controller.K")
        if self.switching not in SWITCHING:
            raise ConfigError(
                source,
                "controller.switching",
                f"unknown {self.switching!r} (known: {', '.join(SWITCHING)})",
            )
        if self.fractional_method not in FRACTIONAL_METHODS:
            raise ConfigError(
                source,
                "controller.fractional_method",
                f"unknown {self.fractional_method!r} (known: {', '.join(FRACTIONAL_METHODS)})",
            )
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int) -> ControllerKernel:
        Lam = parse_gain(self.Lambda, "", "Lambda")
        K = parse_gain(self.K, "", "K")
        params = np.concatenate([[self.alpha, SWITCHING[self.switching], self.boundary_layer], Lam.ravel(), K.ravel()])
        opts: dict[str, Any] = {"horizon": n_steps + 2}
        if self.fractional_method == "fast-l1":
            # Exponentials for a fixed horizon (10^8 steps, 28 h at 1 kHz), not the run's own:
            # the operator, and so the cost per step, is the same for a 10 s and a 600 s run
            # (docs/performance.md), and runs of any length share one (cached) build.
            opts["horizon"] = max(DEFAULT_HORIZON, n_steps + 2)
            opts["tol"] = self.tolerance
        op1 = Caputo(self.alpha, dt, channels=3, method=self.fractional_method, **opts)
        op2 = Caputo(1.0 - self.alpha, dt, channels=3, method=self.fractional_method, **opts)
        return ControllerKernel(FOSMC, np.ascontiguousarray(params), np.zeros(1), op1, op2)

    def matignon(self) -> dict[str, float | bool]:
        """Eq. (48): |arg(lambda_i(-Lambda))| > alpha pi / 2 for every eigenvalue."""
        eig = np.linalg.eigvals(-parse_gain(self.Lambda, "", "Lambda"))
        margin = float(np.min(np.abs(np.angle(eig)))) - self.alpha * np.pi / 2
        return {
            "min_abs_arg": float(np.min(np.abs(np.angle(eig)))),
            "bound": self.alpha * np.pi / 2,
            "satisfied": bool(margin > 0),
        }


def check_jacobian(value: str, source: str) -> None:
    if value not in ("constant", "full"):
        raise ConfigError(source, "controller.jacobian", f'must be "constant" or "full", got {value!r}')
