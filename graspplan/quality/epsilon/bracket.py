"""Convex-hull computations on wrench point sets (scipy ``ConvexHull``, i.e. Qhull).

Two uses:

* :func:`bracket`: a certified lower bound on the exact epsilon ``r = min_{|d|=1} h(d)``. Every
  support point ``G x*(d)`` lies in ``K_U`` (x* is an admissible force), so their convex hull P lies
  in K_U and the inradius of P about the origin is a lower bound on r. L1 with FPC/PCWF contacts
  uses inscribed polygons focused at the worst force (:func:`_focused_bracket`); the other budgets
  and models place support points where the polytope falls short on test directions dense near
  d* (:func:`_support_point_bracket`), then cover the normals of the facets still below the
  target; a normal's exact support value ``h(n)`` is an upper bound on r, and a direction with a
  smaller value than the current worst direction restarts the local search from it.
The inscribed polytopes themselves, and the field's m-edge pyramid epsilon (the tests' and
benchmarks' baseline), are in :mod:`graspplan.quality.epsilon.inscribed`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ...contact_models import groups
from ...vectors import tangent_bases
from . import sphere_cover
from .inscribed import inradius, inscribed_polytope, pyramid_wrenches
from .polygon_hull import Facets
from .support_function import Budget, SupportFunction
from .worst_direction import _DISTINCT, WorstDirection, as_worst, refine, seed_directions


@dataclass(frozen=True)
class Bracket:
    """Certified interval ``lower <= r <= upper`` and how it was found.

    Attributes
    ----------
    lower : float
        Inradius of the inner polytope (a lower bound on r), minus a floating-point margin; or
        (``method`` ``"cover"``) the level the sphere cover proved.
    upper : float
        ``h(d*)`` at the best unit direction found (an exact upper bound on r).
    worst : WorstDirection
        The (possibly improved) worst direction.
    points : int
        Vertices of the inner polytope used (the cover: its points of K).
    rounds : int
    method : str
        ``"inradius"`` or ``"cover"`` (:mod:`~graspplan.quality.epsilon.sphere_cover`).
    """

    lower: float
    upper: float
    worst: WorstDirection
    points: int
    rounds: int
    method: str = "inradius"


#: bracket()'s defaults: the relative width asked for (the loops stop at ``max(WIDTH, tolerance)``),
#: and the nearest facets whose normals the support-point loop searches from per round
TOLERANCE = 1e-6
FACETS_PER_ROUND = 8


def bracket(
    support: SupportFunction,
    worst: WorstDirection,
    tolerance: float = TOLERANCE,
    max_rounds: int = 12,
    facets_per_round: int = FACETS_PER_ROUND,
    pyramid_edges: int = 32,
) -> Bracket:
    """Bracket r between the inradius of an inner polytope of points of K and ``h(d*)``.

    L1 with FPC/PCWF contacts: :func:`_focused_bracket` (four or more contacts: the sphere cover,
    :mod:`~graspplan.quality.epsilon.sphere_cover`); L1 with soft fingers: the sphere cover too, where it runs; otherwise
    :func:`_support_point_bracket` (``max_rounds`` hulls at most; ``MAX_POINTS`` caps the hull).
    The margin subtracted from an inradius is ``ROUNDING`` times the largest point norm, covering
    Qhull's rounding of the facet equations.
    """
    upper = worst.value
    if upper <= 0:
        return Bracket(0.0, 0.0, worst, 0, 0)
    if support.budget is Budget.L1 and all(m.behaviour.l1_pyramid for m in support.contacts.models):
        return _focused_bracket(support, worst, tolerance, pyramid_edges)
    if support.budget is Budget.L1 and sphere_cover.covers(support) and not _at_rounding(support, upper):
        # soft fingers' L1 (their slices are ellipses: the same exact support points): 3-10 times
        # faster than the placed support points (docs/quality.md)
        covered, worst = _covered(support, worst, max(WIDTH, tolerance))
        if covered is not None:
            return covered
    return _support_point_bracket(support, worst, tolerance, max_rounds, facets_per_round)


#: the support-point bracket's test directions around d*: tangent offsets ``t u`` (u unit) at
#: radii ``LOCAL_RADII`` (radians, about), in ``LOCAL_DIRECTIONS`` fixed tangent directions
LOCAL_RADII = 0.03 * 1.5 ** np.arange(10)
LOCAL_DIRECTIONS = 320
GLOBAL_TESTS = 1200  # fixed random unit directions of R^6 beside the seeds
GREEDY_BATCH = 8  # points added per greedy round
GREEDY_CANDIDATES = 256  # candidate support points per round (at the tests furthest below)
GREEDY_SHARE = 0.1  # the greedy placement aims at h(d*) (1 - GREEDY_SHARE * WIDTH) on its tests
PROBE_SEEDS = 5  # local searches from the global tests (other basins)
PROBE_RISE = 1.06  # ... whose h is at most this times h(d*)
COARSE_LEVELS = (0.3, 0.1, 0.03, 0.01)  # the placement's relative shortfalls before the target's
MAX_POINTS = 300  # the hull's points: the refinement stops there (Qhull's cost grows fast)


@functools.lru_cache(maxsize=1)
def _test_patterns():
    rng = np.random.default_rng(20261215)
    local = rng.normal(size=(LOCAL_DIRECTIONS, 5))
    local /= np.linalg.norm(local, axis=1)[:, None]
    far = rng.normal(size=(GLOBAL_TESTS, 6))
    far /= np.linalg.norm(far, axis=1)[:, None]
    return local, far


def _local_tests(support: SupportFunction, direction: np.ndarray) -> np.ndarray:
    """Unit directions on shells around ``direction``: tangent offsets at ``LOCAL_RADII``, half
    of them isotropic and half stretched along the eigenvectors of h's tangent Hessian (finite
    differences of the support points) by ``sqrt(h / (lambda_k - h))`` clipped to [0.1, 10]: the
    quadratic model of h on the sphere is then isotropic, so the shells reach as far along a flat
    direction (lambda near h: K nearly as round as the inscribed ball) as the rise of h asks."""
    local = _test_patterns()[0]
    tangent = np.linalg.qr(np.column_stack([direction, np.eye(6)]))[0][:, 1:6]
    step = 1e-5
    plus = _points(support, direction[None, :] + step * tangent.T)
    minus = _points(support, direction[None, :] - step * tangent.T)
    value = float(support.values(direction[None, :])[0])
    stretch = np.ones(5)
    axes = np.eye(5)
    if len(plus) == 5 and len(minus) == 5 and value > 0:
        hessian = tangent.T @ (plus - minus).T / (2 * step)
        curvature, axes = np.linalg.eigh(0.5 * (hessian + hessian.T))
        excess = np.maximum(curvature - value, 1e-4 * value)
        stretch = np.clip(np.sqrt(value / excess), 0.1, 10.0)
    half = len(local) // 2
    shaped = np.vstack([local[:half], (local[half:] * stretch) @ axes.T])
    offsets = (LOCAL_RADII[:, None, None] * (shaped @ tangent.T)[None]).reshape(-1, 6)
    tests = direction[None, :] + offsets
    return tests / np.linalg.norm(tests, axis=1)[:, None]


def _points(support: SupportFunction, D: np.ndarray) -> np.ndarray:
    """The support points of K_U at the directions D: for L1 the slice maximiser of the contact
    whose slice support is largest (the other contacts' maximisers, which
    :meth:`SupportFunction.support_points` adds, are points of K too but inside it there, and
    would bloat the hull k-fold), else :meth:`SupportFunction.support_points`."""
    if support.budget is not Budget.L1:
        return support.support_points(D)
    raw, W = support.slice_points(D)
    rows = np.arange(len(raw))
    active = np.argmax(raw, axis=1)
    keep = raw[rows, active] > 0
    return W[rows[keep], active[keep]]


def _initial_tests(support: SupportFunction, worst: WorstDirection) -> np.ndarray:
    """The placement's test directions: shells around d* (:func:`_local_tests`), the fixed global
    ones and the seeds."""
    return np.vstack([_local_tests(support, worst.direction), _test_patterns()[1], seed_directions(support)])


def _initial_points(support: SupportFunction, worst: WorstDirection) -> np.ndarray:
    """Support points at d*, the axes and the left singular vectors of G (a start that spans R^6)."""
    U = np.linalg.svd(support.G)[0]
    return _points(support, np.vstack([worst.direction[None, :], np.eye(6), -np.eye(6), U.T, -U.T]))


def _cover(support: SupportFunction, tests: np.ndarray, target: float, points: np.ndarray, limit: int, covered=None):
    """Add support points until the polytope's support ``max_j w_j . d`` is at least ``target``
    at every test direction (or ``limit`` points were added). Candidates are the support points
    of the tests furthest below (each covers its own test, as h(d) >= r > target); a round takes,
    up to ``GREEDY_BATCH`` times, the candidate that lifts the most of the remaining short tests
    to the target (greedy set cover). Every point is a support point, so a point of K.

    ``covered`` (optional): ``max_j w_j . t`` of the tests for ``points``, kept by the caller
    between calls. Returns ``(points, covered)``."""
    if covered is None:
        covered = np.max(tests @ points.T, axis=1)
    added = [points]
    count = 0
    while count < limit:
        short = np.flatnonzero(covered < target)
        if len(short) == 0:
            break
        worst_first = short[np.argsort(covered[short], kind="stable")]
        candidates = _points(support, tests[worst_first[:GREEDY_CANDIDATES]])
        if len(candidates) == 0:
            break
        lifts = tests[short] @ candidates.T >= target
        chosen = []
        counts = lifts.sum(axis=0)  # kept as the chosen candidates' tests leave (the same integers)
        for _ in range(GREEDY_BATCH):
            best = int(np.argmax(counts))
            if counts[best] == 0:
                break
            chosen.append(best)
            lifted = np.flatnonzero(lifts[:, best])
            counts -= lifts[lifted].sum(axis=0)
            lifts[lifted] = False
        if not chosen:
            break
        new = candidates[chosen]
        added.append(new)
        count += len(new)
        covered = np.maximum(covered, np.max(tests @ new.T, axis=1))
    return np.vstack(added), covered


def _placed(support: SupportFunction, worst: WorstDirection, target: float):
    """The placement: :func:`_cover` of :func:`_initial_tests` from :func:`_initial_points`, coarse
    to fine (``COARSE_LEVELS`` below h(d*), then ``target``) under the ``MAX_POINTS`` cap: where
    the points run out before the finest level, as on a round body whose h is near r everywhere,
    they are spread over the whole sphere first. Returns ``(tests, points, covered)``."""
    tests = _initial_tests(support, worst)
    points, covered = _initial_points(support, worst), None
    for goal in (*(worst.value * (1.0 - level) for level in COARSE_LEVELS), target):
        points, covered = _cover(support, tests, goal, points, MAX_POINTS - len(points), covered)
    return tests, points, covered


def _support_point_bracket(support, worst, tolerance, max_rounds, facets_per_round) -> Bracket:
    """The L2 budget's, and L1 / LINF with soft fingers': the hull of support points placed near
    d* by :func:`_placed`, then refined for up to ``max_rounds`` rounds at the facets
    nearest the origin (adding the support points in their normal directions; a normal whose h
    beats the current d* restarts the local search from it) until the relative width is at
    most ``max(WIDTH, tolerance)``. The margin subtracted from the inradius is ``ROUNDING`` times
    the largest point norm, covering the rounding of the facet equations and of the support
    points (each exact to rounding)."""
    upper = worst.value
    goal = max(WIDTH, tolerance)
    # other basins: a local search from the lowest global tests (mutually and from d* more than
    # 0.3 rad apart) whose h is within PROBE_RISE of h(d*); near a max-min optimum several worst
    # directions are nearly tied (Example 1's reported grasp: five within 0.4 %) and the
    # screened search may have settled in one that is not the lowest
    far = _test_patterns()[1]
    values = support.values(far)
    chosen = []
    for index in np.argsort(values, kind="stable"):
        if values[index] > upper * PROBE_RISE or len(chosen) >= PROBE_SEEDS:
            break
        if far[index] @ worst.direction < _DISTINCT and all(far[index] @ far[j] < _DISTINCT for j in chosen):
            chosen.append(index)
    for index in chosen:
        value, direction, force, steps = refine(support, far[index])
        if value < upper * (1.0 - 1e-9):
            worst = as_worst(support, value, direction, force, worst.steps + steps)
            upper = value
    target = upper * (1.0 - goal * GREEDY_SHARE)
    tests, points, covered = _placed(support, worst, target)
    lower = 0.0
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        radius, hull = inradius(points)
        if hull is None:  # Qhull failed on these points: keep the last certified bound
            if rounds == 1:  # (nearly coplanar points, as soft fingers' L1 bodies give): the former loop
                return _former_bracket(support, worst, tolerance, max_rounds, facets_per_round)
            break
        lower = max(lower, _certified(radius, points))
        if upper - lower <= goal * upper or len(points) >= MAX_POINTS:
            break
        # the normals of the facets below the target are where the tests were too sparse: they
        # join the tests, and the cover runs again (a normal whose h beats h(d*) first restarts
        # the local search from it)
        low = hull.equations[-hull.equations[:, -1] < target, :-1]
        if len(low) == 0:
            break
        found = _refined_below(support, worst, low, upper)
        if found is not worst:
            worst, upper = found, found.value
            target = upper * (1.0 - goal * GREEDY_SHARE)
            low = np.vstack([low, found.direction[None, :]])
        tests = np.vstack([tests, low])
        covered = np.concatenate([covered, np.max(low @ points.T, axis=1)])
        points, covered = _cover(support, tests, target, points, MAX_POINTS - len(points), covered)
    return Bracket(min(lower, upper), upper, worst, len(points), rounds)


def _refined_below(support: SupportFunction, worst: WorstDirection, normals: np.ndarray, upper: float) -> WorstDirection:
    """The local search from the facet normal with the lowest h, when that is below ``upper``: its
    minimum where it beats ``upper``, else ``worst`` itself."""
    values = support.values(normals)
    best = int(np.argmin(values))
    if values[best] < upper * (1.0 - 1e-9):
        value, direction, force, steps = refine(support, normals[best])
        if value < upper:
            return as_worst(support, value, direction, force, worst.steps + steps)
    return worst


def _former_bracket(support, worst, tolerance, max_rounds, facets_per_round) -> Bracket:
    """The support-point bracket before issue 15's placement (its fallback where Qhull fails on
    the placed points): seed directions' support points, refined at the nearest facets."""
    upper = worst.value
    seeds = seed_directions(support)
    initial = seeds[:24] if support.budget is Budget.L1 else seeds[:100]
    max_points = 160 if support.budget is Budget.L2 else 250
    points = support.support_points(np.vstack([worst.direction[None, :], initial]))
    lower = 0.0
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        radius, hull = inradius(points)
        if hull is None:
            break
        lower = max(lower, _certified(radius, points))
        if upper - lower <= tolerance * upper or len(points) >= max_points:
            break
        distances = -hull.equations[:, -1]
        normals = hull.equations[np.argsort(distances)[:facets_per_round], :-1]
        found = _refined_below(support, worst, normals, upper)
        if found is not worst:
            worst, upper = found, found.value
            normals = np.vstack([normals, found.direction[None, :]])
        points = np.vstack([points, support.support_points(normals)])
    return Bracket(min(lower, upper), upper, worst, len(points), rounds)


