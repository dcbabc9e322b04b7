"""Pool and Dask runs of the same batch give the same results (real dask.distributed clusters)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest
from distributed import LocalCluster
from typer.testing import CliRunner

from batch_helpers import load_summary, results_without_time, write_job, write_jobs
from graspplan.batch import BatchError, Engine, run_batch
from graspplan.batch.plan import BATCH_KEY
from graspplan.cli.main import app
from graspplan.optimize import run_job
from graspplan.spec import load_job


@pytest.fixture(scope="module")
def cluster():
    with warnings.catch_warnings():  # the scheduler's health endpoint moves off a busy port 8787: fine
        warnings.filterwarnings("ignore", message="Port .* is already in use")
        running = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    with running:
        yield running


@pytest.fixture(scope="module")
def jobs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("jobs")
    write_jobs(folder, 4)
    write_job(folder / "sphere.yaml", radii=(1.0, 1.0, 1.0), quality="simplified_max_transfer", starts=3)
    return sorted(folder.glob("*.yaml"))


@pytest.mark.slow  # a Dask cluster / every example run and drawn: `pytest -m "not slow"` skips it
def test_pool_and_dask_give_the_same_results(tmp_path, jobs, cluster):
    one = run_batch(jobs, tmp_path / "one", Engine(workers=1))
    two = run_batch(jobs, tmp_path / "two", Engine(workers=2))
    dask = run_batch(jobs, tmp_path / "dask", Engine(scheduler=cluster.scheduler_address))
    for report in (one, two, dask):
        assert [row.status for row in report.rows] == ["done"] * len(jobs)
    reference = results_without_time(tmp_path / "one")
    assert len(reference) == len(jobs)
    assert results_without_time(tmp_path / "two") == reference
    assert results_without_time(tmp_path / "dask") == reference
    assert [r.best_quality for r in dask.rows] == [r.best_quality for r in one.rows]


def test_batch_result_is_the_single_job_result(tmp_path, jobs):
    """The batch adds only its own block: the rest is what ``run_job`` computes for the job alone."""
    run_batch(jobs[:1], tmp_path, Engine(workers=1))
    [document] = results_without_time(tmp_path).values()
    block = document.pop(BATCH_KEY)
    alone = run_job(load_job(jobs[0]), str(jobs[0]), jobs[0].parent).document
    alone["stats"].pop("seconds")
    from graspplan.result import clean

    assert document == clean(alone)
    assert block["kind"] == "optimize"
    assert block["best_quality"] == document["grasps"][0]["quality"]["value"]


@pytest.mark.slow  # a Dask cluster / every example run and drawn: `pytest -m "not slow"` skips it
def test_cli_runs_on_a_scheduler_address_and_on_a_local_dask_cluster(tmp_path, jobs, cluster):
    runner = CliRunner()
    folder = str(jobs[0].parent)
    first = runner.invoke(app, ["batch", folder, "-o", str(tmp_path / "address"), "--scheduler", cluster.scheduler_address])
    assert first.exit_code == 0, first.stderr
    assert f"dask scheduler {cluster.scheduler_address}" in first.stderr
    local = runner.invoke(app, ["batch", folder, "-o", str(tmp_path / "local"), "--dask-local", "--workers", "1"])
    assert local.exit_code == 0, local.stderr
    assert "local dask cluster, 1 workers" in local.stderr
    assert load_summary(tmp_path / "local")["engine"] == "local dask cluster, 1 workers"
    assert results_without_time(tmp_path / "local") == results_without_time(tmp_path / "address")


def test_unreachable_scheduler_is_a_batch_error(tmp_path, jobs):
    with pytest.raises(BatchError, match="cannot reach the Dask scheduler tcp://127.0.0.1:9"):
        run_batch(jobs, tmp_path, Engine(scheduler="tcp://127.0.0.1:9", connect_timeout=0.5))
    assert not (tmp_path / "summary.json").exists()


def test_servo_jobs_run_through_their_runner(tmp_path):
    """A ``servo:`` job goes to ``graspplan.servo.run_servo``: the batch writes its document."""
    import yaml

    from graspplan.servo import run_servo
    from graspplan.spec import parse_job

    root = Path(__file__).resolve().parent.parent
    data = yaml.safe_load((root / "configs" / "servo_two_fingers.yaml").read_text())
    data["servo"].update(time_step=0.01, record_every=5)
    data["servo"]["motion"]["duration"] = 0.5
    job = tmp_path / "servo.yaml"
    job.write_text(yaml.safe_dump(data, sort_keys=False))
    [row] = run_batch([job], tmp_path / "out", Engine(workers=1)).rows
    assert (row.kind, row.status, row.error) == ("servo", "done", "")
    document = json.loads((tmp_path / "out" / row.result).read_text())
    assert document.pop(BATCH_KEY)["kind"] == "servo"
    from graspplan.result import clean

    alone = clean(run_servo(parse_job(data, str(job)), str(job)).to_dict())
    assert document == alone
    assert row.best_quality == alone["final"]["g3"] and row.force_closure is None


def test_fixture_jobs_run_through_their_runner(tmp_path):
    """A ``fixture:`` job goes to ``graspplan.fixture.run.run_fixture_job``."""
    import yaml

    from fixture_helpers import block_job
    from graspplan.fixture.run import run_fixture_job
    from graspplan.result import clean
    from graspplan.spec import parse_job

    data = block_job(starts=2, max_iterations=20)
    job = tmp_path / "block.yaml"
    job.write_text(yaml.safe_dump(data, sort_keys=False))
    [row] = run_batch([job], tmp_path / "out", Engine(workers=1)).rows
    assert (row.kind, row.status, row.error) == ("fixture", "done", "")
    document = json.loads((tmp_path / "out" / row.result).read_text())
    assert document.pop(BATCH_KEY)["kind"] == "fixture"
    alone = clean(run_fixture_job(parse_job(data, str(job)), str(job), tmp_path).document)
    document["stats"].pop("seconds"), alone["stats"].pop("seconds")
    assert document == alone
    first = alone["grasps"][0]
    assert (row.best_quality, row.force_closure) == (first["quality"]["value"], first["force_closure"])
    assert {c["role"] for c in first["contacts"]} == {"locator", "clamp"}
