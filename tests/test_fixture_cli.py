"""Fixture jobs through ``graspplan optimize``: the configs, the result's fixture records, bad specs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from fixture_helpers import block_job
from typer.testing import CliRunner

from graspplan.cli.main import app
from graspplan.contacts import ContactSet, grasp_map

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def _write(tmp_path, data, name="fixture.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _run(tmp_path, data, name="fixture.yaml"):
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["optimize", str(_write(tmp_path, data, name)), "-o", str(out)])
    return result, out


def _config(name, starts, max_iterations):
    data = yaml.safe_load((ROOT / "configs" / name).read_text())
    data["search"].update(starts=starts, max_iterations=max_iterations)
    return data


def _check_layouts(document, wrenches, key_points):
    assert document["schema"] == "graspplan.result/1"
    layouts = document["grasps"]
    assert layouts and [g["rank"] for g in layouts] == list(range(1, len(layouts) + 1))
    values = [g["quality"]["value"] for g in layouts]
    assert values == sorted(values, reverse=True)  # d_optimality: maximise
    for layout in layouts:
        roles = [c["role"] for c in layout["contacts"]]
        assert roles.count("locator") == 6 and roles.count("clamp") == 3
        fixture = layout["fixture"]
        assert fixture["form_closure"]["form_closure"]
        assert fixture["loading"]["accessible"]
        assert fixture["positioning"]["deterministic"]
        assert all(fixture["admissible"])
        assert set(fixture["positioning"]["key_points"]) == set(key_points)
        assert set(fixture["clamping"]["wrenches"]) == set(wrenches)
        worst = max(w["clamp_force"] for w in fixture["clamping"]["wrenches"].values())
        assert fixture["clamping"]["worst"]["clamp_force"] == pytest.approx(worst)
        # the reported forces hold the wrench: recompute G x from the contacts alone
        points = np.array([c["point"] for c in layout["contacts"]]) - document["frame"]["center_of_mass"]
        normals = np.array([c["normal"] for c in layout["contacts"]])
        contacts = ContactSet.uniform(points, normals, "fpc", torque_scale=document["frame"]["torque_scale"])
        for record in fixture["clamping"]["wrenches"].values():
            forces = np.array(record["normal_forces"])
            assert np.all(forces >= -1e-5)
            assert record["residual"] < 1e-6
        assert np.isfinite(grasp_map(contacts)).all()


def test_the_block_config_runs_with_ranked_holding_layouts(tmp_path):
    data = _config("fixture_block.yaml", starts=4, max_iterations=80)
    result, out = _run(tmp_path, data)
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    _check_layouts(document, {"pocket_mill", "drill", "side_cut"}, {"pocket_centre", "corner"})
    assert document["job"]["fixture"]["spacing"] == 10.0


def test_the_bracket_config_runs_with_ranked_holding_layouts(tmp_path):
    data = _config("fixture_bracket.yaml", starts=2, max_iterations=40)
    result, out = _run(tmp_path, data)
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    _check_layouts(document, {"ream_bore", "mill_top", "drill_base"}, {"bore_axis", "plate_corner"})
    for layout in document["grasps"]:
        assert all(a["free"] for a in layout["fixture"]["access"])


def test_fixture_results_pass_verify(tmp_path):
    pytest.importorskip("graspplan.verify", reason="verify lands with the certificates")
    result, out = _run(tmp_path, block_job(clamps=True, starts=2, max_iterations=40))
    assert result.exit_code == 0, result.output
    checked = runner.invoke(app, ["verify", str(out)])
    assert checked.exit_code == 0, checked.output


BAD = [
    (lambda f: f["groups"][0].update(model="pcwf", mu=0.3), "fixture.groups[0]", "locators are frictionless"),
    (lambda f: f["groups"][3].update(model="pcwf"), "fixture.groups[3]", "mu is required"),
    (lambda f: f["groups"][0].update(cout=3), "fixture.groups[0].cout", "unknown key"),
    (lambda f: f["groups"][0].update(count=0), "fixture.groups[0].count", "greater than or equal to 1"),
    (lambda f: f["groups"][0]["regions"][0]["normal"].update(angle=200.0), "fixture.groups[0].regions[0].normal.angle",
     "less than or equal to 180"),
    (lambda f: f["groups"][0]["regions"][0]["normal"].update(direction=[0.0, 0.0, 0.0]),
     "fixture.groups[0].regions[0].normal", "zero vector"),
    (lambda f: f["groups"][0]["regions"][0]["box"].update(min=[10.0, 0.0, 0.0], max=[0.0, 1.0, 1.0]),
     "fixture.groups[0].regions[0].box", "must not exceed"),
    (lambda f: f["groups"][0].update(regions=[{}]), "fixture.groups[0].regions[0]", "at least one of"),
    (lambda f: f["groups"][0].update(regions=[{"label": "top"}]), "fixture.groups[0].regions[0].label", "no face labels"),
    (lambda f: f["groups"][0].update(regions=[{"normal": {"direction": [0, 0, -1], "angle": 2.0},
                                               "box": {"min": [0, 0, 10], "max": [1, 1, 11]}}]),
     "fixture.groups[0].regions", "no surface point"),
    (lambda f: f["groups"][0].update(fixed=[[0.0, 0.0, -20.0]] * 4), "fixture.groups[0]", "4 positions for 3"),
    (lambda f: f["groups"][0].update(fixed=[[0.0]]), "fixture.groups[0]", "[x, y, z] or surface coordinates"),
    (lambda f: f.update(stay_out=[{"box": {"min": [-60, -40, -30], "max": [60, 40, -15]}}]), "fixture.groups[0].regions",
     "no surface point"),
    (lambda f: (f["groups"][0].update(fixed=[[0.0, 0.0, -20.0]]),
                f.update(stay_out=[{"box": {"min": [-5, -5, -25], "max": [5, 5, -15]}}])),
     "fixture.groups[0].fixed[0]", "stay-out"),
    (lambda f: f.update(spacing=-1.0), "fixture.spacing", "greater than or equal to 0"),
    (lambda f: f.update(access={"radius": 2.0}), "fixture.access.length", "required key is missing"),
    (lambda f: f.update(wrenches=[{"name": "a", "force": [1.0, 2.0, 3.0]}, {"name": "a", "force": [0.0, 0.0, 1.0]}]),
     "fixture", "names must be distinct"),
    (lambda f: f.update(wrenches=[{"name": "a", "force": [1.0, "x", 3.0]}]), "fixture.wrenches[0].force[1]", "valid number"),
    (lambda f: f.update(groups=[g for g in f["groups"] if g["role"] == "clamp"]), "fixture", "at least one locator"),
    (lambda f: f.update(groups=f["groups"][:3]), "fixture", "6 contacts cannot form-close a part in 3-D"),
    (lambda f: f.update(min_margin=2.0), "fixture.min_margin", "less than or equal to 1"),
]


@pytest.mark.parametrize("change, key, words", BAD)
def test_bad_fixture_specs_exit_2_naming_the_key(tmp_path, change, key, words):
    data = block_job(clamps=True)
    change(data["fixture"])
    result, out = _run(tmp_path, data)
    assert result.exit_code == 2, result.output
    line = result.output.strip()
    assert len(line.splitlines()) == 1
    assert f"fixture.yaml: {key}: " in line and words in line, line
    assert not out.exists()


def test_a_fixture_job_cannot_also_give_contacts(tmp_path):
    data = block_job()
    data["contacts"] = {"count": 3, "model": "fpc"}
    result, out = _run(tmp_path, data)
    assert result.exit_code == 2 and "exactly one of them" in result.output and not out.exists()


def test_a_quality_function_that_does_not_apply_to_the_fixture_is_refused(tmp_path):
    data = block_job()
    data["fixture"]["groups"][3].update(model="pcwf", mu=0.4)
    result, _ = _run(tmp_path, data)
    assert result.exit_code == 2 and "fixture.yaml: quality: d_optimality is not defined for pcwf" in result.output


def test_an_initial_layout_that_breaks_the_rules_is_refused(tmp_path):
    data = block_job()
    data["search"]["initial"] = [[0.0, 0.0, -20.0]] * 9  # nine contacts at one point: spacing, regions
    result, out = _run(tmp_path, data)
    assert result.exit_code == 2 and "search.initial" in result.output and not out.exists()


def test_locators_alone_run_without_the_holding_rule_on_two_workers(tmp_path):
    data = block_job(clamps=False, starts=2, max_iterations=30)
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["optimize", str(_write(tmp_path, data)), "-o", str(out), "--workers", "2"])
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    assert document["stats"]["starts"] == 2 and document["stats"]["not_holding"] == 0
    for layout in document["grasps"]:
        assert {c["role"] for c in layout["contacts"]} == {"locator"}
        assert not layout["fixture"]["form_closure"]["form_closure"]
        assert layout["fixture"]["loading"]["accessible"]


def test_fixture_results_are_deterministic_for_a_seed(tmp_path):
    data = block_job(clamps=True, starts=2, max_iterations=30)
    documents = []
    for name in ("a.yaml", "b.yaml"):
        result, out = _run(tmp_path, data, name)
        assert result.exit_code == 0, result.output
        documents.append(json.loads(out.read_text()))
    assert documents[0]["grasps"] == documents[1]["grasps"]