FACET_SEEDS = 6  # distinct nearest-facet normals searched from (L1 bracket)
#: the L1 bracket's inscribed polygons: (uniform edges, focus levels) of the first stage, and of
#: each refinement after it (measured in benchmarks/bench_bracket.py: (5, 3) gives 1e-4 to 1e-6
#: on most 3-7 contact grasps at a tenth of the cost of 32 uniform edges)
FOCUS_STAGES = ((5, 3), (8, 4))
#: refinements of the L1 bracket after its first stage, each adding edges where the last
#: polytope's facets nearest the origin touch the polygons (:func:`_facet_angles`), before the
#: uniform pyramids of the last resort (4: Example 1's grasp needs a fourth where the twelfth digit of its
#: contacts moves; on 150 random 3-contact grasps none does, so the cost is unchanged)
REFINEMENTS = 4
FACET_FOCUS = (4, 2)  # nearest-facet normals refocused on per refinement, focus levels around each
#: the same for a polytope that Qhull builds (4 or more contacts): Qhull's cost grows steeply with
#: the points (93 % of a 5- or 7-contact bracket), so a refinement adds angles to the first stage's
#: polygons at the ``QHULL_FACET_FOCUS[0]`` nearest facets, one level finer each time
#: (``QHULL_FACET_FOCUS[1] + j - 1`` levels at the j-th), an angle at a time, so a centre refined
#: before gets the finer levels it lacks (with whole centres skipped, as the enumerated path does, a
#: second refinement at the same facets added nothing and the 32-edge last resort ran: 0.4-1.5 s,
#: and still wider than WIDTH on some grasps)
QHULL_REFINEMENTS, QHULL_FACET_FOCUS = 4, (2, 1)
WIDTH = 1e-3
#: the margin subtracted from an inscribed polytope's inradius, relative to its largest point
#: (Qhull's or the enumeration's rounding of the facet equations)
ROUNDING = 1e-12


