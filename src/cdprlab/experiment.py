"""The Experiment: one frozen dataclass per TOML section, and the file format itself.

Sections: ``[robot]`` (``base`` = a preset name or a robot file, plus any Robot field as
an override), ``[trajectory]``, ``[controller]`` (with ``type``), ``[allocation]``,
``[disturbance]`` (with ``type``, "none" allowed), ``[uncertainty]`` (the true plant
against the nominal model), ``[simulation]``, ``[sensing]`` (what the controller measures) and ``[drives]``.
Overrides are dotted keys, the same in Python (``{"controller.alpha": 0.9}``) and on the
command line (``--set controller.alpha=0.9``).
"""

from __future__ import annotations

import copy
import dataclasses
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab import allocation_methods, config
from cdprlab.allocation_methods import FALLBACKS, OBJECTIVES
from cdprlab.config import field
from cdprlab.control import CONTROLLERS, Controller
from cdprlab.disturbance import Disturbance, disturbance_from_mapping
from cdprlab.disturbance import check_robot as check_disturbance
from cdprlab.drives import Drives
from cdprlab.errors import ConfigError
from cdprlab.robot import Robot, SpatialRobot, any_robot_from_mapping, resolve_robot, robot_from_mapping
from cdprlab.sensors import Sensing
from cdprlab.trajectory import Trajectory, trajectory_from_mapping

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Allocation:
    """Positive-tension allocation of eqs. (21)-(27) (see cdprlab.tension, cdprlab.allocation_methods)."""

    method: str = field("min-tension", doc=f"the objective: {', '.join(OBJECTIVES)}")
    fallback: str = field("closest", doc=f"when no admissible internal force exists: {', '.join(FALLBACKS)}")
    margin: float = field(4.0, check="nonnegative", doc="allocate for tensions >= t_min + margin (N)")

    def check(self, source: str) -> None:
        """Both names must be registered (the message lists the registries)."""
        allocation_methods.objective(self.method, source)
        allocation_methods.fallback(self.fallback, source)

    def check_robot(self, robot_kind: str, source: str) -> None:
        """Both must exist for the robot's kind (a spatial robot allocates the least 2-norm tensions)."""
        am = allocation_methods
        am.check_robot(am.objective(self.method), robot_kind, source, "allocation.method")
        am.check_robot(am.fallback(self.fallback), robot_kind, source, "allocation.fallback")


@dataclass(frozen=True)
class Uncertainty:
    """The true plant as scale factors and offsets of the nominal robot."""

    mass_scale: float = field(1.0, check="positive", doc="true mass / nominal mass")
    inertia_scale: float = field(1.0, check="positive", doc="true I_z / nominal I_z")
    actuator_inertia_scale: float = field(1.0, check="positive", doc="true I_m / nominal I_m")
    actuator_damping_scale: float = field(1.0, check="nonnegative", doc="true D / nominal D")
    friction_scale: float = field(
        1.0,
        check="nonnegative",
        doc="true / nominal friction (all Coulomb and platform viscous terms)",
    )
    anchor_error: tuple[tuple[float, ...], ...] = field(
        (), doc="true minus nominal anchor position per cable (m): [dx, dy] planar, [dx, dy, dz] spatial"
    )

    def true_robot(self, nominal: Any, source: str = "") -> Any:
        if getattr(nominal, "kind", "planar") == "spatial":
            return self._true_spatial(nominal, source)
        anchors = nominal.anchors
        if self.anchor_error:
            if len(self.anchor_error) != nominal.cables:
                raise ConfigError(
                    source,
                    "uncertainty.anchor_error",
                    f"needs one [dx, dy] per cable ({nominal.cables}), got {len(self.anchor_error)}",
                )
            if any(len(d) != 2 for d in self.anchor_error):
                raise ConfigError(
                    source, "uncertainty.anchor_error", "a planar robot's anchor errors are [dx, dy] pairs"
                )
            anchors = tuple((a[0] + d[0], a[1] + d[1]) for a, d in zip(nominal.anchors, self.anchor_error, strict=True))
        f = self.friction_scale
        return nominal.replace(
            anchors=anchors,
            mass=nominal.mass * self.mass_scale,
            inertia=nominal.inertia * self.inertia_scale,
            rotor_inertia=nominal.rotor_inertia * self.actuator_inertia_scale,
            drum_inertia=nominal.drum_inertia * self.actuator_inertia_scale,
            motor_damping=nominal.motor_damping * self.actuator_damping_scale,
            motor_coulomb=nominal.motor_coulomb * f,
            platform_viscous=tuple(v * f for v in nominal.platform_viscous),
            platform_coulomb=tuple(v * f for v in nominal.platform_coulomb),
            name=f"{nominal.name} (true plant)",
        )

    def _true_spatial(self, nominal: Any, source: str) -> Any:
        """The true spatial plant: mass and the whole inertia tensor scaled, drives scaled, anchors moved
        (anchor_error as [dx, dy, dz] per cable); the spatial model has no platform friction terms."""
        anchors = nominal.anchors
        if self.anchor_error:
            if len(self.anchor_error) != nominal.cables or any(len(d) != 3 for d in self.anchor_error):
                raise ConfigError(
                    source,
                    "uncertainty.anchor_error",
                    f"needs one [dx, dy, dz] per cable ({nominal.cables}) for a spatial robot",
                )
            anchors = tuple(
                tuple(float(a[k] + d[k]) for k in range(3)) for a, d in zip(anchors, self.anchor_error, strict=True)
            )
        inertia = tuple(tuple(float(v) * self.inertia_scale for v in row) for row in nominal.inertia)
        return nominal.replace(
            anchors=anchors,
            mass=nominal.mass * self.mass_scale,
            inertia=inertia,
            rotor_inertia=nominal.rotor_inertia * self.actuator_inertia_scale,
            drum_inertia=nominal.drum_inertia * self.actuator_inertia_scale,
            motor_damping=nominal.motor_damping * self.actuator_damping_scale,
            motor_coulomb=nominal.motor_coulomb * self.friction_scale,
            name=f"{nominal.name} (true plant)",
        )


