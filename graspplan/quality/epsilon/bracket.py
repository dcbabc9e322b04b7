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
* :func:`pyramid_epsilon`: the field's usual Ferrari-Canny L1 epsilon on m-edge pyramids inscribed
  in the friction cones, the baseline of the tests and benchmarks (not a registered metric).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ...contact_models import groups
from ...contacts import ContactSet, grasp_map
from ...vectors import tangent_bases
from .polygon_hull import polygon_facets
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


def inscribed_polytope(contacts: ContactSet, edges: int, focus: np.ndarray | None = None, levels: int = 12):
    """The wrenches (m, 6) of :func:`pyramid_wrenches` and their hull's facets: enumerated for three
    contacts whose inscribed polygons are planar (PCWF: :func:`polygon_facets`, about 5 times faster
    than Qhull on the 96 points of 32-gons, benchmarks/bench_bracket.py --hulls), else, or where the enumeration cannot vouch for every
    facet, Qhull. Returns ``(wrenches, radius, hull)`` like :func:`inradius` (the wrenches in
    another order, duplicates dropped, when enumerated)."""
    if contacts.count == 3:
        G = grasp_map(contacts)
        offsets = contacts.offsets
        nu = -contacts.normals
        bases = tangent_bases(nu)
        uniform = 2.0 * np.pi * np.arange(edges) / edges
        centres, axes, angles = [], [], []
        for i, model in enumerate(contacts.models):
            polygon = model.behaviour.inscribed_polygon(
                nu[i], bases[i], contacts.mu[i], uniform, None if focus is None else focus[i], edges, levels
            )
            if polygon is None:
                break
            block = G[:, offsets[i] : offsets[i + 1]]  # forces to wrenches
            centres.append(block @ polygon[0])
            axes.append(polygon[1] @ block.T)
            angles.append(polygon[2])
        else:
            points, facets = polygon_facets(np.array(centres), np.array(axes), angles)
            if facets is not None:
                return points, max(0.0, float(np.min(-facets.equations[:, -1]))), facets
    wrenches = pyramid_wrenches(contacts, edges, focus=focus, levels=levels)
    return (wrenches, *inradius(wrenches))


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
    """Bracket r between the inradius of an inner polytope of points of K and ``h(d*)``.

    L1 with FPC/PCWF contacts: :func:`_focused_bracket`; otherwise :func:`_support_point_bracket`
    (``max_rounds`` hulls at most; ``max_points`` is no longer used: ``MAX_POINTS`` caps the hull).
    The margin subtracted from the inradius is ``1e-12`` times the largest point norm, covering
    Qhull's rounding of the facet equations.
    """
    upper = worst.value
    if upper <= 0:
        return Bracket(0.0, 0.0, worst, 0, 0)
    if support.budget is Budget.L1 and all(m.behaviour.l1_pyramid for m in support.contacts.models):
        return _focused_bracket(support, worst, tolerance, pyramid_edges)
    return _support_point_bracket(support, worst, tolerance, max_rounds, facets_per_round)


#: the support-point bracket's test directions around d*: tangent offsets ``t u`` (u unit) at
#: radii ``LOCAL_RADII`` (radians, about), in ``LOCAL_DIRECTIONS`` fixed tangent directions
LOCAL_RADII = 0.03 * 1.5 ** np.arange(10)
LOCAL_DIRECTIONS = 320
GLOBAL_TESTS = 1200  # fixed random unit directions of R^6 beside the seeds
GREEDY_LIMIT = 160  # support points the greedy placement may add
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
    D = np.atleast_2d(D)
    raw, MD, norms = support.raw(D)
    rows = np.arange(len(D))
    active = np.argmax(raw, axis=1)
    keep = raw[rows, active] > 0
    rows, active = rows[keep], active[keep]
    MD, norms = MD[rows, active], norms[rows, active]
    U = np.divide(MD, norms[:, None], out=np.zeros_like(MD), where=norms[:, None] > 0)
    return support.a[active] + np.einsum("mjl,mj->ml", support.M[active], U)  # G_i x_i*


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
        for _ in range(GREEDY_BATCH):
            counts = lifts.sum(axis=0)
            best = int(np.argmax(counts))
            if counts[best] == 0:
                break
            chosen.append(best)
            lifts[lifts[:, best]] = False
        if not chosen:
            break
        new = candidates[chosen]
        added.append(new)
        count += len(new)
        covered = np.maximum(covered, np.max(tests @ new.T, axis=1))
    return np.vstack(added), covered


