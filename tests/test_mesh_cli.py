"""The ``export`` command and exit code 2 for bad meshes, through Typer's test runner."""

import pytest
import trimesh
import yaml
from typer.testing import CliRunner

from graspplan.cli.main import app

from mesh_fixtures import sphere_mesh, write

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
