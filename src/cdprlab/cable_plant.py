"""Real cables in the true spatial plant: elastic (Kelvin-Voigt), hefty and Irvine-catenary cables.

The controller keeps its rigid nominal model; only the plant the loop integrates changes
(docs/cables.md, "Cables in the true plant"). The physics per cable are the kernels of
:mod:`cdprlab.cables`; the platform terms those of :mod:`cdprlab.models.spatial`. This module
composes them into the loop's plant roles (docs/extending.md):

* ``elastic`` and ``catenary``: the drum angles are states of their own, y = (p, q, v, omega,
  theta (m), theta' (m)), 13 + 2 m numbers. The unstrained length of cable i is
  L0_i = L0_ref,i + r theta_i (docs/conventions.md: L - L0 = r q, a positive drum angle pays
  cable out), the drum obeys I_m theta'' + D theta' + F_c sgn(theta') - r tau = u, and the
  platform M_p X'' + b = w_cables + w_ext. Elastic: tau = max(0, EA / L0 (L - L0) + c (L' - L0'))
  (:func:`cdprlab.cables.elastic_tension_kernel`) and w_cables = A^T tau. Catenary: the end forces
  of Irvine's elastic catenary (:func:`cdprlab.cables.catenary_wrench_kernel`, damped Newton
  warm-started from the last (H, V)), w_cables the wrench of the platform-end forces (not tau u);
  the drum feels the anchor-end tension sqrt(H^2 + (V + w L0)^2). Damping c > 0 adds a dashpot in
  parallel along the chord, c (L' - L0') (only while taut, never pushing): an approximation, the
  catenary's own shape is static.
* ``hefty`` (Gouttefarde et al. 2012): inextensible, the ideal plant (13 states, eq. 13 tensions)
  with half of each cable's weight hung at its platform point, w L_i / 2 downwards.

Start: at rest at the start pose, the unstrained lengths chosen so that each cable carries the
least-2-norm static tensions of the true robot there within the allocator's bounds [t_min + margin,
t_max] (``robot.distribute_tensions``); a catenary's
length gives that platform-end tension (:func:`cdprlab.cables.catenary_unstrained_length`).

A cable whose tension is exactly zero (elastic: no longer than its unstrained length or pushed by
its dashpot; catenary: platform-end tension <= ``cables.SLACK_TENSION``) is slack: every slack
interval is an event ``cable-slack`` with its start (s) and duration (s) in the run's events.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from cdprlab import cables as cb
from cdprlab.core.component import Built
from cdprlab.core.kernels import JIT
from cdprlab.errors import ConfigError
from cdprlab.models.spatial import (
    ACT_COULOMB,
    ACT_DAMPING,
    ACT_INERTIA,
    COULOMB_SCALE,
    RADIUS,
    cable_geometry,
    equivalent_bias,
    equivalent_mass,
    quat_to_matrix,
    quaternion_rate,
    rigid_body,
    solve_spd,
)
from cdprlab.models.spatial import plant_rhs as _ideal_rhs
from cdprlab.models.spatial_model import rigid_plant_head as _rigid_head
from cdprlab.models.spatial_model import state_check

#: the cable models a ``[cables]`` table can name
CABLE_MODELS = ("ideal", "elastic", "hefty", "catenary")
#: slack intervals kept per run (more are counted as dropped)
SLACK_LOG = 4096
#: divergence reason of a catenary that has no solution or whose Newton did not converge
REASON_CATENARY = 4
_KEYS = {"model", "preset", "EA", "E", "area", "diameter", "damping", "mass_per_length", "name"}
_STIFFNESS = ("EA", "E", "area", "diameter")


# --------------------------------------------------------------------------------------------------
# the [cables] table
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CableSettings:
    """The cable model of the true plant (a ``[cables]`` table; SI units).

    Attributes
    ----------
    model : str
        ``"ideal"`` (massless inextensible chords, every plant so far), ``"elastic"``, ``"hefty"``
        or ``"catenary"``.
    EA : float
        Axial stiffness, N (NaN when the model does not use it: ideal, hefty).
    damping : float
        Kelvin-Voigt damping c, N s/m (elastic only).
    mass_per_length : float
        kg/m (hefty and catenary; the weight per length is rho g).
    name : str
        The material's label (a preset's name by default).
    """

    model: str = "ideal"
    EA: float = math.nan
    damping: float = 0.0
    mass_per_length: float = 0.0
    name: str = ""

    @property
    def ideal(self) -> bool:
        return self.model == "ideal"

    def to_mapping(self) -> dict[str, Any]:
        """The resolved table (re-reads to the same settings)."""
        out: dict[str, Any] = {"model": self.model}
        if math.isfinite(self.EA):
            out["EA"] = self.EA
        out.update(damping=self.damping, mass_per_length=self.mass_per_length)
        if self.name:
            out["name"] = self.name
        return out


IDEAL = CableSettings()


def merge_tables(robot_table: Mapping[str, Any] | None, experiment_table: Mapping[str, Any] | None) -> dict[str, Any]:
    """The robot file's ``[cables]`` with the experiment's keys on top (a stiffness given by the
    experiment, as EA, E, area or diameter, replaces the robot file's stiffness keys)."""
    base = dict(robot_table or {})
    top = dict(experiment_table or {})
    if any(k in top for k in _STIFFNESS):
        for k in _STIFFNESS:
            base.pop(k, None)
    return {**base, **top}


def settings_from_mapping(data: Mapping[str, Any] | None, source: str, prefix: str = "cables") -> CableSettings:
    """Validate a ``[cables]`` table: ``model``, then a material (``preset``, ``EA`` or ``E`` with
    ``area`` or ``diameter``, ``damping``, ``mass_per_length``, ``name``).

    Raises
    ------
    ConfigError
        Naming ``source`` and ``prefix.key``: an unknown key or model, a missing stiffness (elastic,
        catenary) or weight (hefty, catenary), or a non-physical value.
    """
    if data is None:
        return IDEAL
    if not isinstance(data, Mapping):
        raise ConfigError(source, prefix, "expected a table")
    for key in data:
        if key not in _KEYS:
            raise ConfigError(source, f"{prefix}.{key}", f"unknown key (allowed: {', '.join(sorted(_KEYS))})")
    model = data.get("model", "ideal")
    if model not in CABLE_MODELS:
        raise ConfigError(source, f"{prefix}.model", f"unknown model {model!r} (known: {', '.join(CABLE_MODELS)})")
    table = {k: v for k, v in data.items() if k != "model"}
    if "diameter" in table:
        d = table.pop("diameter")
        if isinstance(d, bool) or not isinstance(d, int | float) or not (math.isfinite(d) and d > 0):
            raise ConfigError(source, f"{prefix}.diameter", f"must be a finite diameter > 0 m, got {d!r}")
        if "area" in table:
            raise ConfigError(source, f"{prefix}.diameter", "give either area or diameter, not both")
        table["area"] = math.pi * float(d) ** 2 / 4.0
    needs_ea = model in ("elastic", "catenary")
    if not needs_ea and not any(k in table for k in ("EA", "E", "area", "preset")):
        table["EA"] = 1.0  # not used by this model; CableData validates the rest
        used_ea = False
    else:
        used_ea = True
    if not table and model == "ideal":
        return IDEAL
    data_ = cb.CableData.from_mapping(table, source, prefix)
    if model in ("hefty", "catenary") and not data_.mass_per_length > 0:
        raise ConfigError(source, f"{prefix}.mass_per_length", f"the {model} model needs a mass per length > 0 kg/m")
    EA = data_.EA if (used_ea and model != "ideal") else math.nan
    if model == "hefty":
        EA = math.nan
    return CableSettings(model, EA, data_.damping, data_.mass_per_length, data_.name)


# --------------------------------------------------------------------------------------------------
# compiled plant steps
# --------------------------------------------------------------------------------------------------
# plant tuple of the elastic and catenary plants:
#  0 geom (m, 6), 1 dyn, 2 cab (5, m) rows EA, c, L0_ref, w, 0; 3 opts [lock, h, steps, logged, dropped, failed]
#  4 R (3, 3), 5 lengths (m), 6 units (m, 3), 7 arms (m, 3), 8 J (m, 6), 9 Mp (6, 6), 10 bias (6),
#  11 rhs (6), 12 Lw (6, 6), 13 tau (m), 14 slack (m), 15 box (6), 16 slack start (m), 17 log (K, 3),
#  18 up (3), 19 points (m, 3), 20 L0 (m), 21 H (m), 22 V (m), 23 f_platform (m, 3), 24 scratch (3), 25 wrench (6),
#  26 anchors (m, 3) (the exit points with pulleys), 27 pulley table (m, 7) ((0, 7): point anchors),
#  28 free lengths (m), 29 pulley scratch (m, cables.PULLEY_AUX), 30 wrapped arcs' unstrained lengths (m),
#  31 the free spans' unstrained lengths (m)
O_LOCK, O_H, O_STEPS, O_LOGGED, O_DROPPED, O_FAILED, O_PULLEY = range(7)
#: divergence reason of a platform point that entered its pulley's roller (DIVERGENCE_REASONS: left the frame)
REASON_PULLEY = 2


@njit(**JIT)
def _geometry(y, plant):
    """R, lengths, u, arms, J at the stage state: point anchors, or the exit points of the swivel pulleys.

    Returns False (and flags opts[O_PULLEY]) when a platform point is inside its roller.
    """
    pul = plant[27]
    if pul.shape[0] == 0:
        cable_geometry(y[0:7], plant[0], plant[4], plant[5], plant[6], plant[7], plant[8])
        return True
    got = cb.pulley_geometry_kernel(
        y[0:7], plant[0], pul, plant[4], plant[5], plant[6], plant[7], plant[8], plant[28], plant[29]
    )
    if got < 0.0:
        plant[3][O_PULLEY] = 1.0
        return False
    return True


@njit(**JIT)
def _platform_and_drums(y, u, w, plant, dy):
    """dy of the platform under plant[25] (the cable wrench) + w, and of the drums under plant[13]."""
    geom, dyn, opts = plant[0], plant[1], plant[3]
    R, Mp, bias, rhs, Lw, tau, wrench = plant[4], plant[9], plant[10], plant[11], plant[12], plant[13], plant[25]
    m = geom.shape[0]
    rigid_body(R, y[10:13], dyn, Mp, bias)
    for a in range(6):
        rhs[a] = wrench[a] + w[a] - bias[a]
    pivot = solve_spd(Mp, rhs, dy[7:13], Lw)
    dy[0] = y[7]
    dy[1] = y[8]
    dy[2] = y[9]
    quaternion_rate(y, dy)
    r = dyn[RADIUS]
    Im, D, Fc, vs = dyn[ACT_INERTIA], dyn[ACT_DAMPING], dyn[ACT_COULOMB], dyn[COULOMB_SCALE]
    locked = opts[O_LOCK] > 0.0
    for i in range(m):
        td = y[13 + m + i]
        if locked:
            dy[13 + i] = 0.0
            dy[13 + m + i] = 0.0
            continue
        torque = u[i] + r * tau[i] - D * td
        if Fc != 0.0:
            torque -= Fc * np.tanh(td / vs)
        dy[13 + i] = td
        dy[13 + m + i] = torque / Im
    return pivot


@njit(**JIT)
def elastic_rhs(y, u, w, plant, dy):
    """dy/dt (13 + 2 m) of platform, drums and unilateral Kelvin-Voigt cables; returns the smallest
    Cholesky pivot of M_p (> 0 while the model is regular)."""
    geom, dyn, cab = plant[0], plant[1], plant[2]
    L, J = plant[5], plant[8]
    tau, slack, wrench = plant[13], plant[14], plant[25]
    m = geom.shape[0]
    if not _geometry(y, plant):
        for k in range(dy.shape[0]):
            dy[k] = np.nan
        return -1.0
    r = dyn[RADIUS]
    for a in range(6):
        wrench[a] = 0.0
    for i in range(m):
        Ld = 0.0
        for a in range(6):
            Ld += J[i, a] * y[7 + a]
        t, s = cb.elastic_tension_kernel(L[i], Ld, cab[2, i] + r * y[13 + i], r * y[13 + m + i], cab[0, i], cab[1, i])
        tau[i] = t
        slack[i] = 1.0 if s else 0.0
        for a in range(6):
            wrench[a] -= J[i, a] * t  # A^T tau, A^T = -J^T
    return _platform_and_drums(y, u, w, plant, dy)


@njit(**JIT)
def catenary_rhs(y, u, w, plant, dy):
    """dy/dt (13 + 2 m) of platform, drums and elastic catenaries (wrench from the end forces)."""
    geom, dyn, cab, opts = plant[0], plant[1], plant[2], plant[3]
    arms, J = plant[7], plant[8]
    tau, slack, up, points, L0 = plant[13], plant[14], plant[18], plant[19], plant[20]
    H, V, fp, scratch, wrench = plant[21], plant[22], plant[23], plant[24], plant[25]
    m = geom.shape[0]
    if not _geometry(y, plant):
        for k in range(dy.shape[0]):
            dy[k] = np.nan
        return -1.0
    r = dyn[RADIUS]
    pul, aux, wrap = plant[27], plant[29], plant[30]
    for i in range(m):
        L0[i] = cab[2, i] + r * y[13 + i]
        for k in range(3):
            points[i, k] = y[k] + arms[i, k]
    got = 0
    if pul.shape[0] == 0:
        got = cb.catenary_wrench_kernel(
            plant[26], points, y[0:3], up, L0, cab[0], cab[3], H, V, cb.NEWTON_TOL, cb.NEWTON_MAX_ITER,
            cb.SLACK_TENSION, fp, scratch, wrench,
        )  # fmt: skip
    else:
        # the free span from the exit point; the wrapped arc r beta is strained by the tension at the exit
        # point, so the span's unstrained length is L0 - r beta / (1 + T_E / EA): a fixed point in T_E,
        # iterated from the last solution (contraction ~ r beta / L0; warm-started Newton)
        anchors = plant[26]
        for i in range(m):
            for k in range(3):
                anchors[i, k] = aux[i, k]
        for _ in range(8):
            change = 0.0
            for i in range(m):
                Tn = 0.0
                if H[i] > 0.0:
                    Vb = V[i] + cab[3, i] * (L0[i] - wrap[i])
                    Tn = np.sqrt(H[i] * H[i] + Vb * Vb)
                share = pul[i, 6] * aux[i, 8] / (1.0 + Tn / cab[0, i])
                change = max(change, abs(share - wrap[i]))
                wrap[i] = share
                plant[31][i] = L0[i] - share  # the span's unstrained length
            got = cb.catenary_wrench_kernel(
                anchors, points, y[0:3], up, plant[31], cab[0], cab[3], H, V, cb.NEWTON_TOL, cb.NEWTON_MAX_ITER,
                cb.SLACK_TENSION, fp, scratch, wrench,
            )  # fmt: skip
            if got < 0 or change <= 1e-13 * L0[0]:
                break
        for i in range(m):
            L0[i] = plant[31][i]  # the drum sees the span's anchor end (L0 is rebuilt from the drums each call)
    if got < 0:
        opts[O_FAILED] = -got
        for k in range(dy.shape[0]):
            dy[k] = np.nan
        return -1.0
    for i in range(m):
        Vb = V[i] + cab[3, i] * L0[i]
        t = np.sqrt(H[i] * H[i] + V[i] * V[i])
        slack[i] = 1.0 if t <= cb.SLACK_TENSION else 0.0
        tb = np.sqrt(H[i] * H[i] + Vb * Vb)  # the anchor end: what the drum feels
        if cab[1, i] > 0.0 and t > cb.SLACK_TENSION:
            # the dashpot in parallel, along the chord, on the elongation rate; it can only pull
            Ld = 0.0
            for a in range(6):
                Ld += J[i, a] * y[7 + a]
            d = cab[1, i] * (Ld - r * y[13 + m + i])
            if tb + d < 0.0:
                d = -tb
            tb += d
            for a in range(6):
                wrench[a] -= J[i, a] * d
        tau[i] = tb
    return _platform_and_drums(y, u, w, plant, dy)


@njit(**JIT)
def cable_tensions(y, dy, u, plant, tau_out):
    """The tensions of the last plant_rhs call (the step start) and the slack intervals' bookkeeping.

    Called once per plant step at its start, so the step count times h is the time.
    """
    opts, tau, slack, start, log = plant[3], plant[13], plant[14], plant[16], plant[17]
    t = opts[O_STEPS] * opts[O_H]
    opts[O_STEPS] += 1.0
    for i in range(tau.shape[0]):
        tau_out[i] = tau[i]
        if slack[i] > 0.0:
            if start[i] < 0.0:
                start[i] = t
        elif start[i] >= 0.0:
            n = int(opts[O_LOGGED])
            if n < log.shape[0]:
                log[n, 0] = i
                log[n, 1] = start[i]
                log[n, 2] = t - start[i]
                opts[O_LOGGED] = n + 1
            else:
                opts[O_DROPPED] += 1.0
            start[i] = -1.0


@njit(**JIT)
def cable_check(y, det, plant):
    """0, or why the run diverged: non-finite state (1), origin outside the frame or a platform point in its
    pulley's roller (2), M_p (3), catenary (4)."""
    if plant[3][O_FAILED] > 0.0:
        return REASON_CATENARY
    if plant[3][O_PULLEY] > 0.0:
        return REASON_PULLEY
    return state_check(y, det, plant[15])


# hefty plant tuple: the ideal spatial plant's (geom, dyn, rows, scratch, geomT, accel, box) then
# 7 up (3), 8 w per cable (m), 9 total wrench (6), 10 R (3, 3)


@njit(**JIT)
def hefty_rhs(y, u, w, plant, dy):
    """The ideal plant (eq. 13 drums) with half of each cable's weight w L_i / 2 at its platform point."""
    geom, dyn, up, wl, wt, R = plant[0], plant[1], plant[7], plant[8], plant[9], plant[10]
    quat_to_matrix(y[3:7], R)
    for a in range(6):
        wt[a] = w[a]
    for i in range(geom.shape[0]):
        rb0 = R[0, 0] * geom[i, 3] + R[0, 1] * geom[i, 4] + R[0, 2] * geom[i, 5]
        rb1 = R[1, 0] * geom[i, 3] + R[1, 1] * geom[i, 4] + R[1, 2] * geom[i, 5]
        rb2 = R[2, 0] * geom[i, 3] + R[2, 1] * geom[i, 4] + R[2, 2] * geom[i, 5]
        d0 = geom[i, 0] - y[0] - rb0
        d1 = geom[i, 1] - y[1] - rb1
        d2 = geom[i, 2] - y[2] - rb2
        half = -0.5 * wl[i] * np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)  # along up: downwards
        f0, f1, f2 = half * up[0], half * up[1], half * up[2]
        wt[0] += f0
        wt[1] += f1
        wt[2] += f2
        wt[3] += rb1 * f2 - rb2 * f1
        wt[4] += rb2 * f0 - rb0 * f2
        wt[5] += rb0 * f1 - rb1 * f0
    return _ideal_rhs(y, u, wt, plant[4], dyn, dy, plant[2], plant[3])