def _at_rounding(support: SupportFunction, upper: float) -> bool:
    """Whether ``upper`` (at least r) is at most ``ROUNDING`` times the largest ``|a_i|``: every
    polytope's lower end is its inradius (at most r <= upper) less ROUNDING times its largest
    point, which is at least ``|a_i|`` (the mean of a polygon's uniform edges, which every stage
    has), so no polytope can certify more than 0 (r at rounding level: a grasp on the boundary of
    force closure). The focused stages and the soft fingers' cover are skipped there alike."""
    return upper <= ROUNDING * float(np.max(np.linalg.norm(support.a, axis=1)))


def _certified(radius: float, points: np.ndarray) -> float:
    """The certified lower end from an inner polytope's inradius: less ``ROUNDING`` times its
    largest point's norm."""
    return radius - ROUNDING * float(np.max(np.linalg.norm(points, axis=1)))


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


def _facet_angles(support: SupportFunction, hull, below: float, edges: int, focus=FACET_FOCUS, known=None, each: bool = False) -> list:
    """Per contact, new edge angles (in the frames of :func:`tangent_bases`) where the ``focus[0]``
    polytope facets nearest the origin (nearer than ``below``) can touch its polygon: the angle of
    its slice's maximiser at the facet's normal n, with ``focus[1]`` levels of edges
    ``+- (pi / edges) 2^-j`` around it. Only contacts whose slice reaches the facet's hyperplane
    (``raw_i(n)`` at least the facet's distance: no vertex of a polygon lies beyond its slice's
    support) are refined, and a centre within half the finest step of an angle in ``known`` (per
    contact) or already added is left out with its levels; with ``each``, every angle of the
    centre and its levels is tested so, one at a time (a centre refined before gets its finer
    levels)."""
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
            candidates = [centre, *(centre + steps), *(centre - steps)]
            for angle in candidates if each else [centre]:
                taken = np.array(out[i] + added[i])
                if len(taken) and np.min(np.abs(np.angle(np.exp(1j * (taken - angle))))) < 0.5 * steps[-1]:
                    continue
                added[i].extend([angle] if each else candidates)
    return [np.array(angles, dtype=float) for angles in added]


