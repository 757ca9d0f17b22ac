"""Robot description: geometry, platform and drive parameters, loading and validation.

A robot file is TOML with one key per field of :class:`Robot` (SI units, angles in rad).
Drive parameters are given where they physically are, on the motor side (rotor inertia,
motor damping, motor Coulomb friction, motor torque limit) or on the drum (drum inertia);
the gear ratio N reflects them to the drum, which is where eq. (5) of the paper lives:

    I_m = N^2 * rotor_inertia + drum_inertia,   D = N^2 * motor_damping,
    F_c = N * motor_coulomb,                    u_max = N * motor_torque_limit.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab import config
from cdprlab.config import field
from cdprlab.dynamics import NDYN
from cdprlab.errors import ConfigError
from cdprlab.kinematics import cable_state, hull_equations, jacobian_rate, pack_geometry

Point = tuple[float, float]


class DriveMixin:
    """The drum-side drive quantities of eq. (5), from the motor-side fields (planar and spatial robots)."""

    gear_ratio: float
    rotor_inertia: float
    drum_inertia: float
    motor_damping: float
    motor_coulomb: float
    motor_torque_limit: float

    @property
    def actuator_inertia(self) -> float:
        """I_m at the drum: N^2 rotor inertia + drum inertia (kg m^2)."""
        return self.gear_ratio**2 * self.rotor_inertia + self.drum_inertia

    @property
    def actuator_damping(self) -> float:
        """D at the drum: N^2 motor damping (N m s/rad)."""
        return self.gear_ratio**2 * self.motor_damping

    @property
    def actuator_coulomb(self) -> float:
        """Coulomb friction torque at the drum (N m)."""
        return self.gear_ratio * self.motor_coulomb

    @property
    def drum_torque_limit(self) -> float:
        """Largest |u| at the drum (N m)."""
        return self.gear_ratio * self.motor_torque_limit


@dataclass(frozen=True)
class Robot(DriveMixin):
    """A planar cable robot with m >= 4 cables and pose X = [x, y, phi]."""

    anchors: tuple[Point, ...] = field(doc="frame anchor points a_i, world frame (m)")
    attachments: tuple[Point, ...] = field(doc="platform attachment points b_i, platform frame (m)")
    mass: float = field(check="positive", doc="platform mass m (kg)")
    inertia: float = field(check="positive", doc="platform rotational inertia I_z (kg m^2)")
    gravity: Point = field((0.0, -9.8), doc="gravity vector (m/s^2); (0, 0) for a horizontal robot")
    drum_radius: float = field(0.05, check="positive", doc="drum radius r (m)")
    gear_ratio: float = field(1.0, check="positive", doc="gear ratio N (motor turns per drum turn)")
    rotor_inertia: float = field(0.0, check="nonnegative", doc="motor rotor inertia (kg m^2, motor side)")
    drum_inertia: float = field(0.0, check="nonnegative", doc="drum and gearbox output inertia (kg m^2, drum side)")
    motor_damping: float = field(0.0, check="nonnegative", doc="viscous damping (N m s/rad, motor side)")
    motor_coulomb: float = field(0.0, check="nonnegative", doc="Coulomb friction torque (N m, motor side)")
    motor_torque_limit: float = field(float("inf"), check="positive", doc="motor torque limit (N m, motor side)")
    platform_viscous: tuple[float, float, float] = field(
        (0.0, 0.0, 0.0),
        check="nonnegative",
        doc="platform viscous friction (N s/m, N s/m, N m s/rad)",
    )
    platform_coulomb: tuple[float, float, float] = field(
        (0.0, 0.0, 0.0), check="nonnegative", doc="platform Coulomb friction (N, N, N m)"
    )
    coulomb_velocity: float = field(1e-3, check="positive", doc="velocity scale of the smoothed sign (m/s or rad/s)")
    tension_min: float = field(1.0, check="nonnegative", doc="lowest admissible cable tension t_min (N)")
    tension_max: float = field(60.0, check="positive", doc="highest admissible cable tension t_max (N)")
    name: str = field("custom", doc="preset name or file stem")

    # ----- derived, drum-side quantities of eq. (5) -----
    @property
    def cables(self) -> int:
        return len(self.anchors)

    @property
    def geometry(self) -> np.ndarray:
        return pack_geometry(np.asarray(self.anchors, float), np.asarray(self.attachments, float))

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """(geom, dyn): the arrays the compiled kernels take (layout in cdprlab.dynamics)."""
        dyn = np.zeros(NDYN)
        dyn[0:8] = (
            self.mass,
            self.inertia,
            self.gravity[0],
            self.gravity[1],
            self.drum_radius,
            self.actuator_inertia,
            self.actuator_damping,
            self.actuator_coulomb,
        )
        dyn[8:11] = self.platform_viscous
        dyn[11:14] = self.platform_coulomb
        dyn[14] = self.coulomb_velocity
        dyn[15:18] = (self.tension_min, self.tension_max, self.drum_torque_limit)
        return self.geometry, dyn

    # ----- kinematics -----
    def cable_lengths(self, X) -> np.ndarray:
        """L(X), one length per cable (m)."""
        return cable_state(self.geometry, X)[0]

    def unit_vectors(self, X) -> np.ndarray:
        """u_i(X): unit vectors from the platform attachment to the anchor, shape (m, 2)."""
        return cable_state(self.geometry, X)[1]

    def jacobian(self, X) -> np.ndarray:
        """J(X), shape (m, 3), with dL/dt = J dX/dt (eq. 8)."""
        return cable_state(self.geometry, X)[3]

    def jacobian_rate(self, X, Xdot) -> np.ndarray:
        """dJ/dt (eq. 11)."""
        return jacobian_rate(self.geometry, X, Xdot)

    def structure_matrix(self, X) -> np.ndarray:
        """W(X) = -J^T, shape (3, m): the cable wrench on the platform is W tau."""
        return -self.jacobian(X).T

    def platform_acceleration(self, X, Xdot, tensions, wrench=None) -> np.ndarray:
        """X'' of the platform for cable tensions ``tensions`` (m,) and an external ``wrench`` (3,), without
        the drums (eqs. 1-2); see :func:`cdprlab.dynamics.platform_acceleration`."""
        from cdprlab.dynamics import platform_acceleration

        return platform_acceleration(self, X, Xdot, tensions, wrench)

    def forward_kinematics(self, lengths, guess=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Pose whose cable lengths are ``lengths`` (Newton's method)."""
        from cdprlab.kinematics import forward_kinematics

        return forward_kinematics(self.geometry, lengths, guess)

    def gravity_wrench(self) -> np.ndarray:
        """Wrench of gravity on the platform (N, N, N m)."""
        return np.array([self.mass * self.gravity[0], self.mass * self.gravity[1], 0.0])

    def distribute_tensions(self, X, wrench, t_min=None, t_max=None) -> np.ndarray:
        """Tensions tau with -J^T tau = wrench inside [t_min, t_max] (default: the robot's bounds).

        ``wrench`` is the wrench the cables must apply to the platform. Raises
        :class:`~cdprlab.errors.InfeasibleTensions` exactly when no such tensions exist.
        """
        from cdprlab.tension import distribute_tensions

        lo = self.tension_min if t_min is None else t_min
        hi = self.tension_max if t_max is None else t_max
        return distribute_tensions(self.structure_matrix(X), wrench, lo, hi)

    def contains(self, X) -> bool:
        """True when every attachment point lies strictly inside the anchors' convex hull."""
        return _inside_hull(np.asarray(self.anchors), self._attachment_points(X))

    def _attachment_points(self, X) -> np.ndarray:
        c, s = np.cos(X[2]), np.sin(X[2])
        R = np.array([[c, -s], [s, c]])
        return np.asarray(X[:2]) + np.asarray(self.attachments) @ R.T

    def replace(self, **changes: Any) -> Robot:
        return dataclasses.replace(self, **changes)


