"""Facets of the convex hull of three planar polygons in R^6, by enumeration (the L1 bracket's
inner polytope for three PCWF contacts, without Qhull).

The L1 bracket's inner polytope is ``conv(P_0 ∪ P_1 ∪ P_2)``, each ``P_i`` the wrenches of a polygon
inscribed in contact i's unit-normal-force slice: a convex polygon in a 2-D affine plane of R^6.
A facet's hyperplane meets each ``P_i`` in a face of it (nothing, a vertex, an edge, or the whole
polygon: 0, 1, 2 or 3 affinely independent points) and holds 6 affinely independent points, so
the counts are a permutation of (2, 2, 2), (3, 2, 1) or (3, 3, 0) when the points are in general
position; for point contacts with friction the (3, 3, 0) hyperplanes pass through the origin
(:func:`_through_origin`: a facet only where the origin is on the boundary). Every other combination
is a candidate hyperplane (for 32-gons about 39,000 of them, each
from 6 x 6 algebra done in batches); a candidate is a facet when every point lies on one side of it
(the origin's side, or beyond it when the origin is outside the hull: the radius is then 0, as
Qhull's, and the facets the same for the bracket's search from them).

Why no facet is missed: a facet through more points than its combination (a hyperplane through 7
or more of them, as symmetric grasps can give) still contains a combination of counts (2, 2, 2) or
(3, 2, 1), whose hyperplane is its own: the facet is found, perhaps more than once. That needs
every combination's points to be linearly independent (the hyperplane unique and not through the
origin); where one is not, :func:`polygon_facets` returns None and the caller runs Qhull. A
candidate accepted within the rounding tolerance that is not quite a facet can only lower the
minimum distance: the inradius stays a lower bound. Measured beside Qhull in
``benchmarks/bench_bracket.py --hulls`` and tested against it in ``tests/test_polygon_hull.py``
(every Qhull facet among the enumerated ones, the same inradius, inside, outside and on the
boundary).
"""

from __future__ import annotations

import numpy as np

#: a point within this fraction of ``|p| |n|`` of a candidate's hyperplane counts as on it
ON_PLANE = 1e-9
#: the smallest singular value (relative) of a combination's points for its hyperplane to be used
#: (a hyperplane then has a relative error of about 1e-8 at worst, the facets of a grasp's polytope
#: about 1e-15: the inradius agrees with Qhull's to 1e-15 in tests/test_polygon_hull.py; with
#: angles 1.5e-4 rad apart, to 3e-14 of the largest coordinate, under the bracket's 1e-12 margin)
SINGULAR = 1e-8


#: angles of a polygon closer than this (rad) are one vertex (the later ones dropped: a polygon of
#: fewer of the same vertices is still inscribed), so that no edge is too short for its
#: combinations to pass the ``SINGULAR`` test
MERGE = 1e-6


class Facets:
    """Hyperplanes of a hull's facets in Qhull's form: ``equations`` (f, 7), rows ``(n, offset)``
    with ``n`` a unit outward normal and ``n . x + offset <= 0`` on the hull."""

    def __init__(self, equations: np.ndarray):
        self.equations = equations


def _null(points: np.ndarray):
    """For stacks of linearly independent rows ``points`` (s, r, 6): the minimum-norm ``n0`` (s, 6)
    with ``points @ n0 = 1`` and an orthonormal basis (s, 6, 6 - r) of the rest; None if some
    stack is nearly dependent."""
    u, sigma, vt = np.linalg.svd(points, full_matrices=True)
    if not np.all(sigma[:, -1] > SINGULAR * sigma[:, 0]):
        return None
    r = points.shape[1]
    n0 = np.einsum("sji,sj->si", vt[:, :r, :], np.einsum("sij,si->sj", u, np.ones(points.shape[:2])) / sigma)
    return n0, vt[:, r:, :].transpose(0, 2, 1)


def _edges(count: int) -> np.ndarray:
    first = np.arange(count)
    return np.stack([first, (first + 1) % count], axis=1)


