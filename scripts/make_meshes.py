"""Regenerate the meshes in meshes/ that graspplan made (see meshes/README.md). From the
repository root:

    python -m scripts.make_meshes [--only NAME ...]

- ``gearwheel_remeshed.stl``: ``gearwheel.stl`` (MIT, not made here) remeshed into near-uniform
  triangles: its signed distance (trimesh, positive inside) sampled on a 0.5 mm grid, trilinearly
  interpolated, and meshed by manifold3d's ``level_set`` with 0.9 mm edges. The sharp CAD edges
  come out rounded by about one grid step; the volume is 0.7 % smaller. The original's long sliver
  triangles fold under smoothing and make its interpolated normals tilt across whole faces; the
  remeshed gear smooths cleanly. About a minute (the signed distance dominates).
- ``block_with_bore.stl``, ``l_bracket.stl``: the rounded CSG workpieces of
  ``configs/csg_block_with_bore.yaml`` and ``configs/csg_l_bracket.yaml`` as built by graspplan.
- ``ellipsoid_1_1_3.stl``: the paper's Example 1 ellipsoid (radii 1, 1, 3), an icosphere of 20,480
  triangles stretched along z.

The outputs are deterministic for given versions of trimesh and manifold3d.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT / "meshes"


def _trimesh_of(manifold):
    import trimesh

    mesh = manifold.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties, dtype=float)[:, :3], np.asarray(mesh.tri_verts), process=False)


def remeshed_gearwheel(grid_step: float = 0.5, edge: float = 0.9):
    """Level-set remeshing of ``gearwheel.stl`` (see the module docstring)."""
    import manifold3d
    import trimesh

    from graspplan.surfaces.mesh_loading import clean_mesh, read_mesh

    source = MESHES / "gearwheel.stl"
    original = clean_mesh(read_mesh(source), str(source))
    low = original.bounds[0] - 2 * grid_step
    high = original.bounds[1] + 2 * grid_step
    axes = [np.arange(low[i], high[i] + grid_step, grid_step) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    distance = trimesh.proximity.signed_distance(original, grid.reshape(-1, 3)).reshape(grid.shape[:3])
    values = distance.tolist()
    nx, ny, nz = distance.shape
    x0, y0, z0 = low.tolist()

    def inside(x, y, z):  # trilinear interpolation of the sampled signed distance
        fx, fy, fz = (x - x0) / grid_step, (y - y0) / grid_step, (z - z0) / grid_step
        i = min(max(int(fx), 0), nx - 2)
        j = min(max(int(fy), 0), ny - 2)
        k = min(max(int(fz), 0), nz - 2)
        u, v, w = fx - i, fy - j, fz - k
        a, b = values[i], values[i + 1]
        c00 = a[j][k] * (1 - u) + b[j][k] * u
        c01 = a[j][k + 1] * (1 - u) + b[j][k + 1] * u
        c10 = a[j + 1][k] * (1 - u) + b[j + 1][k] * u
        c11 = a[j + 1][k + 1] * (1 - u) + b[j + 1][k + 1] * u
        return (c00 * (1 - v) + c10 * v) * (1 - w) + (c01 * (1 - v) + c11 * v) * w

    bounds = (low + grid_step).tolist() + (high - grid_step).tolist()
    level_set = manifold3d.Manifold.level_set(inside, bounds, edge)
    return clean_mesh(_trimesh_of(level_set), "remeshed gearwheel")


def workpiece(config: str):
    from graspplan.problem import build_surface
    from graspplan.spec import load_job

    path = ROOT / "configs" / config
    return build_surface(load_job(path), str(path)).mesh


def ellipsoid():
    import trimesh

    from graspplan.surfaces.mesh_loading import clean_mesh

    mesh = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    mesh.vertices = mesh.vertices * np.array([1.0, 1.0, 3.0])
    return clean_mesh(mesh, "ellipsoid")


MAKERS = {
    "gearwheel_remeshed.stl": remeshed_gearwheel,
    "block_with_bore.stl": lambda: workpiece("csg_block_with_bore.yaml"),
    "l_bracket.stl": lambda: workpiece("csg_l_bracket.yaml"),
    "ellipsoid_1_1_3.stl": ellipsoid,
}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", choices=sorted(MAKERS), help="make only these files")
    args = parser.parse_args(argv)
    from graspplan.export import export_mesh

    for name in args.only or MAKERS:
        mesh = MAKERS[name]()
        export_mesh(mesh, MESHES / name)
        print(f"{name}: {len(mesh.faces)} triangles, watertight {mesh.is_watertight}, volume {mesh.volume:.6g}")


if __name__ == "__main__":
    main()