def _inside_hull(anchors: np.ndarray, points: np.ndarray) -> bool:
    eq = hull_equations(anchors)  # a.x + b <= 0 inside
    return bool(np.all(points @ eq[:, :2].T + eq[:, 2] < 0))


# ----- loading -----


def preset_names() -> list[str]:
    folder = resources.files("cdprlab") / "data" / "robots"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def preset_path(name: str) -> Path:
    return Path(str(resources.files("cdprlab") / "data" / "robots" / f"{name}.toml"))


def robot_from_mapping(data: dict[str, Any], source: str, prefix: str = "") -> Robot:
    """Build and validate a Robot from a TOML mapping."""
    robot = config.build(Robot, data, source, prefix)
    validate_robot(robot, source, prefix)
    return robot


def load_robot(name_or_path: str | Path, overrides: dict[str, Any] | None = None) -> Robot | SpatialRobot:
    """A robot from a preset name (``cdprlab robots`` lists them) or a TOML file path.

    A file with ``kind = "spatial"`` gives a :class:`SpatialRobot`; otherwise (no ``kind`` or
    ``kind = "planar"``) a planar :class:`Robot`.
    """
    path, source = resolve_robot(name_or_path)
    data = config.read_toml(path)
    data.setdefault("name", path.stem)
    data.update(overrides or {})
    return any_robot_from_mapping(data, source)


