"""Task wrenches and the task metrics (wrench_resistance, partial_closure, wrench_volume,
isotropy), each against an independent computation: closed forms and scipy's LP."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from scipy.optimize import linprog
from typer.testing import CliRunner

from graspplan import quality as registry
from graspplan.analysis import analyse
from graspplan.cli.main import app
from graspplan.contacts import ContactModel, ContactSet, grasp_map
from graspplan.quality.task import TaskWrenches
from graspplan.spec import parse_job

runner = CliRunner()


def _task(forces, moments=None, names=None, force_limit=None):
    forces = np.array(forces, dtype=float)
    moments = np.zeros_like(forces) if moments is None else np.array(moments, dtype=float)
    names = tuple(names or (f"wrench_{i}" for i in range(len(forces))))
    return TaskWrenches(names, forces, moments, force_limit)


def _frictionless(points, normals, scale=1.0):
    k = len(points)
    return ContactSet.trusted(np.array(points, float), np.array(normals, float), (ContactModel.FPC,) * k,
                              np.zeros(k), np.zeros(k), scale)


def _cube_faces():
    """Six frictionless contacts at the face centres of the cube [-1, 1]^3 (outward normals)."""
    normals = np.vstack([np.eye(3), -np.eye(3)])
    return _frictionless(normals, normals)


def _value(name, contacts, task):
    return registry.get(name, task=task).evaluate(contacts, gradient=False)


def test_wrench_resistance_on_the_cube_faces_is_the_largest_force_component():
    # through the centre, each component is pushed by one face's contact alone: max |f_i|
    task = _task([[0, 0, -9.81], [3.0, 0, -4.0], [1.0, -2.0, 0.5]])
    evaluation = _value("wrench_resistance", _cube_faces(), task)
    assert evaluation.value == pytest.approx(9.81, rel=1e-6)
    assert evaluation.details["per_wrench"]["wrench_1"] == pytest.approx(4.0, rel=1e-6)
    assert evaluation.details["per_wrench"]["wrench_2"] == pytest.approx(2.0, rel=1e-6)
    for limit, fraction in ((3.5, 1 / 3), (5.0, 2 / 3), (10.0, 1.0), (1.0, 0.0)):
        limited = _task(task.forces, force_limit=limit)
        assert _value("partial_closure", _cube_faces(), limited).value == pytest.approx(fraction)


def test_wrench_resistance_agrees_with_scipys_lp_on_random_frictionless_grasps():
    rng = np.random.default_rng(3)
    for _ in range(3):
        normals = rng.normal(size=(8, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        contacts = _frictionless(normals * 0.7, normals, scale=0.7)  # on a ball of radius 0.7
        wrench = rng.normal(size=(1, 6))
        task = _task(wrench[:, :3], wrench[:, 3:])
        value = _value("wrench_resistance", contacts, task).value
        # min t  s.t.  G x = -(f, m / L),  0 <= x_i <= t, by HiGHS
        G = grasp_map(contacts)
        w = np.concatenate([wrench[0, :3], wrench[0, 3:] / 0.7])
        k = G.shape[1]
        solved = linprog(np.r_[np.zeros(k), 1.0], A_ub=np.hstack([np.eye(k), -np.ones((k, 1))]), b_ub=np.zeros(k),
                         A_eq=np.hstack([G, np.zeros((6, 1))]), b_eq=-w, bounds=[(0, None)] * (k + 1), method="highs")
        if solved.status == 2:
            assert np.isinf(value)
        else:
            assert value == pytest.approx(solved.x[-1], rel=1e-6, abs=1e-9)


def test_a_wrench_no_contact_forces_resist_is_null_with_its_name():
    # two frictionless contacts squeezing along x cannot hold a force along y
    contacts = _frictionless([[1, 0, 0], [-1, 0, 0]], [[1, 0, 0], [-1, 0, 0]])
    task = _task([[0.0, 1.0, 0.0]], names=["sideways"])
    evaluation = _value("wrench_resistance", contacts, task)
    assert not np.isfinite(evaluation.value) and "sideways" in evaluation.reason
    assert _value("partial_closure", contacts, task).value == 0.0
    analysis = analyse(contacts, ["wrench_resistance"], task=task)
    assert analysis.metrics["wrench_resistance"] is None and "sideways" in analysis.reasons["wrench_resistance"]


def test_wrench_volume_and_isotropy_against_det_and_eigenvalues():
    rng = np.random.default_rng(5)
    normals = rng.normal(size=(3, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    k = 3
    contacts = ContactSet.trusted(normals, normals, (ContactModel.PCWF,) * k, np.full(k, 0.5), np.zeros(k), 1.0)
    task = _task([[0.0, 0.0, -1.0]])
    G = grasp_map(contacts)
    eigen = np.linalg.eigvalsh(G @ G.T)
    assert _value("wrench_volume", contacts, task).value == pytest.approx(np.sqrt(np.linalg.det(G @ G.T)), rel=1e-9)
    assert _value("isotropy", contacts, task).value == pytest.approx(np.sqrt(eigen[0] / eigen[-1]), rel=1e-9)
    # the cube's face centres exert no torque: rank 3, volume 0 and isotropy 0 (closed form)
    assert _value("wrench_volume", _cube_faces(), task).value == pytest.approx(0.0, abs=1e-12)
    assert _value("isotropy", _cube_faces(), task).value == pytest.approx(0.0, abs=1e-12)


def test_task_metrics_apply_only_with_a_task():
    models = (ContactModel.PCWF,) * 3
    for name in ("wrench_resistance", "partial_closure", "wrench_volume", "isotropy"):
        assert "task" in registry.get(name).applicable(models)
        assert registry.get(name, task=_task([[0, 0, 1.0]])).applicable(models) == ""
    assert not {"wrench_resistance", "isotropy"} & set(analyse(_cube_faces(), brackets="epsilon_l1").metrics)


def test_task_metrics_solve_with_the_runs_tolerances(monkeypatch):
    """The run's Tolerances reach the task metrics' programs; each tolerance set solves once."""
    from graspplan.quality import task as task_module
    from graspplan.tolerances import Tolerances

    seen = []
    real = task_module.least_clamping_force

    def spy(*args, tolerances, **kwargs):
        seen.append(tolerances)
        return real(*args, tolerances=tolerances, **kwargs)

    monkeypatch.setattr(task_module, "least_clamping_force", spy)
    task = _task([[0, 0, 1.0], [1.0, 0, 0]])
    contacts = _cube_faces()
    loose = Tolerances(strict=False)
    strict = Tolerances(strict=True)
    for tolerances in (loose, strict):
        for name in ("wrench_resistance", "partial_closure"):
            registry.get(name, task=task, tolerances=tolerances).evaluate(contacts, gradient=False)
    assert seen == [loose, loose, strict, strict]


def test_a_point_of_application_adds_its_moment():
    class Spec:
        names = ["lever"]
        force_limit = None

        class wrenches_0:
            force, moment, point = (0.0, 0.0, -2.0), (0.0, 0.0, 1.0), (0.5, 0.0, 0.0)

        wrenches = [wrenches_0]

    task = TaskWrenches.from_spec(Spec, center=np.array([0.0, 0.0, 0.0]))
    assert np.allclose(task.moments[0], [0.0, 0.0 + 1.0, 1.0])  # (0.5, 0, 0) x (0, 0, -2) = (0, 1, 0)
    assert np.allclose(task.scaled(2.0)[0], [0, 0, -2.0, 0, 0.5, 0.5])


def _job(tmp_path, task, quality="max_transfer"):
    data = {"object": {"sphere": {"radius": 1.0}}, "contacts": {"count": 3, "model": "pcwf", "mu": 0.5},
            "quality": quality, "task": task, "search": {"starts": 2, "max_iterations": 5}}
    path = tmp_path / "job.yaml"
    path.write_text(yaml.safe_dump(data).replace("'.nan'", ".nan"))
    return path


@pytest.mark.parametrize(
    "task, key, words",
    [
        ({"wrenches": []}, "task", "at least one wrench"),
        ({"wrenches": [{"force": [0, 0, ".nan"]}]}, "task.wrenches[0].force[2]", "finite"),
        ({"wrenches": [{"force": [0, 0, 1e13]}]}, "task.wrenches[0].force[2]", "less than or equal"),
        ({"wrenches": [{"force": [0, 0, 1]}], "force_limit": 0}, "task.force_limit", "greater than 0"),
        ({"wrenches": [{"force": [0, 0, 1], "name": "a"}, {"force": [1, 0, 0], "name": "a"}]}, "task", "distinct"),
        ({"wrenches": [{"force": [0, 0, 1], "torque": [0, 0, 1]}]}, "task.wrenches[0].torque", "unknown key"),
    ],
)
def test_bad_task_sections_exit_2_naming_the_key(tmp_path, task, key, words):
    path = _job(tmp_path, task)
    result = runner.invoke(app, ["optimize", str(path)])
    assert result.exit_code == 2, result.output
    line = result.output.strip()
    assert line.startswith(f"graspplan: {path}: {key}: ") and words in line and "\n" not in line


def test_a_task_metric_is_reported_not_optimised(tmp_path):
    result = runner.invoke(app, ["optimize", str(_job(tmp_path, {"wrenches": [{"force": [0, 0, -1]}]}, "isotropy"))])
    assert result.exit_code == 2 and "quality: isotropy is a task metric" in result.output


def test_evaluate_reports_the_task_metrics_and_verify_accepts_them(tmp_path):
    path = _job(tmp_path, {"wrenches": [{"force": [0, 0, -9.81], "name": "gravity"}], "force_limit": 100.0})
    contacts = tmp_path / "contacts.json"
    third = [np.cos(a) for a in (0.0, 2.0944, 4.1888)], [np.sin(a) for a in (0.0, 2.0944, 4.1888)]
    points = [[float(x), float(y), 0.0] for x, y in zip(*third)]
    contacts.write_text(json.dumps({"grasps": [{"contacts": [{"point": p, "normal": p} for p in points]}]}))
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["evaluate", str(path), "--contacts", str(contacts), "-o", str(out)])
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())["grasps"][0]["metrics"]
    assert metrics["partial_closure"] == 1.0
    # three contacts in the equator's plane under gravity: mu n_i sums to 9.81 at the least (friction
    # carries it: the least largest normal force is 9.81 / (3 mu))
    assert metrics["wrench_resistance"] == pytest.approx(9.81 / 1.5, rel=1e-5)
    assert 0 < metrics["isotropy"] < 1 and metrics["wrench_volume"] > 0
    verified = runner.invoke(app, ["verify", str(out)])
    assert verified.exit_code == 0, verified.output
    job = parse_job(yaml.safe_load(path.read_text()), str(path))
    assert job.task.names == ["gravity"]