# rigid (ideal or hefty) plant through swivel pulleys: the hefty tuple (0-10) then 11 pulley table (m, 7),
# 12 lengths (m), 13 units (m, 3), 14 arms (m, 3), 15 free lengths (m), 16 pulley scratch (m, PULLEY_AUX),
# 17 Jdot (m, 6), 18 Mp (6, 6), 19 bias (6), 20 Meq (6, 6), 21 heq (6), 22 qbias (m), 23 rhs (6), 24 Lw (6, 6),
# 25 flag (1): a platform point entered its roller, 26 J (m, 6)


@njit(**JIT)
def rigid_pulley_rhs(y, u, w, plant, dy):
    """The rigid-cable plant (eq. 13 drums, L = r beta + L_free through the swivel pulleys) with half of each free
    span's weight w L_free / 2 at its platform point (w = 0: the ideal plant with pulleys).

    The composition of :func:`cdprlab.models.spatial.plant_derivative_kernel` with the pulley geometry
    (:func:`cdprlab.cables.pulley_geometry_kernel`, :func:`cdprlab.cables.pulley_rate_kernel`); stores J and
    the rates (L', dJ/dt X') for :func:`cdprlab.models.spatial_model.plant_tensions`.
    """
    geom, dyn, rows, up, wl, wt, R = plant[0], plant[1], plant[2], plant[7], plant[8], plant[9], plant[10]
    pul, L, units, arms, free, aux, Jdot = plant[11], plant[12], plant[13], plant[14], plant[15], plant[16], plant[17]
    J = plant[26]
    Mp, bias, Meq, heq, qbias, rhs, Lw = plant[18], plant[19], plant[20], plant[21], plant[22], plant[23], plant[24]
    if cb.pulley_geometry_kernel(y[0:7], geom, pul, R, L, units, arms, J, free, aux) < 0.0:
        plant[25][0] = 1.0
        for k in range(dy.shape[0]):
            dy[k] = np.nan
        return -1.0
    Xdot = y[7:13]
    cb.pulley_rate_kernel(Xdot, free, units, arms, aux, Jdot)
    for a in range(6):
        wt[a] = w[a]
    for i in range(geom.shape[0]):
        half = -0.5 * wl[i] * free[i]  # along up: downwards
        f0, f1, f2 = half * up[0], half * up[1], half * up[2]
        rb0, rb1, rb2 = arms[i, 0], arms[i, 1], arms[i, 2]
        wt[0] += f0
        wt[1] += f1
        wt[2] += f2
        wt[3] += rb1 * f2 - rb2 * f1
        wt[4] += rb2 * f0 - rb0 * f2
        wt[5] += rb0 * f1 - rb1 * f0
    rigid_body(R, y[10:13], dyn, Mp, bias)
    equivalent_mass(J, Mp, dyn, Meq)
    equivalent_bias(Xdot, J, Jdot, bias, wt, dyn, heq, qbias)
    for a in range(6):
        s = 0.0
        for i in range(geom.shape[0]):
            s += J[i, a] * u[i]
        rhs[a] = s - heq[a]
    pivot = solve_spd(Meq, rhs, dy[7:13], Lw)
    for i in range(geom.shape[0]):
        Ld = 0.0
        Jdx = 0.0
        for a in range(6):
            Ld += J[i, a] * Xdot[a]
            Jdx += Jdot[i, a] * Xdot[a]
        for a in range(6):  # the rows cable_tensions_rows reads: g = -J^T, L', dJ/dt Xdot
            rows[a, i] = -J[i, a]
        rows[6, i] = Ld
        rows[7, i] = Jdx
    dy[0] = y[7]
    dy[1] = y[8]
    dy[2] = y[9]
    quaternion_rate(y, dy)
    return pivot


