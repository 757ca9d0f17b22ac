"""Study files: validation before anything runs, and the sampled scenarios."""

from __future__ import annotations

import numpy as np
import pytest
from studyutil import cli

from cdprlab.errors import ConfigError
from cdprlab.studies import load_study, preset_names

HEAD = """
name = "t"
kind = "montecarlo"
base = "paper-case2"
samples = 4
seed = 1
"""
SET = """
[set]
"simulation.duration" = 1.0
"""


def write(tmp_path, text: str, top: str = ""):
    path = tmp_path / "study.toml"
    path.write_text(HEAD + top + SET + text)
    return path


def refused(tmp_path, text: str, top: str = "") -> ConfigError:
    path = write(tmp_path, text, top)
    with pytest.raises(ConfigError) as info:
        load_study(path)
    assert info.value.source == str(path)
    return info.value


def test_presets_load():
    assert {"paper-robustness", "paper-tune-alpha"} <= set(preset_names())
    mc = load_study("paper-robustness")
    assert mc.samples == 1000 and len(mc.controllers) == 2 and len(mc.plan()) == 2000
    tune = load_study("paper-tune-alpha")
    assert tune.kind == "tune" and {p.key for p in tune.parameters} == {
        "controller.alpha",
        "controller.Lambda",
        "controller.K",
    }


def test_unknown_parameter_name(tmp_path):
    err = refused(tmp_path, '[distributions]\n"uncertainty.mass_scal" = { dist = "uniform", low = 0.9, high = 1.1 }\n')
    assert "mass_scal" in err.key and "unknown" in err.problem
    err = refused(tmp_path, '[grid]\n"controler.alpha" = [0.5, 0.6]\n')
    assert "controler.alpha" in err.key


def test_normal_on_a_positive_key_needs_truncation(tmp_path):
    err = refused(tmp_path, '[distributions]\n"uncertainty.mass_scale" = { dist = "normal", mean = 1.0, std = 0.1 }\n')
    assert err.key == "distributions.uncertainty.mass_scale" and "must be positive" in err.problem
    study = load_study(
        write(
            tmp_path,
            '[distributions]\n"uncertainty.mass_scale" = '
            '{ dist = "normal", mean = 1.0, std = 0.1, low = 0.8, high = 1.2 }\n',
        )
    )
    values = [v["uncertainty.mass_scale"] for v, _ in study.scenarios(400)]
    assert min(values) >= 0.8 and max(values) <= 1.2


def test_uniform_reaching_zero_on_a_positive_key(tmp_path):
    err = refused(tmp_path, '[distributions]\n"uncertainty.mass_scale" = { dist = "uniform", low = 0.0, high = 1.2 }\n')
    assert "support is [0, 1.2]" in err.problem
    err = refused(tmp_path, '[distributions]\n"controller.alpha" = { dist = "uniform", low = 0.5, high = 1.1 }\n')
    assert "(0, 1]" in err.problem


def test_other_mistakes(tmp_path):
    assert "metric" in refused(tmp_path, "", 'metrics = ["rmse", "nope"]\n').problem
    assert (
        "also varies"
        in refused(
            tmp_path,
            '[grid]\n"uncertainty.mass_scale" = [1.0]\n'
            '[distributions]\n"uncertainty.mass_scale" = { dist = "uniform", low = 0.9, high = 1.1 }\n',
        ).problem
    )
    assert (
        "low and high"
        in refused(tmp_path, '[distributions]\n"uncertainty.mass_scale" = { dist = "uniform" }\n').problem
    )
    assert "Monte Carlo" in refused(tmp_path, "").problem
    # a value the library refuses at one end of the support
    err = refused(
        tmp_path,
        '[distributions]\n"uncertainty.anchor_error" = { dist = "uniform", low = 0.0, high = 9.0, shape = [4, 2] }\n',
    )
    assert err.key.startswith("uncertainty.anchor_error") or err.key.startswith("distributions")


def test_uniform_samples_have_the_uniform_moments(tmp_path):
    study = load_study(
        write(
            tmp_path,
            '[distributions]\n"disturbance.amplitude" = '
            '{ dist = "uniform", low = [1.0, 2.0, 0.0], high = [3.0, 2.5, 0.2] }\n',
        )
    )
    x = np.array([v["disturbance.amplitude"] for v, _ in study.scenarios(3000)])
    lo, hi = np.array([1.0, 2.0, 0.0]), np.array([3.0, 2.5, 0.2])
    assert np.all(x >= lo) and np.all(x <= hi)
    sd = (hi - lo) / np.sqrt(12)
    assert np.all(np.abs(x.mean(axis=0) - (lo + hi) / 2) < 5 * sd / np.sqrt(len(x)))
    assert np.allclose(x.std(axis=0), sd, rtol=0.08)
    # the axes are drawn independently
    assert abs(np.corrcoef(x[:, 0], x[:, 1])[0, 1]) < 5 / np.sqrt(len(x))


