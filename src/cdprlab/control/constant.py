"""Constant-torque controllers: ``none`` (u = 0) and ``hold`` (the static torques at the start pose)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdprlab.config import field
from cdprlab.control.base import HOLD, NONE, ControllerKernel, identity_operator


@dataclass(frozen=True)
class NoControl:
    """u = 0: the platform falls (a check of the plant, not a controller)."""

    type: str = "none"

    def check(self, source: str) -> None:
        return None

    def build(self, robot, pose, dt: float, n_steps: int) -> ControllerKernel:
        return ControllerKernel(
            NONE,
            np.zeros(robot.cables),
            np.zeros(1),
            identity_operator(dt),
            identity_operator(dt),
            False,
        )


@dataclass(frozen=True)
class Hold:
    """Constant torques that hold the platform at rest at its start pose (nominal model).

    The torques are u = -r tau_s with tau_s the least-norm tensions in
    [t_min + margin, t_max] that balance gravity at the start pose (eq. 13 at rest).
    """

    type: str = "hold"
    margin: float = field(4.0, check="nonnegative", doc="tension margin above t_min (N)")

    def check(self, source: str) -> None:
        return None

    def torques(self, robot, pose) -> np.ndarray:
        wrench = -robot.gravity_wrench()
        tau = robot.distribute_tensions(np.asarray(pose, float), wrench, robot.tension_min + self.margin)
        return -robot.drum_radius * tau

    def build(self, robot, pose, dt: float, n_steps: int) -> ControllerKernel:
        u = self.torques(robot, pose)
        return ControllerKernel(
            HOLD,
            np.ascontiguousarray(u),
            np.zeros(1),
            identity_operator(dt),
            identity_operator(dt),
            False,
        )