@njit(**JIT)
def rigid_pulley_check(y, det, plant):
    """0, or why the run diverged: the spatial plant's reasons, 2 when a platform point entered its roller."""
    if plant[25][0] > 0.0:
        return REASON_PULLEY
    return state_check(y, det, plant[6])


# --------------------------------------------------------------------------------------------------
# building the plant
# --------------------------------------------------------------------------------------------------


def static_tensions(robot, X0, margin: float = 0.0) -> np.ndarray:
    """The least-2-norm tensions (N, (m,)) that hold ``robot`` at rest at X0 in [t_min + margin, t_max]."""
    from cdprlab.errors import InfeasibleTensions

    try:
        lo = np.asarray(robot.tension_bounds()[0]) + margin
        return np.asarray(robot.distribute_tensions(X0, -robot.gravity_wrench(X0), lo), float)
    except InfeasibleTensions as exc:
        problem = f"no static tensions hold the true plant at its start pose: {exc}"
        raise ConfigError("", "cables.model", problem) from None


def _box(robot) -> np.ndarray:
    a = np.asarray(robot.anchors, float)
    return np.array([a[:, 0].min(), a[:, 0].max(), a[:, 1].min(), a[:, 1].max(), robot.frame_floor, a[:, 2].max()])


def _up(robot) -> tuple[np.ndarray, float]:
    g = np.asarray(robot.gravity, float)
    gn = float(np.linalg.norm(g))
    if not gn > 0:
        raise ConfigError("", "robot.gravity", "the hefty and catenary cables need gravity (its direction is down)")
    return -g / gn, gn


