"""Workspace jobs: a robot, an analysis, a grid and (optionally) a boundary, from a TOML file or
the command line, run resumably into an output folder.

A job file (presets in src/cdprlab/data/workspaces/, ``cdprlab workspace --list``)::

    robot = "paper"                 # preset or robot file
    kind = "feasible"               # closure | feasible | static | interference
    [robot_set]                     # overrides of the robot's keys (as --set)
    tension_max = 80.0
    [grid]                          # swept coordinates: [start, stop, count]; the rest fixed
    x = [-1.1, 1.1, 221]
    y = [-1.0, 1.0, 201]
    fixed = { phi = 0.0 }
    [wrench_set]                    # wrenches the cables must apply (N, N m), on top of gravity
    box = [[-5, 5], [-5, 5], [-0.5, 0.5]]   # or vertices = [[fx, fy, mz], ...]
    gravity = true
    [payload]                       # static / feasible: a payload and its centre of mass
    mass = 1.0
    com = [0.05, 0.0]               # platform frame (m)
    [interference]
    d_min = 0.005                   # least cable-cable clearance (m)
    [orientations]                  # total orientation workspace over these orientations
    values = [[-0.1], [0.0], [0.1]]
    [boundary]                      # rays from a centre, bisected to the boundary
    centre = [0.0, 0.0, 0.0]
    coords = ["x", "y"]
    rays = 360                      # 2-D; 3-D: subdivisions = 4 (an icosphere's vertices)

Output folder: ``OUT/study.json`` and ``OUT/chunks/`` (the studies' resumable
:class:`~cdprlab.studies.store.ChunkStore`), ``OUT/job.toml`` (the resolved job) and
``OUT/report/`` (written atomically when every chunk is on disk; see
:func:`cdprlab.workspace.output.write_products`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from concurrent.futures import Executor
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab import config
from cdprlab.errors import ConfigError
from cdprlab.workspace.grid import KINDS, Analysis, Grid, boundary, evaluate, inside_measure, orientation_rows
from cdprlab.workspace.pose import WrenchSet, get_model, load_robot_for_job

KNOWN = {"name", "robot", "kind", "robot_set", "grid", "wrench_set", "payload", "interference", "orientations",
         "design", "boundary", "chunk_size"}  # fmt: skip


@dataclasses.dataclass
class WorkspaceJob:
    """A resolved workspace job (see the module docstring for the file format)."""

    name: str
    robot_ref: str
    robot_set: dict[str, Any]
    robot: Any
    analysis: Analysis
    grid: Grid
    boundary: dict[str, Any] | None
    source: str
    chunk_size: int = 4096
    designs: list[dict[str, Any]] = dataclasses.field(default_factory=list)

    # the ChunkStore reads these (it was written for studies)
    @property
    def kind(self) -> str:
        return f"workspace-{self.analysis.kind}"

    def describe(self) -> dict[str, Any]:
        """Everything that decides the numbers, as plain data (the fingerprint hashes it)."""
        a = self.analysis
        return {
            "robot": _robot_fields(self.robot),
            "kind": a.kind,
            "wrench_set": None if a.wrench_set is None else a.wrench_set.vertices.tolist(),
            "gravity": a.gravity,
            "payload_mass": a.payload_mass,
            "payload_com": None if a.payload_com is None else list(a.payload_com),
            "d_min": a.d_min,
            "orientations": None if a.orientations is None else np.asarray(a.orientations).tolist(),
            "grid": [[n, list(v)] for n, v in self.grid.axes],
            "fixed": [list(f) for f in self.grid.fixed],
            "chunk_size": self.chunk_size,
            "designs": [_plain(d) for d in self.designs],
        }

    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(self.describe(), sort_keys=True).encode()).hexdigest()

    def to_toml(self) -> str:
        """The resolved job as a job file (``cdprlab workspace OUT/job.toml`` runs it again)."""
        a = self.analysis
        lines = [f"name = {json.dumps(self.name)}", f"robot = {json.dumps(self.robot_ref)}", f'kind = "{a.kind}"']
        lines.append(f"chunk_size = {self.chunk_size}")
        if self.robot_set:
            lines.append("[robot_set]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in self.robot_set.items()]
        lines.append("[grid]")
        for n, v in self.grid.axes:
            lines.append(f"{n} = [{v[0]!r}, {v[-1]!r}, {len(v)}]")
        if self.grid.fixed:
            lines.append("fixed = { " + ", ".join(f"{k} = {float(v)!r}" for k, v in self.grid.fixed) + " }")
        if a.wrench_set is not None:
            lines.append("[wrench_set]")
            if a.wrench_set.kind == "box" and a.wrench_set.bounds is not None:
                lines.append(f"box = {_toml_value([list(b) for b in a.wrench_set.bounds])}")
            else:
                lines.append(f"vertices = {_toml_value(a.wrench_set.vertices.tolist())}")
            lines.append(f"gravity = {str(a.gravity).lower()}")
        if a.payload_mass:
            lines.append("[payload]")
            lines.append(f"mass = {a.payload_mass!r}")
            if a.payload_com is not None:
                lines.append(f"com = {_toml_value(list(a.payload_com))}")
        if a.d_min:
            lines += ["[interference]", f"d_min = {a.d_min!r}"]
        if a.orientations is not None:
            lines += ["[orientations]", f"values = {_toml_value(np.asarray(a.orientations).tolist())}"]
        if self.boundary:
            lines.append("[boundary]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in self.boundary.items()]
        for d in self.designs:
            lines += ["[[design]]", f"label = {json.dumps(d['label'])}", "[design.robot_set]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in d["robot_set"].items()]
        return "\n".join(lines) + "\n"


def _robot_fields(robot: Any) -> Any:
    """The robot's fields as plain data (every field decides the numbers)."""
    if dataclasses.is_dataclass(robot) and not isinstance(robot, type):
        return _plain(dataclasses.asdict(robot))
    return repr(robot)


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    if isinstance(v, float) and not np.isfinite(v):
        return str(v)
    return v


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v) if np.isfinite(v) else ("inf" if v > 0 else "-inf")
    return str(v)


