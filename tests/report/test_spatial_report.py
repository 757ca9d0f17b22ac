"""`cdprlab reproduce spatial`: one quick report (1.5 s runs) checked against numbers read back from its own
run folders, scipy's rotations, the robot's cable lengths, and headless Chromium (the plotly 3-D view renders,
its slider animates, and the page logs no console error)."""

from __future__ import annotations

import csv
import html
import json
import re
import shutil
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cdprlab import cli

OVERRIDES = {"simulation.duration": 1.5}
KEYS = [
    f"{case}-{ctrl}" for case in ("helix", "helix-disturbed", "cogiro", "helix-encoders") for ctrl in ("fosmc", "smc")
]
TIE = 0.01


@pytest.fixture(scope="session")
def spatial_report(tmp_path_factory) -> Path:
    from cdprlab.report.spatial import reproduce_spatial

    out = tmp_path_factory.mktemp("spatial") / "spatial"
    assert reproduce_spatial(out, dict(OVERRIDES), quick=True) == out
    return out


def _metrics(folder: Path) -> dict[str, float]:
    with open(folder / "metrics.csv") as fh:
        return {row["metric"]: float(row["value"]) for row in csv.DictReader(fh)}


def test_the_folder_holds_every_product(spatial_report):
    out = spatial_report
    for name in ("report.html", "comparison.csv", "comparison.md", "sensing.md", "conditions.json", "findings.json"):
        assert (out / name).is_file(), name
    for key in KEYS:
        for name in ("timeseries.csv", "timeseries.mat", "experiment.toml", "metrics.csv", "events.csv"):
            assert (out / "runs" / key / name).is_file(), (key, name)
    figures = {p.stem for p in (out / "figures").glob("*.png")}
    assert {k for k in KEYS if "encoders" not in k} | {"controller_comparison", "sensing_comparison"} <= figures
    from PIL import Image

    from cdprlab.report.animation import frame_indices

    for robot in ("ipanema3", "cogiro"):
        with Image.open(out / f"animation_{robot}.gif") as im:
            t = np.arange(0.0, OVERRIDES["simulation.duration"] + 5e-4, 1e-3)
            assert im.n_frames == len(frame_indices(t, 5.0, 1.0))
            first = np.asarray(im.convert("RGB"), dtype=int)
            im.seek(im.n_frames - 1)
            last = np.asarray(im.convert("RGB"), dtype=int)
            assert np.abs(first - last).sum() > 0  # the platform moved and the clock changed


def test_every_run_repeats_from_its_folder(spatial_report):
    from cdprlab.experiment import load_experiment
    from cdprlab.simulation import simulate

    for key in ("helix-smc", "cogiro-fosmc"):
        folder = spatial_report / "runs" / key
        exp = load_experiment(folder / "experiment.toml")
        assert exp.controller.alpha == (1.0 if key.endswith("smc") and "fosmc" not in key else 0.8)
        again = simulate(exp).metrics()
        saved = _metrics(folder)
        for name in ("rmse", "rmse_rotation", "chattering", "tension_min"):
            assert again[name] == pytest.approx(saved[name], rel=1e-12), (key, name)


def _category(fo: float, smc: float, lower_is_better: bool) -> str:
    """The test's own rule: about the same within 1 % of SMC's value, else better or worse for FO-SMC."""
    rel = (fo - smc) / abs(smc)
    if abs(rel) < TIE:
        return "same"
    return "better" if (fo < smc) == lower_is_better else "worse"