def test_every_controller_sees_the_same_scenarios(tmp_path):
    study = load_study(
        write(
            tmp_path,
            '[distributions]\n"uncertainty.mass_scale" = { dist = "uniform", low = 0.8, high = 1.2 }\n'
            '[[controllers]]\nname = "a"\n"controller.alpha" = 1.0\n'
            '[[controllers]]\nname = "b"\n"controller.alpha" = 0.7\n',
        )
    )
    plan = study.plan()
    assert len(plan) == 8 and [p.run for p in plan] == list(range(8))
    for a, b in zip(plan[::2], plan[1::2], strict=True):
        assert (a.controller, b.controller) == ("a", "b")
        assert a.sample == b.sample and a.seed == b.seed and a.labels == b.labels
    assert len({p.seed for p in plan}) == 4


def test_cli_bad_inputs_exit_2(tmp_path, data):
    path = write(tmp_path, '[distributions]\n"uncertainty.mass_scale" = { dist = "normal", mean = 1.0, std = 0.1 }\n')
    proc = cli("montecarlo", str(path), "--out", str(tmp_path / "out"), "--workers", "0")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "uncertainty.mass_scale" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    proc = cli("montecarlo", str(data / "small-mc.toml"), "--out", str(tmp_path / "o2"),
               "--scheduler", "tcp://127.0.0.1:9", "--timeout", "1")  # fmt: skip
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "cannot reach the Dask scheduler" in proc.stderr
    proc = cli("tune", str(data / "small-mc.toml"), "--out", str(tmp_path / "o3"), "--workers", "0")
    assert proc.returncode == 2 and "cdprlab montecarlo" in proc.stderr


def test_gains_and_seeds_in_studies(tmp_path):
    err = refused(tmp_path, '[distributions]\n"controller.K" = { dist = "normal", mean = 4.0, std = 3.0 }\n')
    assert err.key == "distributions.controller.K" and "must be positive" in err.problem
    err = refused(tmp_path, '[distributions]\n"controller.Lambda" = { dist = "uniform", low = -1.0, high = 5.0 }\n')
    assert "controller.Lambda" in err.key
    # a run's seed comes from the study's seed: setting it per run would be silently overwritten
    for table in ('[grid]\n"simulation.seed" = [1, 2]\n', '[[controllers]]\nname = "a"\n"simulation.seed" = 3\n'):
        err = refused(tmp_path, table)
        assert err.key.endswith("simulation.seed") and "top-level seed" in err.problem, err


def test_a_folder_left_by_a_kill_at_creation_is_reused(tmp_path):
    """A kill between making the folder and writing its marker leaves only an empty chunks/."""
    from cdprlab.studies.store import ChunkStore

    study = load_study(
        write(tmp_path, '[distributions]\n"uncertainty.mass_scale" = { dist = "uniform", low = 0.9, high = 1.1 }\n')
    )
    out = tmp_path / "out"
    (out / "chunks").mkdir(parents=True)
    (out / ".study.json.tmp-123").write_text("{")
    store = ChunkStore.open(out, study)
    assert (out / "study.json").is_file() and store.done() == set()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="holds no study"):
        ChunkStore.open(other, study)


def test_a_folder_computed_by_other_code_is_not_resumed(tmp_path):
    """The chunks of a resumed study must come from one version of the code."""
    import json

    from cdprlab.studies.store import ChunkStore, code_fingerprint

    study = load_study(
        write(tmp_path, '[distributions]\n"uncertainty.mass_scale" = { dist = "uniform", low = 0.9, high = 1.1 }\n')
    )
    out = tmp_path / "out"
    ChunkStore.open(out, study)
    marker = out / "study.json"
    assert json.loads(marker.read_text())["code"] == code_fingerprint()
    ChunkStore.open(out, study)  # same study, same code: resumed
    stored = json.loads(marker.read_text())
    stored["code"] = "0" * 64  # as if another version of cdprlab had computed the chunks
    marker.write_text(json.dumps(stored))
    with pytest.raises(ConfigError, match="computed by other code"):
        ChunkStore.open(out, study)
    ChunkStore.open(out, study, fresh=True)  # --fresh recomputes
    assert json.loads(marker.read_text())["code"] == code_fingerprint()