@dataclass(frozen=True)
class Simulation:
    """Timing, sensing and run options. Signals are sampled at t_k = k / control_rate."""

    duration: float = field(10.0, check="positive", doc="simulated time (s)")
    control_rate: float = field(1000.0, check="positive", doc="controller rate (Hz); zero-order hold between samples")
    plant_substeps: int = field(1, doc="RK4 steps of the plant per control period")
    plant_rate: float = field(
        0.0,
        check="nonnegative",
        doc="plant rate (Hz); if > 0 it sets plant_substeps and must be a multiple of control_rate",
    )
    initial_offset: Vec3 = field(
        (0.01, -0.01, 0.0),
        doc="start pose minus the path's first pose (m, m, rad); the platform starts at rest",
    )
    seed: int = field(0, check="nonnegative", doc="seed of every random number in the run")
    stop_on_slack: bool = field(False, doc="end the run at the first slack cable")
    torque_saturation: bool = field(True, doc="limit |u| to the drive's torque (recorded as events)")
    computation_delay: bool = field(False, doc="apply u one control period after its sample")
    position_noise: float = field(0.0, check="nonnegative", doc="std of the measured x, y (m)")
    angle_noise: float = field(0.0, check="nonnegative", doc="std of the measured phi (rad)")
    velocity_noise: float = field(0.0, check="nonnegative", doc="std of the measured velocities (m/s, rad/s)")
    position_quantization: float = field(
        0.0, check="nonnegative", doc="resolution of the measured pose (m and rad); 0 = none"
    )
    record_every: int = field(1, doc="keep every n-th control sample in the time series")
    max_events: int = field(10000, doc="events kept in memory (the rest are counted)")
    check_workspace: bool = field(True, doc="check before the run that the path is wrench-feasible")

    @property
    def substeps(self) -> int:
        if self.plant_rate > 0:
            return int(round(self.plant_rate / self.control_rate))
        return self.plant_substeps

    @property
    def n_steps(self) -> int:
        return int(round(self.duration * self.control_rate))

    @property
    def dt(self) -> float:
        return 1.0 / self.control_rate

    def check(self, source: str) -> None:
        if self.plant_substeps < 1:
            raise ConfigError(source, "simulation.plant_substeps", f"must be >= 1, got {self.plant_substeps}")
        if self.plant_rate > 0:
            ratio = self.plant_rate / self.control_rate
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                raise ConfigError(
                    source,
                    "simulation.plant_rate",
                    f"{self.plant_rate} Hz is not a multiple of control_rate = {self.control_rate} Hz",
                )
        n = self.duration * self.control_rate
        if abs(n - round(n)) > 1e-6:
            raise ConfigError(
                source,
                "simulation.duration",
                f"must be a whole number of control periods ({n:.6g})",
            )
        if self.record_every < 1:
            raise ConfigError(source, "simulation.record_every", "must be >= 1")
        if self.max_events < 0:
            raise ConfigError(source, "simulation.max_events", "must be >= 0")
        if self.n_steps < 1:
            raise ConfigError(
                source, "simulation.duration", f"duration x control_rate = {self.n_steps} control steps: an empty run"
            )
        # the recorded series and the event list are preallocated: refuse a run whose arrays cannot fit in memory
        samples = self.n_steps // self.record_every + 1
        need = samples * 40 * 8 + self.max_events * 4 * 8  # ~28-40 doubles per recorded sample (4-8 cables)
        if need > memory_budget():
            raise ConfigError(
                source,
                "simulation.duration" if samples * 40 * 8 >= self.max_events * 4 * 8 else "simulation.max_events",
                f"{samples:,} recorded samples and {self.max_events:,} events need ~{_size(need)}, more than the "
                f"{_size(memory_budget())} cdprlab allows itself here; raise simulation.record_every, shorten the run "
                "or lower simulation.max_events",
            )
        if self.n_steps * self.substeps > 10**11:
            raise ConfigError(
                source,
                "simulation.duration",
                f"{self.n_steps:,} control steps x {self.substeps:,} plant substeps is more than 10^11 plant steps "
                "(days of computing); shorten the run or lower the rates",
            )


