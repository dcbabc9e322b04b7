"""CSG workpieces (boxes, cylinders, spheres; union, difference, intersection; rigid motions).

Two constructions, both with manifold3d, both giving a closed, consistently oriented mesh:

- **sharp** (no ``round``): exact booleans of the primitives (``Manifold.cube``, ``cylinder``,
  ``sphere``, with ``segments`` per full circle), then ``refine_to_length(max_edge)`` so the
  interpolated normal field turns over a band about one ``max_edge`` wide at the edges;
- **rounded** (``round: r``): the workpiece as a signed-distance function, meshed by
  ``Manifold.level_set`` (marching tetrahedra on a body-centred grid of spacing ``max_edge``,
  default ``r / 2``). Primitives are rounded exactly (a box is the set of points within ``r`` of
  a box smaller by ``r`` on every side; a cylinder likewise), booleans are the quadratic smooth
  minimum / maximum of radius ``r`` (so edges made by the booleans, concave or convex, are
  filleted over about ``r``). This is not the Minkowski rounding (manifold3d's
  ``minkowski_sum`` takes seconds on a block with a bore); its fillets differ from circular arcs
  by a fraction of ``r``.

Rotations are Euler angles in degrees about the fixed x, then y, then z axes (manifold3d's own
convention); a node's rotation is applied before its translation.
"""

from __future__ import annotations

import math

import numpy as np

from .mesh_loading import MeshError, clean_mesh

MAX_GRID_POINTS = 3_000_000  # level-set grid points (each costs one Python call, about 13 us)


def rotation_matrix(degrees) -> np.ndarray:
    """``Rz @ Ry @ Rx`` for angles about the fixed x, y, z axes, in degrees."""
    x, y, z = np.radians(np.asarray(degrees, dtype=float))
    cx, sx, cy, sy, cz, sz = math.cos(x), math.sin(x), math.cos(y), math.sin(y), math.cos(z), math.sin(z)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _motion(node):
    """``(R, t)`` of a node: x_world = R x_local + t."""
    rotation = np.eye(3) if node.rotate is None else rotation_matrix(node.rotate)
    translation = np.zeros(3) if node.translate is None else np.asarray(node.translate, dtype=float)
    return rotation, translation


# -- sharp construction ------------------------------------------------------------------------
def _manifold(node, segments: int, key: str):
    from manifold3d import Manifold

    kind = node.kind
    if kind == "box":
        shape = Manifold.cube(tuple(node.box.size), center=True)
    elif kind == "cylinder":
        spec = node.cylinder
        shape = Manifold.cylinder(spec.height, spec.radius, spec.radius, segments, center=True)
    elif kind == "sphere":
        shape = Manifold.sphere(node.sphere.radius, segments)
    else:
        parts = [_manifold(child, segments, f"{key}.{kind}[{i}]") for i, child in enumerate(getattr(node, kind))]
        shape = parts[0]
        for part in parts[1:]:
            if kind == "union":
                shape = shape + part
            elif kind == "difference":
                shape = shape - part
            else:
                shape = shape ^ part
    rotation, translation = _motion(node)
    if node.rotate is not None or node.translate is not None:
        shape = shape.transform(np.hstack([rotation, translation[:, None]]).tolist())
    return shape


# -- rounded construction ----------------------------------------------------------------------
def _smooth_min(a: float, b: float, k: float) -> float:
    h = max(k - abs(a - b), 0.0) / k
    return min(a, b) - h * h * k / 4.0


def _smooth_max(a: float, b: float, k: float) -> float:
    h = max(k - abs(a - b), 0.0) / k
    return max(a, b) + h * h * k / 4.0


def _check_round(node, r: float, key: str) -> None:
    kind = node.kind
    here = f"{key}.{kind}"
    if kind == "box":
        half = min(node.box.size) / 2.0
        if r >= half:
            raise MeshError(here, f"round ({r:g}) must be less than half the box's smallest edge ({half:g})")
    elif kind == "cylinder":
        limit = min(node.cylinder.radius, node.cylinder.height / 2.0)
        if r >= limit:
            raise MeshError(here, f"round ({r:g}) must be less than the cylinder's radius and half its height ({limit:g})")
    elif kind == "sphere":
        return
    else:
        for i, child in enumerate(getattr(node, kind)):
            _check_round(child, r, f"{key}.{kind}[{i}]")


