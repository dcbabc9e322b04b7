"""The certified bracket of the epsilons: its lower end is never above the exact value (checked
against references that share none of its code), the L1 width target, and the recheck's search."""

from __future__ import annotations

import numpy as np
import pytest
from epsilon_helpers import closed_grasp, gauge_by_program, poor_minimum

from graspplan.quality.epsilon import bracket as bracket_module
from graspplan.quality.epsilon import sphere_cover
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon.bracket import WIDTH, bracket, polytope_search
from graspplan.quality.epsilon.inscribed import pyramid_wrenches
from graspplan.quality.epsilon.support_function import SupportFunction

#: (model, contacts, seed): FPC, PCWF and SFCE, 2 to 7 contacts
GRASPS = [("sfce", 2, 0), ("pcwf", 3, 0), ("pcwf", 3, 2), ("pcwf", 4, 0), ("sfce", 3, 0), ("pcwf", 5, 0), ("fpc", 7, 0), ("pcwf", 7, 1)]


def _dense_sphere_minimum(support: SupportFunction, count: int = 4000, seed: int = 7) -> float:
    """An upper estimate of r = min h over the sphere: h at many random unit directions, then the
    reference (Clarabel) tangent-plane iteration from the four lowest of them."""
    rng = np.random.default_rng(seed)
    D = rng.normal(size=(count, 6))
    D /= np.linalg.norm(D, axis=1)[:, None]
    values = support.values(D)
    best = float(values.min())
    for index in np.argsort(values)[:4]:
        best = min(best, wd.refine_reference(support, D[index], max_steps=10)[0])
    return best


CASES = [(*grasp, budget) for grasp in GRASPS for budget in ("l1", "l2") if grasp[:2] != ("sfce", 3) or budget == "l1"]
CASES += [("sfce", 3, 0, "linf"), ("sfce", 4, 1, "linf"), ("pcwf", 4, 0, "linf"), ("sfce", 4, 1, "l2")]


@pytest.mark.parametrize("model,count,seed,budget", CASES)
def test_the_lower_end_is_never_above_the_exact_epsilon(model, count, seed, budget):
    contacts = closed_grasp(model, count, seed)
    support = SupportFunction(contacts, budget)
    worst = wd.worst_direction(support)
    interval = bracket(support, worst, max_rounds=2)  # SFCE and L2 (support-point hull): 2 rounds keep it fast
    assert 0 < interval.lower <= interval.upper <= worst.value * (1 + 1e-12)
    # the dense-sphere reference: every h(d) is at least r, and so at least the lower end
    assert interval.lower <= _dense_sphere_minimum(support) * (1 + 1e-12)
    # the gauge program (Clarabel, written from the definition): r <= 1 / gauge(w) for unit w,
    # at the bracket's own worst direction and at a few others
    rng = np.random.default_rng(seed)
    for w in np.vstack([interval.worst.direction, rng.normal(size=(2, 6))]):
        w = w / np.linalg.norm(w)
        assert interval.lower <= 1.0 / gauge_by_program(contacts, budget, w) * (1 + 1e-7)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_three_finger_l1_bracket_meets_the_width_target(seed):
    support = SupportFunction(closed_grasp("pcwf", 3, seed), "l1")
    interval = bracket(support, wd.worst_direction(support))
    assert interval.upper - interval.lower <= WIDTH * interval.upper
    assert interval.rounds == 1  # the focused polygons alone, not the 32-edge fallback
    # and the polygons are inscribed: every wrench is G x with x in the cone, unit normal force
    wrenches = pyramid_wrenches(support.contacts, 5)
    assert np.all(support.values(wrenches / np.linalg.norm(wrenches, axis=1)[:, None]) > 0)