def any_robot_from_mapping(data: dict[str, Any], source: str, prefix: str = "") -> Robot | SpatialRobot:
    """A planar :class:`Robot` or a :class:`SpatialRobot`, by the file's ``kind`` key."""
    if "cables" in data:  # the true plant's cable model (cdprlab.cable_plant), not a robot field
        from cdprlab.cable_plant import settings_from_mapping

        settings_from_mapping(data["cables"], source)
        data = {k: v for k, v in data.items() if k != "cables"}
    kind = data.get("kind", "planar")
    key = f"{prefix}.kind" if prefix else "kind"
    if kind == "spatial":
        return spatial_robot_from_mapping(data, source, prefix)
    if kind != "planar":
        raise ConfigError(source, key, f'expected "planar" or "spatial", got {kind!r}')
    anchors = data.get("anchors")
    if isinstance(anchors, list) and anchors and isinstance(anchors[0], list) and len(anchors[0]) == 3:
        raise ConfigError(
            source,
            f"{prefix}.anchors" if prefix else "anchors",
            'anchors are 3-vectors: a spatial robot file needs kind = "spatial"',
        )
    planar = {k: v for k, v in data.items() if k != "kind"}
    return robot_from_mapping(planar, source, prefix)


def resolve_robot(name_or_path: str | Path, source: str = "", key: str = "robot") -> tuple[Path, str]:
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text or Path(text).is_file():
        path = Path(text)
        if not path.is_file():
            raise ConfigError(source or text, key if source else "", f"robot file {text!r} not found")
        return path, str(path)
    if text not in preset_names():
        raise ConfigError(source, key, f"unknown robot preset {text!r} (presets: {', '.join(preset_names())})")
    path = preset_path(text)
    return path, f"robot preset '{text}' ({path})"


def validate_robot(robot: Robot, source: str, prefix: str = "") -> None:
    """Physical checks beyond the per-field ones; raise ConfigError naming the key."""

    def key(name: str) -> str:
        return f"{prefix}.{name}" if prefix else name

    m = len(robot.anchors)
    if m < 4:
        raise ConfigError(source, key("anchors"), f"a planar robot needs at least 4 cables (DOF + 1), got {m}")
    if len(robot.attachments) != m:
        raise ConfigError(
            source,
            key("attachments"),
            f"needs one point per anchor ({m}), got {len(robot.attachments)}",
        )
    if robot.tension_min >= robot.tension_max:
        raise ConfigError(
            source,
            key("tension_min"),
            f"must be below tension_max ({robot.tension_min} >= {robot.tension_max})",
        )
    anchors = np.asarray(robot.anchors)
    if np.linalg.matrix_rank(anchors - anchors.mean(axis=0)) < 2:
        raise ConfigError(source, key("anchors"), "anchors are collinear: they span no area")
    home = np.array([*anchors.mean(axis=0), 0.0])
    if not robot.contains(home):
        raise ConfigError(
            source,
            key("attachments"),
            "platform attachments do not fit inside the frame at the home pose",
        )
    W = robot.structure_matrix(home)
    from cdprlab.tension import wrench_closure

    if not wrench_closure(W):
        raise ConfigError(
            source,
            key("anchors"),
            "the cables do not span the platform: no strictly positive tensions balance to zero "
            f"wrench at the home pose {home.tolist()} (the robot is not fully constrained)",
        )


# ----- spatial robots (6 DOF) -----

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
Pose7 = tuple[float, float, float, float, float, float, float]