def _focused_bracket(support: SupportFunction, worst: WorstDirection, tolerance: float, uniform_edges: int) -> Bracket:
    """L1 with FPC and PCWF contacts: the lower end is the inradius of the hull of the wrenches of
    polygons inscribed in the contacts' unit-normal-force slices (every such wrench lies in K, so
    the hull lies in K), each polygon refined around the worst force's angle at that contact
    (:func:`~graspplan.quality.epsilon.inscribed.pyramid_wrenches` ``focus``), where the inscribed polygon's chord loss decides the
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
    if _at_rounding(support, upper):
        return Bracket(0.0, upper, worst, 0, 0)
    target = max(WIDTH, tolerance)
    covering = sphere_cover.covers(support)  # until the cover has been tried (once: where it gave up, it would again)
    if support.contacts.count >= sphere_cover.COVER_CONTACTS and covering:
        covered, worst = _covered(support, worst, target)
        if covered is not None:
            return covered
        covering = False
        upper = worst.value
    lower = 0.0
    points = 0
    searched = False
    (edges, levels), (fine_edges, fine_levels) = FOCUS_STAGES
    extra = [np.zeros(0) for _ in range(support.contacts.count)]
    rounds = refined = 0
    while True:
        rounds += 1
        last = refined > REFINEMENTS
        if last and covering:
            # the focused stages are still wider than the target (several nearly tied worst
            # directions, or a continuum of them): the sphere cover before the last resort
            covered, worst = _covered(support, worst, target, rounds - 1)
            if covered is not None:
                return covered
            covering = False
            upper = worst.value
        if last:  # the uniform pyramids alone: the former method, which no focus or facet moves
            edges, levels, extra = uniform_edges, 0, None
        focus = None if last else _tangential_forces(support, worst.force)
        wrenches, radius, hull = inscribed_polytope(
            support.contacts, edges, focus=focus, levels=max(levels, 1), compiled=support.compiled, extra=extra
        )
        certified = _certified(radius, wrenches)
        if certified > lower:
            lower, points = certified, len(wrenches)
        if upper - lower <= target * upper or last:
            break
        if covering and not isinstance(hull, Facets):
            # Qhull's polytope (three contacts whose enumeration declined, or none at all), still
            # too wide: its refinements cost more than the sphere cover
            covered, worst = _covered(support, worst, target, rounds)
            if covered is not None:
                return covered
            covering = False
            if worst.value < upper:  # the same stage again, focused at the lower worst direction the cover met
                upper = worst.value
                continue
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
        enumerated = isinstance(hull, Facets)  # else Qhull's: fewer, smaller refinements
        refined += 1
        if refined > (REFINEMENTS if enumerated else QHULL_REFINEMENTS):
            refined = REFINEMENTS + 1  # the last resort next
            continue
        below = upper * (1.0 - target)
        if enumerated:
            more = _facet_angles(support, hull, below, fine_edges, known=extra)
            edges, levels = fine_edges, fine_levels
        else:
            focus_levels = (QHULL_FACET_FOCUS[0], QHULL_FACET_FOCUS[1] + refined - 1)
            more = _facet_angles(support, hull, below, edges, focus_levels, known=extra, each=True)
        extra = [np.concatenate([old, new]) for old, new in zip(extra, more)]
    return Bracket(min(lower, upper), upper, worst, points, rounds)


def _covered(support: SupportFunction, worst: WorstDirection, target: float, rounds: int = 0):
    """:func:`sphere_cover.cover_bracket` from :func:`first_stage_wrenches`: ``(Bracket or None,
    worst)``, the bracket's rounds the cover's attempts after ``rounds`` stages before it."""
    proved, worst = sphere_cover.cover_bracket(support, worst, target, lambda worst: first_stage_wrenches(support, worst))
    if proved is None:
        return None, worst
    lower, points, attempts = proved
    return Bracket(lower, worst.value, worst, points, rounds + attempts, "cover"), worst


def first_stage_wrenches(support: SupportFunction, worst: WorstDirection) -> np.ndarray:
    """The wrenches of the first focused stage's polygons (:data:`FOCUS_STAGES`), focused at
    ``worst``'s force: the points of K the sphere cover starts from."""
    edges, levels = FOCUS_STAGES[0]
    return pyramid_wrenches(support.contacts, edges, focus=_tangential_forces(support, worst.force), levels=levels)


