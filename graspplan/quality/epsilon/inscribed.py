"""Inscribed polytopes of the wrench bodies: Qhull's inradius of a point set, the wrenches of
polygons inscribed in the contacts' unit-normal-force slices (with their hull's facets enumerated
for three point contacts, :mod:`graspplan.quality.epsilon.polygon_hull`), and the field's m-edge
pyramid epsilon. The certified bracket (:mod:`graspplan.quality.epsilon.bracket`) builds on them.
"""

from __future__ import annotations

import numpy as np

from ...contacts import ContactSet, grasp_map
from ...vectors import tangent_bases
from .polygon_hull import polygon_facets


#: Qhull's options for a second try where its defaults fail: ``Qs`` searches all points for the
#: initial simplex (on a 7-contact focused polytope of 63 points the default one led to a
#: topology error, ``qh_check_dupridge``, and the bracket to its 224-point last resort: 1.5 s)
RETRY_OPTIONS = "Qx Qs"


def _hull(points: np.ndarray):
    from scipy.spatial import ConvexHull, QhullError

    for options in (None, RETRY_OPTIONS):
        try:
            return ConvexHull(points, qhull_options=options)
        except (QhullError, ValueError):
            continue
    return None


def inradius(points: np.ndarray):
    """Inradius about the origin of the convex hull of ``points`` (m, 6), and the hull.

    Returns ``(radius, hull)``; radius 0 when the origin is not strictly inside or the points
    do not span R^6 (hull None).
    """
    hull = _hull(points)
    if hull is None:
        return 0.0, None
    offsets = hull.equations[:, -1]  # facets n . x + offset <= 0 with unit n
    return max(0.0, float(np.min(-offsets))), hull


def inscribed_polytope(contacts: ContactSet, edges: int, focus: np.ndarray | None = None, levels: int = 12, compiled: bool = False,
                        extra=None):
    """The wrenches (m, 6) of :func:`pyramid_wrenches` and their hull's facets: enumerated for three
    contacts whose inscribed polygons are planar (PCWF: :func:`polygon_facets`, about 5 times faster
    than Qhull on the 96 points of 32-gons, benchmarks/bench_bracket.py --hulls), else, or where the enumeration cannot vouch for every
    facet, Qhull; ``compiled`` enumerates on the numba kernel; ``extra`` (a list of k angle arrays
    in the frames of :func:`~graspplan.vectors.tangent_bases`, optional) adds edges to the
    polygons (:func:`_facet_angles`). Returns ``(wrenches, radius, hull)`` like :func:`inradius` (the wrenches in
    another order, angles closer than ``polygon_hull.MERGE`` merged, when enumerated)."""
    if contacts.count == 3:
        G = grasp_map(contacts)
        offsets = contacts.offsets
        nu = -contacts.normals
        bases = tangent_bases(nu)
        uniform = 2.0 * np.pi * np.arange(edges) / edges
        centres, axes, angles = [], [], []
        for i, model in enumerate(contacts.models):
            polygon = model.behaviour.inscribed_polygon(
                nu[i], bases[i], contacts.mu[i], _with(uniform, extra, i), None if focus is None else focus[i], edges, levels
            )
            if polygon is None:
                break
            block = G[:, offsets[i] : offsets[i + 1]]  # forces to wrenches
            centres.append(block @ polygon[0])
            axes.append(polygon[1] @ block.T)
            angles.append(polygon[2])
        else:
            points, facets = polygon_facets(np.array(centres), np.array(axes), angles, compiled=compiled)
            if facets is not None:
                return points, max(0.0, float(np.min(-facets.equations[:, -1]))), facets
    wrenches = pyramid_wrenches(contacts, edges, focus=focus, levels=levels, extra=extra)
    return (wrenches, *inradius(wrenches))


def _with(uniform: np.ndarray, extra, i: int) -> np.ndarray:
    return uniform if extra is None or not len(extra[i]) else np.concatenate([uniform, extra[i]])


def pyramid_wrenches(contacts: ContactSet, edges: int = 8, focus: np.ndarray | None = None, levels: int = 12, extra=None) -> np.ndarray:
    """Wrenches of the edges of m-edge pyramids inscribed in each unit-normal-force slice.

    PCWF: ``nu + mu (cos t_j e1 + sin t_j e2)``; SFCE: those edges (no torsion) plus the two pure
    torsions ``nu +- mu_t`` about the normal; FPC: the normal force. Returns (m', 6).

    ``focus`` (k, 3), optional: a tangential direction per contact (the worst direction's
    maximising force); PCWF edges are then added at angles ``theta* +- (pi / m) 2^-j``,
    j = 1..levels, around it (an adaptive inscribed polygon). ``extra``: more edge angles per
    contact (see :func:`inscribed_polytope`).
    """
    G = grasp_map(contacts)
    offsets = contacts.offsets
    nu = -contacts.normals
    uniform = 2.0 * np.pi * np.arange(edges) / edges
    wrenches = []
    bases = tangent_bases(nu)
    for i, model in enumerate(contacts.models):
        block = G[:, offsets[i] : offsets[i + 1]]
        edge_forces = model.behaviour.pyramid_forces(
            nu[i], bases[i], contacts.mu[i], contacts.torsion_mu[i], _with(uniform, extra, i), None if focus is None else focus[i], edges,
            levels,
        )
        wrenches.extend(block @ x for x in edge_forces)
    return np.array(wrenches)


def pyramid_epsilon(contacts: ContactSet, edges: int = 8) -> float:
    """Ferrari-Canny L1 epsilon of m-edge inscribed pyramids (the field's usual computation).

    The inscribed pyramids lie inside the exact cones, so this is a lower bound on the exact
    ``epsilon_l1`` that converges to it as ``edges`` grows. 0 when the origin is not inside the
    hull (or Qhull cannot build it).
    """
    return inradius(pyramid_wrenches(contacts, edges))[0]
