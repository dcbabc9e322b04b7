"""``graspplan report`` of a servo run: its page, its figures against the run's own series, its
place in a batch report, and the refusal of bad numbers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from graspplan.batch.summary import JobReport, summary_document
from graspplan.cli.main import app
from graspplan.errors import SpecError
from graspplan.plots.report_servo import servo_page, servo_series
from pictures_support import ROOT

runner = CliRunner()


@pytest.fixture(scope="module")
def servo_run(tmp_path_factory):
    """The two-finger servo example cut to 1 s of simulated time: its result file."""
    folder = tmp_path_factory.mktemp("servo")
    data = yaml.safe_load((ROOT / "configs" / "servo_two_fingers.yaml").read_text())
    data["servo"]["motion"]["duration"] = 1.0
    job = folder / "servo.yaml"
    job.write_text(yaml.safe_dump(data))
    out = folder / "servo.json"
    result = runner.invoke(app, ["servo", str(job), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_the_servo_page_draws_the_runs_own_series(servo_run, tmp_path):
    document = json.loads(servo_run.read_text())
    out = tmp_path / "servo.html"
    result = runner.invoke(app, ["report", str(servo_run), "-o", str(out)])
    assert result.exit_code == 0, result.output
    text = out.read_text()
    assert 'id="servo-view"' in text and 'id="servo-series"' in text and "servo-two-fingers" in text
    # the figures hold exactly the file's series (read back from the page's plotly JSON)
    series = document["series"]
    data = servo_series(document)
    assert np.array_equal(data["t"], series["t"]) and np.array_equal(data["g3"], series["g3"])
    assert np.array_equal(data["paths"][:, 1], series["contacts"][1]["point"])
    from graspplan.plots.report_servo import series_figure

    radius = document["job"]["object"]["sphere"]["radius"]
    figure = series_figure(data, 2.0 * radius, "mm")
    traces = {trace.name: trace for trace in figure.data}
    assert np.array_equal(traces["g3"].y, series["g3"]) and np.array_equal(traces["distance"].y, series["distance"])
    assert list(traces[f"optimum {2.0 * radius:.6g}"].y) == [2.0 * radius] * 2  # the paper's 2R
    # the distance series is the distance between the recorded contact points (another route)
    gap = np.linalg.norm(data["paths"][:, 0] - data["paths"][:, 1], axis=1)
    assert np.allclose(gap, series["distance"], rtol=1e-9)
    assert f"{2.0 * radius:.6g} (2R)" in text


@pytest.mark.tampered_documents
@pytest.mark.parametrize(
    "change, key",
    [
        (lambda d: d["series"]["g3"].__setitem__(3, math.nan), "series.g3"),
        (lambda d: d["series"]["g3"].pop(), "series.g3"),
        (lambda d: d["series"]["contacts"][0]["point"][2].__setitem__(0, "x"), "series.contacts[0].point"),
        (lambda d: d["series"]["t"].__setitem__(0, math.inf), "series.t"),
        (lambda d: d["final"]["contacts"].pop(), "final.contacts"),
    ],
)
def test_bad_numbers_in_a_servo_result_are_one_line_exit_2_and_no_page(servo_run, tmp_path, change, key):
    document = json.loads(servo_run.read_text())
    change(document)
    with pytest.raises(SpecError) as raised:
        servo_page(document, "bad.json")
    assert raised.value.key == key
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(document))  # NaN and Infinity as Python's json writes them
    out = tmp_path / "bad.html"
    result = runner.invoke(app, ["report", str(bad), "-o", str(out)])
    assert result.exit_code == 2 and key in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_a_batch_report_links_a_servo_job_to_its_page(servo_run, tmp_path):
    folder = tmp_path / "batch"
    folder.mkdir()
    (folder / "servo.json").write_text(servo_run.read_text())
    row = JobReport(file=str(servo_run.with_suffix(".yaml")), name="servo-two-fingers", kind="servo", status="done",
                    result="servo.json", best_quality=None, force_closure=None, seconds=1.0, error="", content_hash="sha256:0")
    (folder / "summary.json").write_text(json.dumps(summary_document([row], 1.0, "local", False)))
    out = tmp_path / "site" / "index.html"
    out.parent.mkdir()
    result = runner.invoke(app, ["report", str(folder), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert '<a href="index-servo.html">servo-two-fingers</a>' in out.read_text()
    page = (out.parent / "index-servo.html").read_text()
    assert 'id="servo-series"' in page and '<a href="index.html">' in page
