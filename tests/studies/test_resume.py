"""Nothing lost: a study killed with SIGKILL resumes to the table of an uninterrupted run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from studyutil import REPO, assert_same_rows, cli, read_rows

from cdprlab.studies import load_study, run_study


def bigger(data, tmp_path, samples=40, chunk_size=2):
    text = (data / "small-mc.toml").read_text()
    text = text.replace("samples = 6", f"samples = {samples}").replace("chunk_size = 3", f"chunk_size = {chunk_size}")
    path = tmp_path / "kill.toml"
    path.write_text(text)
    return path


def finished(chunks):
    return [p for p in chunks.glob("*.parquet") if not p.name.startswith(".")]


def test_sigkill_then_resume_equals_uninterrupted(data, tmp_path):
    study_file = bigger(data, tmp_path)
    out = tmp_path / "out"
    n_chunks = 40  # 40 samples x 2 controllers / 2 runs per chunk
    cmd = [sys.executable, "-m", "cdprlab.cli", "montecarlo", str(study_file), "--out", str(out), "--workers", "0"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    chunks = out / "chunks"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if chunks.is_dir() and len(finished(chunks)) >= 3:
            break
        time.sleep(0.005)
    assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in finished(chunks)}
    assert 3 <= len(before) < n_chunks, "the kill must land mid-study"
    assert not (out / "report").exists()

    again = cli("montecarlo", str(study_file), "--out", str(out), "--workers", "0")
    assert again.returncode == 0, again.stderr
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in finished(chunks)}
    assert len(after) == n_chunks
    # the chunks that finished before the kill were not run again
    assert all(after[name] == stamp for name, stamp in before.items())
    assert not list(chunks.glob(".tmp-*"))

    resumed = read_rows(out / "report" / "metrics.parquet")
    assert [r["run"] for r in resumed] == list(range(80))
    reference = tmp_path / "ref"
    run_study(load_study(study_file), reference)
    assert_same_rows(resumed, read_rows(reference / "report" / "metrics.parquet"))


def test_changed_study_is_refused_unless_fresh(data, tmp_path):
    study_file = bigger(data, tmp_path, samples=2, chunk_size=4)
    out = tmp_path / "out"
    first = run_study(load_study(study_file), out)
    rows = read_rows(first / "report" / "metrics.parquet")
    assert len(rows) == 4
    # the same study again: every chunk is on disk, nothing runs, same table
    run_study(load_study(study_file), out)
    assert_same_rows(rows, read_rows(out / "report" / "metrics.parquet"))

    study_file.write_text(study_file.read_text().replace("seed = 7", "seed = 8"))
    proc = cli("montecarlo", str(study_file), "--out", str(out), "--workers", "0")
    assert proc.returncode == 2 and "different study" in proc.stderr and "--fresh" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = cli("montecarlo", str(study_file), "--out", str(out), "--workers", "0", "--fresh")
    assert proc.returncode == 0, proc.stderr
    new = read_rows(out / "report" / "metrics.parquet")
    assert len(new) == 4 and [r["seed"] for r in new] != [r["seed"] for r in rows]

    # a folder that holds something else is never cleared
    other = tmp_path / "other"
    other.mkdir()
    (other / "precious.txt").write_text("keep")
    proc = cli("montecarlo", str(study_file), "--out", str(other), "--workers", "0", "--fresh")
    assert proc.returncode == 2 and (other / "precious.txt").read_text() == "keep"
