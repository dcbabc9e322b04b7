"""Shared builders for the mesh tests (not a test module)."""

from __future__ import annotations

import numpy as np
import trimesh

from graspplan.surfaces.mesh import MeshSurface
from graspplan.surfaces.mesh_loading import clean_mesh, smooth_mesh


def sphere_mesh(radius=1.0, subdivisions=4, center=(0.0, 0.0, 0.0)):
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    mesh.apply_translation(center)
    return clean_mesh(mesh, "icosphere")


def ellipsoid_mesh(radii=(1.0, 1.0, 3.0), subdivisions=5):
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    mesh.vertices = mesh.vertices * np.asarray(radii)
    return clean_mesh(mesh, "ellipsoid")


def surface(mesh, smoothing=True):
    if smoothing:
        mesh = smooth_mesh(mesh, "taubin", 10, 0.5, 0.51, "test mesh")
    return MeshSurface(mesh, "test mesh")


def write(mesh, path):
    mesh.export(str(path))
    return path


def open_mesh():
    mesh = sphere_mesh(subdivisions=2)
    return trimesh.Trimesh(mesh.vertices, mesh.faces[3:], process=False)


def nan_mesh():
    mesh = sphere_mesh(subdivisions=2)
    vertices = mesh.vertices.copy()
    vertices[7] = np.nan
    return trimesh.Trimesh(vertices, mesh.faces, process=False)


def flat_mesh():
    """Closed but flat: a square triangulated on both sides (different diagonals), volume zero."""
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    faces = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])
    return trimesh.Trimesh(vertices, faces, process=False)


def sliver_mesh():
    """A tetrahedron with an extra vertex on an edge: one triangle of zero area."""
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0.0]])
    faces = np.array([[0, 2, 4], [0, 4, 1], [0, 1, 3], [0, 3, 2], [1, 4, 3], [4, 2, 3], [1, 2, 4][::-1]])
    return trimesh.Trimesh(vertices, faces[:6].tolist() + [[1, 4, 2]], process=False)