def test_the_words_follow_the_numbers_of_the_runs(spatial_report):
    """Every comparison sentence: its category recomputed from the runs' metrics.csv, its values in the text."""
    from cdprlab.report.spatial import CASES, COMPARED

    found = json.loads((spatial_report / "findings.json").read_text())
    assert len(found) == len(CASES) * len(COMPARED)
    page = html.unescape((spatial_report / "report.html").read_text())
    k = 0
    for case, _preset, label in CASES:
        fo = _metrics(spatial_report / "runs" / f"{case}-fosmc")
        smc = _metrics(spatial_report / "runs" / f"{case}-smc")
        for metric, _name, scale, _unit, lower in COMPARED:
            item = found[k]
            k += 1
            assert item["text"].startswith(label)
            assert item["category"] == _category(fo[metric], smc[metric], lower), item
            for value in (fo[metric] * scale, smc[metric] * scale):
                assert f"{value:#.4g}".rstrip(".") in item["text"], (value, item["text"])
            assert item["text"] in page
    for title in ("Where FO-SMC (α = 0.8) is better", "about the same", "Where FO-SMC (α = 0.8) is worse"):
        assert title in page


def test_compare_metric_words():
    from cdprlab.report.spatial import compare_metric

    args = ("FO-SMC", "SMC", "helix", "RMS position error", 1e3, "mm", True)
    cat, f = compare_metric(0.910e-3, 0.918e-3, *args)
    assert cat == "same"
    assert "0.9100 against 0.9180 mm" in f.text and "lower by 0.008000 mm, 0.87 %" in f.text
    cat, f = compare_metric(1.0e-3, 1.1e-3, *args)
    assert cat == "better" and "1.000 against 1.100 mm (0.1000 mm, 9.09 % lower)" in f.text
    cat, f = compare_metric(1.2e-3, 1.1e-3, *args)
    assert cat == "worse" and "higher" in f.text
    # a higher lowest tension is the better one
    cat, f = compare_metric(12.0, 10.0, "FO-SMC", "SMC", "helix", "lowest cable tension", 1.0, "N", False)
    assert cat == "better" and "higher" in f.text
    cat, f = compare_metric(5.0, 5.0, *args)
    assert cat == "same" and "identical" in f.text


def test_the_sensing_section_reads_the_runs(spatial_report):
    from cdprlab.sensing_comparison import COLUMNS

    text = (spatial_report / "sensing.md").read_text()
    lines = [ln for ln in text.splitlines() if ln.startswith("| FO-SMC") or ln.startswith("| SMC")]
    assert len(lines) == 4
    for line, key in zip(
        lines, ("helix-fosmc", "helix-encoders-fosmc", "helix-smc", "helix-encoders-smc"), strict=True
    ):
        m = _metrics(spatial_report / "runs" / key)
        cells = [c.strip() for c in line.strip("|").split("|")]
        for j, (name, _title, scale) in enumerate(COLUMNS):
            assert float(cells[2 + j]) == pytest.approx(m[name] * scale, rel=1e-3), (key, name)
        if "encoders" in key:
            assert m["estimation_rmse"] > 0.0  # encoders and FK: the controller sees an estimate
        else:
            assert m["estimation_rmse"] == 0.0  # true state, no noise


def test_the_encoder_preset_is_the_helix_on_encoders():
    """ipanema3-helix-encoders = ipanema3-helix + the [sensing] / [drives] overrides of cdprlab.sensing_comparison."""
    from cdprlab.experiment import load_experiment
    from cdprlab.sensing_comparison import encoder_overrides

    preset = load_experiment("ipanema3-helix-encoders").to_mapping()
    built = load_experiment("ipanema3-helix", encoder_overrides("ipanema3-helix-encoders")).to_mapping()
    preset.pop("name")
    built.pop("name")
    assert preset == built
    assert preset["sensing"]["type"] == "encoders" and preset["drives"]["bandwidth"] == 200.0


def test_pose_errors_against_scipy():
    from scipy.spatial.transform import Rotation

    from cdprlab.report.spatial_figures import pose_errors

    rng = np.random.default_rng(4)
    q = Rotation.random(50, random_state=rng)
    qd = Rotation.from_rotvec(rng.normal(scale=0.5, size=(50, 3))) * q
    X = np.column_stack([rng.normal(size=(50, 3)), np.roll(q.as_quat(), 1, axis=1)])  # scipy: (x, y, z, w)
    Xd = np.column_stack([rng.normal(size=(50, 3)), np.roll(qd.as_quat(), 1, axis=1)])
    e = pose_errors(SimpleNamespace(X=X, Xd=Xd))
    np.testing.assert_allclose(e[:, :3], Xd[:, :3] - X[:, :3], atol=1e-15)
    np.testing.assert_allclose(e[:, 3:], (qd * q.inv()).as_rotvec(), atol=1e-12)


