"""simulate(): build an experiment's components, run the loop they compose, return the Result.

The loop itself is the template of :mod:`cdprlab.core.loop`, specialised for the experiment's
components (plant and robot model, integrator, sensor, reference, disturbance, nominal model,
controller, allocator) and cached on disk; docs/extending.md describes the components.

Timing (docs/conventions.md): the controller samples at t_k = k dt (dt = 1/control_rate).
At t_k it measures X and Xdot (plus noise and quantization when asked), evaluates the
reference X_d(t_k), computes u_k, and the drives apply u_k (or u_(k-1) with the
one-sample computation delay) as a zero-order hold on [t_k, t_(k+1)); the true plant is
integrated over that interval by ``plant_substeps`` RK4 steps with the disturbance
evaluated at each RK4 stage time. The recorded tension at t_k is eq. (13) at the state
of t_k under the applied u. Slack (tension < t_min), over-tension (> t_max), infeasible
allocation and torque saturation are checked at every RK4 step start or control step,
counted and recorded as events; nothing is clipped silently.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numba import typeof

from cdprlab.allocation_methods import fallback
from cdprlab.control.base import model_jacobian
from cdprlab.core.component import Built
from cdprlab.core.integrators import RK4
from cdprlab.core.kernels import (
    A_CHANNELS,
    A_TMAX,
    A_TMIN,
    C_EVENTS,
    C_STATUS,
    COUNTER_NAMES,
    DIVERGED,
    DIVERGENCE_REASONS,
    EVENT_NAMES,
    FK_FAILED,
    INFEASIBLE,
    NCOUNT,
    OVER_TENSION,
    RATE_LIMITED,
    SATURATION,
    SLACK,
    STATUS_NAMES,
)
from cdprlab.core.loop import compiled_loop
from cdprlab.disturbance import check_robot as check_disturbance
from cdprlab.errors import ConfigError
from cdprlab.experiment import Experiment, start_pose
from cdprlab.models import model_for
from cdprlab.sensing import FK_STATUS
from cdprlab.tension import Allocator
from cdprlab.trajectory import reference_component

SENSOR = {"sense": "cdprlab.core.kernels:sense", "sensor_init": "cdprlab.core.kernels:sensor_init"}


@dataclass(frozen=True)
class Run:
    """Everything one run's loop needs: the compiled loop and its arguments in order."""

    loop: Any
    args: tuple[Any, ...]
    rec: dict[str, np.ndarray]
    components: dict[str, Built]