def _edge_edge_edge(polygons):
    """Hyperplanes ``n . x = 1`` through an edge of each polygon: (m0 m1 m2, 6), or None."""
    P0, P1, P2 = polygons
    e0, e1, e2 = _edges(len(P0)), _edges(len(P1)), _edges(len(P2))
    m0, m1 = len(e0), len(e1)
    four = np.concatenate([np.broadcast_to(P0[e0][:, None], (m0, m1, 2, 6)), np.broadcast_to(P1[e1][None, :], (m0, m1, 2, 6))],
                          axis=2).reshape(-1, 4, 6)  # (m0 m1, 4, 6)  # fmt: skip
    found = _null(four)
    if found is None:
        return None
    n0, basis = found  # (s, 6), (s, 6, 2)
    a = 1.0 - np.einsum("sk,mk->sm", n0, P2)  # (s, m2): what the null part must add at each vertex of P2
    b = np.einsum("mc,sck->smk", P2, basis)  # (s, m2, 2)
    j, k = e2[:, 0], e2[:, 1]
    det = b[:, j, 0] * b[:, k, 1] - b[:, j, 1] * b[:, k, 0]  # (s, m2)
    size = np.linalg.norm(b[:, j], axis=2) * np.linalg.norm(b[:, k], axis=2)
    if not np.all(np.abs(det) > SINGULAR * size):
        return None
    c0 = (a[:, j] * b[:, k, 1] - a[:, k] * b[:, j, 1]) / det
    c1 = (b[:, j, 0] * a[:, k] - b[:, k, 0] * a[:, j]) / det
    normals = n0[:, None, :] + basis[:, None, :, 0] * c0[..., None] + basis[:, None, :, 1] * c1[..., None]
    return normals.reshape(-1, 6)