def test_the_view_draws_the_cables_of_the_run():
    """Each slider frame's cables join the anchors to the platform points: their lengths are the robot's
    cable lengths at that sample, their colours the tensions."""
    from cdprlab.experiment import load_experiment
    from cdprlab.report.animation import frame_indices
    from cdprlab.report.spatial_view import view_figure
    from cdprlab.simulation import simulate

    result = simulate(load_experiment("cogiro-pick", {"simulation.duration": 0.6}))
    fig = view_figure(result, fps=5.0)
    idx = frame_indices(result.t, 5.0)
    assert len(fig.frames) == len(idx)
    robot = result.experiment.robot
    for frame, i in zip(fig.frames, idx, strict=True):
        cables = frame.data[0]
        xyz = np.column_stack([np.asarray(cables.x, float), np.asarray(cables.y, float), np.asarray(cables.z, float)])
        ends = xyz.reshape(-1, 3, 3)[:, :2]  # (cable, end, xyz); the third row is the gap
        np.testing.assert_allclose(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1), robot.cable_lengths(result.X[i]))
        np.testing.assert_allclose(np.asarray(cables.line.color, float)[::3], result.tension[i])
    slider = fig.layout.sliders[0]
    assert [s.label for s in slider.steps] == [f.name for f in fig.frames]


def _cli(args, capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["cdprlab", *args])
    try:
        cli.main()
        code = 0
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_reproduce_names_both_reports_and_refuses_bad_overrides(tmp_path, capsys, monkeypatch):
    code, out, _err = _cli(["reproduce", "--help"], capsys, monkeypatch)
    assert code == 0 and "paper" in out and "spatial" in out
    bad = tmp_path / "bad"
    for setting, key in (("controller.type=pid", "controller.type"), ("controller.alpha=1.0", "controller.alpha")):
        code, _out, err = _cli(["reproduce", "spatial", "--out", str(bad), "--set", setting], capsys, monkeypatch)
        assert code == 2 and err.count("\n") == 1 and key in err and "Traceback" not in err
        assert not bad.exists()


# ----------------------------------------------------------------- headless Chromium

PROBE = """<script>
window.__problems = [];
(function () {
  var error = console.error, warn = console.warn;
  console.error = function () { window.__problems.push("console.error: " + Array.from(arguments).join(" "));
                                error.apply(console, arguments); };
  console.warn = function () { window.__problems.push("console.warn: " + Array.from(arguments).join(" "));
                               warn.apply(console, arguments); };
  window.addEventListener("error", function (ev) { window.__problems.push("uncaught: " + ev.message); });
  window.addEventListener("unhandledrejection", function (ev) { window.__problems.push("rejection: " + ev.reason); });
})();
window.addEventListener("load", function () {
  var views = Array.from(document.querySelectorAll(".plotly-graph-div"));
  var report = function (animated) {
    var out = {problems: window.__problems, animated: animated, views: views.map(function (d) {
      return {id: d.id, canvases: d.querySelectorAll("canvas").length, traces: (d.data || []).length,
              frames: ((d._transitionData || {})._frames || []).length,
              sliders: d.querySelectorAll(".slider-container").length,
              slider: d.layout && d.layout.sliders ? d.layout.sliders[0].active : null};
    })};
    var pre = document.createElement("pre"); pre.id = "probe"; pre.textContent = JSON.stringify(out);
    document.body.appendChild(pre);
    if (window.__onlyView) {  // the screenshot test: the first view's section alone at the top of the page
      var keep = document.getElementById(views[0].id).closest("section");
      document.querySelectorAll("body > *").forEach(function (el) { if (el !== keep) el.style.display = "none"; });
    }
  };
  setTimeout(function () {
    Promise.all(views.map(function (d) {
      var frames = d._transitionData._frames;
      return Plotly.animate(d, [frames[frames.length - 1].name],
                            {mode: "immediate", frame: {duration: 0, redraw: true}, transition: {duration: 0}});
    })).then(function () { report(true); }, function (e) { window.__problems.push("animate: " + e); report(false); });
  }, 1000);
});
</script>"""
# no name resolves: the page must work offline
OFFLINE = ["--host-resolver-rules=MAP * ~NOTFOUND"]
# what the software WebGL of a headless browser itself logs (no page code involved)
BROWSER_NOISE = ("GL Driver Message", "Canvas2D: Multiple readback operations")