def _greedy_points(support: SupportFunction, worst: WorstDirection, target: float) -> np.ndarray:
    """The placement's first points: :func:`_cover` of :func:`_initial_tests` from
    :func:`_initial_points`."""
    return _cover(support, _initial_tests(support, worst), target, _initial_points(support, worst), GREEDY_LIMIT)[0]


def _support_point_bracket(support, worst, tolerance, max_rounds, facets_per_round) -> Bracket:
    """The L2 budget's, and L1 / LINF with soft fingers': the hull of support points placed near
    d* by :func:`_greedy_points`, then refined for up to ``max_rounds`` rounds at the facets
    nearest the origin (adding the support points in their normal directions; a normal whose h
    beats the current d* restarts the local search from it) until the relative width is at
    most ``max(WIDTH, tolerance)``. The margin subtracted from the inradius is ``1e-12`` times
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
        if far[index] @ worst.direction < np.cos(0.3) and all(far[index] @ far[j] < np.cos(0.3) for j in chosen):
            chosen.append(index)
    for index in chosen:
        value, direction, force, steps = refine(support, far[index])
        if value < upper * (1.0 - 1e-9):
            stationarity = float(np.linalg.norm(support.G @ force - value * direction))
            worst = WorstDirection(value, direction, force, worst.steps + steps, stationarity)
            upper = value
    target = upper * (1.0 - goal * GREEDY_SHARE)
    tests = _initial_tests(support, worst)
    # coarse to fine: where the points run out (MAX_POINTS) before the finest level, as on a
    # round body whose h is near r everywhere, they are spread over the whole sphere first
    points = _initial_points(support, worst)
    covered = None
    for level in (*COARSE_LEVELS, goal * GREEDY_SHARE):
        points, covered = _cover(support, tests, upper * (1.0 - level), points, MAX_POINTS - len(points), covered)
    lower = 0.0
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        radius, hull = inradius(points)
        if hull is None:  # Qhull failed on these points: keep the last certified bound
            if rounds == 1:  # (nearly coplanar points, as soft fingers' L1 bodies give): the former loop
                return _former_bracket(support, worst, tolerance, max_rounds, facets_per_round)
            break
        scale = float(np.max(np.linalg.norm(points, axis=1)))
        lower = max(lower, radius - 1e-12 * scale)
        if upper - lower <= goal * upper or len(points) >= MAX_POINTS:
            break
        # the normals of the facets below the target are where the tests were too sparse: they
        # join the tests, and the cover runs again (a normal whose h beats h(d*) first restarts
        # the local search from it)
        low = hull.equations[-hull.equations[:, -1] < target, :-1]
        if len(low) == 0:
            break
        values = support.values(low)
        best = int(np.argmin(values))
        if values[best] < upper * (1.0 - 1e-9):
            value, direction, force, steps = refine(support, low[best])
            if value < upper:
                stationarity = float(np.linalg.norm(support.G @ force - value * direction))
                worst = WorstDirection(value, direction, force, worst.steps + steps, stationarity)
                upper = value
                target = upper * (1.0 - goal * GREEDY_SHARE)
                low = np.vstack([low, direction[None, :]])
        tests = np.vstack([tests, low])
        covered = np.concatenate([covered, np.max(low @ points.T, axis=1)])
        points, covered = _cover(support, tests, target, points, MAX_POINTS - len(points), covered)
    return Bracket(min(lower, upper), upper, worst, len(points), rounds)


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
        scale = float(np.max(np.linalg.norm(points, axis=1)))
        lower = max(lower, radius - 1e-12 * scale)
        if upper - lower <= tolerance * upper or len(points) >= max_points:
            break
        distances = -hull.equations[:, -1]
        normals = hull.equations[np.argsort(distances)[:facets_per_round], :-1]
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
    return Bracket(min(lower, upper), upper, worst, len(points), rounds)


FACET_SEEDS = 6  # distinct nearest-facet normals searched from (L1 bracket)
#: the L1 bracket's inscribed polygons: (uniform edges, focus levels) tried in turn until the
#: relative width is at most ``WIDTH`` (measured in benchmarks/bench_bracket.py: (5, 3) gives
#: 1e-4 to 1e-6 on most 3-7 contact grasps at a tenth of the cost of 32 uniform edges)
FOCUS_STAGES = ((5, 3),)
WIDTH = 1e-3


def _tangential_forces(support: SupportFunction, force: np.ndarray) -> np.ndarray:
    """The worst force's tangential part per contact (k, 3): where each focused polygon centres."""
    contacts = support.contacts
    nu = -contacts.normals
    out = np.zeros((contacts.count, 3))
    for behaviour, members, columns in groups(contacts.models):
        forces, _ = behaviour.split(force[columns], nu[members])
        out[members] = forces - np.sum(forces * nu[members], axis=1, keepdims=True) * nu[members]
    return out


