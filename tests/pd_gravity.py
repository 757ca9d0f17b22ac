"""A plain PD controller with gravity compensation, written as a user would add one (docs/extending.md).

    v = r (Kp e + Kd e_dot - G_hat),   G_hat = m_hat g (the nominal gravity wrench)

so that J^T u = v puts the wrench Kp e + Kd e_dot - m_hat g (plus the drums' own terms) on the
platform: the PD law CASPR's examples start from. One file; registering it is one line,
``CONTROLLERS["pd"] = PDGravity``.
"""

from dataclasses import dataclass
from typing import Any

from numba import njit

from cdprlab.config import field
from cdprlab.control.base import check_jacobian, matvec, parse_gain, scratch
from cdprlab.core.component import I_RADIUS, M_GRAVITY, M_INFO, Built
from cdprlab.core.kernels import JIT


@njit(**JIT)
def pd_step(data, model, dt, e, edot, xdd_d, out, s):
    Kp, Kd, w1, w2, _ = data
    matvec(Kp, e, w1)
    matvec(Kd, edot, w2)
    radius = model[M_INFO][I_RADIUS]
    gravity = model[M_GRAVITY]
    for a in range(e.shape[0]):
        out[a] = radius * (w1[a] + w2[a] - gravity[a])
        s[a] = 0.0


@dataclass(frozen=True)
class PDGravity:
    """PD in task space with the nominal gravity wrench as feed-forward."""

    type: str = "pd"
    Kp: Any = field((3000.0, 3000.0, 300.0), doc="stiffness (N/m, N/m, N m/rad)")
    Kd: Any = field((300.0, 300.0, 30.0), doc="damping (N s/m, N s/m, N m s/rad)")
    jacobian: str = field("constant", doc='allocation model: "constant" or "full"')
    nominal_pose: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="pose of the constant J")

    allocates = True

    def check(self, source: str, n: int = 3) -> None:
        parse_gain(self.Kp, source, "controller.Kp", n=n)
        parse_gain(self.Kd, source, "controller.Kd", n=n)
        check_jacobian(self.jacobian, source)

    def build(self, robot, pose, dt: float, n_steps: int, n: int = 3) -> Built:
        data = (parse_gain(self.Kp, "", "", n=n), parse_gain(self.Kd, "", "", n=n), *scratch(n))
        return Built({"control": f"{__name__}:pd_step"}, data)
