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
from cdprlab.registry import LazyRegistry

#: type name -> controller dataclass (the one registry of controllers), imported when first looked up
CONTROLLERS = LazyRegistry(
    {
        "none": "cdprlab.control.constant:NoControl",
        "hold": "cdprlab.control.constant:Hold",
        "fosmc": "cdprlab.control.smc:FractionalSMC",
        "pid": "cdprlab.control.baselines:RobustPID",
        "computed-torque": "cdprlab.control.baselines:ComputedTorque",
        "super-twisting": "cdprlab.control.baselines:SuperTwisting",
        "fopid": "cdprlab.control.fopid:FractionalPID",
        "joint-pd": "cdprlab.control.joint:JointSpacePD",
    }
)
#: any registered controller (a frozen dataclass with check, build and allocates)
Controller = Any


def __getattr__(name: str) -> Any:
    """The controller classes by name (``from cdprlab.control import FractionalSMC``), imported on use."""
    return CONTROLLERS.attribute(name)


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
