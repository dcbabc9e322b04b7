"""A closed triangle mesh with a smooth (Phong) normal field: contacts on real objects.

Geometry. The points live on the flat triangles; the normal reported for a contact is the
*Phong normal*: the vertex normals interpolated with the point's barycentric weights inside its
triangle and normalised,

    n(p) = m / |m|,   m = sum_i b_i(p) N_i,

continuous across edges (the vertex normals are shared) and smooth inside each triangle.

Derivative. The barycentric weights are linear on the triangle's plane with gradients
``g_i = nf x e_i / (2 area)`` (``nf`` the face normal, ``e_i`` the edge opposite vertex i, in the
winding order), so ``dm = sum_i N_i g_i^T`` and

    Dn = (I - n n^T) dm / |m|,

which is zero on ``nf``. A contact moves in its triangle's plane (the retraction is the closest
point, whose derivative is the projection onto that plane), so the sample's ``tangent_normals``
are the face normals and ``Dn v`` is the exact change of the reported normal along any
displacement ``v`` followed by the retraction (as long as the point stays in its triangle).

Retraction. The closest point on the mesh, found exactly: a bound ``d`` from the triangle of the
previous position (the hint) and its three neighbours, then every triangle whose bounding box
meets the cube ``x +- d`` (an R-tree query: a superset of the triangles within distance ``d``),
then the nearest of those. Without a hint, trimesh's global query. Ties go to the lowest triangle
index, so results are deterministic.
"""

from __future__ import annotations

import numpy as np

from ..errors import SurfaceError
from .base import Surface, SurfaceSample
from .mesh_loading import corner_normal_alignment


