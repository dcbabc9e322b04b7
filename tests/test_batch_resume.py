"""Resume: unchanged jobs are skipped, changed ones run again; a killed batch loses nothing on rerun."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import graspplan.batch.plan
from batch_helpers import job_data, load_summary, statuses, write_job, write_jobs
from graspplan.batch import Engine, run_batch
from graspplan.batch.plan import content_hash, plan_jobs


def _mtimes(outdir: Path) -> dict:
    return {p.name: p.stat().st_mtime_ns for p in outdir.glob("job-*.json")}


def test_rerun_skips_unchanged_jobs_and_runs_changed_ones(tmp_path):
    files = write_jobs(tmp_path / "jobs", 3)
    out = tmp_path / "out"
    events = []
    first = run_batch(files, out, Engine(workers=2), progress=events.append)
    assert [r.status for r in first.rows] == ["done"] * 3
    assert [(e.finished, e.failed, e.total, e.skipped) for e in events] == [(i, 0, 3, 0) for i in range(4)]
    assert events[0].last is None and {e.last.name for e in events[1:]} == {"job-00", "job-01", "job-02"}
    before = _mtimes(out)

    again = run_batch(files, out, Engine(workers=2))
    assert [r.status for r in again.rows] == ["skipped"] * 3
    assert _mtimes(out) == before
    assert [r.best_quality for r in again.rows] == [r.best_quality for r in first.rows]

    write_job(files[1], name="job-01", seed=7)  # an edited job
    events.clear()
    edited = run_batch(files, out, Engine(workers=2), progress=events.append)
    assert [(e.finished, e.total, e.skipped) for e in events] == [(0, 1, 2), (1, 1, 2)]
    assert [r.status for r in edited.rows] == ["skipped", "done", "skipped"]
    after = _mtimes(out)
    assert after["job-00.json"] == before["job-00.json"] and after["job-02.json"] == before["job-02.json"]
    assert after["job-01.json"] != before["job-01.json"]
    assert json.loads((out / "job-01.json").read_text())["job"]["search"]["seed"] == 7

    forced = run_batch(files, out, Engine(workers=2), force=True)
    assert [r.status for r in forced.rows] == ["done"] * 3


def test_content_hash_covers_referenced_files_and_version(tmp_path, monkeypatch):
    mesh = tmp_path / "meshes" / "part.stl"
    mesh.parent.mkdir()
    mesh.write_bytes(b"solid part\nendsolid part\n")
    data = job_data()
    data["object"] = {"mesh": {"path": "meshes/part.stl"}}
    job = tmp_path / "part.yaml"
    job.write_text(json.dumps(data))  # JSON is YAML
    [entry] = plan_jobs([job], tmp_path / "out")
    assert entry.content_hash == content_hash(job, data)

    os.utime(mesh, (0, 0))  # touching a file without changing it changes nothing
    assert content_hash(job, data) == entry.content_hash
    mesh.write_bytes(b"solid part\n  facet\nendsolid part\n")  # an edited mesh
    edited = content_hash(job, data)
    assert edited != entry.content_hash
    mesh.unlink()  # a missing file differs from every content, the empty one included
    missing = content_hash(job, data)
    mesh.write_bytes(b"")
    assert len({edited, missing, content_hash(job, data)}) == 3
    mesh.write_bytes(b"solid part\n  facet\nendsolid part\n")
    assert content_hash(job, data) == edited
    monkeypatch.setattr(graspplan.batch.plan, "__version__", "99.0")
    assert content_hash(job, data) != edited  # another graspplan version runs every job again


def test_job_referencing_files_elsewhere_in_the_tree(tmp_path):
    """Every key named ``path`` counts, at any depth and inside lists."""
    from graspplan.batch.plan import referenced_paths

    data = {"object": {"mesh": {"path": "a.stl"}}, "fixture": {"parts": [{"path": "b.stl"}, {"name": "x"}]}, "path": 3}
    assert list(referenced_paths(data)) == [("object.mesh.path", "a.stl"), ("fixture.parts[0].path", "b.stl")]


def _children(pid: int) -> list[int]:
    children = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                children.append(int(entry.name))
    return children


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _slow_jobs(folder: Path, count: int) -> list[Path]:
    return write_jobs(folder, count, starts=4, iterations=100)


@pytest.mark.slow  # a Dask cluster / every example run and drawn: `pytest -m "not slow"` skips it
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from /proc")
def test_killed_batch_resumes_without_losing_or_repeating_work(tmp_path):
    files = _slow_jobs(tmp_path / "jobs", 5)
    out = tmp_path / "out"
    command = [str(Path(sys.executable).parent / "graspplan"), "batch", str(tmp_path / "jobs"), "-o", str(out), "--workers", "1"]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(out.glob("job-*.json")):
        assert process.poll() is None, process.stderr.read().decode()
        time.sleep(0.01)
    workers = _children(process.pid)
    assert workers, "the pool's worker processes are children of the batch process"
    os.kill(process.pid, signal.SIGKILL)  # the batch process only: its pool workers must follow
    process.wait()
    process.stderr.close()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(pid) for pid in workers):
        time.sleep(0.05)
    orphans = [pid for pid in workers if _alive(pid)]
    if orphans:
        os.killpg(process.pid, signal.SIGKILL)
    assert not orphans, "pool workers outlived the killed batch"

    kept = _mtimes(out)
    assert 1 <= len(kept) < len(files), "kill the batch while it is still running (make the jobs slower)"
    for name in kept:  # every result that is there is whole
        assert json.loads((out / name).read_text())["batch"]["content_hash"].startswith("sha256:")
    assert not (out / "summary.json").exists()

    rerun = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    status = statuses(out)
    assert sorted(status.values()).count("skipped") == len(kept)
    assert {name for name, s in status.items() if s == "skipped"} == {n[: -len(".json")] for n in kept}
    assert all(s in ("done", "skipped") for s in status.values())
    assert _mtimes(out) | kept == _mtimes(out)  # nothing finished before the kill was written again
    assert len(_mtimes(out)) == len(files)
    assert not list(out.glob(".*.tmp"))
    assert load_summary(out)["totals"] == {"jobs": 5, "done": 5 - len(kept), "skipped": len(kept), "failed": 0, "interrupted": 0}


def _as_from_a_terminal() -> None:
    """The child's Ctrl-C as a shell gives it: SIGINT neither blocked nor ignored. A child inherits
    both from its parent, here a test worker. Where the test command runs in the background of a
    non-interactive shell, bash starts it with SIGINT ignored, Python then leaves it ignored, and
    every process below inherits that: the batch ran all six jobs with Ctrl-C sent, as if it never
    arrived (the cause of CI's earlier failures here;
    :func:`test_a_child_of_a_background_test_run_ignores_ctrl_c_until_it_is_restored`)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_a_child_of_a_background_test_run_ignores_ctrl_c_until_it_is_restored():
    """Why the Ctrl-C test restores SIGINT in its child: a command run with ``&`` by a
    non-interactive bash starts with SIGINT ignored, a Python started so keeps it ignored (no
    KeyboardInterrupt), and its children inherit that; ``_as_from_a_terminal`` gives the child
    Python's usual handler back."""
    report = "import signal; print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)"
    script = f"{sys.executable} -c '{report}' & wait"
    ignored = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=30)
    assert ignored.stdout.strip() == "True", ignored.stderr

    def ignoring_then_restored() -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # what the background start leaves
        _as_from_a_terminal()

    child = subprocess.run([sys.executable, "-c", report], capture_output=True, text=True, timeout=30, preexec_fn=ignoring_then_restored)
    assert child.stdout.strip() == "False", child.stderr