def test_focused_polygons_are_inscribed_in_the_slices():
    """The focused edges are forces ``nu + mu (cos t e1 + sin t e2)``: unit normal force, on the cone."""
    contacts = closed_grasp("pcwf", 3, 0)
    support = SupportFunction(contacts, "l1")
    worst = wd.worst_direction(support)
    focus = worst.force.reshape(3, 3)
    wrenches = pyramid_wrenches(contacts, 5, focus=focus, levels=3)
    assert len(wrenches) == 3 * (5 + 1 + 2 * 3)
    # h(d) >= d . w for every w in K: no wrench lies beyond the exact body
    D = np.random.default_rng(0).normal(size=(200, 6))
    D /= np.linalg.norm(D, axis=1)[:, None]
    assert np.all(D @ wrenches.T <= support.values(D)[:, None] * (1 + 1e-12) + 1e-14)


def test_the_recheck_search_recovers_a_missed_minimum(rng):
    """Handed a poor local minimum, the recheck's search from the focused polytope's facets finds
    the global one, as the full bracket does."""
    support = SupportFunction(closed_grasp("pcwf", 4), "l1")
    best = wd.worst_direction(support)
    poor = poor_minimum(support, best, rng)
    found = polytope_search(support, poor)
    assert found.value == pytest.approx(best.value, rel=1e-9)


@pytest.mark.parametrize("count,seed", [(3, 8), (3, 27), (4, 16)])
def test_refinements_at_the_nearest_facets_close_a_bracket_the_first_polygons_leave_wide(count, seed, monkeypatch):
    """Grasps whose first focused polygons leave the bracket wider than WIDTH (a second low basin
    where the five uniform edges are too coarse): the refinements at the nearest facets' touching
    angles close it, still a lower bound (the dense-sphere minimum and the exact value above it),
    where the former fallback to 32 uniform edges alone did not (three-contact polytopes
    enumerated, the four-contact one Qhull's: the sphere cover, which brackets four or more
    contacts first, is off)."""
    monkeypatch.setattr(sphere_cover, "COVER", False)
    support = SupportFunction(closed_grasp("pcwf", count, seed), "l1")
    worst = wd.worst_direction(support)
    interval = bracket(support, worst)
    assert interval.rounds > 1
    assert interval.upper - interval.lower <= WIDTH * interval.upper
    assert 0 < interval.lower <= _dense_sphere_minimum(support) * (1 + 1e-12)
    monkeypatch.setattr(bracket_module, "REFINEMENTS", 0)
    monkeypatch.setattr(bracket_module, "QHULL_REFINEMENTS", 0)
    former = bracket(support, worst)
    assert former.upper - former.lower > WIDTH * former.upper
    assert former.lower < interval.lower


def test_a_grasp_on_the_boundary_of_force_closure_is_bracketed_without_a_polytope():
    """Random grasps on the ellipsoid (1, 1, 3), mu 0.5 (benchmarks/bench_evaluate.py's), 4 in 60
    with the worst value at rounding level (about 1e-16: the origin on the wrench body's
    boundary): no inscribed polytope could certify more than 0 after its rounding margin, so none
    is built, [0, upper] (they cost 35-40 ms each before, all stages and the last resort)."""
    from graspplan.contacts import ContactSet
    from graspplan.surfaces import Ellipsoid

    rng = np.random.default_rng(15)
    surface = Ellipsoid([1.0, 1.0, 3.0])
    seen = 0
    for _ in range(35):
        sample = surface.random(rng, 3)
        contacts = ContactSet.uniform(sample.points - surface.center_of_mass, sample.normals, "pcwf", mu=0.5, torque_scale=1.0)
        support = SupportFunction(contacts, "l1")
        worst = wd.worst_direction(support)
        if not 0 < worst.value <= 1e-12 * np.max(np.linalg.norm(support.a, axis=1)):
            continue
        seen += 1
        interval = bracket(support, worst)
        assert interval.lower == 0.0 and interval.upper == worst.value and interval.rounds == 0
    assert seen >= 2