def closest_points_on_triangles(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Closest point of each triangle to its point (Ericson's region tests, vectorised).

    Parameters
    ----------
    triangles : (n, 3, 3) float
    points : (n, 3) float

    Returns
    -------
    (n, 3) float
    """
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ab, ac, ap = b - a, c - a, points - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = points - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = points - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denominator = 1.0 / (va + vb + vc)
        v_inside = vb * denominator
        w_inside = vc * denominator
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    result = a + v_inside[:, None] * ab + w_inside[:, None] * ac
    # later assignments take precedence: regions are disjoint, order as in Ericson
    on_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    result = np.where(on_bc[:, None], b + t_bc[:, None] * (c - b), result)
    on_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    result = np.where(on_ac[:, None], a + t_ac[:, None] * ac, result)
    on_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    result = np.where(on_ab[:, None], a + t_ab[:, None] * ab, result)
    at_c = (d6 >= 0) & (d5 <= d6)
    result = np.where(at_c[:, None], c, result)
    at_b = (d3 >= 0) & (d4 <= d3)
    result = np.where(at_b[:, None], b, result)
    at_a = (d1 <= 0) & (d2 <= 0)
    result = np.where(at_a[:, None], a, result)
    return result


class MeshSurface(Surface):
    """Surface of a closed, outward-oriented triangle mesh with a Phong normal field.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        A checked mesh (see :func:`graspplan.surfaces.mesh_loading.load_mesh`); it is copied.
    name : str
        For error messages.

    Notes
    -----
    The surface stays in the mesh file's frame; :attr:`center_of_mass` is the volumetric centre
    of mass (uniform density), about which the problem takes the wrenches.
    """

    kind = "mesh"

    def __init__(self, mesh, name: str = "mesh"):
        mesh = mesh.copy()
        self.mesh = mesh
        self.name = name
        self.vertices = np.asarray(mesh.vertices, dtype=float)
        self.faces = np.asarray(mesh.faces, dtype=np.int64)
        if not mesh.is_watertight or not mesh.volume > 0:
            raise SurfaceError(f"{name}: a mesh surface needs a closed, outward-oriented mesh")
        alignment = corner_normal_alignment(mesh)
        if np.any(alignment <= 0.0):
            count = int(np.any(alignment <= 0, axis=1).sum())
            raise SurfaceError(f"{name}: the interpolated normal field turns inward on {count} triangles (folds or spikes)")
        self.triangles = self.vertices[self.faces]  # (F, 3, 3)
        self.face_normals = np.asarray(mesh.face_normals, dtype=float)
        self.corner_normals = np.asarray(mesh.vertex_normals, dtype=float)[self.faces]  # (F, 3, 3)
        a, b, c = self.triangles[:, 0], self.triangles[:, 1], self.triangles[:, 2]
        doubled = np.cross(b - a, c - a)
        twice_area = np.linalg.norm(doubled, axis=1)
        # gradients of the barycentric weights in the face plane: nf x (opposite edge) / (2 area)
        opposite = np.stack([c - b, a - c, b - a], axis=1)
        self.weight_gradients = np.cross(self.face_normals[:, None, :], opposite) / twice_area[:, None, None]
        self.cumulative_area = np.cumsum(0.5 * twice_area)
        self.neighbours = self._edge_neighbours(mesh)
        self._center = np.asarray(mesh.center_mass, dtype=float)
        self._size = float(np.max(np.linalg.norm(self.vertices - self._center, axis=1)))
        self._tree = None

    @staticmethod
    def _edge_neighbours(mesh) -> np.ndarray:
        """(F, 3) the triangles sharing an edge with each triangle (closed mesh: exactly three)."""
        adjacency = np.asarray(mesh.face_adjacency)
        pairs = np.concatenate([adjacency, adjacency[:, ::-1]])
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))
        pairs = pairs[order]
        return pairs[:, 1].reshape(len(mesh.faces), 3)

    # -- Surface interface -------------------------------------------------------------------
    @property
    def size(self) -> float:
        """Largest distance from the centre of mass to a vertex."""
        return self._size

    @property
    def center_of_mass(self) -> np.ndarray:
        return self._center.copy()

    @property
    def face_count(self) -> int:
        return len(self.faces)

    def project(self, points, hint=None) -> SurfaceSample:
        """Closest points on the mesh, with the Phong normal field there.

        Parameters
        ----------
        points : (k, 3) float
        hint : (k,) int, optional
            Triangles near which the closest points are expected (the previous positions').
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if points.ndim != 2 or points.shape[1] != 3:
            raise SurfaceError(f"points must be (k, 3), got {points.shape}")
        if not np.all(np.isfinite(points)):
            raise SurfaceError("cannot project a non-finite point onto the mesh")
        if hint is None:
            closest, faces = self.global_closest(points)
        else:
            closest, faces = self.local_closest(points, np.asarray(hint, dtype=np.int64))
        return self.at_faces(closest, faces)

    def global_closest(self, points):
        """trimesh's closest-point query over the whole mesh: ``(closest (k, 3), faces (k,))``."""
        closest, _, faces = self.mesh.nearest.on_surface(points)
        return np.asarray(closest, dtype=float), np.asarray(faces, dtype=np.int64)

    @property
    def tree(self):
        """R-tree of the triangles' bounding boxes (trimesh's, built on first use)."""
        if self._tree is None:
            self._tree = self.mesh.triangles_tree
        return self._tree

    def local_closest(self, points, hint):
        """Exact closest points, searched from the hint triangles: ``(closest (k, 3), faces (k,))``."""
        k = len(points)
        near = np.concatenate([hint[:, None], self.neighbours[hint]], axis=1)  # (k, 4)
        flat = near.ravel()
        repeated = np.repeat(points, near.shape[1], axis=0)
        candidates = closest_points_on_triangles(self.triangles[flat], repeated)
        bound = np.sqrt(np.min(np.sum((candidates - repeated) ** 2, axis=1).reshape(k, -1), axis=1))
        pad = 1e-9 * self._size
        owners, faces = [], []
        for i in range(k):
            low = points[i] - bound[i] - pad
            high = points[i] + bound[i] + pad
            found = np.fromiter(self.tree.intersection(np.concatenate([low, high])), dtype=np.int64)
            owners.append(np.full(len(found), i))
            faces.append(found)
        owners = np.concatenate(owners)
        faces = np.concatenate(faces)
        closest = closest_points_on_triangles(self.triangles[faces], points[owners])
        distance = np.sum((closest - points[owners]) ** 2, axis=1)
        order = np.lexsort((faces, distance, owners))  # per point: nearest, then lowest index
        first = order[np.r_[True, owners[order][1:] != owners[order][:-1]]]
        if len(first) != k:  # pragma: no cover - the hint triangle itself is always found
            return self.global_closest(points)
        return closest[first], faces[first]

    def at_faces(self, points, faces) -> SurfaceSample:
        """Geometry at points lying on the given triangles.

        Parameters
        ----------
        points : (k, 3) float
            Points on the triangles (up to rounding).
        faces : (k,) int
        """
        faces = np.asarray(faces, dtype=np.int64)
        gradients = self.weight_gradients[faces]  # (k, 3, 3): row i = grad b_i
        corners = self.triangles[faces]
        weights = np.empty((len(faces), 3))
        weights[:, 0] = np.einsum("ij,ij->i", gradients[:, 0], points - corners[:, 1])
        weights[:, 1] = np.einsum("ij,ij->i", gradients[:, 1], points - corners[:, 2])
        weights[:, 2] = 1.0 - weights[:, 0] - weights[:, 1]
        normals_at_corners = self.corner_normals[faces]
        blended = np.einsum("ki,kia->ka", weights, normals_at_corners)
        length = np.linalg.norm(blended, axis=1)
        normals = blended / length[:, None]
        derivative = np.einsum("kia,kib->kab", normals_at_corners, gradients)  # dm/dp
        projector = np.eye(3)[None] - normals[:, :, None] * normals[:, None, :]
        shape = projector @ derivative / length[:, None, None]
        return SurfaceSample(points, normals, shape, None, faces, self.face_normals[faces])

    def random(self, rng: np.random.Generator, count: int) -> SurfaceSample:
        """Uniform by area: a triangle with probability proportional to its area, then a uniform
        point inside it (``sqrt`` trick on the barycentric weights)."""
        total = self.cumulative_area[-1]
        faces = np.minimum(np.searchsorted(self.cumulative_area, rng.random(count) * total, side="right"), len(self.faces) - 1)
        r1, r2 = rng.random(count), rng.random(count)
        s = np.sqrt(r1)
        weights = np.stack([1.0 - s, s * (1.0 - r2), s * r2], axis=1)
        points = np.einsum("ki,kia->ka", weights, self.triangles[faces])
        return self.at_faces(points, faces)

    def tessellate(self, resolution: int = 4):
        """The mesh itself: ``(vertices (V, 3), faces (F, 3))`` (``resolution`` is ignored)."""
        return self.vertices.copy(), self.faces.copy()