def cable_frequencies(robot, X0, tau0: np.ndarray, EA: float, L0: np.ndarray, lock: bool = False) -> np.ndarray:
    """Undamped natural angular frequencies (rad/s, ascending) of platform + drums on elastic cables at X0.

    Coordinates: the pose increment (dp, dtheta) and the drums' payout r dtheta_i (m); cable i's
    elongation is -(W^T dX + r dtheta_i), so K = [W; I] diag(EA / L0) [W; I]^T
    (:func:`cdprlab.cables.platform_stiffness` on the augmented structure matrix, with the translational
    geometric stiffness of the tensions tau0) and M = blockdiag(M_p, I_m / r^2 I). ``lock``: drums fixed.
    """
    from cdprlab.models.spatial import cable_state, platform_terms

    geom, dyn = robot.packed()
    if getattr(robot, "pulleys", None) is not None:
        # through pulleys: the axial stiffness along the exit points' J, the geometric one of the free spans
        pk = robot.pulley_kinematics(X0)
        lengths, units, J = pk.free_lengths, pk.unit_vectors, pk.jacobian
    else:
        lengths, units, _, J = cable_state(geom, X0)
    W = -J.T
    m = robot.cables
    k = EA / np.asarray(L0, float)
    Mp, _ = platform_terms(dyn, X0)
    if lock:
        K = cb.platform_stiffness(W, k, tensions=tau0, lengths=lengths, unit_vectors=units)
        return cb.natural_frequencies(K, Mp)
    Waug = np.vstack([W, np.eye(m)])
    K = cb.platform_stiffness(Waug, k, tensions=tau0, lengths=lengths, unit_vectors=units)
    r = dyn[RADIUS]
    M = np.zeros((6 + m, 6 + m))
    M[:6, :6] = Mp
    M[6:, 6:] = np.eye(m) * dyn[ACT_INERTIA] / r**2
    return cb.natural_frequencies(K, M)


