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
from numba import njit

from cdprlab.config import field
from cdprlab.control.base import channel_gains, check_jacobian, matvec, model_output, parse_gain, scratch
from cdprlab.control.switching import sign
from cdprlab.core.component import I_RADIUS, M_GRAVITY, M_HEQ, M_INFO, M_MEQ, Built
from cdprlab.core.kernels import JIT_INLINE
from cdprlab.errors import ConfigError

Vec3 = tuple[float, float, float]


@njit(**JIT_INLINE)
def pid_step(data, model, dt, e, edot, xdd_d, out, s):
    """F = Kp e + Ki int e + Kd e_dot (+ gravity feed-forward); v = r F."""
    gravity, Kp, Ki, Kd, integral, w1, w2, w3 = data
    n = e.shape[0]
    for a in range(n):
        integral[a] += e[a] * dt
    matvec(Kp, e, w1)
    matvec(Ki, integral, w2)
    matvec(Kd, edot, w3)
    g = gravity[0]
    radius = model[M_INFO][I_RADIUS]
    gw = model[M_GRAVITY]
    for a in range(n):
        out[a] = radius * (w1[a] + w2[a] + w3[a] - g * gw[a])
        s[a] = 0.0


@njit(**JIT_INLINE)
def computed_torque_step(data, model, dt, e, edot, xdd_d, out, s):
    """v = M_eq (Xdd_d + Kp e + Kd e_dot) + h_eq."""
    Kp, Kd, w1, w2, w3 = data
    matvec(Kp, e, w1)
    matvec(Kd, edot, w2)
    for a in range(e.shape[0]):
        w3[a] = xdd_d[a] + w1[a] + w2[a]
        s[a] = 0.0
    model_output(model[M_MEQ], model[M_HEQ], w3, out)


@njit(**JIT_INLINE)
def super_twisting_step(data, model, dt, e, edot, xdd_d, out, s):
    """s = e_dot + Lambda e; v = M_eq (Xdd_d + Lambda e_dot + k1 |s|^(1/2) sgn(s) + z) + h_eq, z' = k2 sgn(s)."""
    Lam, k1, k2, z, w1, w2, w3 = data
    n = e.shape[0]
    matvec(Lam, e, w1)
    matvec(Lam, edot, w2)
    for a in range(n):
        s[a] = edot[a] + w1[a]
    for a in range(n):
        sg = sign(s[a], 1.0)
        w3[a] = xdd_d[a] + w2[a] + k1[a] * np.sqrt(abs(s[a])) * sg + z[a]
        z[a] += k2[a] * sg * dt
    model_output(model[M_MEQ], model[M_HEQ], w3, out)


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

    allocates = True

    def check(self, source: str, n: int = 3) -> None:
        for name in ("Kp", "Kd"):
            parse_gain(getattr(self, name), source, f"controller.{name}", n=n)
        Ki = parse_gain(self.Ki, source, "controller.Ki", positive_definite=False, n=n)
        if np.linalg.eigvalsh(0.5 * (Ki + Ki.T)).min() < 0:
            raise ConfigError(source, "controller.Ki", "must be positive semi-definite")
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        Kp, Ki, Kd = (parse_gain(g, "", "", positive_definite=False, n=n) for g in (self.Kp, self.Ki, self.Kd))
        data = (np.array([1.0 if self.gravity else 0.0]), Kp, Ki, Kd, np.zeros(n), *scratch(n))
        return Built({"control": f"{__name__}:pid_step"}, data)


@dataclass(frozen=True)
class ComputedTorque:
    """Computed-torque PD on the nominal equivalent model."""

    type: str = "computed-torque"
    Kp: Any = field((50.0, 50.0, 50.0), doc="stiffness (1/s^2)")
    Kd: Any = field((15.0, 15.0, 15.0), doc="damping (1/s)")
    jacobian: str = field("constant", doc='controller model: "constant" or "full"')
    nominal_pose: Vec3 = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    allocates = True

    def check(self, source: str, n: int = 3) -> None:
        parse_gain(self.Kp, source, "controller.Kp", n=n)
        parse_gain(self.Kd, source, "controller.Kd", n=n)
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        data = (parse_gain(self.Kp, "", "", n=n), parse_gain(self.Kd, "", "", n=n), *scratch(n))
        return Built({"control": f"{__name__}:computed_torque_step"}, data)


@dataclass(frozen=True)
class SuperTwisting:
    """Super-twisting sliding mode control on s = e_dot + Lambda e."""

    type: str = "super-twisting"
    Lambda: Any = field((10.0, 10.0, 10.0), check="positive", doc="surface gain (1/s)")
    k1: Any = field((1.5, 1.5, 1.5), check="positive", doc="gain of |s|^(1/2) sgn(s), a number or one per channel")
    k2: Any = field(
        (2.0, 2.0, 2.0), check="positive", doc="gain of the integral of sgn(s), a number or one per channel"
    )
    jacobian: str = field("constant", doc='controller model: "constant" or "full"')
    nominal_pose: Vec3 = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    allocates = True

    def check(self, source: str, n: int = 3) -> None:
        parse_gain(self.Lambda, source, "controller.Lambda", n=n)
        channel_gains(self.k1, source, "controller.k1", n)
        channel_gains(self.k2, source, "controller.k2", n)
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        k1, k2 = channel_gains(self.k1, "", "k1", n), channel_gains(self.k2, "", "k2", n)
        data = (parse_gain(self.Lambda, "", "", n=n), k1, k2, np.zeros(n))
        return Built({"control": f"{__name__}:super_twisting_step"}, data + scratch(n))
