"""CSG workpieces: watertight meshes from the spec, rounding, transforms, errors with key paths, export."""

import numpy as np
import pytest
import trimesh
import yaml

from graspplan.errors import SpecError
from graspplan.export import export_mesh, export_object, object_mesh
from graspplan.problem import build_problem, build_surface
from graspplan.spec import load_job, parse_job
from graspplan.surfaces.csg import rotation_matrix

BASE = {"contacts": {"count": 3, "model": "pcwf", "mu": 0.5}, "quality": "simplified_analytic_center"}
BLOCK = {"box": {"size": [6.0, 4.0, 2.0]}}
BORE = {"cylinder": {"radius": 0.8, "height": 3.0}}


def workpiece(shape, **options):
    job = parse_job({**BASE, "object": {"csg": {"shape": shape, **options}}}, "job.yaml")
    return build_surface(job, "job.yaml")


def test_block_with_bore_is_watertight_with_the_right_volume():
    surface = workpiece({"difference": [BLOCK, BORE]}, segments=128)
    mesh = surface.mesh
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(6 * 4 * 2 - np.pi * 0.8**2 * 2, rel=1e-3)
    assert np.allclose(surface.center_of_mass, 0.0, atol=1e-9)
    assert mesh.edges_unique_length.max() <= 6.0 / 20 * (1 + 1e-6)  # default max_edge: largest extent / 20
    bore = surface.project(np.array([[0.1, 0.0, 0.0]]))  # inside the bore: its wall, normal towards the axis
    assert np.linalg.norm(bore.points[0, :2]) == pytest.approx(0.8, rel=1e-3)
    assert bore.normals[0, 0] < -0.99


@pytest.mark.parametrize("max_edge", [0.5, 0.3, 0.17])
def test_sharp_workpieces_keep_every_edge_within_max_edge(max_edge):
    """The promise of ``max_edge`` holds whatever ``refine_to_length`` rounds to (it changed in manifold3d 4)."""
    for shape in ({"difference": [BLOCK, BORE]}, BLOCK):
        mesh = workpiece(shape, segments=64, max_edge=max_edge).mesh
        assert mesh.is_watertight
        assert mesh.edges_unique_length.max() <= max_edge * (1 + 1e-6)
        assert mesh.edges_unique_length.max() > 0.3 * max_edge  # refined to about the length, not far below


def test_l_bracket_union_with_translations():
    foot = {"box": {"size": [4.0, 2.0, 0.5]}, "translate": [0.0, 0.0, 0.25]}
    wall = {"box": {"size": [0.5, 2.0, 3.0]}, "translate": [-1.75, 0.0, 1.5]}
    surface = workpiece({"union": [foot, wall]}, max_edge=0.25)
    mesh = surface.mesh
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(4 * 2 * 0.5 + 0.5 * 2 * 2.5, rel=1e-9)
    assert np.allclose(mesh.bounds, [[-2, -1, 0], [2, 1, 3]])
    expected = (4 * 0.5 * np.array([0, 0, 0.25]) * 2 + 0.5 * 2 * 2.5 * np.array([-1.75, 0, 1.75])) / 6.5
    expected[0] = (4.0 * 0.0 + 2.5 * -1.75) / 6.5
    assert np.allclose(surface.center_of_mass, expected, atol=1e-9)


def test_rotation_convention_and_intersection():
    assert np.allclose(rotation_matrix([90, 0, 0]) @ [0, 0, 1], [0, -1, 0])
    assert np.allclose(rotation_matrix([0, 0, 90]) @ [1, 0, 0], [0, 1, 0])
    lying = workpiece({"cylinder": {"radius": 1.0, "height": 4.0}, "rotate": [90.0, 0.0, 0.0]}, max_edge=0.5)
    assert np.allclose(lying.mesh.extents, [2.0, 4.0, 2.0], atol=1e-6)
    lens = workpiece({"intersection": [{"sphere": {"radius": 1.0}}, {"box": {"size": [4.0, 4.0, 1.0]}}]}, max_edge=0.2)
    assert lens.mesh.is_watertight
    assert np.allclose(lens.mesh.extents[2], 1.0)


def test_rounded_workpiece_has_no_sharp_edges():
    sharp = workpiece({"difference": [BLOCK, BORE]}, segments=128)
    rounded = workpiece({"difference": [BLOCK, BORE]}, round=0.4)
    mesh = rounded.mesh
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert np.degrees(mesh.face_adjacency_angles.max()) < 45.0  # sharp: 90
    assert np.degrees(sharp.mesh.face_adjacency_angles.max()) == pytest.approx(90.0)
    # the flat faces stay where they were; the rounding removes a little material at the edges
    assert np.allclose(mesh.bounds, [[-3, -2, -1], [3, 2, 1]], atol=0.02)
    # each convex edge of length l loses r^2 (1 - pi/4) l: 12 block edges and the bore's two rims
    edges = 4 * (6.0 + 4.0 + 2.0) + 2 * 2 * np.pi * 0.8
    assert mesh.volume == pytest.approx(sharp.mesh.volume - 0.4**2 * (1 - np.pi / 4) * edges, rel=2e-3)
    # a contact on the edge region gets a normal between the two faces
    edge = rounded.project(np.array([[3.5, 0.0, 1.5]]))
    assert 0.3 < edge.normals[0, 0] < 0.95 and 0.3 < edge.normals[0, 2] < 0.95


