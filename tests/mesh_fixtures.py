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