def _distance_function(node, r: float):
    """Signed distance (negative inside) of the rounded node, as a function of a 3-tuple."""
    kind = node.kind
    rotation, translation = _motion(node)
    inverse = rotation.T
    moved = node.rotate is not None or node.translate is not None
    if kind == "box":
        hx, hy, hz = (s / 2.0 - r for s in node.box.size)

        def local(x, y, z):
            qx, qy, qz = abs(x) - hx, abs(y) - hy, abs(z) - hz
            outside = math.sqrt(max(qx, 0.0) ** 2 + max(qy, 0.0) ** 2 + max(qz, 0.0) ** 2)
            return outside + min(max(qx, qy, qz), 0.0) - r

    elif kind == "cylinder":
        radius, half = node.cylinder.radius - r, node.cylinder.height / 2.0 - r

        def local(x, y, z):
            dx, dz = math.hypot(x, y) - radius, abs(z) - half
            return min(max(dx, dz), 0.0) + math.hypot(max(dx, 0.0), max(dz, 0.0)) - r

    elif kind == "sphere":
        radius = node.sphere.radius

        def local(x, y, z):
            return math.sqrt(x * x + y * y + z * z) - radius

    else:
        parts = [_distance_function(child, r) for child in getattr(node, kind)]

        def local(x, y, z):
            value = parts[0](x, y, z)
            for part in parts[1:]:
                other = part(x, y, z)
                if kind == "union":
                    value = _smooth_min(value, other, r)
                elif kind == "difference":
                    value = _smooth_max(value, -other, r)
                else:
                    value = _smooth_max(value, other, r)
            return value

    if not moved:
        return local
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = inverse.tolist()
    tx, ty, tz = translation.tolist()

    def transformed(x, y, z):
        x, y, z = x - tx, y - ty, z - tz
        return local(r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z, r20 * x + r21 * y + r22 * z)

    return transformed


#: shrink factor of the length asked of ``refine_to_length`` per retry, and the most retries
REFINE_SHRINK, REFINE_TRIES = 0.7, 8


def longest_edge(manifold) -> float:
    """The longest edge of a manifold's triangulation."""
    mesh = manifold.to_mesh()
    vertices = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    triangles = np.asarray(mesh.tri_verts, dtype=np.int64)
    if len(triangles) == 0:
        return 0.0
    ends = vertices[triangles[:, [1, 2, 0]]] - vertices[triangles]
    return float(np.sqrt((ends**2).sum(axis=2)).max())


def refine_to_edge(manifold, edge: float, key: str = "csg.max_edge"):
    """The manifold refined so that no edge is longer than ``edge``.

    ``Manifold.refine_to_length`` splits edges into pieces of "roughly" the length asked: manifold3d
    3.x kept every edge below it, manifold3d 4.0 leaves edges up to about 1.7 times it on flat
    faces and 4 times it on the long triangles a boolean leaves between a bore and a block's
    corners. The bound is ours to keep, so the length asked shrinks by ``REFINE_SHRINK`` until the
    longest edge is at most ``edge`` (one call on 3.x, two or three on 4.0).
    """
    length = edge
    for _ in range(REFINE_TRIES):
        refined = manifold.refine_to_length(length)
        if longest_edge(refined) <= edge * (1.0 + 1e-6):
            return refined
        length *= REFINE_SHRINK
    raise MeshError(key, f"could not refine the workpiece to edges of at most {edge:g}")


def _to_trimesh(manifold):
    import trimesh

    mesh = manifold.to_mesh()
    vertices = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    return trimesh.Trimesh(vertices, np.asarray(mesh.tri_verts, dtype=np.int64), process=False)


def build_workpiece(spec, key: str = "csg"):
    """The closed triangle mesh of a :class:`~graspplan.spec.mesh.CsgSpec`.

    Parameters
    ----------
    spec : CsgSpec
    key : str
        Key of the CSG section under ``object`` (for error messages).

    Returns
    -------
    trimesh.Trimesh
        Closed, outward-oriented, checked by :func:`~graspplan.surfaces.mesh_loading.clean_mesh`.
    """
    from manifold3d import Manifold

    shape_key = f"{key}.shape"
    sharp = _manifold(spec.shape, spec.segments, shape_key)
    if sharp.is_empty() or sharp.volume() <= 0:
        raise MeshError(shape_key, "the workpiece is empty (nothing is left after the booleans)")
    box = np.asarray(sharp.bounding_box(), dtype=float)
    low, high = box[:3], box[3:]
    extent = float(np.max(high - low))
    if spec.round is None:
        edge = spec.max_edge if spec.max_edge is not None else extent / 20.0
        refined = refine_to_edge(sharp, edge, f"{key}.max_edge")
        return clean_mesh(_to_trimesh(refined), "the CSG workpiece", key=shape_key)
    r = spec.round
    _check_round(spec.shape, r, shape_key)
    edge = spec.max_edge if spec.max_edge is not None else r / 2.0
    points = 2.0 * np.prod((high - low) / edge + 3.0)
    if points > MAX_GRID_POINTS:
        raise MeshError(f"{key}.max_edge", f"max_edge {edge:g} needs about {points:.3g} grid points (at most {MAX_GRID_POINTS:g}); use a larger max_edge or round")
    distance = _distance_function(spec.shape, r)

    def inside(x, y, z):
        return -distance(x, y, z)

    pad = 2.0 * edge
    bounds = np.concatenate([low - pad, high + pad]).tolist()
    rounded = Manifold.level_set(inside, bounds, edge)
    if rounded.is_empty() or rounded.volume() <= 0:
        raise MeshError(shape_key, "the rounded workpiece is empty (round too large for its features?)")
    return clean_mesh(_to_trimesh(rounded), "the rounded CSG workpiece", key=shape_key)