def _focused_bracket(support: SupportFunction, worst: WorstDirection, tolerance: float, uniform_edges: int) -> Bracket:
    """L1 with FPC and PCWF contacts: the lower end is the inradius of the hull of the wrenches of
    polygons inscribed in the contacts' unit-normal-force slices (every such wrench lies in K, so
    the hull lies in K), each polygon refined around the worst force's angle at that contact
    (:func:`pyramid_wrenches` ``focus``), where the inscribed polygon's chord loss decides the
    bound. Qhull's cost grows with the product of the contacts' polygon sizes, so a few uniform
    edges and a few focus levels are tried first, finer ones only when the width is above
    ``WIDTH``; the uniform ``uniform_edges`` pyramids are the last resort (the former method).
    The upper end is ``h(d*)``, after a local search from the nearest facets' normals, which
    catches a global minimum the seeded search missed (the polygons are then refocused there)."""
    upper = worst.value
    lower = 0.0
    points = 0
    searched = False
    stages = [(edges, levels, True) for edges, levels in FOCUS_STAGES] + [(uniform_edges, 0, False)]
    stage = rounds = 0
    while stage < len(stages):
        edges, levels, focused = stages[stage]
        rounds += 1
        focus = _tangential_forces(support, worst.force) if focused else None
        wrenches, radius, hull = inscribed_polytope(support.contacts, edges, focus=focus, levels=max(levels, 1))
        scale = float(np.max(np.linalg.norm(wrenches, axis=1)))
        if radius - 1e-12 * scale > lower:
            lower, points = radius - 1e-12 * scale, len(wrenches)
        if hull is not None and not searched:
            # the normals of the facets nearest the origin point into the basins of the worst
            # directions (the polytope is close to the exact body): a local search from each
            # catches a global minimum the seeded search missed
            searched = True
            found = _search_from_facets(support, worst, hull)
            if found.value < worst.value:
                worst, upper = found, found.value
                if focused:
                    continue  # the same polygons again, refocused at the new worst force
        if upper - lower <= max(WIDTH, tolerance) * upper:
            break
        stage += 1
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
        hull = inscribed_polytope(support.contacts, edges, focus=_tangential_forces(support, worst.force), levels=levels)[2]
        return worst if hull is None else _search_from_facets(support, worst, hull)
    return bracket(support, worst, max_rounds=RECHECK_ROUNDS).worst


RECHECK_ROUNDS = 2


def _search_from_facets(support: SupportFunction, worst: WorstDirection, hull, count: int = FACET_SEEDS) -> WorstDirection:
    """Refine from the normals of the facets nearest the origin (mutually more than 0.1 rad
    apart); keep the lowest value found, the given one included."""
    order = np.argsort(-hull.equations[:, -1], kind="stable")
    chosen = []
    for index in order:
        normal = hull.equations[index, :-1]
        if all(normal @ other < np.cos(0.1) for other in chosen):
            chosen.append(normal)
        if len(chosen) >= count:
            break
    steps = worst.steps
    for normal in chosen:
        if support.values(normal[None, :])[0] >= worst.value * 1.5:
            continue  # far from the minimum: its basin is not the worst one
        value, direction, force, more = refine(support, normal)
        steps += more
        if value < worst.value * (1.0 - 1e-12):
            stationarity = float(np.linalg.norm(support.G @ force - value * direction))
            worst = WorstDirection(value, direction, force, steps, stationarity)
    return worst


def pyramid_wrenches(contacts: ContactSet, edges: int = 8, focus: np.ndarray | None = None, levels: int = 12) -> np.ndarray:
    """Wrenches of the edges of m-edge pyramids inscribed in each unit-normal-force slice.

    PCWF: ``nu + mu (cos t_j e1 + sin t_j e2)``; SFCE: those edges (no torsion) plus the two pure
    torsions ``nu +- mu_t`` about the normal; FPC: the normal force. Returns (m', 6).

    ``focus`` (k, 3), optional: a tangential direction per contact (the worst direction's
    maximising force); PCWF edges are then added at angles ``theta* +- (pi / m) 2^-j``,
    j = 1..levels, around it (an adaptive inscribed polygon).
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
            nu[i], bases[i], contacts.mu[i], contacts.torsion_mu[i], uniform, None if focus is None else focus[i], edges, levels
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
