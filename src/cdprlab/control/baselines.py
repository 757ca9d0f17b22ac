"""Baselines a control engineer compares with (references, sec. 7).

* ``pid``: robust PID in task space with an internal-force term (Khosravi and Taghirad,
  Mechatronics 24 (2014) 87-97): F = Kp e + Ki int e + Kd e_dot on the platform, turned into
  motor torques by the same positive-tension allocation (the internal force is the
  null-space term of the allocation). Their paper gives no model terms; ``gravity = true``
  adds the nominal gravity wrench as a feed-forward (an assumption, off by default).
  Because v = J^T u is the equivalent model's input (eq. 14, multiplied by r), v = r F.
* ``computed-torque``: v = M_eq_hat (Xdd_d + Kp e + Kd e_dot) + h_eq_hat (CASPR's example
  gains Kp = 50, Kd = 15).
* ``super-twisting``: s = e_dot + Lambda e, v = M_eq_hat (Xdd_d + Lambda e_dot + k1 |s|^(1/2) sgn(s) + z) + h_eq_hat,
  z' = k2 sgn(s) (integrated at the control rate).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdprlab.config import field
from cdprlab.control.base import CTC, PID, STA, ControllerKernel, identity_operator, parse_gain
from cdprlab.control.smc import check_jacobian
from cdprlab.errors import ConfigError

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class RobustPID:
    """Task-space PID with the internal force of the allocation (Khosravi and Taghirad 2014)."""

    type: str = "pid"
    Kp: Any = field((3000.0, 3000.0, 300.0), doc="proportional gain (N/m, N/m, N m/rad)")
    Ki: Any = field((6000.0, 6000.0, 300.0), doc="integral gain (N/(m s), ..)")
    Kd: Any = field((300.0, 300.0, 30.0), doc="derivative gain (N s/m, ..)")
    gravity: bool = field(False, doc="add the nominal gravity wrench as feed-forward (not in the 2014 paper)")
    jacobian: str = field("constant", doc='allocation model: "constant" or "full"')
    nominal_pose: Vec3 = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    def check(self, source: str) -> None:
        for name in ("Kp", "Kd"):
            parse_gain(getattr(self, name), source, f"controller.{name}")
        Ki = parse_gain(self.Ki, source, "controller.Ki", positive_definite=False)
        if np.linalg.eigvalsh(0.5 * (Ki + Ki.T)).min() < 0:
            raise ConfigError(source, "controller.Ki", "must be positive semi-definite")
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int) -> ControllerKernel:
        gains = [parse_gain(g, "", "", positive_definite=False).ravel() for g in (self.Kp, self.Ki, self.Kd)]
        params = np.concatenate([[1.0 if self.gravity else 0.0], *gains])
        return ControllerKernel(PID, params, np.zeros(3), identity_operator(dt), identity_operator(dt))


@dataclass(frozen=True)
class ComputedTorque:
    """Computed-torque PD on the nominal equivalent model."""

    type: str = "computed-torque"
    Kp: Any = field((50.0, 50.0, 50.0), doc="stiffness (1/s^2)")
    Kd: Any = field((15.0, 15.0, 15.0), doc="damping (1/s)")
    jacobian: str = field("constant", doc='controller model: "constant" or "full"')
    nominal_pose: Vec3 = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    def check(self, source: str) -> None:
        parse_gain(self.Kp, source, "controller.Kp")
        parse_gain(self.Kd, source, "controller.Kd")
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int) -> ControllerKernel:
        params = np.concatenate([parse_gain(self.Kp, "", "").ravel(), parse_gain(self.Kd, "", "").ravel()])
        return ControllerKernel(CTC, params, np.zeros(1), identity_operator(dt), identity_operator(dt))


@dataclass(frozen=True)
class SuperTwisting:
    """Super-twisting sliding mode control on s = e_dot + Lambda e."""

    type: str = "super-twisting"
    Lambda: Any = field((10.0, 10.0, 10.0), doc="surface gain (1/s)")
    k1: Vec3 = field((1.5, 1.5, 1.5), check="positive", doc="gain of |s|^(1/2) sgn(s)")
    k2: Vec3 = field((2.0, 2.0, 2.0), check="positive", doc="gain of the integral of sgn(s)")
    jacobian: str = field("constant", doc='controller model: "constant" or "full"')
    nominal_pose: Vec3 = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    def check(self, source: str) -> None:
        parse_gain(self.Lambda, source, "controller.Lambda")
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int) -> ControllerKernel:
        params = np.concatenate([parse_gain(self.Lambda, "", "").ravel(), self.k1, self.k2])
        return ControllerKernel(STA, params, np.zeros(3), identity_operator(dt), identity_operator(dt))
