"""The ``export`` command and exit code 2 for bad meshes, through Typer's test runner."""

import json
from pathlib import Path

import pytest
import trimesh
import yaml
from typer.testing import CliRunner

from graspplan.cli.main import app

from mesh_fixtures import flat_mesh, nan_mesh, open_mesh, sliver_mesh, sphere_mesh, write

BASE = {"contacts": {"count": 3, "model": "pcwf", "mu": 0.5}, "quality": "simplified_analytic_center"}


def run(*args):
    return CliRunner().invoke(app, ["export", *map(str, args)])


def test_export_writes_the_workpiece(tmp_path):
    job = tmp_path / "block.yaml"
    job.write_text(yaml.safe_dump({**BASE, "object": {"csg": {"shape": {"difference": [{"box": {"size": [6.0, 4.0, 2.0]}}, {"cylinder": {"radius": 0.8, "height": 3.0}}]}}}}))
    result = run(job, "-o", tmp_path / "block.stl")
    assert result.exit_code == 0, result.output
    assert trimesh.load(str(tmp_path / "block.stl")).is_watertight


@pytest.mark.parametrize("kind", ["missing", "open", "garbage"])
def test_bad_meshes_exit_2_with_one_line(tmp_path, kind):
    if kind == "open":
        mesh = sphere_mesh(subdivisions=2)
        write(trimesh.Trimesh(mesh.vertices, mesh.faces[2:], process=False), tmp_path / "part.stl")
    elif kind == "garbage":
        (tmp_path / "part.stl").write_bytes(b"\x00\x01 not a mesh")
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump({**BASE, "object": {"mesh": {"path": "part.stl"}}}))
    result = run(job, "-o", tmp_path / "out.stl")
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "job.yaml: object.mesh.path:" in lines[0] and "part.stl" in lines[0]
    assert not (tmp_path / "out.stl").exists()


def test_unknown_output_format_exits_2(tmp_path):
    job = tmp_path / "ball.yaml"
    job.write_text(yaml.safe_dump({**BASE, "object": {"sphere": {"radius": 1.0}}}))
    result = run(job, "-o", tmp_path / "ball.xyz")
    assert result.exit_code == 2 and "unsupported mesh format" in result.output


@pytest.mark.parametrize(
    "kind, words",
    [("open", "not closed"), ("nan", "not finite"), ("flat", "volume is zero"), ("sliver", "zero-area"),
     ("missing", "file not found"), ("garbage", "cannot read")],
)
def test_optimize_refuses_bad_meshes_with_exit_2(tmp_path, kind, words):
    makers = {"open": open_mesh, "nan": nan_mesh, "flat": flat_mesh, "sliver": sliver_mesh}
    if kind in makers:
        write(makers[kind](), tmp_path / "part.ply")
    elif kind == "garbage":
        (tmp_path / "part.ply").write_bytes(b"ply\nformat nonsense\n")
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump({**BASE, "object": {"mesh": {"path": "part.ply", "smoothing": {"method": "none"}}}}))
    result = CliRunner().invoke(app, ["optimize", str(job), "-o", str(tmp_path / "out.json")])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and f"{job}: object.mesh.path: {tmp_path / 'part.ply'}: " in lines[0] and words in lines[0]
    assert not (tmp_path / "out.json").exists()


def test_real_world_mesh_job_gives_verified_force_closure_grasps(tmp_path):
    """The gear wheel (not made by this project): ranked grasps, certificates accepted by verify."""
    gear = Path(__file__).resolve().parents[1] / "meshes" / "gearwheel_remeshed.stl"
    job = tmp_path / "gear.yaml"
    job.write_text(yaml.safe_dump({
        **BASE,
        "object": {"mesh": {"path": str(gear)}},
        "search": {"starts": 2, "seed": 0, "max_iterations": 80,
                   "initial": [[20.0, 0.0, 4.0], [-10.0, 17.0, 4.0], [-10.0, -17.0, 4.0]]},
        "output": {"keep": 3},
    }))
    out = tmp_path / "gear.json"
    result = CliRunner().invoke(app, ["optimize", str(job), "-o", str(out)])
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    grasps = document["grasps"]
    assert grasps and [g["rank"] for g in grasps] == list(range(1, len(grasps) + 1))
    assert any(g["force_closure"] for g in grasps)
    assert all("coords" not in c for g in grasps for c in g["contacts"])
    verified = CliRunner().invoke(app, ["verify", str(out)])
    assert verified.exit_code == 0, verified.output
