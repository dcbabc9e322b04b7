"""Exact distances between gripper boxes and the object's triangle mesh (python-fcl).

The object is FCL's bounding-volume hierarchy of its triangles (built by
:func:`trimesh.collision.mesh_to_BVH`). Whether a box meets the object is FCL's collision test of
the solid box (an ``fcl.Box`` primitive against the triangles); its distance is FCL's exact
triangle-triangle distance between the box's surface and the object's, not a sampling of points.
A box wholly inside the object meets no triangle, so a box that meets none is also tested for
lying inside (its centre, by trimesh's ray test: such a box is wholly inside or wholly outside).

For a parametric surface the mesh is its tessellation, whose vertices lie on the surface; the
true surface can bulge past a triangle by at most about ``deviation`` (the largest distance from
a triangle's centroid to the surface, measured once), which is subtracted from every distance.
For mesh and CSG objects the mesh is the surface itself (``deviation`` 0).
"""

from __future__ import annotations

import numpy as np

from ..fixture.access import LazyMesh

#: a distance standing for "crosses the object" (FCL reports -1 for intersecting pairs)
INSIDE = -np.inf


class ObjectCollider(LazyMesh):
    """The object's triangle mesh as FCL sees it.

    Parameters
    ----------
    vertices : (V, 3) float
    faces : (F, 3) int
    deviation : float
        How far the true surface may lie outside the triangles (subtracted from distances).
    """

    cached = ("_mesh", "_bvh")  # FCL objects do not pickle either: rebuilt in each worker process

    def __init__(self, vertices, faces, deviation: float = 0.0):
        super().__init__(vertices, faces)
        self.deviation = float(deviation)

    @property
    def bvh(self):
        if self._bvh is None:
            import fcl
            from trimesh.collision import mesh_to_BVH

            self._bvh = fcl.CollisionObject(mesh_to_BVH(self.mesh), fcl.Transform())
        return self._bvh

    def box_distance(self, extents, transform) -> float:
        """Least distance between one box and the object (``INSIDE`` when they overlap).

        Overlap is FCL's collision test of the solid box (an ``fcl.Box``: object triangles
        inside the box count); the distance is then FCL's triangle-triangle distance between the
        box's 12 triangles and the object's, which is exact (its box-primitive distance runs GJK
        to a tolerance and can overstate the distance in the fifth digit)."""
        import fcl
        import trimesh
        from trimesh.collision import mesh_to_BVH

        transform = np.asarray(transform, dtype=float)
        placed = fcl.Transform(transform[:3, :3], transform[:3, 3])
        solid = fcl.CollisionObject(fcl.Box(*map(float, extents)), placed)
        if fcl.collide(self.bvh, solid, fcl.CollisionRequest(), fcl.CollisionResult()):
            return INSIDE
        surface = fcl.CollisionObject(mesh_to_BVH(trimesh.creation.box(extents=extents)), placed)
        distance = fcl.distance(self.bvh, surface, fcl.DistanceRequest(), fcl.DistanceResult())
        return float(distance) - self.deviation

    def overlaps(self, boxes, margin: float) -> bool:
        """Whether any of ``boxes`` (``(extents, transform)`` pairs), each grown by ``margin`` on
        every side (plus ``deviation``), meets the object's triangles or lies inside the object.
        False means every box is at least ``margin`` from the object: the grown box contains the
        set of points within ``margin`` of the box. A collision query, much cheaper than a distance."""
        import fcl

        grow = 2.0 * (float(margin) + self.deviation)
        centres = []
        for extents, transform in boxes:
            transform = np.asarray(transform, dtype=float)
            box = fcl.CollisionObject(fcl.Box(*(float(e) + grow for e in extents)),
                                      fcl.Transform(transform[:3, :3], transform[:3, 3]))
            if fcl.collide(self.bvh, box, fcl.CollisionRequest(), fcl.CollisionResult()):
                return True
            centres.append(transform[:3, 3])
        return bool(centres) and bool(np.any(self.inside(np.array(centres))))

    def inside(self, points) -> np.ndarray:
        """(m,) bool: which points lie inside the object (ray parity on the mesh)."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        return np.asarray(self.mesh.ray.contains_points(points), dtype=bool)

    def clearance(self, boxes) -> float:
        """Least distance between the object and any of ``boxes`` (``(extents, transform)`` pairs);
        ``INSIDE`` when one overlaps it or lies inside it."""
        least = np.inf
        centres = []
        for extents, transform in boxes:
            least = min(least, self.box_distance(extents, transform))
            if least == INSIDE:
                return least
            centres.append(np.asarray(transform)[:3, 3])
        if centres and np.any(self.inside(np.array(centres))):
            return INSIDE
        return least


def tessellation_deviation(surface, vertices, faces) -> float:
    """The largest distance from a triangle's centroid to the surface (0 for a mesh object)."""
    centroids = np.asarray(vertices)[np.asarray(faces)].mean(axis=1)
    projected = surface.project(centroids).points
    return float(np.max(np.linalg.norm(projected - centroids, axis=1)))