@dataclass(frozen=True)
class Pulleys:
    """Swivel pulleys at the anchors of a spatial robot (its ``[pulleys]`` table; docs/cables.md "Swivel pulleys").

    The robot's ``anchors`` are then the points p_i on the swivel axes where the cable from the winch
    meets the roller; the cable runs along ``axis`` there, wraps the roller of radius ``radius`` and
    leaves it at a pose-dependent exit point towards the platform point (:func:`cdprlab.cables.swivel_pulley`).
    """

    radius: tuple[float, ...]  #: roller radius per cable (m), > 0
    axis: tuple[Vec3, ...]  #: unit swivel axis per cable, base frame, the way the cable runs at p_i

    def table(self) -> np.ndarray:
        """The (m, 7) array of the plant kernels (:func:`cdprlab.cables.pulley_table`)."""
        from cdprlab.cables import pulley_table

        return pulley_table(self.radius, self.axis)


PULLEY_KEYS = ("radius", "axis")


def pulleys_from_mapping(data: Any, m: int, source: str, prefix: str = "pulleys") -> Pulleys:
    """Validate a ``[pulleys]`` table for m cables: ``radius`` (m; one value or one per cable) and ``axis``
    (a unit 3-vector or one per cable; default base z, (0, 0, 1)).

    Raises
    ------
    ConfigError
        Naming ``source`` and ``prefix.key``: an unknown or missing key, a radius <= 0, a zero or
        non-unit axis, or the wrong number of entries.
    """
    import math

    if not isinstance(data, dict):
        raise ConfigError(source, prefix, f"expected a table, got {config.show(data)}")
    for k in data:
        if k not in PULLEY_KEYS:
            raise ConfigError(source, f"{prefix}.{k}", f"unknown key (known keys: {', '.join(PULLEY_KEYS)})")
    if "radius" not in data:
        raise ConfigError(source, f"{prefix}.radius", "missing required key (the roller radius, m)")

    def number(v: Any, key: str) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(source, key, f"must be a finite number, got {config.show(v)}")
        return float(v)

    r = data["radius"]
    key = f"{prefix}.radius"
    radii = [number(v, f"{key}[{i}]") for i, v in enumerate(r)] if isinstance(r, list) else [number(r, key)] * m
    if len(radii) != m:
        raise ConfigError(source, key, f"needs one radius per cable ({m}) or a single value, got {len(radii)}")
    for i, v in enumerate(radii):
        if not v > 0:
            raise ConfigError(source, key, f"cable {i}: the roller radius must be > 0 m, got {v!r}")
    ax = data.get("axis", [0.0, 0.0, 1.0])
    key = f"{prefix}.axis"
    if not isinstance(ax, list) or not ax:
        raise ConfigError(source, key, f"expected a 3-vector or one per cable, got {config.show(ax)}")
    rows = ax if isinstance(ax[0], list) else [ax] * m
    if len(rows) != m:
        raise ConfigError(source, key, f"needs one axis per cable ({m}) or a single 3-vector, got {len(rows)}")
    axes: list[Vec3] = []
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != 3:
            raise ConfigError(source, key, f"cable {i}: expected a 3-vector, got {config.show(row)}")
        vec = tuple(number(c, f"{key}[{i}]") for c in row)
        norm = math.sqrt(sum(c * c for c in vec))
        if norm == 0.0:
            raise ConfigError(source, key, f"cable {i}: the swivel axis must not be zero")
        if abs(norm - 1.0) > 1e-6:
            raise ConfigError(source, key, f"cable {i}: the swivel axis must be a unit vector, |n| = {norm:.9g}")
        axes.append((vec[0], vec[1], vec[2]))
    return Pulleys(radius=tuple(radii), axis=tuple(axes))