# ----- loading -----


def preset_folder() -> Path:
    return Path(str(resources.files("cdprlab") / "data" / "workspaces"))


def preset_names() -> list[str]:
    folder = preset_folder()
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def resolve_job(name_or_path: str) -> Path | None:
    """The job file of a preset name or a path, or None when it names no job (e.g. a robot)."""
    text = str(name_or_path)
    if text in preset_names():
        return preset_folder() / f"{text}.toml"
    path = Path(text)
    if path.suffix == ".toml" and path.is_file():
        data = config.read_toml(path)
        return path if "kind" in data or "grid" in data else None
    return None


def load_job(name_or_path: str, **options: Any) -> WorkspaceJob:
    """A job from a preset, a job file, or a robot (preset or file) and ``options`` (the CLI's:
    kind, slice, volume, resolution, ranges, wrench_set, robot_set, d_min, payload_mass, centre,
    boundary)."""
    path = resolve_job(name_or_path)
    if path is not None:
        data = config.read_toml(path)
        source = str(path)
    else:
        data = {"robot": str(name_or_path)}
        source = "command line"
    return job_from_mapping(data, source, **options)


def job_from_mapping(data: dict[str, Any], source: str, **opt: Any) -> WorkspaceJob:
    """Validate and resolve a job mapping, with command-line options on top."""

    unknown = sorted(set(data) - KNOWN)
    if unknown:
        raise ConfigError(source, unknown[0], f"unknown key (known: {', '.join(sorted(KNOWN))})")
    if "robot" not in data:
        raise ConfigError(source, "robot", "missing: name a robot preset or file")
    robot_ref = str(data["robot"])
    robot_set = dict(data.get("robot_set", {}))
    robot_set.update(opt.get("robot_set") or {})
    robot = load_robot_for_job(robot_ref, robot_set, source)
    model = get_model(robot)
    kind = str(opt.get("kind") or data.get("kind") or "closure")
    if kind not in KINDS:
        raise ConfigError(
            source if not opt.get("kind") else "--kind", "kind", f"unknown kind {kind!r} (one of {', '.join(KINDS)})"
        )
    # wrench set
    ws_data = dict(data.get("wrench_set", {}))
    wrench_set = None
    if opt.get("wrench_set"):
        wrench_set = parse_wrench_set(opt["wrench_set"], model.n)
    elif "box" in ws_data or "vertices" in ws_data:
        wrench_set = _wrench_set_from(ws_data, model.n, source)
    if kind == "feasible" and wrench_set is None:
        raise ConfigError(
            source, "wrench_set", "the feasible workspace needs a wrench set (--wrench-set or [wrench_set])"
        )
    gravity = bool(ws_data.get("gravity", True))
    payload = dict(data.get("payload", {}))
    pmass = _number(opt["payload_mass"] if opt.get("payload_mass") is not None else payload.get("mass", 0.0),
                    source, "payload.mass")  # fmt: skip
    if pmass < 0:
        raise ConfigError(source, "payload.mass", f"must be >= 0, got {pmass}")
    com = payload.get("com")
    if com is not None:
        com = tuple(float(c) for c in com)
        if len(com) != model.d:
            raise ConfigError(source, "payload.com", f"needs {model.d} coordinates, got {len(com)}")
    d_min = _number(opt["d_min"] if opt.get("d_min") is not None else data.get("interference", {}).get("d_min", 0.0),
                    source, "interference.d_min")  # fmt: skip
    if d_min < 0:
        raise ConfigError(source, "interference.d_min", f"must be >= 0, got {d_min}")
    ori = data.get("orientations", {}).get("values")
    orientations = None
    if ori is not None:
        try:
            orientations = orientation_rows(model, ori)
        except (ConfigError, ValueError) as exc:
            raise ConfigError(source, "orientations.values", getattr(exc, "problem", str(exc))) from None
    analysis = Analysis(kind, wrench_set, gravity, pmass, com, d_min, orientations)
    grid = _grid(model, data.get("grid", {}), source, opt)
    bnd = dict(data["boundary"]) if "boundary" in data else None
    if opt.get("boundary") is not None:
        bnd = bnd or {}
        bnd["coords"] = [a for a, _ in grid.axes]
    if bnd is not None:
        bnd.setdefault("coords", [a for a, _ in grid.axes])
        if opt.get("centre") is not None:
            bnd["centre"] = list(opt["centre"])
        bnd.setdefault("centre", _default_centre(model, grid))
        if len(bnd["centre"]) != len(model.names):
            raise ConfigError(source, "boundary.centre", f"needs {len(model.names)} coordinates {model.names}")
    name = str(data.get("name") or opt.get("name") or f"{getattr(robot, 'name', 'robot')}-{kind}")
    chunk = int(data.get("chunk_size", 4096))
    designs = []
    for k, d in enumerate(data.get("design", [])):
        if not isinstance(d, dict) or not isinstance(d.get("robot_set", {}), dict):
            raise ConfigError(source, f"design[{k}]", "each [[design]] needs a label and a robot_set table")
        label = str(d.get("label", f"design {k}"))
        changes = {**robot_set, **dict(d.get("robot_set", {}))}
        try:
            load_robot_for_job(robot_ref, changes, source)
        except ConfigError as exc:
            raise ConfigError(source, f"design[{k}] ({label})", exc.problem) from None
        designs.append({"label": label, "robot_set": changes})
    return WorkspaceJob(name, robot_ref, robot_set, robot, analysis, grid, bnd, source, chunk, designs)