def memory_budget() -> int:
    """Bytes one run may preallocate: half the physical memory, at most 8 GiB."""
    import os

    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        physical = 16 * 2**30
    return int(min(8 * 2**30, physical // 2))


def _size(n: float) -> str:
    return f"{n / 2**30:.3g} GiB" if n >= 2**30 else f"{n / 2**20:.3g} MiB"


@dataclass(frozen=True)
class Experiment:
    """A complete, validated experiment: nominal robot, path, controller and run options."""

    robot: Any  # Robot or SpatialRobot
    robot_base: str
    trajectory: Trajectory
    controller: Controller
    allocation: Allocation
    disturbance: Disturbance
    uncertainty: Uncertainty
    simulation: Simulation
    sensing: Sensing = Sensing()
    drives: Drives = Drives()
    name: str = "experiment"
    source: str = ""
    #: the true plant's cables (cdprlab.cable_plant): the robot file's [cables] under the
    #: experiment's; the controller's nominal model keeps ideal cables
    cables: Any = None

    @property
    def true_robot(self) -> Robot:
        return self.uncertainty.true_robot(self.robot, self.source)

    def to_mapping(self) -> dict[str, Any]:
        """The fully resolved experiment as a TOML mapping (re-runs to the same result)."""
        robot = config.to_mapping(self.robot)
        robot.pop("name", None)
        return {
            "name": self.name,
            "robot": {"base": self.robot_base, **robot},
            "trajectory": config.to_mapping(self.trajectory),
            "controller": config.to_mapping(self.controller),
            "allocation": config.to_mapping(self.allocation),
            "disturbance": config.to_mapping(self.disturbance),
            "uncertainty": config.to_mapping(self.uncertainty),
            "simulation": config.to_mapping(self.simulation),
            "sensing": config.to_mapping(self.sensing),
            "drives": config.to_mapping(self.drives),
        } | ({"cables": self.cables.to_mapping()} if self.cables is not None else {})

    def to_toml(self) -> str:
        return config.dumps_toml(self.to_mapping())

    def with_overrides(self, overrides: dict[str, Any]) -> Experiment:
        touched = {key.split(".")[0] for key in overrides or {}}
        if "cables" in touched and not touched & {"robot", "uncertainty"}:  # the true plant's cables alone
            from cdprlab.cable_plant import merge_tables, settings_from_mapping

            table = {k.split(".", 1)[1]: v for k, v in overrides.items() if k.split(".")[0] == "cables"}
            current = self.cables.to_mapping() if self.cables is not None else {}
            cables = settings_from_mapping(merge_tables(current, table), self.source)
            if not cables.ideal and getattr(self.robot, "kind", "planar") != "spatial":
                raise ConfigError(self.source, "cables.model", "the cable plants exist for spatial robots only")
            rest = {k: v for k, v in overrides.items() if k.split(".")[0] != "cables"}
            exp = dataclasses.replace(self, cables=cables)
            return exp.with_overrides(rest) if rest else exp
        if touched & {"robot", "uncertainty"} or not touched <= set(SECTIONS):
            data = apply_overrides(self.to_mapping(), overrides, self.source)
            return experiment_from_mapping(data, self.source, None)
        # The robots are unchanged (and were validated with this experiment): map, override,
        # rebuild and check only the overridden sections, exactly as experiment_from_mapping
        # does (same errors).
        mapping = {"name": self.name} | {s: config.to_mapping(getattr(self, s)) for s in touched - {"name"}}
        data = apply_overrides(mapping, overrides, self.source)
        changes: dict[str, Any] = {}
        for section in _SECTION_BUILDERS:
            if section in touched:
                changes[section] = _build_section(section, data, self.source, None, getattr(self.robot, "dof", 3))
        if "name" in touched:
            changes["name"] = _check_name(data, self.source)
        exp = dataclasses.replace(self, **changes)
        if ("trajectory" in touched or "simulation" in touched) and not np.array_equal(
            start_pose(exp), start_pose(self)
        ):
            _check_start(exp)  # a new start pose (the old one was checked with this experiment)
        if touched & {"controller", "trajectory", "simulation"}:
            _check_hold(exp)
        if "allocation" in touched:
            exp.allocation.check_robot(getattr(exp.robot, "kind", "planar"), exp.source)
        if "disturbance" in touched:
            check_disturbance(exp.disturbance, getattr(exp.robot, "kind", "planar"), exp.source)
        return exp


SECTIONS = (
    "name",
    "robot",
    "trajectory",
    "controller",
    "allocation",
    "disturbance",
    "uncertainty",
    "simulation",
    "sensing",
    "drives",
    "cables",
)


def preset_names() -> list[str]:
    folder = resources.files("cdprlab") / "data" / "experiments"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def resolve_experiment(name_or_path: str | Path) -> Path:
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text or Path(text).is_file():
        path = Path(text)
        if not path.is_file():
            raise ConfigError(text, "", "experiment file not found")
        return path
    if text not in preset_names():
        raise ConfigError(
            "",
            "experiment",
            f"unknown experiment preset {text!r} (presets: {', '.join(preset_names())})",
        )
    return Path(str(resources.files("cdprlab") / "data" / "experiments" / f"{text}.toml"))


def parse_sets(items: list[str] | None) -> dict[str, Any]:
    """The overrides of the command line's ``--set KEY=VALUE`` options (values as TOML: numbers, strings, arrays)."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError("--set", item, "expected key=value, e.g. --set controller.alpha=0.9")
        key, value = item.split("=", 1)
        out[key.strip()] = parse_override_value(value.strip())
        config.check_plain(out[key.strip()], "--set", key.strip())
    return out


def parse_override_value(text: str) -> Any:
    """A --set value: a TOML value (number, bool, array, quoted string) or else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any] | None, source: str) -> dict[str, Any]:
    out = copy.deepcopy(data)
    for dotted, value in (overrides or {}).items():
        parts = dotted.split(".")
        if parts[0] not in SECTIONS or len(parts) > 2 or (parts[0] == "name") != (len(parts) == 1):
            raise ConfigError(source, dotted, f"not a valid key (sections: {', '.join(SECTIONS[1:])})")
        if len(parts) == 1:
            out["name"] = value
            continue
        section = out.setdefault(parts[0], {})
        if parts[0] == "controller" and parts[1] == "type" and section.get("type") != value:
            section = out[parts[0]] = {}  # a new controller family starts from its own defaults
        if parts[0] == "trajectory" and parts[1] == "type" and section.get("type") != value:
            section = out[parts[0]] = {}
        section[parts[1]] = value
    return out