@dataclass(frozen=True)
class SpatialRobot(DriveMixin):
    """A spatial cable robot with m >= 6 cables, pose X = (x, y, z, qw, qx, qy, qz), twist (v, omega).

    omega is in the base frame (docs/conventions.md). The platform frame's origin is the point the
    attachments, the home pose and the wrenches refer to; the centre of mass may lie elsewhere.
    The physics live in :mod:`cdprlab.models.spatial`; this class holds the data and the public API.
    """

    anchors: tuple[Vec3, ...] = field(doc="frame anchor points a_i, base frame (m)")
    attachments: tuple[Vec3, ...] = field(doc="platform attachment points b_i, platform frame (m)")
    mass: float = field(check="positive", doc="platform mass m (kg)")
    inertia: Mat3 = field(doc="inertia tensor I_G about the centre of mass, platform frame (kg m^2), 3x3")
    kind: str = field("spatial", doc='robot kind: "spatial" for this class (planar files omit it)')
    center_of_mass: Vec3 = field((0.0, 0.0, 0.0), doc="centre of mass c, platform frame (m)")
    gravity: Vec3 = field((0.0, 0.0, -9.81), doc="gravity vector, base frame (m/s^2); along -z")
    home: Pose7 = field(
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0), doc="home pose (x, y, z, qw, qx, qy, qz) (m, unit quaternion)"
    )
    drum_radius: float = field(0.05, check="positive", doc="drum radius r (m)")
    gear_ratio: float = field(1.0, check="positive", doc="gear ratio N (motor turns per drum turn)")
    rotor_inertia: float = field(0.0, check="nonnegative", doc="motor rotor inertia (kg m^2, motor side)")
    drum_inertia: float = field(0.0, check="nonnegative", doc="drum and gearbox output inertia (kg m^2, drum side)")
    motor_damping: float = field(0.0, check="nonnegative", doc="viscous damping (N m s/rad, motor side)")
    motor_coulomb: float = field(0.0, check="nonnegative", doc="Coulomb friction torque (N m, motor side)")
    motor_torque_limit: float = field(float("inf"), check="positive", doc="motor torque limit (N m, motor side)")
    coulomb_velocity: float = field(1e-3, check="positive", doc="velocity scale of the smoothed sign (rad/s)")
    tension_min: float | tuple[float, ...] = field(
        1.0, check="nonnegative", doc="lowest admissible tension t_min (N): one value or one per cable"
    )
    tension_max: float | tuple[float, ...] = field(
        1000.0, check="positive", doc="highest admissible tension t_max (N): one value or one per cable"
    )
    floor_z: float | None = field(
        None, doc="lowest admissible z of the platform points (m); default: lowest anchor (none if suspended)"
    )
    name: str = field("custom", doc="preset name or file stem")
    pulleys: Pulleys | None = field(
        None, doc="swivel pulleys at the anchors ([pulleys]: radius (m), axis); none: point anchors"
    )

    # ----- sizes and packed arrays -----
    @property
    def cables(self) -> int:
        return len(self.anchors)

    @property
    def dof(self) -> int:
        """Degrees of freedom n = 6."""
        return 6

    @property
    def geometry(self) -> np.ndarray:
        """The (m, 6) array (a_x, a_y, a_z, b_x, b_y, b_z) of the kernels."""
        from cdprlab.models.spatial import pack_geometry

        return pack_geometry(self.anchors, self.attachments)

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """(geom, dyn): the arrays the compiled kernels take (layout in :mod:`cdprlab.models.spatial`)."""
        from cdprlab.models.spatial import pack_dynamics

        dyn = pack_dynamics(
            self.mass,
            self.inertia,
            self.center_of_mass,
            self.gravity,
            self.drum_radius,
            self.actuator_inertia,
            self.actuator_damping,
            self.actuator_coulomb,
            self.coulomb_velocity,
        )
        return self.geometry, dyn

    def tension_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_min, t_max), one value per cable (N), shape (m,) each."""
        m = self.cables
        lo = np.broadcast_to(np.asarray(self.tension_min, float), (m,)).copy()
        hi = np.broadcast_to(np.asarray(self.tension_max, float), (m,)).copy()
        return lo, hi

    # ----- kinematics -----
    def cable_lengths(self, X) -> np.ndarray:
        """Cable lengths L_i = |a_i - p - R b_i|; with pulleys the wrapped plus the free length r beta + L_free.

        Parameters
        ----------
        X : array (7,)
            Pose (x, y, z (m), qw, qx, qy, qz); the quaternion is normalised.

        Returns
        -------
        array (m,)
            Lengths (m).
        """
        if self.pulleys is not None:
            return self.pulley_kinematics(X).lengths
        from cdprlab.models.spatial import cable_state

        return cable_state(self.geometry, X)[0]

    def unit_vectors(self, X) -> np.ndarray:
        """Unit vectors u_i from the platform point to the anchor (with pulleys: to the exit point), (m, 3), at X."""
        if self.pulleys is not None:
            return self.pulley_kinematics(X).unit_vectors
        from cdprlab.models.spatial import cable_state

        return cable_state(self.geometry, X)[1]

    def pulley_kinematics(self, X):
        """The swivel pulleys at pose X (7,): lengths, exit points, swivel and wrap angles, J.

        Returns
        -------
        cdprlab.cables.PulleyKinematics
            Arrays (m,) or (m, 3) in m and rad (:func:`cdprlab.cables.pulley_kinematics`).

        Raises
        ------
        ConfigError
            The robot has no ``[pulleys]``.
        WorkspaceError
            A platform point inside its roller.
        """
        from cdprlab.cables import pulley_kinematics

        if self.pulleys is None:
            raise ConfigError(self.name, "pulleys", "this robot has no [pulleys] table")
        return pulley_kinematics(self.geometry, self.pulleys.table(), X)

    def exit_points(self, X) -> np.ndarray:
        """Where each cable leaves its pulley's roller at pose X (7,), base frame (m), (m, 3); else the anchors."""
        if self.pulleys is None:
            return np.asarray(self.anchors, float).copy()
        return self.pulley_kinematics(X).exit_points

    def swivel_angles(self, X) -> np.ndarray:
        """Swivel angle gamma_i (rad, (m,)) of each pulley at pose X (7,), from base x (base y for an axis along x)."""
        return self.pulley_kinematics(X).swivel_angles

    def point_anchor(self) -> SpatialRobot:
        """This robot with its pulleys replaced by point anchors at the swivel-axis points (the controller's model)."""
        return self if self.pulleys is None else dataclasses.replace(self, pulleys=None)

    def jacobian(self, X) -> np.ndarray:
        """The Jacobian J with L' = J Xdot, row i = -[u_i^T, ((R b_i) x u_i)^T] (with pulleys: u towards the exit
        point, L the total length; the wrapped length's change cancels the exit point's motion).

        Parameters
        ----------
        X : array (7,)
            Pose (x, y, z (m), qw, qx, qy, qz).

        Returns
        -------
        array (m, 6)
            J (dimensionless | m), for the twist Xdot = (p' (m/s), omega (rad/s) in the base frame).
        """
        if self.pulleys is not None:
            return self.pulley_kinematics(X).jacobian
        from cdprlab.models.spatial import cable_state

        return cable_state(self.geometry, X)[3]

    def jacobian_rate(self, X, Xdot) -> np.ndarray:
        """dJ/dt along the motion.

        Parameters
        ----------
        X : array (7,)
            Pose (x, y, z (m), qw, qx, qy, qz).
        Xdot : array (6,)
            Twist (p' (m/s), omega (rad/s), base frame).

        Returns
        -------
        array (m, 6)
            dJ/dt (1/s | m/s).
        """
        if self.pulleys is not None:
            from cdprlab.cables import pulley_jacobian_rate

            return pulley_jacobian_rate(self.geometry, self.pulleys.table(), X, Xdot)
        from cdprlab.models.spatial import jacobian_rate

        return jacobian_rate(self.geometry, X, Xdot)

    def structure_matrix(self, X) -> np.ndarray:
        """The structure (wrench) matrix A^T = -J^T, column i = [u_i; (R b_i) x u_i] (u towards the exit point
        with pulleys).

        Parameters
        ----------
        X : array (7,)
            Pose (x, y, z (m), qw, qx, qy, qz).

        Returns
        -------
        array (6, m)
            A^T: A^T tau is the cable wrench on the platform (force (N), moment about the origin (N m)).
        """
        return -self.jacobian(X).T

    # ----- dynamics -----
    def gravity_wrench(self, X=None) -> np.ndarray:
        """Wrench of gravity on the platform, shape (6,): (m g (N), r_c x m g (N m) about the origin), base frame.

        ``X`` is the pose (7,) (the moment depends on the orientation when the CoM is off the
        origin); default the home pose.
        """
        from cdprlab.models.spatial import gravity_wrench

        return gravity_wrench(self.packed()[1], self.home if X is None else X)

    def platform_acceleration(self, X, Xdot, tensions, wrench=None) -> np.ndarray:
        """The platform's acceleration under given cable tensions, without the drums.

        Newton-Euler about the platform origin with the CoM offset, the full inertia tensor and the
        gyroscopic term (:func:`cdprlab.models.spatial.rigid_body`); gravity is always included.

        Parameters
        ----------
        X : array (7,)
            Pose (x, y, z (m), qw, qx, qy, qz).
        Xdot : array (6,)
            Twist (p' (m/s), omega (rad/s), base frame).
        tensions : array (m,)
            Cable tensions (N).
        wrench : array (6,), optional
            External wrench (force (N), torque about the platform origin (N m)), base frame.

        Returns
        -------
        array (6,)
            X'' = (p'' (m/s^2), omega' (rad/s^2)).
        """
        from cdprlab.models.spatial import platform_acceleration

        geom, dyn = self.packed()
        return platform_acceleration(geom, dyn, X, Xdot, tensions, wrench)

    def distribute_tensions(self, X, wrench, t_min=None, t_max=None) -> np.ndarray:
        """Least-2-norm tensions with A^T tau = wrench inside the bounds (:func:`cdprlab.allocation.distribute`).

        Parameters
        ----------
        X : array (7,)
            Pose (x, y, z (m), qw, qx, qy, qz).
        wrench : array (6,)
            The wrench the cables must apply (N, N m about the origin); for static balance
            ``-gravity_wrench(X)``.
        t_min, t_max : float or array (m,), optional
            Bounds (N); default the robot's.

        Returns
        -------
        array (m,)
            Tensions (N).

        Raises
        ------
        InfeasibleTensions
            When no tensions within the bounds produce the wrench.
        """
        from cdprlab.allocation import distribute
        from cdprlab.errors import InfeasibleTensions

        lo, hi = self.tension_bounds()
        m = self.cables
        if t_min is not None:
            lo = np.broadcast_to(np.asarray(t_min, float), (m,)).copy()
        if t_max is not None:
            hi = np.broadcast_to(np.asarray(t_max, float), (m,)).copy()
        tau, feasible, violation = distribute(self.structure_matrix(X), wrench, lo, hi)
        if not feasible:
            raise InfeasibleTensions(
                f"no tensions within the bounds produce the wrench {np.asarray(wrench).tolist()} "
                f"(the least-norm exact solution misses a bound by {violation:.6g} N)"
            )
        return tau

    def platform_points(self, X) -> np.ndarray:
        """Platform points B_i = p + R b_i in the base frame (m), shape (m, 3)."""
        from cdprlab.models.spatial import as_pose, quaternion_to_matrix

        X = as_pose(X)
        return X[:3] + np.asarray(self.attachments, float) @ quaternion_to_matrix(X[3:7]).T

    def contains(self, X) -> bool:
        """True when every platform point lies inside the frame: strictly inside the convex hull of the
        anchors seen from above (x, y), and strictly between :attr:`frame_floor` and the highest anchor in z."""
        pts = self.platform_points(X)
        anchors = np.asarray(self.anchors, float)
        eq = hull_equations(anchors[:, :2])
        inside_xy = bool(np.all(pts[:, :2] @ eq[:, :2].T + eq[:, 2] < 0))
        return inside_xy and bool(np.all((pts[:, 2] > self.frame_floor) & (pts[:, 2] < anchors[:, 2].max())))

    @property
    def frame_floor(self) -> float:
        """Lowest admissible z of the platform points (m): ``floor_z``, else the lowest anchor, else (all anchors
        at one height, z spread under 10 % of the frame's horizontal size: a suspended robot) no floor (-inf)."""
        if self.floor_z is not None:
            return self.floor_z
        a = np.asarray(self.anchors, float)
        z_span = a[:, 2].max() - a[:, 2].min()
        xy_span = float(np.max(a[:, :2].max(axis=0) - a[:, :2].min(axis=0)))
        return -np.inf if z_span < 0.1 * xy_span else float(a[:, 2].min())

    def replace(self, **changes: Any) -> SpatialRobot:
        return dataclasses.replace(self, **changes)