def _signal_state(pid: int) -> str:
    """The blocked and ignored signal masks of a process (Linux), for a failure's message."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return "unknown"
    return ", ".join(line.replace("\t", " ") for line in lines if line.startswith(("SigBlk", "SigIgn")))


def test_ctrl_c_keeps_finished_results_and_leaves_no_partial_file(tmp_path):
    # two quick jobs, whose results say that the batch is under way, then four slow ones that
    # are still running when Ctrl-C comes (with six equal jobs, a loaded CI machine ran all six
    # before the test process got round to sending it: the batch ended 0, not interrupted)
    folder = tmp_path / "jobs"
    files = [write_job(folder / f"job{index:02d}.yaml", name=f"job-{index:02d}", seed=index) for index in range(2)]
    files += [write_job(folder / f"job{index:02d}.yaml", name=f"job-{index:02d}", seed=index, starts=8, iterations=100) for index in range(2, 6)]
    out = tmp_path / "out"
    command = [str(Path(sys.executable).parent / "graspplan"), "batch", str(tmp_path / "jobs"), "-o", str(out), "--workers", "2"]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=_as_from_a_terminal)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(out.glob("job-*.json")):
        assert process.poll() is None, process.stderr.read()
        time.sleep(0.01)
    signals = _signal_state(process.pid)
    os.killpg(process.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole process group
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130, f"{stderr} (the batch's signal state before Ctrl-C: {signals})"
    assert "interrupted" in stderr
    summary = load_summary(out)
    assert summary["interrupted"] is True
    kept = _mtimes(out)
    finished = {row["name"] for row in summary["jobs"] if row["status"] == "done"}
    assert finished == {name[: -len(".json")] for name in kept} and 1 <= len(finished) < len(files)
    assert {row["status"] for row in summary["jobs"]} <= {"done", "interrupted"}
    assert not list(out.glob(".*.tmp"))
    rerun = run_batch(files, out, Engine(workers=2))
    assert {r.name for r in rerun.rows if r.status == "skipped"} == finished
    assert _mtimes(out) | kept == _mtimes(out)


def test_ctrl_c_between_writing_a_result_and_recording_it_counts_the_job_done(tmp_path, monkeypatch):
    """Ctrl-C can land after a job's result is written whole and before the batch records it
    (seen once in CI): the summary must still list that job as done, since its file is there."""
    from graspplan.batch import run as run_module

    files = write_jobs(tmp_path / "jobs", 3)
    out = tmp_path / "out"
    real = run_module._finish

    def finish_then_interrupt(entry, result):
        real(entry, result)  # the result is on disk
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "_finish", finish_then_interrupt)
    report = run_batch(files, out, Engine(workers=1))
    assert report.interrupted
    done = {row.name for row in report.rows if row.status == "done"}
    written = {name[: -len(".json")] for name in _mtimes(out)}
    assert len(done) == 1 and done == written
    assert {row["name"] for row in load_summary(out)["jobs"] if row["status"] == "done"} == written


def test_ctrl_c_while_the_pool_hands_over_a_result_interrupts_the_batch(tmp_path, monkeypatch):
    """Ctrl-C can land in the batch process while it takes a finished job's result from the pool:
    the batch is interrupted, and the job is not recorded as a failure of its worker (the pool
    path caught every exception there as one, the Dask path re-raised Ctrl-C first)."""
    from concurrent.futures import Future

    files = write_jobs(tmp_path / "jobs", 3)
    out = tmp_path / "out"
    real = Future.result
    calls = []

    def interrupted_once(self, timeout=None):
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return real(self, timeout)

    monkeypatch.setattr(Future, "result", interrupted_once)
    report = run_batch(files, out, Engine(workers=2))
    assert calls and report.interrupted
    assert not [row for row in report.rows if row.status == "failed"]
    assert load_summary(out)["interrupted"] is True
