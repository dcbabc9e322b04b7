"""Convex-hull computations on wrench point sets (scipy ``ConvexHull``, i.e. Qhull).

Two uses:

* :func:`bracket`: a certified lower bound on the exact epsilon ``r = min_{|d|=1} h(d)``. Every
  support point ``G x*(d)`` lies in ``K_U`` (x* is an admissible force), so their convex hull P lies
  in K_U and the inradius of P about the origin is a lower bound on r. Facets nearest the origin
  are refined by adding the support points in their normal directions; the normal's exact
  support value ``h(n)`` is an upper bound on r, and a direction with a smaller value than the
  current worst direction restarts the local search from it.
* :func:`pyramid_epsilon`: the field's usual Ferrari-Canny L1 epsilon on m-edge pyramids inscribed
  in the friction cones, the baseline of the tests and benchmarks (not a registered metric).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...contact_models import groups
from ...contacts import ContactSet, grasp_map
from ...vectors import tangent_bases
from .polygon_hull import Facets, polygon_facets
from .support_function import Budget, SupportFunction
from .worst_direction import WorstDirection, refine, seed_directions


def _hull(points: np.ndarray):
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ConvexHull(points)
    except (QhullError, ValueError):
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


@dataclass(frozen=True)
class Bracket:
    """Certified interval ``lower <= r <= upper`` and how it was found.

    Attributes
    ----------
    lower : float
        Inradius of the inner polytope (a lower bound on r), minus a floating-point margin.
    upper : float
        ``h(d*)`` at the best unit direction found (an exact upper bound on r).
    worst : WorstDirection
        The (possibly improved) worst direction.
    points : int
        Vertices of the inner polytope used.
    rounds : int
    """

    lower: float
    upper: float
    worst: WorstDirection
    points: int
    rounds: int


def bracket(
    support: SupportFunction,
    worst: WorstDirection,
    tolerance: float = 1e-6,
    max_rounds: int = 12,
    max_points: int | None = None,
    facets_per_round: int = 8,
    pyramid_edges: int = 32,
) -> Bracket:
    """Bracket r between the inradius of an inner polytope of support points and ``h(d*)``.

    Each round adds the support points in the normal directions of the facets nearest the
    origin and rebuilds the hull (Qhull's incremental mode breaks down on these nearly
    degenerate point sets). The margin subtracted
    from the inradius is ``1e-12`` times the largest point norm, covering Qhull's rounding of the
    facet equations.
    """
    upper = worst.value
    if upper <= 0:
        return Bracket(0.0, 0.0, worst, 0, 0)
    if support.budget is Budget.L1 and all(m.behaviour.l1_pyramid for m in support.contacts.models):
        return _focused_bracket(support, worst, tolerance, pyramid_edges)
    seeds = seed_directions(support)
    # L1 support points lie on the contacts' base circles, whose hull has about (m/k)^k facets
    # for m points: start coarse there and let the refinement add points where they matter
    initial = seeds[:24] if support.budget is Budget.L1 else seeds[:100]
    if max_points is None:
        max_points = 160 if support.budget is Budget.L2 else 250
    points = support.support_points(np.vstack([worst.direction[None, :], initial]))
    lower = 0.0
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        radius, hull = inradius(points)
        if hull is None:  # Qhull failed on these points: keep the last certified bound
            break
        scale = float(np.max(np.linalg.norm(points, axis=1)))
        lower = max(lower, radius - 1e-12 * scale)
        if upper - lower <= tolerance * upper or len(points) >= max_points:
            break
        distances = -hull.equations[:, -1]
        nearest = np.argsort(distances)[:facets_per_round]
        normals = hull.equations[nearest, :-1]
        values = support.values(normals)
        best = int(np.argmin(values))
        if values[best] < upper * (1.0 - 1e-9):
            value, direction, force, steps = refine(support, normals[best])
            if value < upper:
                stationarity = float(np.linalg.norm(support.G @ force - value * direction))
                worst = WorstDirection(value, direction, force, worst.steps + steps, stationarity)
                upper = value
                normals = np.vstack([normals, direction[None, :]])
        points = np.vstack([points, support.support_points(normals)])
    count = len(points)
    return Bracket(min(lower, upper), upper, worst, count, rounds)


FACET_SEEDS = 6  # distinct nearest-facet normals searched from (L1 bracket)
#: the L1 bracket's inscribed polygons: (uniform edges, focus levels) of the first stage, and of
#: each refinement after it (measured in benchmarks/bench_bracket.py: (5, 3) gives 1e-4 to 1e-6
#: on most 3-7 contact grasps at a tenth of the cost of 32 uniform edges)
FOCUS_STAGES = ((5, 3), (8, 4))
#: refinements of the L1 bracket after its first stage, each adding edges where the last
#: polytope's facets nearest the origin touch the polygons (:func:`_facet_angles`), before the
#: uniform pyramids of the last resort
REFINEMENTS = 3
FACET_FOCUS = (4, 2)  # nearest-facet normals refocused on per refinement, focus levels around each
#: the same for a polytope that Qhull builds (4 or more contacts): Qhull's cost grows steeply with
#: the points, so a refinement adds fewer, to the first stage's polygons
QHULL_REFINEMENTS, QHULL_FACET_FOCUS = 2, (2, 1)
WIDTH = 1e-3
#: the margin subtracted from an inscribed polytope's inradius, relative to its largest point
#: (Qhull's or the enumeration's rounding of the facet equations)
ROUNDING = 1e-12


def _tangential_forces(support: SupportFunction, force: np.ndarray) -> np.ndarray:
    """The worst force's tangential part per contact (k, 3): where each focused polygon centres."""
    contacts = support.contacts
    nu = -contacts.normals
    out = np.zeros((contacts.count, 3))
    for behaviour, members, columns in groups(contacts.models):
        forces, _ = behaviour.split(force[columns], nu[members])
        out[members] = forces - np.sum(forces * nu[members], axis=1, keepdims=True) * nu[members]
    return out