def spatial_robot_from_mapping(data: dict[str, Any], source: str, prefix: str = "") -> SpatialRobot:
    """Build and validate a :class:`SpatialRobot` from a TOML mapping (raises ConfigError naming file and key)."""
    table = data.get("pulleys")
    robot = config.build(SpatialRobot, {k: v for k, v in data.items() if k != "pulleys"}, source, prefix)
    if table is not None:
        key = f"{prefix}.pulleys" if prefix else "pulleys"
        robot = dataclasses.replace(robot, pulleys=pulleys_from_mapping(table, robot.cables, source, key))
    validate_spatial_robot(robot, source, prefix)
    return robot


def validate_spatial_robot(robot: SpatialRobot, source: str, prefix: str = "") -> None:
    """Physical checks beyond the per-field ones; raise ConfigError naming the key."""

    def key(name: str) -> str:
        return f"{prefix}.{name}" if prefix else name

    if robot.kind != "spatial":
        raise ConfigError(source, key("kind"), f'expected "spatial", got {robot.kind!r}')
    m = len(robot.anchors)
    if m < 6:
        raise ConfigError(source, key("anchors"), f"a spatial robot needs at least 6 cables (one per DOF), got {m}")
    if len(robot.attachments) != m:
        raise ConfigError(source, key("attachments"), f"needs one point per anchor ({m}), got {len(robot.attachments)}")
    for name in ("tension_min", "tension_max"):
        value = getattr(robot, name)
        if isinstance(value, tuple) and len(value) != m:
            raise ConfigError(source, key(name), f"needs one value per cable ({m}) or a single value, got {len(value)}")
    lo, hi = robot.tension_bounds()
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        i = int(bad[0])
        raise ConfigError(source, key("tension_min"), f"cable {i}: must be below tension_max ({lo[i]} >= {hi[i]})")
    inertia = np.asarray(robot.inertia, float)
    if not np.allclose(inertia, inertia.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(inertia).max()))):
        raise ConfigError(source, key("inertia"), f"must be symmetric, got {inertia.tolist()}")
    eig = np.linalg.eigvalsh(inertia)
    if not eig[0] > 0.0:
        raise ConfigError(source, key("inertia"), f"must be positive definite (eigenvalues {eig.tolist()})")
    if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9):
        raise ConfigError(
            source,
            key("inertia"),
            f"principal moments {eig.tolist()} break the triangle inequality I1 + I2 >= I3 (no rigid body has them)",
        )
    q = np.asarray(robot.home[3:7])
    if abs(np.linalg.norm(q) - 1.0) > 1e-6:
        raise ConfigError(source, key("home"), f"(qw, qx, qy, qz) must be a unit quaternion, |q| = {np.linalg.norm(q)}")
    anchors = np.asarray(robot.anchors, float)
    attach = np.asarray(robot.attachments, float)
    for i in range(m):
        for j in range(i):
            if np.array_equal(anchors[i], anchors[j]) and np.array_equal(attach[i], attach[j]):
                raise ConfigError(
                    source, key("anchors"), f"cables {j} and {i} coincide (same anchor and same platform point)"
                )
    if robot.pulleys is not None:
        _check_pulleys(robot, source, key("pulleys"))
    lengths = robot.point_anchor().cable_lengths(robot.home)
    if lengths.min() <= 1e-9 * max(1.0, float(np.abs(anchors).max())):
        i = int(np.argmin(lengths))
        raise ConfigError(source, key("anchors"), f"anchor {i} coincides with its platform point at the home pose")
    if not robot.contains(robot.home):
        raise ConfigError(source, key("home"), f"the platform points are not inside the frame at {list(robot.home)}")
    W = robot.structure_matrix(robot.home)
    s = np.linalg.svd(W, compute_uv=False)
    rank = int(np.sum(s > 1e-9 * s[0]))
    if rank < 6:
        raise ConfigError(
            source,
            key("anchors"),
            f"the structure matrix at the home pose has rank {rank} < 6 (singular values {s.tolist()}): "
            "the cables cannot hold every direction of the platform",
        )


def _check_pulleys(robot: SpatialRobot, source: str, key: str) -> None:
    """The pulleys at the home pose: each platform point outside its roller and off its swivel axis."""
    from cdprlab.cables import swivel_pulley

    assert robot.pulleys is not None
    p = np.asarray(robot.anchors, float)
    n = np.asarray(robot.pulleys.axis, float)
    r = np.asarray(robot.pulleys.radius, float)
    B = robot.platform_points(robot.home)
    d = B - p
    rho = np.linalg.norm(d - np.sum(d * n, axis=1, keepdims=True) * n, axis=1)
    h = np.sum(d * n, axis=1)
    inside = (rho - r) ** 2 + h**2 <= r**2
    for i in np.flatnonzero(inside | (rho <= 1e-9 * max(1.0, float(np.abs(p).max())))):
        where = "inside its roller circle" if inside[i] else "on its swivel axis (the swivel angle is undefined)"
        raise ConfigError(
            source, f"{key}.radius" if inside[i] else f"{key}.axis",
            f"cable {int(i)}: the platform point {B[i].tolist()} at the home pose is {where} (radius {r[i]} m)",
        )  # fmt: skip
    swivel_pulley(p, n, r, B)  # the compiled kernel agrees (raises WorkspaceError otherwise)