#: (model, contacts, seed, budget): the support-point bracket's fixed set for the width target
SUPPORT_POINT_WIDTH = [("pcwf", 3, 1, "l2"), ("pcwf", 4, 2, "l2"), ("pcwf", 7, 0, "l2"), ("sfce", 4, 1, "linf"), ("sfce", 5, 1, "l1")]


@pytest.mark.parametrize("model,count,seed,budget", SUPPORT_POINT_WIDTH)
def test_support_point_bracket_meets_the_width_target(model, count, seed, budget):
    """L2, and soft fingers' LINF and L1: the support points placed near d* bring the relative
    width to WIDTH (the former loop left 1e-3 to 3e-2 on these, and [0, r] on the SFCE L1 grasp,
    where Qhull failed on its points), and the lower end is still below the dense-sphere minimum."""
    support = SupportFunction(closed_grasp(model, count, seed), budget)
    worst = wd.worst_direction(support)
    interval = bracket(support, worst)
    assert 0 < interval.upper - interval.lower <= WIDTH * interval.upper
    assert interval.upper <= worst.value * (1 + 1e-12)
    assert interval.lower <= _dense_sphere_minimum(support, count=2000) * (1 + 1e-12)


@pytest.mark.parametrize("model,budget", [("pcwf", "l2"), ("sfce", "l2"), ("sfce", "l1"), ("sfce", "linf")])
def test_placed_support_points_lie_in_the_body(model, budget):
    """Every point the placement uses is a point of K: no direction's exact support value is below
    its projection (L2: the forces are in the cones with |x| = 1, checked from their definition)."""
    from graspplan.cones import cone_value, project
    from graspplan.quality.epsilon.bracket import WIDTH as goal
    from graspplan.quality.epsilon.bracket import _placed

    contacts = closed_grasp(model, 4, 0)
    support = SupportFunction(contacts, budget)
    worst = wd.worst_direction(support)
    points = _placed(support, worst, worst.value * (1 - goal / 4))[1]
    assert len(points) > 20
    D = np.random.default_rng(3).normal(size=(400, 6))
    D /= np.linalg.norm(D, axis=1)[:, None]
    assert np.all(D @ points.T <= support.values(D)[:, None] * (1 + 1e-12) + 1e-14)
    if budget == "l2":  # each point is G x with x = Proj_FC(G^T d) / |Proj_FC(G^T d)|: in FC, unit
        for d in D[:20]:
            x = project(contacts, d @ support.G)
            x /= np.linalg.norm(x)
            assert np.all(cone_value(contacts, x) >= -1e-14 * np.abs(x).max())
            assert np.allclose(support.support_points(d[None, :])[0], support.G @ x, rtol=0, atol=1e-14)


def test_support_points_batch_matches_one_direction_at_a_time():
    """The batched support points equal the closed forms direction by direction (``support``
    and the slice maximisers of ``slice_forces``), for every budget."""
    D = np.random.default_rng(5).normal(size=(30, 6))
    for model in ("pcwf", "sfce"):
        contacts = closed_grasp(model, 4, 1)
        for budget in ("l1", "l2", "linf"):
            support = SupportFunction(contacts, budget)
            expected = []
            for d in D:
                if budget == "l1":
                    raw = support.raw(d[None, :])[0][0]
                    expected.extend(support.slice_forces(d)[raw > 0] @ support.G.T)
                else:
                    value, x = support.support(d)
                    if value > 0:
                        expected.append(support.G @ x)
            assert np.allclose(support.support_points(D), np.array(expected), rtol=0, atol=1e-12)


