"""Output folders: a user's folder is never replaced, one writer at a time, Ctrl-C and a full disk leave
a consistent, resumable folder."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from studyutil import REPO, assert_same_rows, cli, read_rows

from cdprlab.io import LOCK_SUFFIX, MARKER
from cdprlab.studies import load_study, run_study

HOLD = """
import sys, time
from cdprlab import io
io.COMMAND = "cdprlab holder-test"
with io.output_folder(sys.argv[1], "holder-test", resume=True):
    print("holding", flush=True)
    sys.stdin.readline()
"""


def bigger(data, tmp_path, samples=40, chunk_size=2):
    text = (data / "small-mc.toml").read_text()
    text = text.replace("samples = 6", f"samples = {samples}").replace("chunk_size = 3", f"chunk_size = {chunk_size}")
    path = tmp_path / "big.toml"
    path.write_text(text)
    return path


def finished(chunks: Path) -> list[Path]:
    return [p for p in chunks.glob("*.parquet") if not p.name.startswith(".")] if chunks.is_dir() else []


def leftovers(where: Path) -> list[str]:
    return sorted(p.name for p in where.rglob("*") if ".tmp-" in p.name or ".old-" in p.name)


def test_a_users_folder_is_never_replaced(tmp_path):
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "draft.tex").write_text("chapter 1")
    for args in (["run", "paper-hold"], ["run", "paper-hold", "--force"], ["reproduce", "paper", "--quick"],
                 ["reproduce", "paper", "--quick", "--force"]):  # fmt: skip
        proc = cli(*args, "--out", str(mine), "--set", "simulation.duration=0.1")
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.count("\n") == 1 and str(mine) in proc.stderr and MARKER in proc.stderr
        assert sorted(p.name for p in mine.iterdir()) == ["draft.tex"]
        assert (mine / "draft.tex").read_text() == "chapter 1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_an_earlier_output_is_replaced_only_with_force(tmp_path):
    out = tmp_path / "run"
    first = cli("run", "paper-hold", "--out", str(out), "--set", "simulation.duration=0.1")
    assert first.returncode == 0, first.stderr
    marker = json.loads((out / MARKER).read_text())
    assert marker["tool"] == "cdprlab" and marker["command"].startswith("cdprlab run paper-hold")
    again = cli("run", "paper-hold", "--out", str(out), "--set", "simulation.duration=0.2")
    assert again.returncode == 2 and "--force" in again.stderr and again.stderr.count("\n") == 1
    assert "duration = 0.1" in (out / "experiment.toml").read_text()
    forced = cli("run", "paper-hold", "--out", str(out), "--set", "simulation.duration=0.2", "--force")
    assert forced.returncode == 0, forced.stderr
    assert "duration = 0.2" in (out / "experiment.toml").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no lock file, no temporary folder left


def test_second_writer_is_refused_naming_the_holder(data, tmp_path):
    """Two real processes: one holds the folder, every command that writes it is refused."""
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], cwd=REPO, stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "holding"
        for args in (
            ["run", "paper-hold", "--set", "simulation.duration=0.1"],
            ["reproduce", "paper", "--quick"],
            ["montecarlo", str(data / "small-mc.toml"), "--workers", "0"],
            ["sweep", str(data / "small-sweep.toml"), "--workers", "0"],
            ["tune", str(data / "small-tune.toml"), "--workers", "0"],
        ):
            proc = cli(*args, "--out", str(out))
            assert proc.returncode == 2, (args, proc.stderr)
            assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
            assert f"pid {holder.pid}" in proc.stderr and "cdprlab holder-test" in proc.stderr, proc.stderr
        assert not out.exists()
    finally:
        holder.communicate("\n", timeout=30)
    assert holder.returncode == 0
    assert not (tmp_path / f".out{LOCK_SUFFIX}").exists()  # released and removed
    proc = cli("run", "paper-hold", "--set", "simulation.duration=0.1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr


def test_run_into_a_running_study_is_refused_and_the_study_completes(data, tmp_path):
    study_file = bigger(data, tmp_path, samples=20, chunk_size=2)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cdprlab.cli", "montecarlo", str(study_file), "--out", str(out), "--workers", "0"]
    study = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and study.poll() is None and not finished(out / "chunks"):
        time.sleep(0.01)
    assert study.poll() is None, "the study must still run"
    intruders = [cli("run", "paper-hold", "--out", str(out), "--force"), cli(*cmd[3:])]
    _, err = study.communicate(timeout=300)
    assert study.returncode == 0, err
    for proc in intruders:
        assert proc.returncode == 2 and f"pid {study.pid}" in proc.stderr, proc.stderr
    rows = read_rows(out / "report" / "metrics.parquet")
    assert [r["run"] for r in rows] == list(range(40))


def _interrupt_when(proc: subprocess.Popen, ready, timeout: float = 120, signum: int = signal.SIGINT) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None and not ready():
        time.sleep(0.005)
    assert proc.poll() is None, proc.communicate()[1]
    proc.send_signal(signum)


def test_ctrl_c_exits_130_clean_and_resumable(data, tmp_path):
    study_file = bigger(data, tmp_path)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cdprlab.cli", "montecarlo", str(study_file), "--out", str(out), "--workers", "0"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _interrupt_when(proc, lambda: len(finished(out / "chunks")) >= 3)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err, err
    before = {p.name for p in finished(out / "chunks")}
    assert 3 <= len(before) < 40
    assert leftovers(tmp_path) == [] and not (tmp_path / f".out{LOCK_SUFFIX}").exists()
    again = cli(*cmd[3:])
    assert again.returncode == 0, again.stderr
    reference = tmp_path / "ref"
    run_study(load_study(study_file), reference)
    assert_same_rows(read_rows(out / "report" / "metrics.parquet"), read_rows(reference / "report" / "metrics.parquet"))


def test_ctrl_c_on_the_embedded_dask_cluster_is_one_line(data, tmp_path):
    """As a terminal does: SIGINT to the whole process group (the workers ignore it, the command acts)."""
    study_file = bigger(data, tmp_path)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cdprlab.cli", "montecarlo", str(study_file), "--out", str(out), "--workers", "2"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and proc.poll() is None and len(finished(out / "chunks")) < 3:
        time.sleep(0.01)
    assert proc.poll() is None, proc.communicate()[1]
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and "interrupted" in err, err
    assert leftovers(tmp_path) == [] and not (tmp_path / f".out{LOCK_SUFFIX}").exists()
    assert len(finished(out / "chunks")) < 40


def test_ctrl_c_during_reproduce_leaves_no_temporary_folder(tmp_path):
    out = tmp_path / "paper"
    cmd = [sys.executable, "-m", "cdprlab.cli", "reproduce", "paper", "--quick", "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _interrupt_when(proc, lambda: any(tmp_path.glob(".paper.tmp-*/runs/*/summary.json")))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_sigterm_during_reproduce_cleans_up_like_ctrl_c(tmp_path):
    out = tmp_path / "paper"
    cmd = [sys.executable, "-m", "cdprlab.cli", "reproduce", "paper", "--quick", "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _interrupt_when(proc, lambda: any(tmp_path.glob(".paper.tmp-*/runs/*/summary.json")), signum=signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.count("\n") == 1 and "terminated (SIGTERM)" in err and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_sigterm_during_a_study_leaves_it_resumable(data, tmp_path):
    study_file = bigger(data, tmp_path)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cdprlab.cli", "montecarlo", str(study_file), "--out", str(out), "--workers", "0"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _interrupt_when(proc, lambda: len(finished(out / "chunks")) >= 2, signum=signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM and "terminated" in err, err
    assert leftovers(tmp_path) == [] and not (tmp_path / f".out{LOCK_SUFFIX}").exists()
    assert 2 <= len(finished(out / "chunks")) < 40
    again = cli(*cmd[3:])
    assert again.returncode == 0, again.stderr
    runs = [r["run"] for r in read_rows(out / "report" / "metrics.parquet")]
    assert runs == list(range(2 * 40))  # every sample once under each of the study's two controllers


def test_leftovers_of_a_kill_are_removed_by_the_next_run(tmp_path):
    out = tmp_path / "run"
    for name in (".run.tmp-abc123", ".run.old-999"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "timeseries.csv").write_text("partial")
    (tmp_path / ".other.tmp-keep").mkdir()  # another folder's: not ours to remove
    proc = cli("run", "paper-hold", "--out", str(out), "--set", "simulation.duration=0.1")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.tmp-keep", "run"]
    # a study's report temporary folder inside its output
    study = tmp_path / "study"
    first = cli("montecarlo", str(REPO / "tests/studies/data/small-mc.toml"), "--out", str(study), "--workers", "0")
    assert first.returncode == 0, first.stderr
    (study / ".report.tmp-xyz").mkdir()
    (study / "chunks" / ".tmp-runs-00000-1.parquet").write_text("partial")
    again = cli("montecarlo", str(REPO / "tests/studies/data/small-mc.toml"), "--out", str(study), "--workers", "0")
    assert again.returncode == 0, again.stderr
    assert leftovers(study) == []


def _mount_tmpfs(where: Path, size: str) -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    where.mkdir()
    ok = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True)
    return ok.returncode == 0


@pytest.fixture
def small_disk(tmp_path):
    where = tmp_path / "disk"
    if not _mount_tmpfs(where, "3m"):
        pytest.skip("cannot mount a tmpfs here (needs root and permission)")
    yield where
    subprocess.run(["umount", str(where)], check=False)


def test_disk_full_is_one_line_and_leaves_a_resumable_study(data, small_disk, tmp_path):
    # 3 MiB disk; a run whose time series does not fit: one line, nothing left on the disk
    ballast = small_disk / "ballast"
    ballast.write_bytes(b"\0" * 2_800_000)
    proc = cli("run", "paper-case2", "--out", str(small_disk / "run"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "no space left" in proc.stderr and "Traceback" not in proc.stderr
    assert [p.name for p in small_disk.iterdir()] == ["ballast"]
    # a study that fills the disk part-way (40 chunks need ~0.5 MiB): one line, whole chunks, resumable
    ballast.write_bytes(b"\0" * 2_900_000)
    study_file = bigger(data, tmp_path, samples=40, chunk_size=2)
    out = small_disk / "study"
    proc = cli("montecarlo", str(study_file), "--out", str(out), "--workers", "0")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "no space left" in proc.stderr and "Traceback" not in proc.stderr
    assert leftovers(small_disk) == []
    assert 0 < len(finished(out / "chunks")) < 40
    ballast.unlink()
    again = cli("montecarlo", str(study_file), "--out", str(out), "--workers", "0")
    assert again.returncode == 0, again.stderr
    reference = tmp_path / "ref"
    run_study(load_study(study_file), reference)
    assert_same_rows(read_rows(out / "report" / "metrics.parquet"), read_rows(reference / "report" / "metrics.parquet"))


@pytest.fixture
def read_only_disk(tmp_path):
    where = tmp_path / "ro"
    if not _mount_tmpfs(where, "1m"):
        pytest.skip("cannot mount a tmpfs here (needs root and permission)")
    subprocess.run(["mount", "-o", "remount,ro", str(where)], check=True)
    yield where
    subprocess.run(["umount", str(where)], check=False)


def test_read_only_file_system_is_one_line(data, read_only_disk):
    for args in (["run", "paper-hold"], ["montecarlo", str(data / "small-mc.toml"), "--workers", "0"]):
        proc = cli(*args, "--out", str(read_only_disk / "out"))
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
        assert "Read-only file system" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere: no permission to refuse")
def test_folder_without_write_permission_is_one_line(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    proc = cli("run", "paper-hold", "--out", str(locked / "out"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Permission denied" in proc.stderr, proc.stderr


def test_a_run_that_diverges_exits_3_with_its_results(tmp_path):
    out = tmp_path / "run"
    proc = cli("run", "paper-case2", "--out", str(out), "--set", "disturbance.amplitude=[1e308, 1e308, 1e308]")
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.count("\n") == 1 and "diverged" in proc.stderr and "Traceback" not in proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "diverged"