def build_run(experiment: Experiment) -> Run:
    """Build every component of ``experiment`` and the loop that composes them (no run yet)."""
    exp = experiment
    sim = exp.simulation
    model = model_for(exp.robot)
    n, dt, steps = model.dof, sim.dt, sim.n_steps
    X0 = start_pose(exp)
    nominal_robot, true_robot = exp.robot, exp.true_robot
    if getattr(nominal_robot, "pulleys", None) is not None:  # the controller's model ignores the pulleys
        nominal_robot = nominal_robot.point_anchor()
    m = nominal_robot.cables
    seeds = np.random.SeedSequence(sim.seed).spawn(3)  # disturbance, measurement noise, encoder phases
    plant = _true_plant(exp, model, true_robot, X0)
    if n == 3:
        constant, _ = model_jacobian(exp.controller, nominal_robot)
        alloc: Any = Allocator(
            exp.allocation.method,
            exp.allocation.fallback,
            nominal_robot.tension_min + exp.allocation.margin,
            nominal_robot.tension_max,
        )
        reference = reference_component(exp.trajectory, sim.duration, dt)
        disturbance = exp.disturbance.build(sim.duration, seeds[0])
    else:  # the spatial model: its allocator, 3-D path and 6-D wrench (cdprlab.models.spatial_model)
        constant = getattr(exp.controller, "jacobian", "constant") == "constant"
        alloc, reference, disturbance = _spatial_components(exp, model)
    nominal = model.nominal(nominal_robot, constant, getattr(exp.controller, "nominal_pose", (0.0, 0.0, 0.0)))
    if getattr(exp.controller, "joint_space", False):  # what it needs of the rest of the experiment
        exp.controller.check_experiment(exp)
    try:
        controller = _build_controller(exp, nominal_robot, X0, plant, n)
    except ConfigError as exc:  # gains sized for another n (the check of [controller] assumes none)
        raise ConfigError(exp.source, f"controller.{exc.key}" if exc.key else "controller", exc.problem) from None
    c = {
        "plant": plant,
        "integrator": RK4().build(plant.info.get("state_size", model.state_size)),
        "sensor": _sensor(exp, model, X0, seeds),
        "reference": reference,
        "disturbance": disturbance,
        "nominal": nominal,
        "controller": controller,
        "allocator": alloc.build(nominal, exp.controller.allocates),
        "drives": exp.drives.build(
            (
                np.array([float(sim.computation_delay), float(sim.torque_saturation), true_robot.drum_torque_limit]),
                np.zeros(m),
                np.zeros(m, dtype=np.bool_),
            ),
            dt,
        ),
    }
    roles: dict[str, str] = {}
    for built in c.values():
        roles.update(built.steps)
    n_rec = steps // sim.record_every + 1
    # np.empty: the loop writes every field of each recorded row, and only those rows are kept
    rec = {
        "t": np.empty(n_rec),
        "X": np.empty((n_rec, model.pose_size)),
        "Xdot": np.empty((n_rec, n)),
        "ref": np.empty((n_rec, model.pose_size + n)),
        "u": np.empty((n_rec, m)),
        "tension": np.empty((n_rec, m)),
        "s": np.empty((n_rec, n)),
        "w": np.empty((n_rec, n)),
        "lam": np.empty(n_rec),
    }
    pose, twist = np.empty(model.pose_size), np.empty(n)
    bus: tuple[Any, ...] = (
        pose,
        twist,
        np.empty(model.reference_size),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(max(n, m)),
    )
    bus = bus + (np.zeros(n), np.zeros(m), np.zeros(m), np.zeros(m), np.empty(m), np.empty(n), np.empty(n), np.empty(m))
    if "links" in controller.info:
        c["controller"] = _link_controller(controller, c["sensor"], bus[2])
    monitor = (
        np.array([true_robot.tension_min, true_robot.tension_max, float(sim.stop_on_slack)]),
        np.zeros(m, dtype=np.bool_),
        np.zeros(m, dtype=np.bool_),
        np.zeros(1, dtype=np.bool_),
    )
    acc = np.zeros(A_CHANNELS + n + 1)
    acc[A_TMIN] = np.inf
    acc[A_TMAX] = -np.inf
    args = (
        steps, dt, sim.substeps, sim.record_every, plant.info.get("initial_state", model.initial_state(X0)), bus,
        c["plant"].data, c["integrator"].data, c["sensor"].data, c["reference"].data, c["disturbance"].data,
        c["nominal"].data, c["controller"].data, c["allocator"].data, c["drives"].data, monitor,
        tuple(rec.values()), acc, np.zeros((sim.max_events, 4)), np.zeros(NCOUNT),
    )  # fmt: skip
    return Run(compiled_loop(roles), args, rec, c)


def _build_controller(exp: Experiment, robot, X0, plant: Built, n: int) -> Built:
    """The controller of [controller]; a joint-space one (``joint_space``) also gets the true plant's cables'
    data, the unstrained lengths at zero drum angle (the homing) and the allocation's margin."""
    sim = exp.simulation
    if not getattr(exp.controller, "joint_space", False):
        return exp.controller.build(robot, X0, sim.dt, sim.n_steps, n=n)
    zero = plant.info.get("L0_ref", robot.cable_lengths(X0))  # [assumption] homed to the unstrained length
    stop = exp.allocation.fallback == "stop"
    return exp.controller.build(
        robot, X0, sim.dt, sim.n_steps, n=n, cables=exp.cables, zero_lengths=zero, margin=exp.allocation.margin,
        stop=stop,
    )  # fmt: skip


def _link_controller(controller: Built, sensor: Built, reference_row: np.ndarray) -> Built:
    """The controller's data with its ``links`` slots holding the loop's reference row and the encoder sensor's
    drum angles and rates (the same arrays: the loop writes them, the controller reads them)."""
    links = controller.info["links"]
    data = list(controller.data)
    data[links["reference"]] = reference_row
    for key in ("drum_angles", "drum_rates"):
        if key in links:
            data[links[key]] = sensor.data[sensor.info[key]]
    return Built(controller.steps, tuple(data), controller.info)