def _nearest_normals(hull, count: int, below: float = np.inf) -> list:
    """``(unit normal, distance)`` of the facets nearest the origin (nearer than ``below``),
    normals mutually more than 0.1 rad apart, at most ``count``."""
    order = np.argsort(-hull.equations[:, -1], kind="stable")
    chosen = []
    for index in order:
        distance = -hull.equations[index, -1]
        if distance >= below or len(chosen) >= count:
            break
        normal = hull.equations[index, :-1]
        if all(normal @ other < np.cos(0.1) for other, _ in chosen):
            chosen.append((normal, distance))
    return chosen


def _facet_angles(support: SupportFunction, hull, below: float, edges: int, focus=FACET_FOCUS, known=None) -> list:
    """Per contact, new edge angles (in the frames of :func:`tangent_bases`) where the ``focus[0]``
    polytope facets nearest the origin (nearer than ``below``) can touch its polygon: the angle of
    its slice's maximiser at the facet's normal n, with ``focus[1]`` levels of edges
    ``+- (pi / edges) 2^-j`` around it. Only contacts whose slice reaches the facet's hyperplane
    (``raw_i(n)`` at least the facet's distance: no vertex of a polygon lies beyond its slice's
    support) are refined, and an angle within half the finest step of one in ``known`` (per
    contact) or already added is left out."""
    contacts = support.contacts
    nu = -contacts.normals
    bases = tangent_bases(nu)
    steps = (np.pi / edges) * 0.5 ** np.arange(1, focus[1] + 1)
    out = [list(angles) for angles in known] if known is not None else [[] for _ in range(contacts.count)]
    added = [[] for _ in range(contacts.count)]
    for normal, distance in _nearest_normals(hull, focus[0], below):
        raw = support.raw(normal[None, :])[0][0]
        forces = _tangential_forces(support, support.slice_forces(normal).sum(axis=0))
        for i in range(contacts.count):
            along = forces[i] @ bases[i]
            if raw[i] < distance or not np.linalg.norm(along) > 0:
                continue
            centre = float(np.arctan2(along[1], along[0]))
            taken = np.array(out[i] + added[i])
            if len(taken) and np.min(np.abs(np.angle(np.exp(1j * (taken - centre))))) < 0.5 * steps[-1]:
                continue
            added[i].extend([centre, *(centre + steps), *(centre - steps)])
    return [np.array(angles, dtype=float) for angles in added]


