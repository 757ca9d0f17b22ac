"""Controllers: a configuration dataclass per family and one compiled step per family.

A controller is a small object built from its configuration and the *nominal* robot only
(never the true plant): ``spec.build(nominal, dt, n_steps) -> ControllerKernel``. The
kernel holds plain arrays (parameters, state, two Caputo operators) and a ``code`` that
:func:`cdprlab.control.kernels.controller_step` dispatches on. The simulator calls that one
function; adding a controller adds a module here and a branch in ``kernels.py``, and does
not touch the simulator.

Every task-space controller returns the virtual input v of the paper (eq. 25, J^T u = v),
which the allocation turns into motor torques; constant-torque controllers (``none``,
``hold``) return u directly.
"""

from __future__ import annotations

from cdprlab.control.base import ControllerKernel, NominalModel, parse_gain
from cdprlab.control.baselines import ComputedTorque, RobustPID, SuperTwisting
from cdprlab.control.constant import Hold, NoControl
from cdprlab.control.smc import FractionalSMC

CONTROLLERS = {
    "none": NoControl,
    "hold": Hold,
    "fosmc": FractionalSMC,
    "pid": RobustPID,
    "computed-torque": ComputedTorque,
    "super-twisting": SuperTwisting,
}
Controller = NoControl | Hold | FractionalSMC | RobustPID | ComputedTorque | SuperTwisting

__all__ = [
    "CONTROLLERS",
    "ComputedTorque",
    "Controller",
    "ControllerKernel",
    "FractionalSMC",
    "Hold",
    "NoControl",
    "NominalModel",
    "RobustPID",
    "SuperTwisting",
    "parse_gain",
]