def _true_plant(exp: Experiment, model, true_robot, X0) -> Built:
    """The model's ideal-cable plant, or the cable plant of the experiment's [cables] (true plant only)."""
    pulleys = getattr(true_robot, "pulleys", None) is not None  # ideal cables through pulleys: the rigid plant
    if (exp.cables is None or exp.cables.ideal) and not pulleys:
        return model.plant(true_robot)
    from cdprlab.cable_plant import IDEAL, build_cable_plant

    margin = float(getattr(exp.controller, "margin", exp.allocation.margin))  # the first command's bounds
    return build_cable_plant(true_robot, exp.cables or IDEAL, X0, exp.simulation, exp.source, margin=margin)


def _cable_info(result: Result, plant: Built) -> None:
    """The cable plant's facts in result.info and its slack intervals as ``cable-slack`` events."""
    if "cable_model" not in plant.info:
        return
    from cdprlab.cable_plant import slack_events

    info = plant.info
    result.info["cable_model"] = info["cable_model"]
    if "cable_omega" in info:
        result.info["cable_omega"] = np.asarray(info["cable_omega"]).tolist()
        result.info["cable_rk4_max_step"] = float(info["rk4_max_step"])
    events, dropped = slack_events(plant)
    result.events.extend(events)
    result.info["cable_slack_intervals"] = len(events)
    result.info["cable_slack_dropped"] = dropped


def _spatial_components(exp: Experiment, model) -> tuple[Any, Built, Built]:
    """Allocator, reference and disturbance of a spatial experiment (ConfigError on planar ones)."""
    from cdprlab.spatial_paths import SpatialWrench

    exp.allocation.check_robot("spatial", exp.source)  # a spatial robot allocates the least 2-norm tensions
    dist: Any = exp.disturbance
    traj: Any = exp.trajectory
    check_disturbance(dist, "spatial", exp.source)
    if "spatial" not in getattr(dist, "robots", ()):  # the planar section's "none"
        dist = SpatialWrench()  # zero
    stops = fallback(exp.allocation.fallback).stops
    alloc = model.allocator(exp.robot, exp.allocation.margin, stops)
    sim = exp.simulation
    return alloc, reference_component(traj, sim.duration, sim.dt), dist.build(sim.duration)


def _sensor(exp: Experiment, model, X0: np.ndarray, seeds) -> Built:
    """The sensor component of [sensing]: the true state with the [simulation] options, or encoders + FK."""
    sim = exp.simulation
    if exp.sensing.type == "true-state":
        N = sim.n_steps + 1
        history = (
            np.full((N, model.pose_size), np.nan),
            np.full((N, model.pose_size), np.nan),
            np.full((N, model.dof), np.nan),
        )
        return Built(SENSOR, _sensor_arrays(sim, model, seeds[1]) + history, {"history": (3, 4, 5)})
    from cdprlab.trajectory import sample

    if getattr(exp.true_robot, "pulleys", None) is not None:
        problem = "encoders on a robot with [pulleys] are not modelled (they read the wrapped length): use true-state"
        raise ConfigError(exp.source, "sensing.type", problem)
    guess = sample(exp.trajectory, [0.0], sim.dt)[0, : model.pose_size]  # the controller believes it starts on the path
    return exp.sensing.build(exp.robot, exp.true_robot, X0, guess, sim.dt, sim.n_steps, seeds[2])