def _corners(polygon: np.ndarray) -> np.ndarray:
    """Three vertices of a polygon spread around it (they span its plane)."""
    m = len(polygon)
    return polygon[[0, m // 3, (2 * m) // 3]]


#: the (whole polygon, edged polygon, vertex polygon) orders of the (3, 2, 1) combinations
_ORDERS = tuple((w, a, b) for w in range(3) for a in range(3) for b in range(3) if len({w, a, b}) == 3)


def _polygon_edge_vertex(polygons):
    """Hyperplanes through a whole polygon, an edge of another and a vertex of the third, every
    order of the three (one batched null-space computation for all)."""
    five = np.concatenate([
        np.concatenate([np.broadcast_to(_corners(polygons[w]), (len(polygons[a]), 3, 6)), polygons[a][_edges(len(polygons[a]))]], axis=1)
        for w, a, _ in _ORDERS
    ])  # fmt: skip
    found = _null(five)
    if found is None:
        return None
    n0, basis = found  # (s, 6), (s, 6, 1)
    out, start = [], 0
    for _, a, b in _ORDERS:
        stop = start + len(polygons[a])
        vertices = polygons[b]
        offsets = 1.0 - n0[start:stop] @ vertices.T  # (ma, mb)
        along = basis[start:stop, :, 0] @ vertices.T
        if not np.all(np.abs(along) > SINGULAR * np.linalg.norm(vertices, axis=1)[None, :]):
            return None
        out.append((n0[start:stop, None, :] + (offsets / along)[..., None] * basis[start:stop, None, :, 0]).reshape(-1, 6))
        start = stop
    return np.vstack(out)


def _through_origin(polygons, points):
    """The facets through the origin that hold two whole polygons, as equations (f, 7) (offset 0),
    or None when that cannot be decided (two planes that do not span a hyperplane through the
    origin).

    The six points of two PCWF polygons span only the wrenches of two point contacts, a space of
    rank 5 (no force at two points has a moment about the line through them), so the hyperplane
    holding both passes through the origin: where it supports the hull, the origin is on the hull's
    boundary (radius 0)."""
    pairs = np.array([np.concatenate([_corners(polygons[i]), _corners(polygons[j])]) for i, j in ((0, 1), (0, 2), (1, 2))])
    sigma, vt = np.linalg.svd(pairs)[1:]
    if not (np.all(sigma[:, -2] > SINGULAR * sigma[:, 0]) and np.all(sigma[:, -1] <= SINGULAR * sigma[:, 0])):
        return None
    normals = vt[:, -1]  # (3, 6) unit
    values = points @ normals.T  # (points, 3)
    reach = ON_PLANE * np.linalg.norm(points, axis=1).max()
    found = [sign * normals[j] for j in range(3) for sign in (1.0, -1.0) if np.all(sign * values[:, j] <= reach)]
    return np.array([np.append(n, 0.0) for n in found]).reshape(-1, 7)


def _extremes(normals, centres, axes, angles):
    """For each hyperplane ``n . x = 1`` (c, 6), the largest and smallest ``n . p`` over the
    vertices ``p(t_j) = centre_i + cos t_j axes_i[0] + sin t_j axes_i[1]`` of every polygon
    (``angles[i]`` sorted in [0, 2 pi)).

    On polygon i ``n . p(t) = A + B cos t + C sin t`` is a sinusoid ``A + R cos(t - phi)``: its
    largest sample is at the vertex nearest to ``phi`` in angle, one of the two around it, and its
    smallest around ``phi + pi``; only those four are evaluated. (The values differ from the
    vertices' own dot products by rounding, far below :data:`ON_PLANE`.)"""
    # einsum, not matmul: many short rows, where a threaded BLAS only contends on a busy machine
    A, B, C = (np.einsum("ck,ik->ic", normals, part) for part in (centres, axes[:, 0], axes[:, 1]))  # (3, c) each
    phases = np.arctan2(C, B)
    highest = np.full(len(normals), -np.inf)
    lowest = np.full(len(normals), np.inf)
    for i, t in enumerate(angles):
        count = len(t)
        cos, sin = np.cos(t), np.sin(t)
        for shift in (0.0, np.pi):
            after = np.searchsorted(t, np.mod(phases[i] + shift, 2.0 * np.pi)) % count
            before = (after - 1) % count
            first = A[i] + B[i] * cos[after] + C[i] * sin[after]
            second = A[i] + B[i] * cos[before] + C[i] * sin[before]
            if shift == 0.0:
                highest = np.maximum(highest, np.maximum(first, second))
            else:
                lowest = np.minimum(lowest, np.minimum(first, second))
    return highest, lowest


def polygon_facets(centres, axes, angles, compiled: bool = False) -> tuple[np.ndarray, Facets | None]:
    """The facets of ``conv(P_0 ∪ P_1 ∪ P_2)`` in R^6, ``P_i`` the convex polygon with vertices
    ``centres[i] + cos t axes[i, 0] + sin t axes[i, 1]`` for t in ``angles[i]`` (the inscribed
    polygon of a point contact with friction: its wrenches, ``axes`` independent).

    Returns ``(points, facets)``: the vertices (m, 6), polygon by polygon in angle order, and
    :class:`Facets` (Qhull's equations, facets beyond which the origin lies and facets through it
    included; a facet through more than 6 points may be listed more than once), or None when the
    enumeration cannot vouch for every facet (some combination of points nearly linearly
    dependent): then Qhull. ``compiled`` runs the enumeration on the numba kernel of
    :mod:`graspplan.quality.epsilon.polygon_kernels` (the same combinations, a stricter
    independence test; about 10 times faster)."""
    centres, axes = np.asarray(centres, dtype=float), np.asarray(axes, dtype=float)
    polygons, sorted_angles = [], []
    for i in range(len(centres)):
        t = np.unique(np.mod(np.asarray(angles[i], dtype=float), 2.0 * np.pi))
        t = t[np.concatenate([[True], np.diff(t) > MERGE])]
        if len(t) > 1 and t[-1] - t[0] > 2.0 * np.pi - MERGE:
            t = t[:-1]  # the same angle either side of 0
        sorted_angles.append(t)
        polygons.append(centres[i] + np.cos(t)[:, None] * axes[i, 0] + np.sin(t)[:, None] * axes[i, 1])
    points = np.vstack(polygons)
    if len(polygons) != 3 or any(len(p) < 3 for p in polygons):
        return points, None
    through_origin = _through_origin(polygons, points)
    if through_origin is None:
        return points, None
    if compiled:
        from ... import native  # numba, where the kernels are not built ahead: only a compiled support function loads it
        from ...kernel_codes import ENUMERATED

        starts = np.cumsum([0] + [len(p) for p in polygons]).astype(np.int64)
        found, status = native.kernel("enumerate_facets")(np.ascontiguousarray(points), starts, ON_PLANE, SINGULAR)
        if status != ENUMERATED:
            return points, None
        equations = np.vstack([found, through_origin])
        return points, (Facets(equations) if len(equations) else None)
    blocks = [_edge_edge_edge(polygons), _polygon_edge_vertex(polygons)]
    if any(block is None for block in blocks):
        return points, None
    normals = np.vstack(blocks)  # every hyperplane n . x = 1 of a combination
    if not np.all(np.isfinite(normals)):
        return points, None
    lengths = np.sqrt(np.einsum("ij,ij->i", normals, normals))
    tolerance = ON_PLANE * np.sqrt(np.einsum("ij,ij->i", points, points).max()) * lengths  # of n . p, per candidate
    highest, lowest = _extremes(normals, centres, axes, sorted_angles)
    inner = np.flatnonzero(highest <= 1.0 + tolerance)  # facets with the origin on the hull's side
    outer = np.flatnonzero(lowest >= 1.0 - tolerance)  # facets with the origin beyond them (outside)
    equations = [
        np.hstack([normals[inner] / lengths[inner, None], -1.0 / lengths[inner, None]]),
        np.hstack([-normals[outer] / lengths[outer, None], 1.0 / lengths[outer, None]]),
        through_origin,
    ]
    equations = np.vstack(equations)
    if len(equations) == 0:
        return points, None
    return points, Facets(equations)
