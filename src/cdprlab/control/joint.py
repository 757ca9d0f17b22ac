"""Joint-space drum control with inverse kinematics with or without sag (issue 13, item 5).

What large robots such as CoGiRo run: the drum encoders are servoed to the drum angles that the inverse
kinematics gives for the desired pose, with the allocated tensions as feed-forward. Per cable i, at t_k:

    u_i = u_ff,i + Kp_i (theta_d,i - theta_i) + Kd_i (theta_d,i' - theta_i')

* ``u_ff``: the drum torques of the nominal model's feed-forward wrench at the desired state,
  v = M_eq(X_d) X_d'' + h_eq(X_d, X_d') (:func:`cdprlab.models.spatial_model.nominal_full`), allocated by the
  robot model's own allocator (:class:`cdprlab.models.spatial_model.SpatialAllocator`: J^T u = v with the
  eq. (13) tensions tau_ff in [t_min + margin, t_max]); at rest u_ff = -r tau_ff (docs/conventions.md).
* ``theta_d = (L0_d - L0_zero) / r``: the drum angle that pays out the reference unstrained length
  (L - L0 = r q, a positive angle pays cable out). ``reference_lengths = "rigid"``: L0_d is the chord
  L(X_d), what an ideal-cable IK gives. ``"catenary"``: L0_d is the unstrained length of the experiment's
  ``[cables]`` (EA, weight per length w) whose platform-end tension is tau_ff with the anchor where it is
  (:func:`cdprlab.cables.catenary_unstrained_length_kernel`, the IK with sag; an elastic cable is the same
  kernel with w = 0, L0 = L EA / (EA + tau)). With weight, the allocated wrench also holds half of each
  cable's weight at its platform point and the IK takes the platform-end tension of that hefty cable,
  |tau u - (w L / 2) up| (Gouttefarde et al., ICRA 2012), so the catenaries' end forces balance the
  nominal wrench to the hefty model's accuracy (docs/cables.md). L0_zero is the unstrained length at zero
  drum angle (the homing: the chord at the start pose for ideal cables, the true plant's unstrained lengths at the start
  for real cables; docs/cables.md, "Joint-space control").
* ``theta_d' = J(X_d) X_d' / r``: the chord rate (the rate of the sag correction, of order w L / T times
  smaller, is left out).
* ``theta``, ``theta'``: the drum encoders' angles and their filtered difference, from the encoder sensor
  (:mod:`cdprlab.sensors`, ``[sensing] type = "encoders"``), which shares its output arrays with this
  controller (docs/extending.md, "A controller that reads more than the pose error").

The desired state comes from the loop's reference row (shared with the loop, the same way). Only the
spatial model is covered (the cable plants are spatial).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from cdprlab import cables as cb
from cdprlab.config import field, require_numbers
from cdprlab.control.base import model_output
from cdprlab.core.component import M_HEQ, M_MEQ, Built
from cdprlab.core.kernels import C_INFEASIBLE, JIT, NCOUNT
from cdprlab.errors import ConfigError
from cdprlab.models.spatial import cable_geometry
from cdprlab.models.spatial_model import (
    SPATIAL,
    allocate_spatial_qp,
    allocate_spatial_r0,
    allocate_spatial_r1,
    allocate_spatial_r2,
    nominal_full,
)

REFERENCE_LENGTHS = ("rigid", "catenary")
# parameter vector offsets
P_RADIUS, P_K, P_DT, P_STRATEGY, P_CATENARY, P_TOL, P_ITER, P_IK_FAILED, P_INFEASIBLE = range(9)
# data tuple indices (the ones build_run links to other components' arrays: D_REF, D_THETA, D_RATE)
(
    D_PAR, D_KP, D_KD, D_REF, D_THETA, D_RATE, D_ZERO, D_MODEL, D_ALLOC, D_XD, D_XDD, D_ACC, D_V, D_UFF,
    D_THETA_D, D_RATE_D, D_EA, D_W, D_UP, D_GEOM, D_R, D_LEN, D_UNITS, D_ARMS, D_JD, D_EVENTS, D_COUNTERS, D_L0,
    D_POINTS, D_FP, D_FA,
) = range(31)  # fmt: skip


def _gains(value: Any, source: str, key: str, m: int | None) -> np.ndarray:
    """A positive gain per cable: a number or a list of m numbers (m unknown: any length)."""
    try:
        require_numbers(value, source, key)
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(source, key, f"expected a number or one number per cable, got {value!r}") from None
    if arr.ndim > 1 or arr.size == 0:
        raise ConfigError(source, key, f"expected a number or one number per cable, got shape {arr.shape}")
    if arr.ndim == 1 and m is not None and arr.shape[0] != m:
        raise ConfigError(source, key, f"expected a number or {m} numbers (one per cable), got {arr.shape[0]}")
    if not np.all(np.isfinite(arr) & (arr > 0.0)):
        raise ConfigError(source, key, f"entries must be finite and positive, got {arr.tolist()}")
    return np.ascontiguousarray(np.broadcast_to(arr, (m,)) if m is not None else arr, dtype=float)


@dataclass(frozen=True)
class JointSpacePD:
    """Drum-angle PD with allocated feed-forward and rigid or sag-compensated inverse kinematics (module doc)."""

    type: str = "joint-pd"
    Kp: Any = field(1000.0, doc="drum-angle stiffness (N m/rad), a number or one per cable")
    Kd: Any = field(24.0, doc="drum-angle damping (N m s/rad), a number or one per cable")
    reference_lengths: str = field(
        "rigid", doc='"rigid": the chord L(X_d); "catenary": the IK with sag of the [cables] data'
    )

    allocates = False
    #: built by build_run with the experiment's cables, homing lengths and allocation margin
    joint_space = True

    def check(self, source: str, n: int = 3) -> None:
        _gains(self.Kp, source, "controller.Kp", None)
        _gains(self.Kd, source, "controller.Kd", None)
        if self.reference_lengths not in REFERENCE_LENGTHS:
            raise ConfigError(
                source,
                "controller.reference_lengths",
                f"unknown {self.reference_lengths!r} (known: {', '.join(REFERENCE_LENGTHS)})",
            )

    def check_experiment(self, exp: Any) -> None:
        """What the controller needs from the rest of the experiment (ConfigError naming the key)."""
        src = exp.source
        robot = exp.robot
        if getattr(robot, "kind", "planar") != "spatial":
            raise ConfigError(src, "controller.type", "joint-pd exists for spatial robots only (the cable plants)")
        m = robot.cables
        _gains(self.Kp, src, "controller.Kp", m)
        _gains(self.Kd, src, "controller.Kd", m)
        if not robot.actuator_inertia > 0.0:
            raise ConfigError(
                src,
                "controller.type",
                f"joint-pd servoes drum angles, but robot {robot.name!r} has no drums (drum inertia I_m = "
                "gear_ratio^2 rotor_inertia + drum_inertia = 0)",
            )
        if exp.sensing.type != "encoders":
            raise ConfigError(
                src,
                "sensing.type",
                f'joint-pd reads the drum encoders: set [sensing] type = "encoders" (got {exp.sensing.type!r})',
            )
        cables = exp.cables
        if self.reference_lengths == "catenary":
            usable = cables is not None and cables.model in ("elastic", "catenary")
            if not usable:
                what = "no [cables] table" if cables is None else f"cables.model = {cables.model!r}"
                raise ConfigError(
                    src,
                    "controller.reference_lengths",
                    f'"catenary" needs the cable data (EA, mass_per_length) of an elastic or catenary '
                    f"[cables] table, got {what}",
                )

    def build(
        self,
        robot,
        pose,
        dt: float,
        n_steps: int,
        n: int = 6,
        *,
        cables: Any = None,
        zero_lengths: Any = None,
        margin: float = 0.0,
        stop: bool = False,
    ) -> Built:
        """The step's arrays from the nominal robot, the experiment's ``cables`` (catenary IK), the unstrained
        lengths at zero drum angle ``zero_lengths`` (m, (m,)) and the allocator's ``margin`` (N).

        ``info["links"]``: the data slots build_run fills with the loop's reference row and the encoder
        sensor's drum angles and rates.
        """
        if n != 6:
            raise ConfigError("", "type", "joint-pd exists for spatial robots only")
        m = robot.cables
        Kp = _gains(self.Kp, "", "Kp", m)
        Kd = _gains(self.Kd, "", "Kd", m)
        nominal = SPATIAL.nominal(robot, False, pose)
        alloc = SPATIAL.allocator(robot, margin, stop).build(nominal, True)
        strategy = {0: 0.0, 1: 1.0, 2: 2.0}.get(m - 6, 3.0)
        catenary = self.reference_lengths == "catenary"
        EA = np.full(m, np.inf)
        w = np.zeros(m)
        if catenary:
            EA[:] = float(cables.EA)
            if cables.model == "catenary":
                w[:] = float(cables.mass_per_length) * float(np.linalg.norm(robot.gravity))
        g = np.asarray(robot.gravity, float)
        up = -g / np.linalg.norm(g)
        par = np.zeros(9)
        par[P_RADIUS] = robot.drum_radius
        par[P_DT] = dt
        par[P_STRATEGY] = strategy
        par[P_CATENARY] = 1.0 if catenary else 0.0
        par[P_TOL] = cb.NEWTON_TOL
        par[P_ITER] = cb.NEWTON_MAX_ITER
        zero = robot.cable_lengths(np.asarray(pose, float)) if zero_lengths is None else zero_lengths
        geom, _ = robot.packed()
        data: tuple[Any, ...] = (
            par, Kp, Kd, np.zeros(SPATIAL.reference_size), np.zeros(m), np.zeros(m),
            np.ascontiguousarray(zero, dtype=float), nominal.data, alloc.data, np.empty(7), np.empty(6),
            np.empty(6), np.empty(6), np.empty(m), np.empty(m), np.empty(m), EA, w, up, geom, np.empty((3, 3)),
            np.empty(m), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 6)), np.zeros((4, 4)), np.zeros(NCOUNT),
            np.empty(m), np.empty((m, 3)), np.empty(3), np.empty(3),
        )  # fmt: skip
        info: dict[str, Any] = {"links": {"reference": D_REF, "drum_angles": D_THETA, "drum_rates": D_RATE}}
        # counts the run reports in result.info: infeasible feed-forward allocations, failed catenary IKs
        info["report"] = {
            "feedforward_infeasible_steps": (D_PAR, P_INFEASIBLE),
            "sag_ik_failures": (D_PAR, P_IK_FAILED),
        }
        return Built({"control": f"{__name__}:joint_pd_step"}, data, info)


@njit(**JIT)
def half_weights(X, arms, lengths, w, up, r, v):
    """v -= r W_h: the wrench W_h (force; moment about the platform origin) of half of each cable's weight
    w L_i / 2 hung at its platform point (the hefty cable, Gouttefarde et al. 2012), which the cable
    tensions must hold too; an external wrench enters h_eq as -r w_ext (docs/conventions.md)."""
    for i in range(lengths.shape[0]):
        half = 0.5 * w[i] * lengths[i]
        f0, f1, f2 = -half * up[0], -half * up[1], -half * up[2]
        v[0] -= r * f0
        v[1] -= r * f1
        v[2] -= r * f2
        v[3] -= r * (arms[i, 1] * f2 - arms[i, 2] * f1)
        v[4] -= r * (arms[i, 2] * f0 - arms[i, 0] * f2)
        v[5] -= r * (arms[i, 0] * f1 - arms[i, 1] * f0)


@njit(**JIT)
def sag_lengths(par, X, geom, lengths, units, tau, EA, w, up, points, fp, fa, L0):
    """The reference unstrained lengths L0 (m, (m,)) at pose X (7,): the chords ``lengths`` (rigid IK), or
    (``par[P_CATENARY]``) the catenary IK with sag for the platform-end tension |tau u - (w L / 2) up| of
    the hefty cable with chord tension tau (:func:`cdprlab.cables.hefty_end_forces_kernel`).
    ``points`` receives the platform points (m, 3); ``fp``, ``fa`` are (3,) scratch.

    Returns the number of cables whose IK failed (their L0 is the chord).
    """
    m = geom.shape[0]
    for i in range(m):
        L0[i] = lengths[i]
    if par[P_CATENARY] == 0.0:
        return 0
    tol = par[P_TOL]
    iters = int(par[P_ITER])
    failed = 0
    for i in range(m):
        # the anchor relative to the platform point, in the vertical plane of the chord
        dx = lengths[i] * units[i, 0]
        dy = lengths[i] * units[i, 1]
        dz = lengths[i] * units[i, 2]
        for k in range(3):
            points[i, k] = geom[i, k] - lengths[i] * units[i, k]
        cb.hefty_end_forces_kernel(geom[i, 0:3], points[i], up, tau[i], w[i], fp, fa)
        T = math.sqrt(fp[0] * fp[0] + fp[1] * fp[1] + fp[2] * fp[2])
        z = dx * up[0] + dy * up[1] + dz * up[2]
        hx = dx - z * up[0]
        hy = dy - z * up[1]
        hz = dz - z * up[2]
        x = math.sqrt(hx * hx + hy * hy + hz * hz)
        L, _, _, _, status = cb.catenary_unstrained_length_kernel(x, z, T, EA[i], w[i], tol, iters)
        if status == cb.CONVERGED:
            L0[i] = L
        else:
            failed += 1
    return failed


@njit(**JIT)
def joint_pd_step(data, model, dt, e, edot, xdd_d, out, s):
    """u = u_ff + Kp (theta_d - theta) + Kd (theta_d' - theta') per drum (module docstring)."""
    par, Kp, Kd, ref, theta, rate = data[D_PAR], data[D_KP], data[D_KD], data[D_REF], data[D_THETA], data[D_RATE]
    zero, nom, alloc = data[D_ZERO], data[D_MODEL], data[D_ALLOC]
    Xd, Xdd, acc, v, uff = data[D_XD], data[D_XDD], data[D_ACC], data[D_V], data[D_UFF]
    theta_d, rate_d, J, L0 = data[D_THETA_D], data[D_RATE_D], data[D_JD], data[D_L0]
    events, counters = data[D_EVENTS], data[D_COUNTERS]
    m = theta.shape[0]
    r = par[P_RADIUS]
    t = par[P_K] * par[P_DT]
    par[P_K] += 1.0
    for a in range(7):
        Xd[a] = ref[a]
    for a in range(6):
        Xdd[a] = ref[7 + a]
        acc[a] = ref[13 + a]
    # the feed-forward: the nominal model at the desired state (+ the cables' half weights when they have
    # weight), allocated: eq. (13) tensions into alloc[10], drum torques into uff
    nominal_full(Xd, Xdd, nom)
    model_output(nom[M_MEQ], nom[M_HEQ], acc, v)
    geom, lengths, units, arms, w = data[D_GEOM], data[D_LEN], data[D_UNITS], data[D_ARMS], data[D_W]
    cable_geometry(Xd, geom, data[D_R], lengths, units, arms, J)
    if par[P_CATENARY] > 0.0:
        half_weights(Xd, arms, lengths, w, data[D_UP], r, v)
    code = par[P_STRATEGY]
    if code == 0.0:
        allocate_spatial_r0(alloc, nom, Xdd, v, uff, t, events, counters)
    elif code == 1.0:
        allocate_spatial_r1(alloc, nom, Xdd, v, uff, t, events, counters)
    elif code == 2.0:
        allocate_spatial_r2(alloc, nom, Xdd, v, uff, t, events, counters)
    else:
        allocate_spatial_qp(alloc, nom, Xdd, v, uff, t, events, counters)
    par[P_INFEASIBLE] = counters[C_INFEASIBLE]  # counted here; the feed-forward keeps no event table
    failed = sag_lengths(
        par, Xd, geom, lengths, units, alloc[10], data[D_EA], w, data[D_UP], data[D_POINTS], data[D_FP],
        data[D_FA], L0,
    )  # fmt: skip
    par[P_IK_FAILED] += failed
    for i in range(m):
        theta_d[i] = (L0[i] - zero[i]) / r
        ld = 0.0
        for a in range(6):
            ld += J[i, a] * Xdd[a]
        rate_d[i] = ld / r
        out[i] = uff[i] + Kp[i] * (theta_d[i] - theta[i]) + Kd[i] * (rate_d[i] - rate[i])
    for a in range(s.shape[0]):
        s[a] = 0.0
