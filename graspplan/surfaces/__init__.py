"""Surfaces: geometry only (points, normals, normal derivatives, steps, random points)."""

from .base import Surface, SurfaceSample, riemannian_gradient, tangent_projection
from .parametric import Ellipsoid, Sphere, StarSurface, Superquadric

__all__ = [
    "Surface",
    "SurfaceSample",
    "riemannian_gradient",
    "tangent_projection",
    "Ellipsoid",
    "Sphere",
    "StarSurface",
    "Superquadric",
]