def check_step(omega_max: float, sim, source: str) -> None:
    """Refuse a plant step RK4 cannot integrate stably (ConfigError naming the step key and the sub-steps
    that would work)."""
    h = sim.dt / sim.substeps
    if cb.rk4_step_ok(h, omega_max):
        return
    hmax = cb.rk4_max_step(omega_max)
    need = int(math.ceil(sim.dt / hmax))
    key = "simulation.plant_rate" if sim.plant_rate > 0 else "simulation.plant_substeps"
    fix = f"plant_rate = {need * sim.control_rate:g} Hz" if sim.plant_rate > 0 else f"plant_substeps = {need}"
    raise ConfigError(
        source,
        key,
        f"the plant step {h:.3g} s is unstable for RK4 on the stiffest cable mode ({omega_max:.4g} rad/s, "
        f"{omega_max / (2 * math.pi):.4g} Hz): h omega = {h * omega_max:.3g} > 0.8 * 2 sqrt(2); "
        f"{fix} works (h <= {hmax:.3g} s)",
    )


def build_cable_plant(
    robot, settings: CableSettings, X0, sim, source: str = "", lock_drums: bool = False, margin: float = 0.0
) -> Built:
    """The true plant of a spatial ``robot`` with ``settings``' cables, starting at rest at X0.

    ``info``: ``state_size``, ``initial_state`` (the plant state at t = 0), ``cable_model``, ``tensions0``
    (N), ``L0_ref`` (m), and for the elastic and catenary cables the natural frequencies
    ``cable_omega`` (rad/s) at the start pose and the RK4 step bound ``rk4_max_step`` (s).
    ``margin``: the start tensions lie in [t_min + margin, t_max] (the allocator's bounds, so the first
    command and the cables roughly agree). ``lock_drums`` (tests): the drum angles stay fixed.
    """
    if getattr(robot, "kind", "planar") != "spatial":
        raise ConfigError(source, "cables.model", f"the {settings.model!r} cable plant exists for spatial robots only")
    X0 = np.asarray(X0, float).copy()
    X0[3:7] /= np.linalg.norm(X0[3:7])
    geom, dyn = robot.packed()
    m = robot.cables
    up, g = _up(robot)
    wl = np.full(m, settings.mass_per_length * g)
    tau0 = static_tensions(robot, X0, margin)
    lengths = robot.cable_lengths(X0)
    y_ideal = np.concatenate([X0, np.zeros(6)])
    box = _box(robot)
    info: dict[str, Any] = {"cable_model": settings.model, "tensions0": tau0}
    pulleys = getattr(robot, "pulleys", None)
    pul = np.empty((0, cb.PULLEY_COLUMNS)) if pulleys is None else pulleys.table()
    if settings.model == "ideal" and pulleys is None:
        problem = "the ideal cables of a robot without pulleys are the model's own plant"
        raise ConfigError(source, "cables.model", problem)
    if settings.model in ("hefty", "ideal") and pulleys is not None:
        wl = wl if settings.model == "hefty" else np.zeros(m)
        data: tuple[Any, ...] = _rigid_head(geom, dyn, box)
        data = data + (up, wl, np.empty(6), np.empty((3, 3)), pul, np.empty(m), np.empty((m, 3)), np.empty((m, 3)))
        data = data + (np.empty(m), np.empty((m, cb.PULLEY_AUX)), np.empty((m, 6)), np.empty((6, 6)), np.empty(6))
        data = data + (np.empty((6, 6)), np.empty(6), np.empty(m), np.empty(6), np.empty((6, 6)), np.zeros(1))
        data = data + (np.empty((m, 6)),)
        steps = {
            "plant_rhs": f"{__name__}:rigid_pulley_rhs",
            "plant_tensions": "cdprlab.models.spatial_model:plant_tensions",
            "plant_check": f"{__name__}:rigid_pulley_check",
            "plant_post": "cdprlab.models.spatial_model:renormalize",
            "pose_error": "cdprlab.models.spatial_model:pose_error",
            "state_error": "cdprlab.models.spatial_model:state_error",
        }
        info.update(state_size=13, initial_state=y_ideal, cables=m, pulleys=True)
        return Built(steps, data, info)
    if settings.model == "hefty":
        data = _rigid_head(geom, dyn, box) + (up, wl, np.empty(6), np.empty((3, 3)))
        steps = {
            "plant_rhs": f"{__name__}:hefty_rhs",
            "plant_tensions": "cdprlab.models.spatial_model:plant_tensions",
            "plant_check": "cdprlab.models.spatial_model:plant_check",
            "plant_post": "cdprlab.models.spatial_model:renormalize",
            "pose_error": "cdprlab.models.spatial_model:pose_error",
            "state_error": "cdprlab.models.spatial_model:state_error",
        }
        info.update(state_size=13, initial_state=y_ideal, cables=m)
        return Built(steps, data, info)
    dynp = dyn.copy()
    if not (dynp[ACT_INERTIA] > 0) and not lock_drums:
        raise ConfigError(
            source, "robot.drum_inertia", f"the {settings.model} cable plant needs a drum inertia I_m > 0 (the drum "
            "angle is a state of its own)",
        )  # fmt: skip
    EA = float(settings.EA)
    if settings.model == "elastic":
        L0 = lengths / (1.0 + tau0 / EA)  # EA (L - L0) / L0 = tau0
    elif pulleys is None:
        B = robot.platform_points(X0)
        a = np.asarray(robot.anchors, float)
        L0, _ = cb.sag_compensated_lengths(a, B, tau0, np.full(m, EA), wl, up)
    else:
        # the free span from the exit point, plus the wrapped arc strained by the span's anchor-end tension
        B = robot.platform_points(X0)
        pk = robot.pulley_kinematics(X0)
        span, fp = cb.sag_compensated_lengths(pk.exit_points, B, tau0, np.full(m, EA), wl, up)
        T_exit = np.linalg.norm(fp + (wl * span)[:, None] * up, axis=1)
        L0 = span + pk.wrapped_lengths / (1.0 + T_exit / EA)
    omega = cable_frequencies(robot, X0, tau0, EA, L0, lock=lock_drums)
    hmax = cb.rk4_max_step(float(omega.max()))
    info.update(cable_omega=omega, rk4_max_step=hmax)
    check_step(float(omega.max()), sim, source)
    cab = np.zeros((5, m))
    cab[0] = EA
    cab[1] = settings.damping
    cab[2] = L0
    cab[3] = wl
    opts = np.array([1.0 if lock_drums else 0.0, sim.dt / sim.substeps, 0.0, 0.0, 0.0, 0.0, 0.0])
    data = (
        geom, dynp, cab, opts, np.empty((3, 3)), np.empty(m), np.empty((m, 3)), np.empty((m, 3)),
        np.empty((m, 6)), np.empty((6, 6)), np.empty(6), np.empty(6), np.empty((6, 6)), np.zeros(m), np.zeros(m),
        box, np.full(m, -1.0), np.zeros((SLACK_LOG, 3)), up, np.empty((m, 3)), L0.copy(), np.full(m, -1.0),
        np.zeros(m), np.empty((m, 3)), np.empty(3), np.zeros(6), np.ascontiguousarray(geom[:, 0:3]),
        pul, np.empty(m), np.empty((m, cb.PULLEY_AUX)), np.zeros(m), np.empty(m),
    )  # fmt: skip
    rhs = "elastic_rhs" if settings.model == "elastic" else "catenary_rhs"
    steps = {
        "plant_rhs": f"{__name__}:{rhs}",
        "plant_tensions": f"{__name__}:cable_tensions",
        "plant_check": f"{__name__}:cable_check",
        "plant_post": "cdprlab.models.spatial_model:renormalize",
        "pose_error": "cdprlab.models.spatial_model:pose_error",
        "state_error": "cdprlab.models.spatial_model:state_error",
    }
    y0 = np.concatenate([y_ideal, np.zeros(2 * m)])
    info.update(state_size=13 + 2 * m, initial_state=y0, cables=m, L0_ref=L0)
    return Built(steps, data, info)