def _sensor_arrays(sim, model, seed: np.random.SeedSequence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Noise std per pose channel (position_noise or angle_noise by the model's pose kinds), per twist
    channel, and [quantisation step, seed] (the measurement options of [simulation])."""
    noise = {"position": sim.position_noise, "angle": sim.angle_noise}
    pose_std = np.array([noise[kind] for kind in model.pose_kinds])
    twist_std = np.full(model.dof, sim.velocity_noise)
    opts = np.array([sim.position_quantization, float(seed.generate_state(1)[0] % (2**31)), 0.0])
    return pose_std, twist_std, opts


@dataclass
class Result:
    """Time series and events of one run (SI units; samples in rows).

    t (N,), X, Xdot, Xd, Xd_dot (N, 3), u (N, m) applied drum torques, tension (N, m),
    s (N, 3) sliding variable, disturbance (N, 3) wrench on the platform, internal_force (N,)
    the allocation's lambda (4 cables: the signed coefficient of the unit null vector, N m;
    m > 4 cables: ||N z||, the 2-norm of the null-space torques, N m). ``events`` is a list of dicts; ``counters`` and
    ``accumulators`` hold the run's counts and the metric sums over every control sample.
    """

    experiment: Experiment
    t: np.ndarray
    X: np.ndarray
    Xdot: np.ndarray
    Xd: np.ndarray
    Xd_dot: np.ndarray
    u: np.ndarray
    tension: np.ndarray
    s: np.ndarray
    disturbance: np.ndarray
    internal_force: np.ndarray
    events: list[dict[str, Any]]
    counters: dict[str, int]
    accumulators: dict[str, float]
    status: str
    message: str
    wall_time: float
    info: dict[str, Any] = field(default_factory=dict)
    #: every control sample's measured pose "X" (N, pose size) as the controller received it, the true pose
    #: "X_true" at the same t_k, the measured twist "Xdot" (N, n); with ``[sensing] type = "encoders"`` also
    #: the FK "fk_iterations", "fk_residual" (N,) (rms of L(pose) - lengths, m); and the tension readings
    measured: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def error(self) -> np.ndarray:
        """e = X_d - X (eq. 28)."""
        return self.Xd - self.X

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def metrics(self, names: Iterable[str] | None = None) -> dict[str, float]:
        """The run's metrics (cdprlab.metrics.METRICS), or only those in ``names``."""
        from cdprlab.metrics import compute_metrics

        return compute_metrics(self, names=names)

    def write(self, folder: str | Path, formats=("csv",)) -> Path:
        """Write the run to ``folder`` atomically (complete or absent); ``formats`` adds "parquet" / "mat"
        time series beside timeseries.csv (:func:`cdprlab.io.write_timeseries`)."""
        from cdprlab.io import write_result

        return write_result(self, Path(folder), formats)


def preflight(experiment: Experiment) -> None:
    """The checks before a run: the desired path must be wrench-feasible (cdprlab.path_check.check_path,
    when ``simulation.check_workspace`` is on); raises :class:`~cdprlab.errors.WorkspaceError`."""
    if experiment.simulation.check_workspace and getattr(experiment.robot, "kind", "planar") == "spatial":
        from cdprlab.spatial_checks import check_spatial_path

        check_spatial_path(experiment)
        return
    if experiment.simulation.check_workspace:
        from cdprlab.path_check import check_path

        check_path(experiment)


def simulate(experiment: Experiment, check: bool = False) -> Result:
    """Run one experiment in the compiled closed loop.

    ``check``: run :func:`preflight` (the workspace check of the path) first; the CLI and the studies
    do, a caller that has checked the path already does not need to.
    """
    if check:
        preflight(experiment)
    run = build_run(experiment)
    # Load (or compile) the machine code before the clock starts: wall_time is the loop alone.
    loaded = time.perf_counter()
    _load_kernel(run.loop, run.args)
    start = time.perf_counter()
    got = run.loop(*run.args)
    wall = time.perf_counter() - start
    acc, events, counters = run.args[-3], run.args[-2], run.args[-1]
    result = _make_result(experiment, run.rec, got, events, counters, acc, wall)
    result.info["load_time"] = start - loaded
    _cable_info(result, run.components["plant"])
    ctrl = run.components["controller"]
    for name, (i, j) in ctrl.info.get("report", {}).items():  # counts a controller keeps (cdprlab.control.joint)
        result.info[name] = int(ctrl.data[i][j])
    _measurements(result, run.components["sensor"], int(counters[COUNTER_NAMES.index("steps")]))
    return result


def _measurements(result: Result, sensor: Built, steps: int) -> None:
    """Attach the encoder sensor's history (every control sample up to the last step) and the tension
    readings of [sensing] (load cells, motor-current estimates; at the recorded samples) to the result."""
    if "history" in sensor.info:
        arrays = [sensor.data[i] for i in sensor.info["history"]]
        k = steps + 1
        result.measured = {"X": arrays[0][:k], "X_true": arrays[1][:k], "Xdot": arrays[2][:k]}
        if len(arrays) > 3:  # the encoder sensor's forward kinematics
            result.measured.update(fk_iterations=arrays[3][:k, 0], fk_residual=arrays[3][:k, 1])
    result.measured.update(tension_readings(result))


def tension_readings(result: Result) -> dict[str, np.ndarray]:
    """The tension sensors of [sensing] at the recorded samples, (N, m) in N, seeded by simulation.seed.

    ``load_cell_tension`` = tension + N(0, load_cell_noise^2); ``current_tension`` (the tension a drive
    infers from its motor current, ignoring drum friction) = tension + current_friction_bias sign(L') +
    N(0, current_noise^2), with L' = J(X) Xdot the true cable speed (Coulomb friction opposes the drum).
    """
    sens = result.experiment.sensing
    out: dict[str, np.ndarray] = {}
    if not (sens.load_cells or sens.current_estimate) or result.t.size == 0:
        return out
    # a fourth child of the run's seed (build_run uses the first three), so the readings never shift the rest
    rng = np.random.default_rng(np.random.SeedSequence(result.experiment.simulation.seed, spawn_key=(3,)))
    noise_lc = rng.standard_normal(result.tension.shape)
    noise_c = rng.standard_normal(result.tension.shape)
    if sens.load_cells:
        out["load_cell_tension"] = result.tension + sens.load_cell_noise * noise_lc
    if sens.current_estimate:
        robot = result.experiment.true_robot
        speed = np.array([robot.jacobian(X) @ V for X, V in zip(result.X, result.Xdot, strict=True)])
        out["current_tension"] = (
            result.tension + sens.current_friction_bias * np.sign(speed) + sens.current_noise * noise_c
        )
    return out


def _load_kernel(dispatcher, args) -> None:
    """Give ``dispatcher`` its machine code (from the disk cache, or by compiling) before the
    first call in a process, so that wall_time does not include the cache load."""
    if not dispatcher.overloads:
        dispatcher.compile(tuple(typeof(a) for a in args))


def _make_result(exp, rec, got, events, counters, acc, wall) -> Result:
    ev = []
    for row in events[: int(counters[C_EVENTS])]:
        kind = int(row[1])
        item: dict[str, Any] = {"t": float(row[0]), "kind": EVENT_NAMES[kind]}
        if kind in (SLACK, OVER_TENSION, SATURATION, RATE_LIMITED):
            item["cable"] = int(row[2]) + 1
            item["value"] = float(row[3])
        elif kind == INFEASIBLE:
            item["value"] = float(row[3])
        elif kind == FK_FAILED:
            item["status"] = FK_STATUS.get(int(row[2]), "unknown")
            item["value"] = float(row[3])
        elif kind == DIVERGED:
            item["reason"] = DIVERGENCE_REASONS.get(int(row[3]), "unknown")
        ev.append(item)
    status_code = int(counters[C_STATUS])
    status = STATUS_NAMES[status_code]
    message = status
    if status_code == 1:
        last = next(e for e in reversed(ev) if e["kind"] == "diverged") if ev else {"t": float("nan"), "reason": "?"}
        message = f"diverged at t = {last['t']:.4f} s: {last.get('reason')}"
    elif status_code == 2:
        first = next((e for e in ev if e["kind"] == "slack"), None)
        if first:
            message = f"stopped on slack: cable {first['cable']} at t = {first['t']:.4f} s ({first['value']:.3g} N)"
    cnt = {k: int(v) for k, v in zip(COUNTER_NAMES, counters, strict=True)}
    from cdprlab.metrics import accumulator_names

    accd = {k: float(v) for k, v in zip(accumulator_names(model_for(exp.robot).channels), acc, strict=True)}
    npose = rec["X"].shape[1]
    return Result(
        experiment=exp,
        t=rec["t"][:got],
        X=rec["X"][:got],
        Xdot=rec["Xdot"][:got],
        Xd=rec["ref"][:got, :npose],
        Xd_dot=rec["ref"][:got, npose:],
        u=rec["u"][:got],
        tension=rec["tension"][:got],
        s=rec["s"][:got],
        disturbance=rec["w"][:got],
        internal_force=rec["lam"][:got],
        events=ev,
        counters=cnt,
        accumulators=accd,
        status=status,
        message=message,
        wall_time=wall,
    )