def test_verify_rechecks_the_l2_brackets_and_catches_a_tampered_one(tmp_path):
    """The L2 brackets (bounds: all) of an evaluated grasp pass ``verify``; a lower end raised
    above the value, or above the support function at a sampled direction, fails it."""
    import copy
    import json

    from graspplan.evaluate import evaluate_job
    from graspplan.result import to_json
    from graspplan.spec import parse_job
    from graspplan.verify import verify_result

    job = {
        "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}},
        "contacts": {"count": 3, "model": "pcwf", "mu": 1.5},
        "quality": "max_transfer",
        "torque_scale": 1.0,
        "output": {"bounds": "all"},
    }
    contacts = {"grasps": [{"contacts": [{"coords": [0.0, 0.0]}, {"coords": [0.0, 2.1]}, {"coords": [0.1, -2.1]}]}]}
    path = tmp_path / "contacts.json"
    path.write_text(json.dumps(contacts))
    document = json.loads(to_json(evaluate_job(parse_job(job, "job.yaml"), path, "job.yaml")))
    grasp = document["grasps"][0]
    lower, upper = grasp["bounds"]["epsilon_l2"]
    assert 0 < lower <= grasp["metrics"]["epsilon_l2"] == upper
    assert grasp["bounds"]["max_transfer"] == pytest.approx([lower**2, upper**2], rel=1e-12)
    assert verify_result(document).ok
    for name, value in (("epsilon_l2", [upper * 1.01, upper * 1.02]), ("max_transfer", [upper**2 * 1.01, upper**2 * 1.02])):
        tampered = copy.deepcopy(document)
        tampered["grasps"][0]["bounds"][name] = value
        report = verify_result(tampered)
        assert not report.ok and name in report.failure


def _benchmark_grasp(seed: int, count: int, mu: float, index: int):
    """The ``index``-th (1-based) grasp for ``count`` contacts and friction ``mu`` that
    ``benchmarks/bench_bracket.py``'s sampler (random PCWF contacts on the ellipsoid (1, 1.5, 2)
    whose worst value is above 0.02) draws from ``seed`` in the order of the Qhull refinement
    comparison in docs/speed.md: 4, 5 and 7 contacts, mu 0.3, 0.6 and 1.0, eight grasps each,
    from one generator."""
    from graspplan.contacts import ContactSet
    from graspplan.surfaces import Ellipsoid

    rng = np.random.default_rng(seed)
    surface = Ellipsoid([1.0, 1.5, 2.0])
    for k in (4, 5, 7):
        for friction in (0.3, 0.6, 1.0):
            found = 0
            while found < 8:
                sample = surface.random(rng, k)
                contacts = ContactSet.uniform(sample.points, sample.normals, "pcwf", mu=friction, torsion_mu=0.3, torque_scale=1.5)
                support = SupportFunction(contacts, "l1")
                worst = wd.worst_direction(support)
                if worst.value <= 0.02:
                    continue
                found += 1
                if (k, friction, found) == (count, mu, index):
                    return support, worst
    raise AssertionError("no such grasp")


def test_a_qhull_refinement_refines_a_centre_it_refined_before():
    """Four contacts (Qhull's polytope): the first refinement's angles, given back as known, stop
    a second refinement at the same facets from adding anything when whole centres are skipped
    (the stall that sent the bracket to its 32-edge last resort), while ``each`` adds the finer
    level, angle by angle, none within half the finest step of a known one."""
    from graspplan.quality.epsilon.inscribed import inscribed_polytope

    support, worst = _benchmark_grasp(11, 4, 0.6, 4)
    edges, levels = bracket_module.FOCUS_STAGES[0]
    focus = bracket_module._tangential_forces(support, worst.force)
    hull = inscribed_polytope(support.contacts, edges, focus=focus, levels=levels)[2]
    below = worst.value * (1 - WIDTH)
    nearest = bracket_module.QHULL_FACET_FOCUS[0]
    first = bracket_module._facet_angles(support, hull, below, edges, (nearest, 1), each=True)
    assert sum(len(angles) for angles in first) > 0
    assert sum(len(angles) for angles in bracket_module._facet_angles(support, hull, below, edges, (nearest, 1), known=first)) == 0
    finer = bracket_module._facet_angles(support, hull, below, edges, (nearest, 2), known=first, each=True)
    assert sum(len(angles) for angles in finer) > 0
    half_step = 0.5 * (np.pi / edges) / 4
    for old, new in zip(first, finer):
        for angle in new:
            assert np.all(np.abs(np.angle(np.exp(1j * (old - angle)))) >= half_step)