def test_rounded_transforms_match_the_sharp_ones():
    node = {"box": {"size": [2.0, 1.0, 1.0]}, "rotate": [0.0, 0.0, 90.0], "translate": [1.0, 2.0, 3.0]}
    sharp = workpiece(node, max_edge=0.2)
    rounded = workpiece(node, round=0.2)
    assert np.allclose(rounded.center_of_mass, [1, 2, 3], atol=1e-3)
    assert np.allclose(rounded.mesh.bounds, sharp.mesh.bounds, atol=0.02)


@pytest.mark.parametrize(
    "csg, key, words",
    [
        ({"shape": {"difference": [BLOCK, {"box": {"size": [9.0, 9.0, 9.0]}}]}}, "object.csg.shape", "empty"),
        ({"shape": {"difference": [BLOCK, BORE]}, "round": 1.5}, "object.csg.shape.difference[0].box", "half the box"),
        ({"shape": {"union": [BLOCK, {"cylinder": {"radius": 0.3, "height": 5.0}}]}, "round": 0.4}, "object.csg.shape.union[1].cylinder", "radius"),
        ({"shape": {"difference": [BLOCK, BORE]}, "round": 0.4, "max_edge": 0.005}, "object.csg.max_edge", "grid points"),
        ({"shape": {"difference": [BLOCK, {"cylindre": {"radius": 1.0}}]}}, "object.csg.shape.difference[1].cylindre", "unknown key"),
        ({"shape": {"union": [BLOCK]}}, "object.csg.shape", "at least two"),
        ({"shape": {"box": {"size": [1.0, 1.0]}}}, "object.csg.shape.box.size", ""),
        ({"shape": {"box": {"size": [1.0, 1.0, 1.0]}, "sphere": {"radius": 1.0}}}, "object.csg.shape", "exactly one"),
        ({"shape": {"sphere": {"radius": 1.0}, "rotate": [0.0, 90.0]}}, "object.csg.shape.rotate", ""),
        ({"shape": {"sphere": {"radius": 1.0}}, "segments": 3}, "object.csg.segments", ""),
        ({"shape": BLOCK, "round": -1.0}, "object.csg.round", "greater than or equal to 0.000000001"),
    ],
)
def test_bad_csg_specs_name_the_key(csg, key, words):
    with pytest.raises(SpecError) as caught:
        build_problem(parse_job({**BASE, "object": {"csg": csg}}, "job.yaml"), "job.yaml")
    assert caught.value.file == "job.yaml"
    assert caught.value.key.startswith(key)
    assert words in caught.value.message


def test_export_writes_the_workpiece_whole(tmp_path):
    job_path = tmp_path / "part.yaml"
    job_path.write_text(yaml.safe_dump({**BASE, "object": {"csg": {"shape": {"difference": [BLOCK, BORE]}, "round": 0.4}}}))
    job = load_job(job_path)
    written = export_object(job, tmp_path / "part.stl", str(job_path))
    again = trimesh.load(str(written))
    built = build_surface(job, str(job_path)).mesh
    assert again.is_watertight and len(again.faces) == len(built.faces)
    assert again.volume == pytest.approx(built.volume, rel=1e-6)
    # an exported part is a valid mesh object again
    mesh_job = tmp_path / "again.yaml"
    mesh_job.write_text(yaml.safe_dump({**BASE, "object": {"mesh": {"path": "part.stl", "smoothing": {"method": "none"}}}}))
    assert build_surface(load_job(mesh_job), str(mesh_job)).mesh.volume == pytest.approx(built.volume, rel=1e-6)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_export_of_parametric_surfaces_and_bad_suffix(tmp_path):
    job = parse_job({**BASE, "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}}})
    written = export_object(job, tmp_path / "ellipsoid.ply")
    mesh = trimesh.load(str(written))
    assert mesh.is_watertight and mesh.volume == pytest.approx(4 / 3 * np.pi * 3, rel=1e-2)
    with pytest.raises(SpecError, match="unsupported mesh format"):
        export_mesh(mesh, tmp_path / "ellipsoid.xyz")
    assert not (tmp_path / "ellipsoid.xyz").exists()
    assert len(object_mesh(build_surface(job), resolution=2).faces) == 320


def test_workpieces_and_flows_are_deterministic():
    from graspplan.flow import FlowSettings, gradient_flow
    from graspplan.multistart import start_samples

    first = workpiece({"difference": [BLOCK, BORE]}, round=0.4)
    second = workpiece({"difference": [BLOCK, BORE]}, round=0.4)
    assert np.array_equal(first.vertices, second.vertices) and np.array_equal(first.faces, second.faces)
    problem = build_problem(parse_job({**BASE, "object": {"csg": {"shape": {"difference": [BLOCK, BORE]}, "round": 0.4}}}))
    runs = []
    for _ in range(2):
        start = start_samples(problem, 2, seed=3)[1]
        runs.append(gradient_flow(problem, start, FlowSettings(max_iterations=40), record=False))
    assert np.array_equal(runs[0].sample.points, runs[1].sample.points)
    assert runs[0].evaluation.value == runs[1].evaluation.value