def load_experiment(name_or_path: str | Path, overrides: dict[str, Any] | None = None) -> Experiment:
    """An experiment from a preset name (``cdprlab experiments``) or a TOML file, with dotted overrides."""
    path = resolve_experiment(name_or_path)
    source = str(path)
    data = config.read_toml(path)
    data.setdefault("name", path.stem)
    data = apply_overrides(data, _paths_from_here(overrides), source)
    return experiment_from_mapping(data, source, path.parent)


# override keys that name files; the file's own relative paths are relative to the file
_PATH_KEYS = ("robot.base", "trajectory.file", "disturbance.file")


def _paths_from_here(overrides: dict[str, Any] | None) -> dict[str, Any] | None:
    """Relative file paths given as overrides (``--set robot.base=my.toml``) are relative to the
    working directory, not to the experiment file's folder: made absolute here."""
    if not overrides:
        return overrides
    out = dict(overrides)
    for key in _PATH_KEYS:
        value = out.get(key)
        if isinstance(value, str) and value and (value.endswith((".toml", ".csv")) or "/" in value):
            if not Path(value).is_absolute():
                out[key] = str(Path(value).resolve())
    return out


def experiment_from_mapping(data: dict[str, Any], source: str, base_dir: Path | None) -> Experiment:
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise ConfigError(source, unknown[0], f"unknown section (known: {', '.join(SECTIONS[1:])})")
    for section in SECTIONS[1:]:
        if section in data and not isinstance(data[section], dict):
            raise ConfigError(source, section, "expected a table")
    robot_data = dict(data.get("robot", {}))
    base = robot_data.pop("base", "paper")
    if not isinstance(base, str):
        raise ConfigError(source, "robot.base", f"expected a preset name or a file path, got {base!r}")
    if base_dir is not None and (base.endswith(".toml") or "/" in base) and not Path(base).is_absolute():
        base = str((base_dir / base).resolve())
    robot_path, robot_source = resolve_robot(base, source, "robot.base")
    base_data = config.read_toml(robot_path)
    base_data.setdefault("name", robot_path.stem)
    robot_cables = base_data.pop("cables", None)
    spatial = base_data.get("kind", "planar") == "spatial"
    robot_class = SpatialRobot if spatial else Robot
    unknown_robot = sorted(set(robot_data) - {f.name for f in dataclasses.fields(robot_class)})
    if unknown_robot:
        raise ConfigError(source, f"robot.{unknown_robot[0]}", "unknown key of a robot")
    # errors in the base file name that file; errors in overrides name the experiment
    if spatial:
        any_robot_from_mapping(base_data, robot_source, "")
    else:
        config.build(Robot, base_data, robot_source, "")
    robot = (any_robot_from_mapping if spatial else robot_from_mapping)(
        {**base_data, **robot_data},
        source if robot_data else robot_source,
        "robot" if robot_data else "",
    )

    n = getattr(robot, "dof", 3)
    sections = {name: _build_section(name, data, source, base_dir, n) for name in _SECTION_BUILDERS}
    name = _check_name(data, source)
    exp = Experiment(
        robot=robot,
        robot_base=base,
        **sections,
        name=name,
        source=source,
        cables=_build_cables(robot_cables, data.get("cables"), robot_source, source, spatial),
    )
    true = exp.true_robot
    from cdprlab.robot import validate_robot, validate_spatial_robot

    validate: Any = validate_spatial_robot if spatial else validate_robot
    validate(true, source, "uncertainty")
    _check_start(exp)
    _check_hold(exp)
    exp.allocation.check_robot(getattr(robot, "kind", "planar"), source)
    check_disturbance(exp.disturbance, getattr(robot, "kind", "planar"), source)
    if getattr(exp.controller, "joint_space", False):  # cdprlab.control.joint: sensing, cables, drums
        exp.controller.check_experiment(exp)
    return exp


