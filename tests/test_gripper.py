"""Parallel-jaw grippers: the spec and presets, the gripper frame and boxes, FCL distances against
closed forms, the search's rule, and gripper jobs end to end (every claim re-checked independently)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml
from gripper_helpers import box_part, check_gripper_grasp, gripper_job
from typer.testing import CliRunner

from graspplan.cli.main import app
from graspplan.gripper.collision import INSIDE, ObjectCollider
from graspplan.gripper.geometry import Jaws, closing_frame, rotations
from graspplan.gripper.placement import GraspPlacer, angular_margin
from graspplan.spec import parse_job
from graspplan.spec.gripper import PRESETS

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def _jaws(**changes):
    values = dict(max_width=0.08, min_width=0.0, finger=(0.02, 0.01, 0.018), palm=(0.063, 0.204, 0.058),
                  offset=0.045, approaches=8, clearance=0.001)
    values.update(changes)
    return Jaws(**values)


# -- the spec ------------------------------------------------------------------------------------
def test_presets_resolve_scaled_into_the_objects_units(tmp_path):
    data = gripper_job(box_part(tmp_path), {"preset": "robotiq_2f85", "scale": 1000.0})
    jaws = parse_job(data).gripper.jaws
    assert jaws.max_width == pytest.approx(85.0)
    assert jaws.finger.width == pytest.approx(1000 * PRESETS["robotiq_2f85"].finger.width)
    assert jaws.palm.offset == pytest.approx(60.0)
    assert jaws.least_clearance == pytest.approx(0.85)  # 1 % of the opening
    assert parse_job(gripper_job(box_part(tmp_path))).gripper.jaws.max_width == 0.08


@pytest.mark.parametrize(
    "gripper, key, words",
    [
        ({"preset": "franka_hand", "colour": 1}, "gripper.colour", "unknown key"),
        ({"preset": "franka"}, "gripper.preset", "franka_hand"),
        ({}, "gripper", "exactly one"),
        ({"parallel_jaw": {"max_width": 0.05, "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}},
          "preset": "franka_hand"}, "gripper", "exactly one"),
        ({"parallel_jaw": {"max_width": ".nan", "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}}},
         "gripper.parallel_jaw.max_width", "finite"),
        ({"parallel_jaw": {"max_width": 0.05, "finger": {"width": 0.01, "depth": 0.01}}},
         "gripper.parallel_jaw.finger.thickness", "missing"),
        ({"parallel_jaw": {"max_width": 0.05, "min_width": 0.06,
                           "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}}}, "gripper.parallel_jaw",
         "min_width"),
        ({"parallel_jaw": {"max_width": 0.05, "approaches": 100000,
                           "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}}},
         "gripper.parallel_jaw.approaches", "360"),
        ({"parallel_jaw": {"max_width": 0.05, "finger": {"width": 0.01, "depth": 0.04, "thickness": 0.005},
                           "palm": {"size": [0.1, 0.1, 0.1], "offset": 0.01}}}, "gripper.parallel_jaw", "palm.offset"),
        ({"parallel_jaw": {"max_width": 0.05, "clearance": 0.02,
                           "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}}}, "gripper.parallel_jaw",
         "clearance"),
        ({"parallel_jaw": {"max_width": 1e12, "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}}},
         "gripper.parallel_jaw.max_width", "less than or equal"),
        ({"parallel_jaw": {"max_width": 0.05, "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}},
          "scale": 2.0}, "gripper", "scale applies to a preset"),
        ({"preset": "franka_hand", "scale": 1e9}, "gripper.scale", "less than or equal"),
    ],
)
def test_bad_gripper_specs_exit_2_with_one_line_naming_the_key(tmp_path, gripper, key, words):
    data = gripper_job(box_part(tmp_path), gripper)
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump(data).replace("'.nan'", ".nan"))
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["optimize", str(job), "-o", str(out)])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"graspplan: {job}: {key}: "), lines
    assert words in lines[0]
    assert not out.exists()


@pytest.mark.parametrize("contacts", [{"count": 3, "model": "sfce", "mu": 0.5, "torsion_mu": 0.1},
                                      {"count": 2, "model": "fpc"}])
def test_a_gripper_needs_two_contacts_with_friction(tmp_path, contacts):
    data = gripper_job(box_part(tmp_path))
    data["contacts"] = contacts
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump(data))
    result = runner.invoke(app, ["optimize", str(job)])
    assert result.exit_code == 2
    assert f"{job}: gripper: a parallel-jaw gripper needs contacts.count: 2" in result.output


# -- the frame and the boxes ---------------------------------------------------------------------
def test_gripper_frames_are_right_handed_and_turn_about_the_closing_axis():
    origin, closing, width = closing_frame([0.0, -0.01, 0.0], [0.0, 0.02, 0.04])
    assert width == pytest.approx(0.05) and np.allclose(origin, [0.0, 0.005, 0.02])
    frames = rotations(closing, 12)
    for frame in frames:
        assert np.allclose(frame.T @ frame, np.eye(3)) and np.isclose(np.linalg.det(frame), 1.0)
        assert np.allclose(frame[:, 1], closing)
    angles = np.arccos(np.clip(np.einsum("i,ki->k", frames[0][:, 2], frames[:, :, 2]), -1, 1))
    assert np.allclose(np.degrees(angles[:7]), 30.0 * np.arange(7), atol=1e-5)  # arccos near 1: ~1e-6 degrees


def test_finger_boxes_sweep_from_the_open_jaws_to_twice_the_clearance_before_the_contacts():
    jaws = _jaws()
    width = 0.03
    boxes = {name: (extents, centre) for name, extents, centre in jaws.collision_boxes(width)}
    extents, centre = boxes["finger_2"]
    inner, outer = centre[1] - extents[1] / 2, centre[1] + extents[1] / 2
    assert inner == pytest.approx(width / 2 + 2 * jaws.clearance)
    assert outer == pytest.approx(jaws.max_width / 2 + jaws.finger[1])
    assert centre[2] + extents[2] / 2 == pytest.approx(jaws.finger[2] / 2)  # fingertip
    assert centre[2] - extents[2] / 2 == pytest.approx(-jaws.offset)  # palm face
    palm_extents, palm_centre = boxes["palm"]
    assert palm_centre[2] + palm_extents[2] / 2 == pytest.approx(-jaws.offset)
    assert np.allclose(boxes["finger_1"][1], boxes["finger_2"][1] * [1, -1, 1])
    assert jaws.fits([0.0, 0.076, 0.0761]).tolist() == [True, True, False]  # widest grasp 0.08 - 4 x 0.001


def test_angular_margin_counts_steps_to_the_nearest_colliding_approach():
    assert angular_margin([True] * 4).tolist() == [4, 4, 4, 4]
    assert angular_margin([False, True, True, True, True, False, True, True]).tolist() == [0, 1, 2, 2, 1, 0, 1, 1]


# -- distances against closed forms --------------------------------------------------------------
@pytest.fixture(scope="module")
def cube():
    part = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    return ObjectCollider(part.vertices, part.faces)


def _transform(angle_x=0.0, angle_z=0.0, centre=(0.0, 0.0, 3.0)):
    matrix = trimesh.transformations.euler_matrix(angle_x, 0.0, angle_z)
    matrix[:3, 3] = centre
    return matrix


def test_fcl_box_distances_match_closed_forms(cube):
    extents = (1.0, 1.0, 1.0)
    assert cube.box_distance(extents, _transform()) == pytest.approx(1.5, abs=1e-9)
    assert cube.box_distance(extents, _transform(angle_z=0.7)) == pytest.approx(1.5, abs=1e-9)
    # turned 45 degrees about x: its lowest edge is sqrt(2)/2 below the centre
    assert cube.box_distance(extents, _transform(angle_x=np.pi / 4)) == pytest.approx(2.0 - np.sqrt(0.5), abs=1e-9)
    # beside a corner: the distance between the corners
    assert cube.box_distance(extents, _transform(centre=(2.5, 2.5, 2.5))) == pytest.approx(np.sqrt(3.0), abs=1e-9)
    assert cube.box_distance(extents, _transform(centre=(0.0, 0.0, 1.2))) == INSIDE  # crossing the surface


def test_a_box_inside_the_object_is_a_collision(cube):
    inside = [((0.2, 0.2, 0.2), _transform(centre=(0.0, 0.0, 0.0)))]
    assert cube.box_distance(*inside[0]) > 0  # FCL alone sees no triangle ...
    assert cube.clearance(inside) == INSIDE  # ... the inside test catches it
    assert cube.overlaps(inside, 0.01)


def test_the_grown_box_test_is_a_sufficient_distance_test(cube):
    boxes = [((1.0, 1.0, 1.0), _transform(angle_x=0.3))]
    distance = cube.clearance(boxes)
    assert not cube.overlaps(boxes, 0.999 * distance / np.sqrt(3))
    assert cube.overlaps(boxes, 1.001 * distance)


def test_the_deviation_of_a_tessellation_is_subtracted():
    part = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    near = ObjectCollider(part.vertices, part.faces, deviation=0.25)
    assert near.box_distance((1.0, 1.0, 1.0), _transform()) == pytest.approx(1.25)


# -- the search's rule ---------------------------------------------------------------------------
def test_a_grasp_is_executable_only_when_it_fits_and_an_approach_is_free():
    part = trimesh.creation.box(extents=(0.04, 0.03, 0.3))  # a tall bar
    placer = GraspPlacer(_jaws(), ObjectCollider(part.vertices, part.faces))
    # across the 4 cm side at mid height: free from the sides, blocked along the bar
    p1, p2 = [-0.02, 0.0, 0.0], [0.02, 0.0, 0.0]
    assert placer.executable(p1, p2)
    placement = placer.best(p1, p2)
    assert placement.collision_free and 0 < placement.free_approaches < 8
    approach = placement.frame[:3, 2]
    assert abs(approach[2]) < 1e-9  # the approach that is farthest from colliding: perpendicular to the bar
    # across the 30 cm length: wider than the opening
    assert not placer.executable([0.0, 0.0, -0.15], [0.0, 0.0, 0.15])
    # a grasp whose palm would be inside the part whichever way it comes: near the end of a long bar
    long = trimesh.creation.box(extents=(0.04, 0.6, 0.6))
    blocked = GraspPlacer(_jaws(), ObjectCollider(long.vertices, long.faces))
    assert not blocked.executable([-0.02, 0.0, 0.0], [0.02, 0.0, 0.0])
    assert not blocked.best([-0.02, 0.0, 0.0], [0.02, 0.0, 0.0]).collision_free


# -- gripper jobs --------------------------------------------------------------------------------
def _run_job(tmp_path, data):
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump(data))
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["optimize", str(job), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return json.loads(out.read_text()), out


def test_a_gripper_job_reports_executable_grasps_that_pass_every_independent_check(tmp_path):
    mesh_path = box_part(tmp_path)
    data = gripper_job(mesh_path)
    document, out = _run_job(tmp_path, data)
    assert document["grasps"] and document["stats"]["not_executable"] == 0
    jaws = parse_job(data).gripper.jaws
    mesh = trimesh.load(mesh_path)
    for grasp in document["grasps"]:
        check_gripper_grasp(grasp, mesh, jaws, 1e-9)
        assert grasp["force_closure"] is True
    verified = runner.invoke(app, ["verify", str(out)])
    assert verified.exit_code == 0, verified.output
    assert "contacts on the object" not in verified.output  # the contacts' places were checked too
    glb = tmp_path / "scene.glb"
    rendered = runner.invoke(app, ["render", str(out), "-o", str(glb)])
    assert rendered.exit_code == 0, rendered.output
    scene = trimesh.load(glb)
    drawn = set(scene.geometry)
    assert {"gripper_finger_1", "gripper_finger_2", "gripper_palm", "gripper_pad_1", "gripper_pad_2"} <= drawn
    palm = scene.geometry["gripper_palm"]
    box = next(e for e in document["grasps"][0]["gripper"]["geometry"] if e["name"] == "palm")["box"]
    expected = trimesh.creation.box(extents=box["extents"], transform=np.array(box["transform"]))
    assert np.allclose(np.sort(palm.vertices, axis=0), np.sort(expected.vertices, axis=0), atol=1e-9)
    exported = runner.invoke(app, ["export-grasps", str(out), "-o", str(tmp_path / "grasps.npz")])
    assert exported.exit_code == 0, exported.output
    table = np.load(tmp_path / "grasps.npz")
    assert np.array_equal(table["transforms"], [g["gripper"]["pose"]["matrix"] for g in document["grasps"]])
    again, _ = _run_job(tmp_path, data)
    again["stats"].pop("seconds"), document["stats"].pop("seconds")
    assert again == document  # deterministic for a seed


def test_an_initial_grasp_the_gripper_cannot_hold_is_refused(tmp_path):
    data = gripper_job(box_part(tmp_path, extents=(0.2, 0.03, 0.06)))
    data["search"]["initial"] = [[-0.1, 0.0, 0.0], [0.1, 0.0, 0.0]]  # 20 cm apart: wider than 8 cm
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump(data))
    result = runner.invoke(app, ["optimize", str(job)])
    assert result.exit_code == 2
    assert f"{job}: search.initial: the gripper cannot hold this grasp" in result.output


def test_a_part_too_wide_everywhere_is_a_one_line_error(tmp_path):
    data = gripper_job(box_part(tmp_path, extents=(0.2, 0.2, 0.2)))
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump(data))
    result = runner.invoke(app, ["optimize", str(job)])
    assert result.exit_code == 2, result.output
    assert f"{job}: gripper: cannot draw an admissible start: no executable grasp" in result.output


@pytest.mark.slow
@pytest.mark.parametrize("config", ["gripper_franka_gearwheel.yaml", "gripper_robotiq_bracket.yaml"])
def test_the_gripper_configs_give_grasps_clear_of_the_part(tmp_path, config):
    """Each shipped gripper config, with 2 starts of 20 iterations (the config's object, contact
    model and gripper as shipped), re-checked independently and by verify."""
    path = ROOT / "configs" / config
    data = yaml.safe_load(path.read_text())
    mesh_path = (path.parent / data["object"]["mesh"]["path"]).resolve()
    data["object"]["mesh"]["path"] = str(mesh_path)
    data["search"].update(starts=2, max_iterations=20)
    data["output"]["keep"] = 1
    job = tmp_path / config
    job.write_text(yaml.safe_dump(data))
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["optimize", str(job), "-o", str(out)])
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    jaws = parse_job(data, str(path)).gripper.jaws
    mesh = trimesh.load(mesh_path)
    assert document["grasps"]
    for grasp in document["grasps"]:
        check_gripper_grasp(grasp, mesh, jaws, 1e-6 * float(np.max(mesh.extents)))
    verified = runner.invoke(app, ["verify", str(out)])
    assert verified.exit_code == 0, verified.output
    assert "contacts on the object" not in verified.output


def test_steps_are_halved_until_the_grasp_fits_and_starts_are_executable():
    from graspplan.gripper.run import build_gripper

    data = {
        "object": {"ellipsoid": {"radii": [0.02, 0.03, 0.05]}},
        "contacts": {"count": 2, "model": "sfce", "mu": 0.5, "torsion_mu": 0.5},
        "quality": "epsilon_l1",
        "gripper": {"parallel_jaw": {"max_width": 0.07, "approaches": 8,
                                     "finger": {"width": 0.01, "depth": 0.01, "thickness": 0.005}}},
    }
    gripper = build_gripper(parse_job(data, "job.yaml"), "job.yaml")
    surface = gripper.problem.surface
    assert 0 < gripper.placer.collider.deviation < 1e-4  # the tessellation's sag, subtracted from distances
    sample = surface.project(np.array([[-0.02, 0.0, 0.0], [0.02, 0.0, 0.0]]))
    assert surface.executable(sample)
    # pull the contacts towards the poles: the full step would open the grasp beyond the widest (0.0672)
    tangent = np.array([[0.02, 0.0, -0.05], [-0.02, 0.0, 0.05]])
    assert not surface.executable(surface.base.step(sample, tangent))
    moved = surface.step(sample, tangent)
    width = np.linalg.norm(moved.points[1] - moved.points[0])
    assert surface.executable(moved) and 0.04 < width <= gripper.placer.jaws.widest_grasp
    starts = [surface.random(np.random.default_rng(seed), 2) for seed in range(3)]
    assert all(surface.executable(start) for start in starts)
    again = surface.random(np.random.default_rng(0), 2)
    assert np.array_equal(again.points, starts[0].points)  # a start is a function of its generator


@pytest.mark.tampered_documents
def test_verify_rechecks_the_gripper_record_and_catches_each_forgery(tmp_path):
    """verify re-derives the gripper record from the contacts, the job's jaws and the object's
    points (graspplan/gripper_check.py): each forged field fails, naming it. The job names its mesh
    relative to its folder, and the result is written elsewhere: --job-dir finds the mesh."""
    folder = tmp_path / "job"
    folder.mkdir()
    box_part(folder)
    data = gripper_job("part.stl")
    (folder / "job.yaml").write_text(yaml.safe_dump(data))
    out = tmp_path / "elsewhere" / "out.json"
    out.parent.mkdir()
    ran = runner.invoke(app, ["optimize", str(folder / "job.yaml"), "-o", str(out)])
    assert ran.exit_code == 0, ran.output
    document = json.loads(out.read_text())
    lost = runner.invoke(app, ["verify", str(out)])
    assert lost.exit_code == 0 and "--job-dir" in lost.output and "clearance against the object" in lost.output
    found = runner.invoke(app, ["verify", str(out), "--job-dir", str(folder)])
    assert found.exit_code == 0, found.output
    assert "contacts on the object" not in found.output and "clearance against the object" not in found.output
    gripper = document["grasps"][0]["gripper"]
    assert gripper["collision_free"] is True and gripper["clearance"] > 0

    from graspplan.gripper.geometry import Jaws
    from graspplan.gripper_check import check_gripper
    from graspplan.verify import object_check, verify_result

    objects = object_check(document, out, base_dir=folder)  # the object rebuilt once for every forgery
    assert objects.surface is not None
    assert verify_result(document, objects=objects).ok

    def forged(change):
        copy = json.loads(json.dumps(document))
        change(copy["grasps"][0]["gripper"])
        return verify_result(copy, objects=objects)

    def shift(box):
        box["box"]["transform"][0][3] += 0.01

    forgeries = {
        "gripper.clearance": lambda g: g.update(clearance=g["clearance"] + 0.05),
        "gripper.collision_free": lambda g: g.update(collision_free=False),
        "gripper.width": lambda g: g.update(width=g["width"] + 1e-3),
        "gripper.pose.quaternion_xyzw": lambda g: g["pose"].update(quaternion_xyzw=[0.0, 0.0, 0.0, 1.0]),
        "gripper.geometry[0].box.transform": lambda g: shift(g["geometry"][0]),
        "gripper.required_clearance": lambda g: g.update(required_clearance=0.0),
    }
    for key, change in forgeries.items():
        report = forged(change)
        assert not report.ok and key in report.failure, (key, report.failure)
    # every number of the record replaced by NaN, an infinity, a huge value or a string fails,
    # with the object or without it (the contacts alone then bound the clearance)
    jaws = Jaws.from_spec(parse_job(data).gripper.jaws)
    points = np.array([c["point"] for c in document["grasps"][0]["contacts"]])
    samples = objects.surface.tessellate(4)[0]
    assert check_gripper(gripper, points, jaws, jaws.max_width, samples) == ""
    fields = [("width",), ("clearance",), ("required_clearance",), ("free_approaches",), ("approaches",),
              ("approach", 1), ("closing", 0), ("pose", "position", 2), ("pose", "quaternion_xyzw", 3),
              ("pose", "matrix", 1, 2), ("geometry", 1, "box", "extents", 0), ("pads", 0, "box", "transform", 0, 3)]
    for field in fields:
        for bad in (float("nan"), float("inf"), 1e300, "0.1"):
            copy = json.loads(json.dumps(gripper))
            holder = copy
            for key in field[:-1]:
                holder = holder[key]
            holder[field[-1]] = bad
            for on_object in (samples, None):
                failure = check_gripper(copy, points, jaws, jaws.max_width, on_object)
                assert failure.startswith("gripper."), (field, bad, failure)
