"""Constant-torque controllers: ``none`` (u = 0) and ``hold`` (the static torques at the start pose)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdprlab.config import field
from cdprlab.core.component import Built

STEP = {"control": "cdprlab.control.base:constant_torques"}


@dataclass(frozen=True)
class NoControl:
    """u = 0: the platform falls (a check of the plant, not a controller)."""

    type: str = "none"

    allocates = False

    def check(self, source: str, n: int = 3) -> None:
        return None

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        return Built(STEP, (np.zeros(robot.cables),))


@dataclass(frozen=True)
class Hold:
    """Constant torques that hold the platform at rest at its start pose (nominal model).

    The torques are u = -r tau_s with tau_s the least-norm tensions in
    [t_min + margin, t_max] that balance gravity at the start pose (eq. 13 at rest).
    """

    type: str = "hold"
    margin: float = field(4.0, check="nonnegative", doc="tension margin above t_min (N)")

    allocates = False

    def check(self, source: str, n: int = 3) -> None:
        return None

    def torques(self, robot, pose) -> np.ndarray:
        wrench = -robot.gravity_wrench()
        tau = robot.distribute_tensions(np.asarray(pose, float), wrench, robot.tension_min + self.margin)
        return -robot.drum_radius * tau

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        return Built(STEP, (np.ascontiguousarray(self.torques(robot, pose)),))