def _build_cables(robot_table: Any, exp_table: Any, robot_source: str, source: str, spatial: bool) -> Any:
    """The true plant's cable settings: the robot file's [cables] (checked in that file), then the
    experiment's [cables] on top (checked in the experiment); None when both are absent."""
    if robot_table is None and exp_table is None:
        return None
    from cdprlab.cable_plant import merge_tables, settings_from_mapping

    if robot_table is not None:
        settings_from_mapping(robot_table, robot_source)
    settings = settings_from_mapping(merge_tables(robot_table, exp_table), source if exp_table else robot_source)
    if not settings.ideal and not spatial:
        key_source = source if exp_table and "model" in exp_table else robot_source
        problem = f"the {settings.model!r} cable plant exists for spatial robots only"
        raise ConfigError(key_source, "cables.model", problem)
    return settings


def _build_controller(data: dict[str, Any], source: str, base_dir: Path | None, n: int = 3) -> Controller:
    """The [controller] section, its gains checked for the robot's n degrees of freedom."""
    ctrl_data = dict(data.get("controller", {"type": "hold"}))
    kind = ctrl_data.get("type")
    if not isinstance(kind, str) or kind not in CONTROLLERS:
        raise ConfigError(
            source,
            "controller.type",
            f"unknown or missing {kind!r} (known: {', '.join(CONTROLLERS)})",
        )
    controller: Controller = config.build(CONTROLLERS[kind], ctrl_data, source, "controller")
    controller.check(source, n)
    return controller


def _build_allocation(data: dict[str, Any], source: str, base_dir: Path | None) -> Allocation:
    allocation = config.build(Allocation, data.get("allocation", {}), source, "allocation")
    allocation.check(source)
    return allocation