def slack_events(plant: Built) -> tuple[list[dict[str, Any]], int]:
    """The ``cable-slack`` events of a finished run (t = start, value = duration, s: the slack plant steps
    times h; an interval still open at the end counts up to the end of its last step) and the number
    dropped (more than SLACK_LOG intervals)."""
    if "L0_ref" not in plant.info:
        return [], 0
    opts, start, log = plant.data[3], plant.data[16], plant.data[17]
    t_end = opts[O_STEPS] * opts[O_H]
    out = [
        {"t": float(row[1]), "kind": "cable-slack", "cable": int(row[0]) + 1, "value": float(row[2])}
        for row in log[: int(opts[O_LOGGED])]
    ]
    for i, s in enumerate(start):
        if s >= 0.0:
            out.append({"t": float(s), "kind": "cable-slack", "cable": i + 1, "value": float(t_end - s)})
    out.sort(key=lambda e: (e["t"], e["cable"]))
    return out, int(opts[O_DROPPED])


def plant_derivative(built: Built, y, u, wrench=None) -> tuple[np.ndarray, np.ndarray]:
    """(dy/dt, tensions (m,) N) of a built elastic or catenary plant at state y under drum torques u (N m).

    For tests and scripts: the compiled right-hand side the loop calls, without the slack bookkeeping.
    """
    y = np.ascontiguousarray(y, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    w = np.zeros(6) if wrench is None else np.ascontiguousarray(wrench, dtype=float)
    dy = np.empty_like(y)
    rhs = {
        "elastic_rhs": elastic_rhs, "catenary_rhs": catenary_rhs, "hefty_rhs": hefty_rhs,
        "rigid_pulley_rhs": rigid_pulley_rhs,
    }  # fmt: skip
    name = built.steps["plant_rhs"].partition(":")[2]
    det = rhs[name](y, u, w, built.data, dy)
    if not det > 0:
        raise ValueError("the plant's right-hand side is not regular at this state")
    if name in ("hefty_rhs", "rigid_pulley_rhs"):
        from cdprlab.models.spatial_model import plant_tensions

        tau = np.empty(u.shape[0])
        plant_tensions(y, dy, u, built.data, tau)
        return dy, tau
    return dy, built.data[13].copy()