def _probed_page(report: Path, tmp_path: Path, only_view: bool = False) -> Path:
    page = tmp_path / "probed.html"
    text = report.read_text()
    flag = "<script>window.__onlyView = true;</script>" if only_view else ""
    page.write_text(text.replace("<head>", "<head>" + flag + PROBE, 1))
    return page


@pytest.mark.browser
def test_the_3d_view_renders_and_animates_in_chromium(spatial_report, tmp_path):
    from test_browser import CHROMIUM, _chromium

    if CHROMIUM is None or shutil.which(CHROMIUM) is None:
        pytest.skip("no chromium binary installed")
    page = _probed_page(spatial_report / "report.html", tmp_path)
    flags = [*OFFLINE, "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--virtual-time-budget=20000"]
    proc = _chromium([*flags, "--dump-dom", page.resolve().as_uri()], tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    console = [ln for ln in proc.stderr.splitlines() if "CONSOLE" in ln and not any(n in ln for n in BROWSER_NOISE)]
    assert not console, console
    start = proc.stdout.index('<pre id="probe">') + len('<pre id="probe">')
    probe = json.loads(html.unescape(proc.stdout[start : proc.stdout.index("</pre>", start)]))
    assert probe["problems"] == [] and probe["animated"] is True, probe
    assert [v["id"] for v in probe["views"]] == ["view-helix-disturbed", "view-cogiro"]
    for v in probe["views"]:
        assert v["canvases"] >= 1 and v["sliders"] == 1 and v["frames"] > 2 and v["traces"] >= 7, v
    # plotly.js is inlined: no script is loaded from elsewhere (and the browser above had no network)
    assert not re.search(r"<script[^>]*\bsrc=", spatial_report.joinpath("report.html").read_text())


@pytest.mark.browser
def test_the_3d_view_is_drawn(spatial_report, tmp_path):
    from PIL import Image
    from test_browser import CHROMIUM, _chromium

    if CHROMIUM is None:
        pytest.skip("no chromium binary installed")
    page = _probed_page(spatial_report / "report.html", tmp_path, only_view=True)
    shot = tmp_path / "view.png"
    flags = [*OFFLINE, "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--virtual-time-budget=20000"]
    proc = _chromium([*flags, "--window-size=1280,900", f"--screenshot={shot}", page.resolve().as_uri()], tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    with Image.open(shot) as im:
        rgb = np.asarray(im.convert("RGB")).astype(int)
    # the 3-D scene (left of the colour bar, below the legend) holds cables in the plasma scale's dark
    # blue (slack side, ~ (13, 8, 135)) and yellow (~ (240, 249, 33)): the WebGL canvas was drawn
    h, w = rgb.shape[:2]
    scene = rgb[int(0.45 * h) : int(0.95 * h), int(0.2 * w) : int(0.85 * w)]
    r, g, b = scene[..., 0], scene[..., 1], scene[..., 2]
    assert ((r < 80) & (g < 60) & (b > 100)).sum() > 100
    assert ((r > 200) & (g > 180) & (b < 120)).sum() > 100
