"""Figures along the flows: produced headless for every example job, redrawn from saved results."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from graspplan.cli.main import app
from pictures_support import assert_picture, example_configs, load, small_copy

runner = CliRunner()

QUALITY_SIZE = (900, 420)
MERIT_SIZE = (900, 420)
TRAJECTORY_SIZE = (1200, 480)


@pytest.fixture(scope="module")
def plotted(tmp_path_factory):
    """Each example job, optimised small with --plot: {config name: (job, result, plot folder)}."""
    runs = {}
    for config in example_configs():
        folder = tmp_path_factory.mktemp(config.stem)
        job = small_copy(config, folder)
        out, plots = folder / "out.json", folder / "plots"
        result = runner.invoke(app, ["optimize", str(job), "-o", str(out), "--plot", str(plots)])
        assert result.exit_code == 0, (config.name, result.output)
        runs[config.name] = (job, out, plots)
    return runs


def _expected_files(document):
    from graspplan.plots.figures import file_stem

    stem = file_stem(document["job"]["name"])
    k = document["job"]["contacts"]["count"]
    names = [f"{stem}_quality.png", f"{stem}_trajectories.png"]
    from graspplan import quality

    margin = "fc_margin" in quality.names() and not quality.get("fc_margin").applicable([document["job"]["contacts"]["model"]] * k)
    if k in (2, 3) or margin:
        names.append(f"{stem}_merit.png")
    return sorted(names)


@pytest.mark.slow  # a Dask cluster / every example run and drawn: `pytest -m "not slow"` skips it
@pytest.mark.parametrize("config", [c.name for c in example_configs()])
def test_optimize_plot_writes_every_figure_of_every_example(plotted, config):
    job, out, plots = plotted[config]
    document = load(out)
    assert sorted(p.name for p in plots.iterdir()) == _expected_files(document)
    for path in plots.iterdir():
        size = {"quality": QUALITY_SIZE, "merit": MERIT_SIZE, "trajectories": TRAJECTORY_SIZE}[path.stem.rsplit("_", 1)[1]]
        assert_picture(path, *size)


def test_figures_redraw_from_a_saved_result(plotted, tmp_path):
    from graspplan.plots import traces_from_document, write_figures

    # one job with phase one and one on a sphere cover both kinds of history
    chosen = [name for name in ("example3_min_analytic_center.yaml", "example4_antipodal.yaml") if name in plotted]
    for config in chosen or list(plotted):
        job, out, plots = plotted[config]
        written = write_figures(traces_from_document(load(out), str(out), out.parent), tmp_path / config)
        assert sorted(p.name for p in written) == sorted(p.name for p in plots.iterdir())
        for path in written:
            assert_picture(path, *{"quality": QUALITY_SIZE, "merit": MERIT_SIZE, "trajectories": TRAJECTORY_SIZE}[path.stem.rsplit("_", 1)[1]])


def test_traces_from_a_run_and_from_its_document_agree(tmp_path):
    from graspplan.optimize import run_job
    from graspplan.plots import traces_from_document, traces_from_run
    from graspplan.result import to_json
    from graspplan.spec import load_job
    import json

    config = next(c for c in example_configs() if c.name == "example5_symmetric.yaml")
    job = small_copy(config, tmp_path, starts=3)
    run = run_job(load_job(job), str(job), job.parent, record=True)
    live = traces_from_run(run)
    saved = traces_from_document(json.loads(to_json(run.document)), str(job))
    assert [t.start for t in live.traces] == [t.start for t in saved.traces] == [0, 1, 2]
    assert [t.rank for t in live.traces] == [t.rank for t in saved.traces]
    assert sorted(r for r in (t.rank for t in live.traces) if r) == [g.rank for g in live.grasps]
    for a, b in zip(live.traces, saved.traces):
        np.testing.assert_allclose(a.flow.values, b.flow.values, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(a.flow.points, b.flow.points, rtol=1e-10, atol=1e-9)
    for a, b in zip(live.grasps, saved.grasps):
        np.testing.assert_allclose(a.points, b.points, atol=1e-9)
        assert a.start == b.start


def test_without_history_only_the_final_grasps_are_drawn(tmp_path):
    from graspplan.plots import traces_from_document, write_figures

    config = next(c for c in example_configs() if c.name == "example4_antipodal.yaml")
    job = small_copy(config, tmp_path, history=False)
    out = tmp_path / "out.json"
    assert runner.invoke(app, ["optimize", str(job), "-o", str(out)]).exit_code == 0
    document = load(out)
    assert "runs" not in document
    written = write_figures(traces_from_document(document, str(out)), tmp_path / "plots")
    assert [p.name for p in written] == ["example4-antipodal_contacts.png"]
    assert_picture(written[0], *TRAJECTORY_SIZE)


def test_plot_with_a_history_free_job_still_draws_the_flows(tmp_path):
    """--plot records the histories in memory even when output.history is false (and does not write them)."""
    config = next(c for c in example_configs() if c.name == "example4_antipodal.yaml")
    job = small_copy(config, tmp_path, history=False)
    out, plots = tmp_path / "out.json", tmp_path / "plots"
    result = runner.invoke(app, ["optimize", str(job), "-o", str(out), "--plot", str(plots)])
    assert result.exit_code == 0
    assert "runs" not in load(out)
    assert {p.stem.rsplit("_", 1)[1] for p in plots.iterdir()} == {"quality", "merit", "trajectories"}
    assert "wrote " in result.stderr


def test_bad_job_with_plot_exits_2_and_draws_nothing(tmp_path):
    job = tmp_path / "job.yaml"
    job.write_text("object: {sphere: {radius: 1.0}}\ncontacts: {count: 2, model: fpc}\nquality: distanse\n")
    result = runner.invoke(app, ["optimize", str(job), "--plot", str(tmp_path / "plots")])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "quality" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["job.yaml"]


# -- the pieces --------------------------------------------------------------------------------
def test_merits_reach_the_closed_forms_on_a_sphere():
    from graspplan.plots.flows import finger_distance, triangle_perimeter

    R = 100.0
    antipodal = np.array([[[R, 0, 0], [-R, 0, 0]]])
    assert finger_distance(antipodal)[0] == pytest.approx(2 * R)
    angles = np.array([0.3, 0.3 + 2 * np.pi / 3, 0.3 + 4 * np.pi / 3])
    symmetric = R * np.stack([np.cos(angles), np.zeros(3), np.sin(angles)], axis=1)[None]
    assert triangle_perimeter(symmetric)[0] == pytest.approx(3 * math.sqrt(3) * R, rel=1e-12)
    # an independent route: the law of cosines on the central angles
    chords = [2 * R * math.sin(abs(a - b) / 2) for a, b in ((angles[0], angles[1]), (angles[1], angles[2]), (angles[2], angles[0]))]
    assert triangle_perimeter(symmetric)[0] == pytest.approx(sum(chords), rel=1e-12)


def _synthetic(phase_one=True):
    from graspplan.plots.traces import FlowTraces, Grasp, Phase, Trace
    from graspplan.problem import ContactTemplate, build_surface
    from graspplan.spec import parse_job

    job = parse_job({"object": {"sphere": {"radius": 1.0}}, "contacts": {"count": 2, "model": "pcwf", "mu": 0.5}, "quality": "distance"})
    surface = build_surface(job)
    template = ContactTemplate.from_job(job, surface)
    u = np.linspace(0.0, 1.0, 6)
    points = np.stack([np.stack([np.cos(u), np.sin(u), 0 * u], 1), np.stack([-np.cos(u), 0 * u, np.sin(u)], 1)], 1)
    phases = []
    if phase_one:
        phases.append(Phase("phase_one", "fc_margin", np.linspace(-0.5, 0.001, 4), points[:4], "target_reached"))
    phases.append(Phase("flow", "distance", np.linspace(1.0, 4.0, 3), points[3:], "value_tolerance"))
    traces = [Trace(0, True, tuple(phases), rank=1)]
    grasps = [Grasp(1, 0, points[-1], points[-1], 4.0)]
    return FlowTraces("synthetic", surface, template, "distance", "maximise", traces, grasps)


def test_phase_one_gets_its_own_panel_and_a_shaded_span():
    from graspplan.plots.flows import quality_figure

    figure = quality_figure(_synthetic())
    assert len(figure.axes) == 2
    assert figure.axes[0].get_ylabel() == "fc_margin"
    main = figure.axes[1]
    line = [l for l in main.get_lines() if l.get_label().startswith("rank 1")][0]
    # the main flow starts where phase one ended: iteration 3 of the start
    assert list(line.get_xdata()) == [3, 4, 5]
    assert any(p.get_label() == "phase one (rank 1)" for p in main.patches)
    assert len(quality_figure(_synthetic(phase_one=False)).axes) == 1


def test_fc_margin_panel_uses_the_registered_function(monkeypatch):
    """Until fc_margin lands, a stand-in registered under its name is drawn (and a failed solve is a gap)."""
    from graspplan import quality as registry
    from graspplan.errors import SolverError
    from graspplan.plots import flows

    calls = []

    class Margin:
        name = "fc_margin"

        def applicable(self, models):
            return ""

        def evaluate(self, contacts, gradient=True):
            calls.append(contacts.points.copy())
            if len(calls) == 2:
                raise SolverError("inner solve failed")
            return type("E", (), {"value": float(np.linalg.norm(contacts.points[0] - contacts.points[1]))})()

    monkeypatch.setattr(registry, "names", lambda: ["distance", "fc_margin"])
    monkeypatch.setattr(registry, "get", lambda name, **options: Margin())
    data = _synthetic()
    assert flows.merits(data) == ["distance", "fc_margin"]
    figure = flows.merit_figure(data)
    assert len(figure.axes) == 2
    line = [l for l in figure.axes[1].get_lines() if l.get_label().startswith("rank 1")][0]
    y = np.asarray(line.get_ydata(), dtype=float)
    # phase one's own values (3 of 4: its last iterate is the flow's first), then the margin at the flow's 3 iterates
    np.testing.assert_allclose(y[:3], np.linspace(-0.5, 0.001, 4)[:3])
    assert math.isnan(y[4]) and len(calls) == 3
    flow_points = data.traces[0].flow.points
    np.testing.assert_allclose(y[[3, 5]], np.linalg.norm(flow_points[[0, 2], 0] - flow_points[[0, 2], 1], axis=1))


def test_hidden_path_runs_cover_the_path_and_alternate():
    from graspplan.plots.trajectories import _path_segments

    points = np.arange(7 * 3, dtype=float).reshape(7, 3)
    visible = np.array([1, 1, 0, 0, 0, 1, 1], dtype=bool)
    runs = _path_segments(points, visible)
    assert [shown for _, shown in runs] == [True, False, True]
    assert [len(segment) for segment, _ in runs] == [3, 4, 2]  # each run overlaps the next by one point
    np.testing.assert_array_equal(runs[-1][0][-1], points[-1])


def test_eye_direction_matches_matplotlib_views():
    from graspplan.plots.trajectories import eye_direction

    np.testing.assert_allclose(eye_direction(90.0, 0.0), [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(eye_direction(0.0, 90.0), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(eye_direction(0.0, 0.0), [1, 0, 0], atol=1e-15)


def test_importing_graspplan_does_not_import_matplotlib_or_trimesh():
    code = (
        "import sys, graspplan.plots, graspplan.optimize, graspplan.cli.main; "
        "bad = [m for m in ('matplotlib', 'trimesh') if m in sys.modules]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_damaged_history_is_a_spec_error_naming_the_start(plotted):
    from graspplan.errors import SpecError
    from graspplan.plots import traces_from_document

    job, out, plots = plotted["example4_antipodal.yaml"]
    document = load(out)
    document["runs"][1] = {"flow": {"value": [1.0]}}
    with pytest.raises(SpecError, match=r"runs\[1\]: not a start's history"):
        traces_from_document(document, str(out))
    document = load(out)
    document["job"]["contacts"]["count"] = "two"
    with pytest.raises(SpecError, match=r"job.contacts.count"):
        traces_from_document(document, str(out))


def test_evaluate_plot_draws_the_given_contacts(tmp_path):
    config = next(c for c in example_configs() if c.name == "example5_symmetric.yaml")
    contacts = tmp_path / "contacts.json"
    third = 2 * math.pi / 3
    contacts.write_text(
        '{"grasps": [{"contacts": [{"coords": [0.0, 0.0]}, {"coords": [0.0, %r]}, {"coords": [0.0, %r]}]},'
        ' {"contacts": [{"point": [100, 0, 0], "normal": [1, 0, 0]}, {"coords": [0.5, 2.0]}, {"coords": [-0.5, 4.0]}]}]}'
        % (third, 2 * third)
    )
    out, plots = tmp_path / "out.json", tmp_path / "plots"
    result = runner.invoke(app, ["evaluate", str(config), "--contacts", str(contacts), "-o", str(out), "--plot", str(plots)])
    assert result.exit_code == 0, result.output
    assert [p.name for p in plots.iterdir()] == ["example5-symmetric_contacts.png"]
    assert_picture(plots / "example5-symmetric_contacts.png", *TRAJECTORY_SIZE)


def test_evaluate_plot_with_bad_contacts_exits_2_and_draws_nothing(tmp_path):
    config = next(c for c in example_configs() if c.name == "example5_symmetric.yaml")
    contacts = tmp_path / "contacts.json"
    contacts.write_text('{"grasps": [{"contacts": [{"coords": [0.0]}]}]}')
    result = runner.invoke(app, ["evaluate", str(config), "--contacts", str(contacts), "--plot", str(tmp_path / "plots")])
    assert result.exit_code == 2 and len(result.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["contacts.json"]


def test_a_start_that_failed_at_once_is_left_out_of_every_figure():
    from dataclasses import replace

    from graspplan.plots.flows import merit_figure, quality_figure
    from graspplan.plots.traces import Phase, Trace
    from graspplan.plots.trajectories import trajectory_figure

    data = _synthetic()
    failed = Trace(1, False, (Phase("flow", "distance", np.empty(0), None, "inner_solve_failed"),))
    data = replace(data, traces=data.traces + [failed])
    quality = quality_figure(data)
    assert [l.get_label() for l in quality.axes[1].get_lines()] == ["rank 1 (start 0)"]
    assert merit_figure(data) is not None
    assert trajectory_figure(data) is not None