def _build_simulation(data: dict[str, Any], source: str, base_dir: Path | None) -> Simulation:
    simulation = config.build(Simulation, data.get("simulation", {}), source, "simulation")
    simulation.check(source)
    return simulation


def _build_sensing(data: dict[str, Any], source: str, base_dir: Path | None) -> Sensing:
    sensing = config.build(Sensing, data.get("sensing", {}), source, "sensing")
    sensing.check(source)
    return sensing


def _build_drives(data: dict[str, Any], source: str, base_dir: Path | None) -> Drives:
    drives = config.build(Drives, data.get("drives", {}), source, "drives")
    drives.check(source)
    return drives


# the sections after [robot], each built and checked from the experiment's mapping
_SECTION_BUILDERS = {
    "trajectory": lambda data, source, base_dir: _build_trajectory(data, source, base_dir),
    "controller": _build_controller,
    "allocation": _build_allocation,
    "disturbance": lambda data, source, base_dir: _build_disturbance(data, source, base_dir),
    "uncertainty": lambda data, source, base_dir: config.build(
        Uncertainty, data.get("uncertainty", {}), source, "uncertainty"
    ),
    "simulation": _build_simulation,
    "sensing": _build_sensing,
    "drives": _build_drives,
}


def _build_trajectory(data: dict[str, Any], source: str, base_dir: Path | None) -> Any:
    """The path of [trajectory], by its type (cdprlab.trajectory.TRAJECTORIES, planar and spatial)."""
    return trajectory_from_mapping(dict(data.get("trajectory", {})), source, base_dir)


def _build_disturbance(data: dict[str, Any], source: str, base_dir: Path | None) -> Any:
    """The disturbance of [disturbance], by its type (cdprlab.disturbance.DISTURBANCES)."""
    return disturbance_from_mapping(dict(data.get("disturbance", {})), source, base_dir)


def _build_section(section: str, data: dict[str, Any], source: str, base_dir: Path | None, n: int = 3) -> Any:
    if section == "controller":  # its gains are checked for the robot's n degrees of freedom
        return _build_controller(data, source, base_dir, n)
    return _SECTION_BUILDERS[section](data, source, base_dir)


def _check_name(data: dict[str, Any], source: str) -> str:
    name = data.get("name", "experiment")
    if not isinstance(name, str):
        raise ConfigError(source, "name", "expected a string")
    return name


def start_pose(exp: Experiment) -> np.ndarray:
    """The platform's start pose: the path's first pose plus ``simulation.initial_offset``
    (planar: (dx, dy, dphi); spatial: (dx, dy, dz), the orientation starts on the path)."""
    from cdprlab.trajectory import check_robot, sample

    kind = getattr(exp.robot, "kind", "planar")
    check_robot(exp.trajectory, kind, exp.source)
    if kind == "spatial":
        return _spatial_start(exp)
    return sample(exp.trajectory, [0.0])[0, :3] + np.asarray(exp.simulation.initial_offset)


def _check_hold(exp: Experiment) -> None:
    """The hold controller's torques must exist: tensions in [t_min + margin, t_max] at the start."""
    from cdprlab.control.constant import Hold
    from cdprlab.errors import InfeasibleTensions

    ctrl = exp.controller
    if not isinstance(ctrl, Hold):
        return
    lo, hi = exp.robot.tension_min + ctrl.margin, exp.robot.tension_max
    if not lo < hi:
        raise ConfigError(exp.source, "controller.margin", f"t_min + margin = {lo:g} N is not below t_max = {hi:g} N")
    try:
        ctrl.torques(exp.robot, start_pose(exp))
    except InfeasibleTensions as exc:
        raise ConfigError(
            exp.source, "controller.margin", f"no tensions in [{lo:g}, {hi:g}] N hold the platform at its start: {exc}"
        ) from None


def _spatial_start(exp: Experiment) -> np.ndarray:
    from cdprlab.trajectory import sample

    X0 = sample(exp.trajectory, [0.0])[0, :7].copy()
    X0[:3] += np.asarray(exp.simulation.initial_offset)
    return X0


def _check_start(exp: Experiment) -> None:
    X0 = start_pose(exp)
    for robot, key in (
        (exp.robot, "simulation.initial_offset"),
        (exp.true_robot, "uncertainty.anchor_error"),
    ):
        if not robot.contains(X0):
            raise ConfigError(
                exp.source,
                key,
                f"the start pose {np.round(X0, 6).tolist()} puts the platform outside the frame",
            )
