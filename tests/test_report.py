"""``graspplan report``: self-contained HTML pages of a result and of a batch (the figures are
checked as plotly objects here; tests/test_report_browser.py loads a page in a real browser)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from graspplan.cli.main import app
from pictures_support import ROOT, example_configs, load, small_copy

runner = CliRunner()


@pytest.fixture(scope="module")
def example5(tmp_path_factory):
    """Example 5 optimised small (2 starts, histories kept): its result file."""
    folder = tmp_path_factory.mktemp("example5")
    config = next(c for c in example_configs() if c.name == "example5_symmetric.yaml")
    job = small_copy(config, folder, starts=2, iterations=10)
    out = folder / "example5.json"
    result = runner.invoke(app, ["optimize", str(job), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def gripper_record(document: dict) -> dict:
    """The document's first grasp with a hand-built ``gripper.geometry`` (two boxes)."""
    palm = np.eye(4)
    palm[:3, 3] = [0.0, 0.0, 160.0]
    finger = np.eye(4)
    finger[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    finger[:3, 3] = [120.0, 0.0, 40.0]
    record = json.loads(json.dumps(document["grasps"][0]))
    record["gripper"] = {"geometry": [
        {"name": "palm", "box": {"extents": [80.0, 40.0, 20.0], "transform": palm.tolist()}},
        {"name": "finger_1", "box": {"extents": [10.0, 20.0, 60.0], "transform": finger.tolist()}},
    ]}
    return record


def test_the_result_page_is_self_contained_and_lists_every_grasp(example5, tmp_path):
    page = tmp_path / "report.html"
    result = runner.invoke(app, ["report", str(example5), "-o", str(page)])
    assert result.exit_code == 0, result.output
    assert f"wrote {page}" in result.stderr
    text = page.read_text()
    document = load(example5)
    # offline: plotly.js is in the page, and outside it nothing names another address
    from plotly.offline import get_plotlyjs

    assert get_plotlyjs() in text
    rest = text.replace(get_plotlyjs(), "")
    assert not re.search(r"<script[^>]+src=", text) and not re.search(r"https?://", rest)
    for grasp in document["grasps"]:
        assert f'id="grasp-{grasp["rank"]}"' in text and f'id="grasp-{grasp["rank"]}-view"' in text
        value = grasp["quality"]["value"]
        assert f"{value:.6g}" in text
    # every certificate re-checked by verify, and said so
    assert text.count("force closure: verified") >= len(document["grasps"])
    assert 'id="flows"' in text
    for name in document["grasps"][0]["metrics"]:
        assert f"<th>{name}</th>" in text


def test_the_grasp_figure_draws_object_contacts_inward_forces_cones_and_paths(example5):
    from graspplan.plots.canvas import css_colour, finger_colour
    from graspplan.plots.report_figures import grasp_figure
    from graspplan.plots.traces import surface_of_result, traces_from_document

    document = load(example5)
    job, surface, _ = surface_of_result(document, str(example5))
    data = traces_from_document(document, str(example5))
    trace = next(t for t in data.traces if t.rank == 1)
    path = np.concatenate([p.points for p in trace.phases if p.points is not None])
    record = document["grasps"][0]
    figure = grasp_figure(surface, record, path, job.contacts.model, job.contacts.mu, "mm")
    names = [t.name for t in figure.data]
    assert names[0] == "object" and figure.data[0].type == "mesh3d"
    assert figure.data[0].flatshading is False  # smooth shading
    assert figure.layout.scene.xaxis.title.text == "x (mm)" and figure.layout.scene.aspectmode == "data"
    for i, contact in enumerate(record["contacts"]):
        colour = css_colour(finger_colour(i))
        marker = next(t for t in figure.data if t.name == f"finger {i + 1}")
        assert marker.marker.color == colour
        np.testing.assert_allclose([marker.x[0], marker.y[0], marker.z[0]], contact["point"])
        # the force: a shaft from outside to the contact and a head whose tip is the contact,
        # opening outward, so it points along the inward normal
        shaft = next(t for t in figure.data if t.type == "scatter3d" and t.name == f"finger {i + 1}: force, into the object")
        start = np.array([shaft.x[0], shaft.y[0], shaft.z[0]])
        end = np.array([shaft.x[1], shaft.y[1], shaft.z[1]])
        inward = (end - start) / np.linalg.norm(end - start)
        np.testing.assert_allclose(inward, -np.asarray(contact["normal"]), atol=1e-9)
        head = next(t for t in figure.data if t.type == "mesh3d" and t.name == f"finger {i + 1}: force, into the object")
        tip = np.array([head.x[0], head.y[0], head.z[0]])
        np.testing.assert_allclose(tip, contact["point"], atol=1e-9)
        cone = next(t for t in figure.data if t.name.startswith(f"finger {i + 1}: friction cone"))
        assert cone.opacity < 1 and cone.color == colour
        # an independent route to the cone's half-angle: base radius / height = mu
        corners = np.c_[cone.x, cone.y, cone.z]
        apex, axis = corners[0], np.asarray(contact["normal"])
        offsets = corners[1:-1] - apex
        heights = offsets @ axis
        radii = np.linalg.norm(offsets - heights[:, None] * axis, axis=1)
        np.testing.assert_allclose(radii / heights, job.contacts.mu, rtol=1e-9)
        line = next(t for t in figure.data if t.name == f"finger {i + 1}: path")
        np.testing.assert_allclose(np.c_[line.x, line.y, line.z], path[:, i])


def test_gripper_boxes_are_drawn_from_a_hand_built_record(example5):
    from graspplan.plots.report_figures import box_mesh, grasp_figure
    from graspplan.plots.traces import surface_of_result

    document = load(example5)
    _, surface, _ = surface_of_result(document, str(example5))
    record = gripper_record(document)
    figure = grasp_figure(surface, record)
    boxes = [t for t in figure.data if t.name.startswith("gripper: ")]
    assert [b.name for b in boxes] == ["gripper: palm", "gripper: finger_1"]
    finger = record["gripper"]["geometry"][1]["box"]
    corners = np.c_[boxes[1].x, boxes[1].y, boxes[1].z]
    # the rotated finger box (a quarter turn about z): extents 20 along x, 10 along y, 60 along z
    np.testing.assert_allclose(np.ptp(corners, axis=0), [20.0, 10.0, 60.0], atol=1e-9)
    np.testing.assert_allclose(corners.mean(axis=0), np.asarray(finger["transform"])[:3, 3])
    # the 12 triangles wind outward: the divergence theorem gives the box's volume
    vertices, faces = box_mesh([1.0, 2.0, 3.0], np.eye(4))
    triangles = vertices[faces]
    volume = np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum() / 6.0
    assert volume == pytest.approx(6.0)


@pytest.mark.tampered_documents  # a hand-built gripper record (geometry only)
def test_a_page_for_a_record_with_gripper_geometry(example5, tmp_path):
    document = load(example5)
    document["grasps"] = [gripper_record(document)]
    source = tmp_path / "gripper.json"
    source.write_text(json.dumps(document))
    page = tmp_path / "gripper.html"
    result = runner.invoke(app, ["report", str(source), "-o", str(page)])
    assert result.exit_code == 0, result.output
    assert "gripper: palm" in page.read_text()


@pytest.mark.tampered_documents  # a hand-built, minimal document (not a whole one)
def test_a_batch_folder_gets_a_summary_page_linking_to_each_job(example5, tmp_path):
    folder = tmp_path / "batch"
    folder.mkdir()
    (folder / "one.json").write_text(example5.read_text())
    (folder / "two.json").write_text(example5.read_text())
    rows = [
        {"file": str(example5), "name": "one", "kind": "optimize", "status": "done", "result": "one.json",
         "best_quality": 1.0e-18, "force_closure": True, "seconds": 0.5, "error": None},
        {"file": str(example5), "name": "two", "kind": "optimize", "status": "skipped", "result": "two.json",
         "best_quality": 1.0e-18, "force_closure": True, "seconds": None, "error": None},
        {"file": "bad.yaml", "name": "bad", "kind": "optimize", "status": "failed", "result": "",
         "best_quality": None, "force_closure": None, "seconds": 0.01, "error": "bad.yaml: search.strats: unknown key"},
    ]
    (folder / "summary.json").write_text(json.dumps({"schema": "graspplan.batch/1", "totals": {"jobs": 3, "done": 1}, "jobs": rows}))
    out = tmp_path / "site" / "index.html"
    out.parent.mkdir()
    result = runner.invoke(app, ["report", str(folder), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.parent.iterdir()) == ["index-one.html", "index-two.html", "index.html"]
    summary = out.read_text()
    assert '<a href="index-one.html">one</a>' in summary and '<a href="index-two.html">two</a>' in summary
    assert "search.strats: unknown key" in summary and summary.count("<tr>") == 4
    assert "Plotly" not in summary  # the summary has no figure
    job_page = (out.parent / "index-one.html").read_text()
    assert '<a href="index.html">' in job_page and 'id="grasp-1-view"' in job_page


@pytest.mark.tampered_documents  # documents broken on purpose
@pytest.mark.parametrize(
    "setup, words",
    [
        (lambda d: None, "file not found"),
        (lambda d: (d / "in.json").write_text("{not json"), "not valid JSON"),
        (lambda d: (d / "in.json").write_text('{"schema": "graspplan.servo/1"}'), "series: missing"),
        (lambda d: (d / "in.json").write_text('{"schema": "graspplan.other/1"}'), "not a graspplan result"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_page(tmp_path, setup, words):
    setup(tmp_path)
    out = tmp_path / "out.html"
    result = runner.invoke(app, ["report", str(tmp_path / "in.json"), "-o", str(out)])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1 and words in result.stderr
    assert not out.exists()


def test_the_report_must_be_html_and_a_bad_batch_folder_is_refused(tmp_path, example5):
    result = runner.invoke(app, ["report", str(example5), "-o", str(tmp_path / "out.png")])
    assert result.exit_code == 2 and "must end in .html" in result.stderr
    (tmp_path / "batch").mkdir()
    (tmp_path / "batch" / "summary.json").write_text('{"schema": "something/1", "jobs": []}')
    result = runner.invoke(app, ["report", str(tmp_path / "batch"), "-o", str(tmp_path / "out.html")])
    assert result.exit_code == 2 and "not a graspplan batch summary" in result.stderr
    assert not (tmp_path / "out.html").exists()


@pytest.mark.tampered_documents  # a hand-built, minimal document (not a whole one)
def test_a_relative_mesh_path_needs_the_job_folder(tmp_path):
    """A mesh job's result written elsewhere: the hint names --job-dir, and --job-dir works."""
    from graspplan.result import to_json
    from graspplan.spec import job_to_dict, load_job

    job = load_job(ROOT / "configs" / "mesh_ellipsoid.yaml")
    contacts = [{"point": [1.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0], "model": "pcwf", "mu": 0.5},
                {"point": [-1.0, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0], "model": "pcwf", "mu": 0.5}]
    document = {"schema": "graspplan.result/1", "job": job_to_dict(job),
                "grasps": [{"rank": 1, "quality": {"name": job.quality, "value": 0.5, "sense": "minimise"}, "contacts": contacts}]}
    source = tmp_path / "mesh.json"
    source.write_text(to_json(document))
    out = tmp_path / "mesh.html"
    result = runner.invoke(app, ["report", str(source), "-o", str(out)])
    assert result.exit_code == 2 and "--job-dir" in result.stderr
    result = runner.invoke(app, ["report", str(source), "-o", str(out), "--job-dir", str(ROOT / "configs")])
    assert result.exit_code == 0, result.output
    text = out.read_text()
    assert "verify failed" in text  # a hand-placed grasp without a certificate is not passed off as verified