def _number(v: Any, source: str, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ConfigError(source, key, f"must be a number, got {v!r}")
    return float(v)


def _wrench_set_from(ws: dict[str, Any], n: int, source: str) -> WrenchSet:
    if "box" in ws:
        box = np.asarray(ws["box"], float)
        if box.shape != (n, 2):
            raise ConfigError(source, "wrench_set.box", f"needs {n} rows [min, max], got shape {box.shape}")
        try:
            return WrenchSet.box(box[:, 0], box[:, 1])
        except ConfigError as exc:
            raise ConfigError(source, "wrench_set.box", exc.problem) from None
    v = np.asarray(ws["vertices"], float)
    if v.ndim != 2 or v.shape[1] != n:
        raise ConfigError(source, "wrench_set.vertices", f"needs rows of {n} numbers, got shape {v.shape}")
    return WrenchSet.polytope(v)


def parse_wrench_set(text: str, n: int) -> WrenchSet:
    """``--wrench-set``: a box ``min:max,min:max,...`` (n components, N and N m) or a CSV file of
    vertices (one row of n numbers per vertex)."""
    path = Path(text)
    if path.suffix == ".csv" or path.is_file():
        if not path.is_file():
            raise ConfigError("--wrench-set", "", f"file {text!r} not found")
        try:
            v = np.loadtxt(path, delimiter=",", ndmin=2, comments="#")
        except ValueError as exc:
            raise ConfigError(str(path), "", f"not a CSV of numbers: {exc}") from None
        if v.shape[1] != n:
            raise ConfigError(str(path), "", f"rows need {n} numbers (wrench components), got {v.shape[1]}")
        return WrenchSet.polytope(v)
    parts = [p for p in text.split(",") if p.strip()]
    if len(parts) != n:
        raise ConfigError("--wrench-set", "", f"a box needs {n} ranges min:max separated by commas, got {len(parts)}")
    lo, hi = [], []
    for k, p in enumerate(parts):
        try:
            a, b = (float(x) for x in p.split(":"))
        except ValueError:
            raise ConfigError("--wrench-set", f"component {k}", f"{p!r} is not min:max") from None
        lo.append(a)
        hi.append(b)
    try:
        return WrenchSet.box(lo, hi)
    except ConfigError as exc:
        raise ConfigError("--wrench-set", "", exc.problem) from None


def _grid(model, gdata: dict[str, Any], source: str, opt: dict[str, Any]) -> Grid:
    names = list(model.names)
    gdata = dict(gdata)
    fixed = {str(k): float(v) for k, v in dict(gdata.pop("fixed", {})).items()}
    ranges: dict[str, tuple[float, float, int]] = {}
    for k, v in gdata.items():
        if k not in names:
            raise ConfigError(source, f"grid.{k}", f"is not a pose coordinate ({', '.join(names)})")
        if not (isinstance(v, list) and len(v) == 3):
            raise ConfigError(source, f"grid.{k}", "needs [start, stop, count]")
        ranges[k] = (float(v[0]), float(v[1]), int(v[2]))
    res = opt.get("resolution")
    lo, hi = model.anchors.min(axis=0), model.anchors.max(axis=0)
    position = names[: model.d]
    if opt.get("slice") or opt.get("volume"):
        fixed = dict(opt.get("slice") or {})
        for k in fixed:
            if k not in names:
                raise ConfigError("--slice", k, f"is not a pose coordinate ({', '.join(names)})")
        free = [c for c in position if c not in fixed]
        if opt.get("volume") and model.d == 2:
            free = [c for c in names if c not in fixed]  # planar: (x, y, phi)
        if opt.get("slice") and len(free) != 2:
            raise ConfigError("--slice", "", f"fix {model.d - 2} position coordinate(s) to get a 2-D slice, e.g. "
                              + ("phi=0" if model.d == 2 else "z=0.5"))  # fmt: skip
        k_default = int(res or (200 if len(free) == 2 else 40))
        ranges = {c: _default_range(model, c, k_default) for c in free}
    elif not ranges:
        k_default = int(res or (200 if model.d == 2 else 40))
        free = position[:2]
        if model.d == 3:  # the horizontal slice at mid-height
            fixed.setdefault(names[2], float(0.5 * (lo[2] + hi[2])))
        ranges = {c: _default_range(model, c, k_default) for c in free}
    elif res:
        ranges = {k: (a, b, int(res)) for k, (a, b, _) in ranges.items()}
    for k, spec in (opt.get("ranges") or {}).items():
        if k not in names:
            raise ConfigError("--range", k, f"is not a pose coordinate ({', '.join(names)})")
        ranges[k] = spec
        fixed.pop(k, None)
    for k in ranges:
        fixed.pop(k, None)
    if len(ranges) not in (2, 3):
        raise ConfigError(source, "grid", f"sweep 2 (a slice) or 3 (a volume) coordinates, got {len(ranges)}")
    return Grid.make(ranges, fixed)


def _default_range(model, c: str, k: int) -> tuple[float, float, int]:
    """The anchors' bounding box on a position coordinate; +-pi/4 on an orientation one (rad)."""
    names = list(model.names)
    i = names.index(c)
    if i < model.d:
        return float(model.anchors[:, i].min()), float(model.anchors[:, i].max()), k
    return -np.pi / 4, np.pi / 4, k


def _default_centre(model, grid: Grid) -> list[float]:
    """The middle of the grid's axes, the fixed coordinates as given."""
    pose = grid.poses(model.names, 0, 1, model.default_pose)[0]
    names = list(model.names)
    for n, v in grid.axes:
        pose[names.index(n)] = 0.5 * (v[0] + v[-1])
    return pose.tolist()


# ----- running -----


def run_job(
    job: WorkspaceJob,
    out: str | Path,
    executor: Executor | None = None,
    *,
    fresh: bool = False,
    progress=None,
    products: bool = True,
) -> dict[str, Any]:
    """Run (or resume) ``job`` into ``out``: the grid chunk by chunk (saved as they land), then the
    boundary and the products. Returns the summary (also in OUT/report/summary.json).

    The folder is claimed for the whole run as the studies claim theirs (one writer, the marker
    rule; :func:`cdprlab.studies.store.claim`)."""
    from cdprlab.studies.store import claim

    with claim(out, "workspace"):
        return _run_claimed(job, Path(out), executor, fresh=fresh, progress=progress, products=products)


def _run_claimed(job, out: Path, executor, *, fresh: bool, progress, products: bool) -> dict[str, Any]:
    from cdprlab.studies.store import ChunkStore, write_atomic

    if job.designs:
        from cdprlab.workspace.design import run_designs

        return run_designs(job, out, executor, fresh=fresh, progress=progress, products=products)
    store = ChunkStore.open(out, job, fresh)
    write_atomic(out / "job.toml", f"# resolved workspace job; `cdprlab workspace {out / 'job.toml'}` runs it again\n"
                 + job.to_toml())  # fmt: skip
    t0 = time.perf_counter()
    cols = evaluate(job.robot, job.analysis, job.grid, executor, chunk_size=job.chunk_size, store=store,
                    progress=progress)  # fmt: skip
    t_grid = time.perf_counter() - t0
    bnd = None
    t_bnd = 0.0
    if job.boundary:
        t1 = time.perf_counter()
        b = job.boundary
        kwargs: dict[str, Any] = {k: b[k] for k in ("rays", "subdivisions", "steps", "iterations") if k in b}
        axes = dict(job.grid.axes)
        if "box" in b:
            kwargs["box"] = (b["box"][0], b["box"][1])
        elif all(c in axes for c in b["coords"]):  # the rays end on the grid's box
            kwargs["box"] = ([axes[c][0] for c in b["coords"]], [axes[c][-1] for c in b["coords"]])
        bnd = boundary(job.robot, job.analysis, b["centre"], b["coords"], **kwargs)
        t_bnd = time.perf_counter() - t1
    summary = summarise(job, cols, bnd, t_grid, t_bnd)
    if products:
        from cdprlab.workspace.output import write_products

        write_products(job, cols, bnd, summary, out / "report")
    return summary


def summarise(job: WorkspaceJob, cols: dict[str, np.ndarray], bnd, t_grid: float, t_bnd: float) -> dict[str, Any]:
    from cdprlab.version import __version__

    model = get_model(job.robot)
    margin = cols["margin"]
    finite = margin[np.isfinite(margin)]
    q = len(job.grid.axes)
    units = dict(zip(model.names, model.units, strict=True))
    axis_units = [units[a] for a, _ in job.grid.axes]
    measure_unit = "*".join(axis_units) if len(set(axis_units)) > 1 else f"{axis_units[0]}^{q}"
    out: dict[str, Any] = {
        "name": job.name,
        "robot": getattr(job.robot, "name", job.robot_ref),
        "robot_set": job.robot_set,
        "kind": job.analysis.kind,
        "margin_unit": job.analysis.unit,
        "wrench_set": None if job.analysis.wrench_set is None else job.analysis.wrench_set.describe(),
        "gravity": job.analysis.gravity if job.analysis.kind == "feasible" else job.analysis.kind == "static",
        "payload_mass": job.analysis.payload_mass,
        "payload_com": job.analysis.payload_com,
        "d_min": job.analysis.d_min,
        "total_orientation_over": None
        if job.analysis.orientations is None
        else np.asarray(job.analysis.orientations).tolist(),
        "grid": {a: [v[0], v[-1], len(v)] for a, v in job.grid.axes},
        "fixed": dict(job.grid.fixed),
        "poses": job.grid.size,
        "inside": int(np.count_nonzero(cols["inside"])),
        "inside_fraction": float(np.mean(cols["inside"])),
        "measure_grid": inside_measure(job.grid, cols["inside"]),
        "measure_unit": measure_unit,
        "measure_name": "area" if q == 2 else "volume",
        "margin_max": float(finite.max()) if finite.size else None,
        "margin_min": float(finite.min()) if finite.size else None,
        "seconds_grid": round(t_grid, 3),
        "seconds_boundary": round(t_bnd, 3),
        "cdprlab_version": __version__,
    }
    if bnd is not None:
        out["boundary"] = {
            "coords": list(bnd.coords),
            "centre": bnd.centre.tolist(),
            "rays": int(bnd.points.shape[0]),
            "measure": bnd.measure,
            "rays_on_the_box": int(np.count_nonzero(bnd.capped)),
        }
    return out