def polytope_search(support: SupportFunction, worst: WorstDirection) -> WorstDirection:
    """The bracket's search for a lower worst direction without its lower bound (a flow's
    recheck): L1 with FPC and PCWF contacts searches from the nearest facets of the first, focused
    inscribed polytope alone (tens of milliseconds where the full bracket may build the 32-edge
    one); other budgets and models run ``RECHECK_ROUNDS`` rounds of the former support-point
    loop (:func:`_former_bracket`: each restarts the local search from its nearest facets'
    normals). The placed support points of :func:`_support_point_bracket` search more basins (on
    Example 1, before the compiled L2 search, they found worst directions this recheck missed, and
    the flow went on to g1 0.893549 in 78 iterations, 5.6 s of CPU instead of 0.7 s); the reported
    grasps' certification runs them, so a value the flow got wrong is reported corrected, its own
    kept as ``search.flow_value`` (docs/quality.md)."""
    if worst.value > 0 and support.budget is Budget.L1 and all(m.behaviour.l1_pyramid for m in support.contacts.models):
        edges, levels = FOCUS_STAGES[0]
        hull = inscribed_polytope(support.contacts, edges, focus=_tangential_forces(support, worst.force), levels=levels, compiled=support.compiled)[2]
        return worst if hull is None else _search_from_facets(support, worst, hull)
    return _former_bracket(support, worst, TOLERANCE, RECHECK_ROUNDS, FACETS_PER_ROUND).worst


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
            worst = as_worst(support, value, direction, force, steps)
    return worst