def _focused_bracket(support: SupportFunction, worst: WorstDirection, tolerance: float, uniform_edges: int) -> Bracket:
    """L1 with FPC and PCWF contacts: the lower end is the inradius of the hull of the wrenches of
    polygons inscribed in the contacts' unit-normal-force slices (every such wrench lies in K, so
    the hull lies in K), each polygon refined around the worst force's angle at that contact
    (:func:`pyramid_wrenches` ``focus``), where the inscribed polygon's chord loss decides the
    bound. The hull's cost grows with the product of the contacts' polygon sizes, so the first
    stage has few edges (:data:`FOCUS_STAGES`); while the width is above ``WIDTH``, each of
    ``REFINEMENTS`` further stages adds edges where the facets nearest the origin touch the
    polygons (:func:`_facet_angles`: a second low basin the coarse polygons cut off), and the
    uniform ``uniform_edges`` pyramids are the last resort (they depend on the contacts alone: on a
    symmetric grasp, whose worst directions are many, the focused stages follow whichever one the
    search found, and where they fail the bound still does not depend on that choice).
    The upper end is ``h(d*)``. Where the first stage leaves the bracket wider than ``WIDTH``, a
    local search from its nearest facets' normals runs once (it catches a global minimum the
    seeded search missed, which is what a wide bracket most often means; the polygons are then
    refocused there); a bracket already within ``WIDTH`` is certified as it stands."""
    upper = worst.value
    if upper <= ROUNDING * float(np.max(np.linalg.norm(support.a, axis=1))):
        # every polytope's lower end is its inradius (at most r <= upper) less ROUNDING times its
        # largest point, which is at least |a_i| (the mean of a polygon's uniform edges, which
        # every stage has): no polytope can certify more than 0 (r at rounding level: a grasp on
        # the boundary of force closure)
        return Bracket(0.0, upper, worst, 0, 0)
    lower = 0.0
    points = 0
    searched = False
    target = max(WIDTH, tolerance)
    (edges, levels), (fine_edges, fine_levels) = FOCUS_STAGES
    extra = [np.zeros(0) for _ in range(support.contacts.count)]
    rounds = refined = 0
    while True:
        rounds += 1
        last = refined > REFINEMENTS
        if last:  # the uniform pyramids alone: the former method, which no focus or facet moves
            edges, levels, extra = uniform_edges, 0, None
        focus = None if last else _tangential_forces(support, worst.force)
        wrenches, radius, hull = inscribed_polytope(
            support.contacts, edges, focus=focus, levels=max(levels, 1), compiled=support.compiled, extra=extra
        )
        scale = float(np.max(np.linalg.norm(wrenches, axis=1)))
        if radius - ROUNDING * scale > lower:
            lower, points = radius - ROUNDING * scale, len(wrenches)
        if upper - lower <= target * upper or last:
            break
        if hull is None:  # neither the enumeration nor Qhull built this polytope: the last resort
            refined = REFINEMENTS + 1
            continue
        if not searched:
            # the normals of the facets nearest the origin point into the basins of the worst
            # directions (the polytope is close to the exact body): a local search from each
            # catches a global minimum the seeded search missed
            searched = True
            found = _search_from_facets(support, worst, hull, race=True)
            if found.value < worst.value:
                worst, upper = found, found.value
                continue  # the same polygons again, refocused at the new worst force
        below = upper * (1.0 - target)
        refined += 1
        if isinstance(hull, Facets):
            more = _facet_angles(support, hull, below, fine_edges, known=extra)
            edges, levels = fine_edges, fine_levels
        else:  # Qhull's
            more = _facet_angles(support, hull, below, edges, QHULL_FACET_FOCUS, known=extra)
            if refined > QHULL_REFINEMENTS:
                refined = REFINEMENTS + 1  # the last resort next
        extra = [np.concatenate([old, new]) for old, new in zip(extra, more)]
    return Bracket(min(lower, upper), upper, worst, points, rounds)


def polytope_search(support: SupportFunction, worst: WorstDirection) -> WorstDirection:
    """The bracket's search for a lower worst direction without its lower bound (a flow's
    recheck): L1 with FPC and PCWF contacts searches from the nearest facets of the first, focused
    inscribed polytope alone (tens of milliseconds where the full bracket may build the 32-edge
    one); other budgets and models run ``RECHECK_ROUNDS`` rounds of the support-point bracket
    (each restarts the local search from its nearest facets' normals; Example 1's reported grasp:
    the same worst direction as 12 rounds, in a tenth of the time)."""
    if worst.value > 0 and support.budget is Budget.L1 and all(m.behaviour.l1_pyramid for m in support.contacts.models):
        edges, levels = FOCUS_STAGES[0]
        hull = inscribed_polytope(support.contacts, edges, focus=_tangential_forces(support, worst.force), levels=levels, compiled=support.compiled)[2]
        return worst if hull is None else _search_from_facets(support, worst, hull)
    return bracket(support, worst, max_rounds=RECHECK_ROUNDS).worst


RECHECK_ROUNDS = 2


#: the bracket's search from its facets as a race: every normal gets this many unpolished steps,
#: and the RACE_FINALISTS lowest are refined fully (the recheck's search refines every normal)
RACE_STEPS, RACE_FINALISTS = 3, 2


def _search_from_facets(support: SupportFunction, worst: WorstDirection, hull, count: int = FACET_SEEDS, race: bool = False) -> WorstDirection:
    """Refine from the normals of the facets nearest the origin (mutually more than 0.1 rad
    apart); keep the lowest value found, the given one included. With ``race``, each normal
    gets ``RACE_STEPS`` steps first and only the ``RACE_FINALISTS`` lowest go on (a third of the
    cost; a basin the race drops only leaves the bracket wider, never wrong)."""
    steps = worst.steps
    starts = [normal for normal, _ in _nearest_normals(hull, count) if support.values(normal[None, :])[0] < worst.value * 1.5]
    if race and len(starts) > RACE_FINALISTS:  # (a normal at 1.5 times the value is far from the minimum: its basin is not the worst one)
        trials = []
        for normal in starts:
            trial = refine(support, normal, max_steps=RACE_STEPS, polish=False)
            steps += trial[3]
            trials.append(trial)
        trials.sort(key=lambda trial: trial[0])
        starts = [trial[1] for trial in trials[:RACE_FINALISTS]]
    for normal in starts:
        value, direction, force, more = refine(support, normal)
        steps += more
        if value < worst.value * (1.0 - 1e-12):
            stationarity = float(np.linalg.norm(support.G @ force - value * direction))
            worst = WorstDirection(value, direction, force, steps, stationarity)
    return worst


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
