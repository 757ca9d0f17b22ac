"""Controllers: one frozen dataclass per family, each naming its own compiled step.

A controller is built from its configuration and the *nominal* robot only (never the true
plant): ``spec.build(nominal, pose, dt, n_steps) -> Built`` (cdprlab.control.base). Adding a
controller is one new module with its dataclass and step plus one line in ``CONTROLLERS``
(docs/extending.md); the loop is generated for whatever step the controller names.

Every task-space controller returns the virtual input v of the paper (eq. 25, J^T u = v),
which the allocation turns into motor torques; constant-torque controllers (``none``,
``hold``) return u directly (``allocates = False``).
"""

from __future__ import annotations

from typing import Any

from cdprlab.control.base import parse_gain
from cdprlab.control.baselines import ComputedTorque, RobustPID, SuperTwisting
from cdprlab.control.constant import Hold, NoControl
from cdprlab.control.fopid import FractionalPID
from cdprlab.control.joint import JointSpacePD
from cdprlab.control.smc import FractionalSMC

#: type name -> controller dataclass (the one registry of controllers)
CONTROLLERS: dict[str, type] = {
    "none": NoControl,
    "hold": Hold,
    "fosmc": FractionalSMC,
    "pid": RobustPID,
    "computed-torque": ComputedTorque,
    "super-twisting": SuperTwisting,
    "fopid": FractionalPID,
    "joint-pd": JointSpacePD,
}
#: any registered controller (a frozen dataclass with check, build and allocates)
Controller = Any

__all__ = [
    "CONTROLLERS",
    "ComputedTorque",
    "Controller",
    "FractionalPID",
    "FractionalSMC",
    "Hold",
    "JointSpacePD",
    "NoControl",
    "RobustPID",
    "SuperTwisting",
    "parse_gain",
]