def test_a_four_contact_bracket_the_stalled_refinements_left_wide_meets_the_width(monkeypatch):
    """The grasp where the former Qhull refinements stalled (1.3e-3 wide after the 32-edge last
    resort, 0.44 s): the finer levels close it below WIDTH without the last resort, still a lower
    bound (the dense-sphere minimum above it). Qhull's path (the cover off)."""
    monkeypatch.setattr(sphere_cover, "COVER", False)
    support, worst = _benchmark_grasp(11, 4, 0.6, 4)
    interval = bracket(support, worst)
    assert interval.upper - interval.lower <= WIDTH * interval.upper
    assert interval.rounds <= 1 + bracket_module.QHULL_REFINEMENTS
    assert 0 < interval.lower <= _dense_sphere_minimum(support) * (1 + 1e-12)


def test_qhull_retries_with_a_searched_initial_simplex_where_its_defaults_fail(monkeypatch):
    """Seven contacts whose first focused polytope (63 points) makes Qhull's defaults fail with a
    topology error: the retry (``RETRY_OPTIONS``) builds the hull, its inradius below the exact
    epsilon, and the bracket stays within WIDTH from its first stage (it ran the 224-point last
    resort before: 1.5 s, 4.5e-3 wide). Qhull's path (the cover off)."""
    from scipy.spatial import ConvexHull, QhullError

    monkeypatch.setattr(sphere_cover, "COVER", False)
    from graspplan.quality.epsilon import inscribed

    support, worst = _benchmark_grasp(31, 7, 0.6, 8)
    points = bracket_module.first_stage_wrenches(support, worst)
    with pytest.raises(QhullError):
        ConvexHull(points)
    radius, hull = inscribed.inradius(points)
    assert hull is not None
    assert np.all(points @ hull.equations[:, :-1].T + hull.equations[:, -1] <= 1e-12)
    assert 0 < radius <= worst.value
    interval = bracket(support, worst)
    assert interval.upper - interval.lower <= WIDTH * interval.upper
    assert interval.points < 100


def test_the_greedy_cover_takes_the_candidate_lifting_the_most_remaining_tests_each_time():
    """One round of the support-point placement's cover (L2, three PCWF contacts): its chosen points
    are those of a greedy set cover that recounts, at every pick, how many of the still-short tests
    each candidate lifts to the target (the cover keeps the counts as the chosen candidates' tests
    leave instead: the same integers, so the same picks)."""
    support = SupportFunction(closed_grasp("pcwf", 3, 0), "l2")
    worst = wd.worst_direction(support)
    tests = bracket_module._initial_tests(support, worst)
    points = bracket_module._initial_points(support, worst)
    target = worst.value * (1.0 - bracket_module.COARSE_LEVELS[-1])
    covered = np.max(tests @ points.T, axis=1)
    placed, _ = bracket_module._cover(support, tests, target, points, bracket_module.GREEDY_BATCH)
    short = np.flatnonzero(covered < target)
    order = short[np.argsort(covered[short], kind="stable")]
    candidates = bracket_module._points(support, tests[order[: bracket_module.GREEDY_CANDIDATES]])
    remaining = tests[short] @ candidates.T >= target
    expected = []
    for _ in range(bracket_module.GREEDY_BATCH):
        counts = remaining.sum(axis=0)
        if counts.max() == 0:
            break
        best = int(np.argmax(counts))
        expected.append(candidates[best])
        remaining[remaining[:, best].copy()] = False
    assert len(expected) > 1
    np.testing.assert_array_equal(placed[len(points) : len(points) + len(expected)], np.array(expected))
