"""Pose-wise workspace tests and margins (field.md section 5), public API.

Every function takes a robot (planar :class:`~cdprlab.robot.Robot` or a spatial robot) and a
pose X, or a stack of poses of shape (P, dof), and returns a float (or an array of P floats).
The work is done by the compiled kernels of :mod:`cdprlab.workspace.kernels` on the structure
matrices W(X) (n x m, the cable wrench on the platform is W f).

Wrench sets are the wrenches the cables must apply to the platform (as in
:meth:`cdprlab.robot.Robot.distribute_tensions`): to hold a platform against gravity the
cables apply minus the gravity wrench. Components are (f_x, f_y, m_z) planar and
(f_x, f_y, f_z, m_x, m_y, m_z) spatial, in N and N m.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

from cdprlab.errors import ConfigError
from cdprlab.workspace import kernels
from cdprlab.workspace.model import Model, model_of

#: margins above this count as inside (closure: the LP's t*, dimensionless; capacity: N)
INSIDE_TOL = 1e-9


@dataclass(frozen=True)
class WrenchSet:
    """A required wrench set: a convex polytope given by its vertices, shape (V, n) (N, N m).

    Build it with :meth:`box` (min and max per component: 2^n vertices) or :meth:`polytope`.
    """

    vertices: np.ndarray
    kind: str = "polytope"
    bounds: tuple[tuple[float, float], ...] | None = None

    @classmethod
    def box(cls, lower, upper) -> WrenchSet:
        """The box lower <= w <= upper (per component, length n): its 2^n corners."""
        lo = np.asarray(lower, float).ravel()
        hi = np.asarray(upper, float).ravel()
        if lo.shape != hi.shape:
            raise ConfigError("wrench set", "box", f"lower and upper differ in length ({lo.size} vs {hi.size})")
        if np.any(lo > hi):
            k = int(np.argmax(lo > hi))
            raise ConfigError("wrench set", "box", f"component {k}: min {lo[k]} > max {hi[k]}")
        corners = np.array(list(itertools.product(*zip(lo, hi, strict=True))), float)
        return cls(np.unique(corners, axis=0), "box", tuple(zip(lo.tolist(), hi.tolist(), strict=True)))

    @classmethod
    def polytope(cls, vertices) -> WrenchSet:
        """The convex hull of ``vertices`` (V, n)."""
        v = np.atleast_2d(np.asarray(vertices, float))
        if v.ndim != 2 or v.shape[0] == 0:
            raise ConfigError("wrench set", "vertices", "needs at least one vertex (rows of n numbers)")
        if not np.all(np.isfinite(v)):
            raise ConfigError("wrench set", "vertices", "holds a value that is not a finite number")
        return cls(np.ascontiguousarray(v), "polytope")

    @classmethod
    def point(cls, wrench) -> WrenchSet:
        """The single wrench ``wrench`` (n,)."""
        return cls.polytope(np.asarray(wrench, float)[None, :])

    @property
    def dim(self) -> int:
        return int(self.vertices.shape[1])

    def scaled(self, factor: float, about=None) -> WrenchSet:
        """The set scaled by ``factor`` about ``about`` (default: the origin)."""
        c = np.zeros(self.dim) if about is None else np.asarray(about, float)
        return WrenchSet(c + factor * (self.vertices - c), "polytope")

    def describe(self) -> str:
        if self.kind == "box" and self.bounds is not None:
            return "box " + ", ".join(f"[{a:g}, {b:g}]" for a, b in self.bounds)
        return f"polytope of {self.vertices.shape[0]} vertices"


def zero_set(n: int) -> WrenchSet:
    return WrenchSet.point(np.zeros(n))


@functools.lru_cache(maxsize=16)
def _cached_model(robot) -> Model:
    return model_of(robot)


def get_model(robot) -> Model:
    """The cached :class:`Model` of a robot (robots are frozen dataclasses, hashable)."""
    try:
        return _cached_model(robot)
    except TypeError:  # an unhashable robot: build it each time
        return model_of(robot)


def _poses(model: Model, X) -> tuple[np.ndarray, bool]:
    arr = np.asarray(X, float)
    single = arr.ndim == 1
    arr = np.atleast_2d(arr)
    if arr.shape[1] != len(model.names):
        raise ValueError(f"poses must have {len(model.names)} coordinates {model.names}, got shape {arr.shape}")
    return np.ascontiguousarray(arr), single


def _out(values: np.ndarray, single: bool):
    return float(values[0]) if single else values


def _check_set(model: Model, wrench_set: WrenchSet) -> WrenchSet:
    if not isinstance(wrench_set, WrenchSet):
        wrench_set = WrenchSet.polytope(wrench_set)
    if wrench_set.dim != model.n:
        raise ConfigError("wrench set", "", f"has {wrench_set.dim} components, the robot's wrenches have {model.n}")
    return wrench_set


def wrench_closure_margin(robot, X):
    """Wrench-closure margin t* = max t subject to W(X) f = 0, t <= f_i <= 1.

    Parameters
    ----------
    robot : Robot or spatial robot
    X : array, shape (dof,) or (P, dof)
        Pose(s) (m and rad).

    Returns
    -------
    float or array of shape (P,)
        t* (dimensionless, in (0, 1] inside): X is in the wrench-closure workspace iff t* > 0
        (and W has full rank, which the kernel checks; rank-deficient poses get 0).
    """
    model = get_model(robot)
    poses, single = _poses(model, X)
    out = np.empty(poses.shape[0])
    kernels.closure_margins(model.structure(poses), out)
    return _out(out, single)


def _offsets(model: Model, poses: np.ndarray, gravity: bool, payload_mass: float, payload_com) -> np.ndarray:
    if not gravity and not payload_mass:
        return np.zeros((poses.shape[0], model.n))
    g = model.gravity_wrench(poses, payload_mass if gravity or payload_mass else 0.0, payload_com)
    if not gravity:  # the payload alone
        g = g - model.gravity_wrench(poses)
    return np.ascontiguousarray(-g)


def capacity_margin(robot, X, wrench_set, *, gravity: bool = False, payload_mass: float = 0.0, payload_com=None):
    """Capacity margin of a required wrench set (hyperplane shifting, Guay et al. 2014).

    Parameters
    ----------
    robot : Robot or spatial robot
        Tension bounds [tension_min, tension_max] (N) give the available wrench zonotope.
    X : array, shape (dof,) or (P, dof)
        Pose(s).
    wrench_set : WrenchSet or array (V, n)
        Wrenches the cables must apply (N, N m).
    gravity : bool
        Add minus the platform's gravity wrench (and the payload's) to every wrench of the set.
    payload_mass, payload_com : float (kg), array (d,) (m, platform frame)
        A payload held by the platform.

    Returns
    -------
    float or array (P,)
        The least distance (N, N m mixed) from the set to a facet of the available wrench set:
        >= 0 iff every wrench of the set is balanced by tensions in the bounds; negative when
        a vertex lies outside (minus how far it sticks out through the worst facet).
    """
    model = get_model(robot)
    poses, single = _poses(model, X)
    ws = _check_set(model, wrench_set)
    off = _offsets(model, poses, gravity, payload_mass, payload_com)
    out = np.empty(poses.shape[0])
    kernels.capacity_margins(model.structure(poses), off, ws.vertices, model.lo, model.hi, model.subsets, out)
    return _out(out, single)


def tension_violation(robot, X, wrench_set, *, gravity: bool = False, payload_mass: float = 0.0, payload_com=None):
    """Largest over the set's vertices of the least largest tension-bound violation (N).

    One LP per vertex (:func:`cdprlab.tension.lp_minmax` in null-space coordinates). Returns
    float or array (P,): <= 0 iff the whole set is feasible (by convexity of the feasible set,
    the vertices decide); its value is how far (N) the worst vertex's best tensions leave
    [tension_min, tension_max].
    """
    model = get_model(robot)
    poses, single = _poses(model, X)
    ws = _check_set(model, wrench_set)
    off = _offsets(model, poses, gravity, payload_mass, payload_com)
    out = np.empty(poses.shape[0])
    kernels.vertex_violations(model.structure(poses), off, ws.vertices, model.lo, model.hi, False, out)
    return _out(out, single)


def feasible(robot, X, wrench_set, *, gravity: bool = False, payload_mass: float = 0.0, payload_com=None):
    """True where every wrench of ``wrench_set`` is balanced by tensions in [tension_min, tension_max].

    Decided by one LP per vertex (:func:`tension_violation` <= 0, within 1e-9 of the bounds'
    scale). Returns bool or bool array (P,).
    """
    model = get_model(robot)
    tol = INSIDE_TOL * max(1.0, abs(model.lo), abs(model.hi))
    v = tension_violation(robot, X, wrench_set, gravity=gravity, payload_mass=payload_mass, payload_com=payload_com)
    return bool(v <= tol) if np.ndim(v) == 0 else np.asarray(v) <= tol


def static_margin(robot, X, *, payload_mass: float = 0.0, payload_com=None):
    """Capacity margin (N) of holding the platform (and payload) still against gravity alone.

    The static workspace is where it is >= 0: the single required wrench is minus the gravity
    wrench of the platform and of a payload of ``payload_mass`` (kg) at ``payload_com``
    (platform frame, m). Returns float or array (P,).
    """
    model = get_model(robot)
    return capacity_margin(
        robot, X, zero_set(model.n), gravity=True, payload_mass=payload_mass, payload_com=payload_com
    )


def min_cable_distance(robot, X):
    """Least distance (m) between two cables, each the segment from its platform point to its
    anchor. Pairs that share an anchor or a platform point are left out (they meet there by
    design). Returns float or array (P,) (+inf when no pair is left)."""
    model = get_model(robot)
    poses, single = _poses(model, X)
    out = np.empty(poses.shape[0])
    kernels.cable_distances(np.ascontiguousarray(model.platform_points(poses)), model.anchors, model.skip, out)
    return _out(out, single)


def platform_penetration(robot, X):
    """Longest length (m) of a cable inside the platform's convex hull (planar robots: the
    polygon of the platform points). 0 (up to rounding, 1e-9 m) means no cable-platform
    interference. A platform whose
    points span no area (planar) or volume (spatial) has no interior: always 0. Returns float or
    array (P,)."""
    model = get_model(robot)
    poses, single = _poses(model, X)
    out = np.zeros(poses.shape[0])
    if model.hull_normals.shape[0]:
        kernels.platform_penetration(
            np.ascontiguousarray(model.local_anchors(poses)), model.attachments, model.hull_normals,
            model.hull_offsets, out,
        )  # fmt: skip
    return _out(out, single)


def load_robot_for_job(ref: str, overrides: dict, source: str):
    """The robot of a workspace job with its ``robot_set`` overrides (their errors say where they were set)."""
    from cdprlab.robot import load_robot

    try:
        return load_robot(ref, overrides)
    except ConfigError as exc:
        if exc.key and overrides and exc.key.split(".")[0] in overrides:
            raise ConfigError(exc.source, exc.key, f"{exc.problem} (set by --set / robot_set)") from None
        raise
