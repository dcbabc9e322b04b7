"""The sphere cover's certified lower end of the L1 radius (graspplan.quality.epsilon.cover_kernels,
sphere_cover.cover_bracket): its box programs against HiGHS, its lower ends against dense sampling
of the exact support function and against Qhull's inscribed polytopes, and its refusal of a level
above the radius."""

from __future__ import annotations

import numpy as np
import pytest
from epsilon_helpers import poor_minimum
from scipy.optimize import linprog

from graspplan.quality.epsilon import bracket as bracket_module
from graspplan.quality.epsilon import sphere_cover
from graspplan.quality.epsilon import cover_kernels
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon.bracket import WIDTH, bracket
from graspplan.quality.epsilon.support_function import SupportFunction
from test_bracket import _benchmark_grasp, _dense_sphere_minimum


def _highs(g, B, w):
    """``min_{|d_i| <= w_i} max_j g_j + B_j . d`` by scipy's HiGHS."""
    m = len(g)
    done = linprog(np.r_[np.zeros(5), 1.0], A_ub=np.c_[B, -np.ones(m)], b_ub=-g, bounds=[(-x, x) for x in w] + [(None, None)], method="highs")
    assert done.status == 0
    return done.fun


def test_the_box_program_reaches_highs_optimum_and_its_weights_certify_it(rng):
    """Random programs (6 to 80 pieces): the simplex ends optimal, its value is HiGHS's, and the
    bound its weights give in closed form (the certificate) is that value too."""
    for _ in range(200):
        m = int(rng.integers(6, 80))
        g, B, w = rng.normal(size=m), rng.normal(size=(m, 5)), rng.uniform(0.01, 1.0, 5)
        lam = np.zeros(m)
        status, value = cover_kernels._box_program(g, B, w, -np.inf, lam)
        assert status == 1
        optimum = _highs(g, B, w)
        assert value == pytest.approx(optimum, abs=1e-9)
        assert np.all(lam >= 0) and lam.sum() == pytest.approx(1.0, abs=1e-12)
        q = lam @ B
        assert lam @ g - np.abs(q) @ w == pytest.approx(optimum, abs=1e-9)
        # and it stops as soon as a vertex is below the level asked for (the box cannot be proved)
        status, value = cover_kernels._box_program(g, B, w, optimum + 1.0, np.zeros(m))
        assert status == 0 and value < optimum + 1.0


def test_the_points_below_need_on_the_whole_box_do_not_change_a_proving_program(rng):
    """``_reaching`` keeps the pieces that reach ``need`` on the box. Where the whole program's
    optimum (HiGHS) is at least ``need``, the program over the kept pieces has that optimum too;
    where it is below, the kept pieces' program does not prove the box either. Most pieces are
    dropped in these programs, so the test is not an empty one."""
    dropped = proving = 0
    for _ in range(200):
        m = int(rng.integers(6, 120))
        g, B, w = rng.normal(size=m), rng.normal(size=(m, 5)), rng.uniform(0.01, 0.3, 5)
        optimum = _highs(g, B, w)
        need = optimum + rng.uniform(-0.5, 0.2)
        spread = np.abs(B) @ w
        gk, Bk, index = np.zeros(m), np.zeros((m, 5)), np.zeros(m, dtype=np.int64)
        kept = cover_kernels._reaching(g, B, spread, m, need, gk, Bk, index)
        assert list(index[:kept]) == list(np.flatnonzero(g + spread >= need))
        dropped += m - kept
        if kept == 0:
            assert optimum < need
            continue
        np.testing.assert_array_equal(gk[:kept], g[index[:kept]])
        np.testing.assert_array_equal(Bk[:kept], B[index[:kept]])
        lam = np.zeros(kept)
        status, value = cover_kernels._box_program(gk[:kept], Bk[:kept], w, need, lam)
        if optimum >= need:
            proving += 1
            assert status == 1 and value == pytest.approx(optimum, abs=1e-9)
            q = lam @ Bk[:kept]
            assert lam @ gk[:kept] - np.abs(q) @ w == pytest.approx(optimum, abs=1e-9)
        else:
            assert status == 0 or value < need
    assert proving > 50 and dropped > 200 * 20


def test_the_tangent_gap_is_the_largest_gap_on_the_box_and_below_the_quadratic_bound(rng):
    """``_tangent_gap`` (the most ``|x| - u_c . x`` can be on a box of a face of the cube) against
    dense sampling of the box (nothing above it, and a vertex attains it), and against the
    quadratic bound ``|w|^2 / (2 min |x|)`` it replaced (never above)."""
    for _ in range(100):
        axis, sign = int(rng.integers(6)), float(rng.choice([-1.0, 1.0]))
        w = rng.uniform(1e-3, 1.0, 5) * rng.choice([1e-3, 1e-1, 1.0])
        centre = rng.uniform(-1.0, 1.0, 5) * (1.0 - w)
        x = np.insert(centre, axis, sign)
        uc = x / np.linalg.norm(x)
        gap = cover_kernels._tangent_gap(x, axis, w, uc)
        samples = centre + rng.uniform(-1.0, 1.0, (4000, 5)) * w
        corners = centre + np.array(np.meshgrid(*[[-1.0, 1.0]] * 5)).reshape(5, -1).T * w
        for inside, attained in ((samples, False), (corners, True)):
            points = np.insert(inside, axis, sign, axis=1)
            gaps = np.linalg.norm(points, axis=1) - points @ uc
            assert gaps.max() <= gap * (1 + 1e-12) + 1e-15
            if attained:
                assert gaps.max() == pytest.approx(gap, rel=1e-12, abs=1e-15)
        least = np.sqrt(1.0 + np.sum(np.maximum(np.abs(centre) - w, 0.0) ** 2))
        assert gap <= np.sum(w * w) / (2.0 * least) * (1 + 1e-12)


def test_the_box_program_on_a_degenerate_polytope_program():
    """The programs of real boxes are degenerate (many polygon points through one vertex): the
    optimum and its certificate still agree with HiGHS on boxes around the worst direction."""
    support, worst = _benchmark_grasp(11, 4, 0.6, 4)
    P = bracket_module.first_stage_wrenches(support, worst)
    L = worst.value * (1 - 0.9 * WIDTH)
    d = worst.direction
    axis = int(np.argmax(np.abs(d)))
    x_c = d / abs(d[axis])  # the worst direction on its cube face
    for width in (0.5, 0.1, 0.01, 1e-3):
        for shift in (0.0, 0.3 * width):
            x = x_c.copy()
            x[[i for i in range(6) if i != axis]] += shift
            u = x / np.linalg.norm(x)
            Q = P - L * u
            g, B = Q @ x, np.delete(Q, axis, axis=1)
            w = np.full(5, width)
            lam = np.zeros(len(P))
            status, _ = cover_kernels._box_program(g, B, w, -np.inf, lam)
            assert status == 1
            assert lam @ g - np.abs(lam @ B) @ w == pytest.approx(_highs(g, B, w), abs=1e-10)


@pytest.mark.parametrize("count", [4, 5, 7])
@pytest.mark.parametrize("index", [1, 2, 3])
def test_the_cover_bracket_is_a_lower_bound_within_the_width(count, index, monkeypatch):
    """Four to seven contacts (the benchmark's grasps): the cover proves its level, within WIDTH of
    the upper end; the exact h is above it at 20,000 random directions and at the dense-sphere
    minimum; and Qhull's path (the cover off) brackets the same radius (the two intervals meet)."""
    support, worst = _benchmark_grasp(7, count, 0.6, index)
    interval = bracket(support, worst)
    assert interval.upper - interval.lower <= WIDTH * interval.upper
    assert interval.lower == pytest.approx(interval.upper * (1 - sphere_cover.COVER_SHARE * WIDTH), rel=1e-14)
    directions = np.random.default_rng(count * 10 + index).normal(size=(20000, 6))
    assert support.values(directions / np.linalg.norm(directions, axis=1)[:, None]).min() >= interval.lower
    assert 0 < interval.lower <= _dense_sphere_minimum(support) * (1 + 1e-12)
    assert interval.method == "cover"
    monkeypatch.setattr(sphere_cover, "COVER", False)
    qhull = bracket(support, worst)
    assert qhull.lower <= interval.upper and interval.lower <= qhull.upper
    assert qhull.method == "inradius"


def test_the_cover_refuses_a_level_above_the_radius():
    """Asked to prove a level above the worst value, the cover refuses: it ends at a direction
    where the exact h is below the level (LOWER), or at a box it cannot prove on the edge of that
    region (STALLED), from which the local search goes below the level; at the bracket's own
    level it proves it."""
    support, worst = _benchmark_grasp(7, 5, 0.6, 2)
    initial = bracket_module.first_stage_wrenches(support, worst)

    def certify(level):
        return sphere_cover.certify(support, initial, level)

    level = worst.value * (1 + 1e-4)
    status, boxes, programs, count, direction = certify(level)
    assert status in (cover_kernels.LOWER, cover_kernels.STALLED)
    assert wd.refine(support, direction)[0] < level
    status, boxes, programs, count, _ = certify(worst.value * (1 - 0.9 * WIDTH))
    assert status == cover_kernels.CERTIFIED
    assert 12 <= boxes and programs <= boxes and len(initial) <= count <= len(initial) + 400


def test_the_cover_finds_a_basin_the_search_missed(rng):
    """Handed a local minimum 2 % above the global one, the cover meets directions below its level
    and searches from them: the bracket ends at the global value, still a lower bound."""
    support, best = _benchmark_grasp(7, 4, 0.6, 1)
    poor = poor_minimum(support, best, rng, seeds=400)
    interval = bracket(support, poor)
    assert interval.upper == pytest.approx(best.value, rel=1e-9)
    assert interval.rounds > 1
    assert 0 < interval.lower <= _dense_sphere_minimum(support) * (1 + 1e-12)


def test_a_cover_that_gives_up_leaves_the_bracket_to_qhull(monkeypatch):
    """With a box budget too small to prove anything, the bracket comes from Qhull's polytopes as
    before (the same interval as with the cover off)."""
    support, worst = _benchmark_grasp(7, 4, 0.6, 2)
    monkeypatch.setattr(sphere_cover, "COVER_BOXES", 12)
    calls = []
    cover = sphere_cover.cover_bracket
    monkeypatch.setattr(sphere_cover, "cover_bracket", lambda *args: calls.append(1) or cover(*args))
    small = bracket(support, worst)
    assert calls == [1]  # tried once: where it gave up, it would again
    assert small.method == "inradius"
    monkeypatch.setattr(sphere_cover, "COVER", False)
    qhull = bracket(support, worst)
    assert (small.lower, small.upper, small.points) == (qhull.lower, qhull.upper, qhull.points)


@pytest.mark.parametrize("count,seed", [(2, 0), (3, 1), (4, 2)])
def test_soft_fingers_l1_bracket_on_the_cover(count, seed, monkeypatch):
    """Soft fingers' L1 (elliptic slices: the same exact support points ``a_i + M_i^T u``): the
    cover proves its level, below the exact h at random directions and the dense-sphere minimum,
    and meets the placed-support-point bracket (the cover off) on the same grasp."""
    from epsilon_helpers import closed_grasp

    support = SupportFunction(closed_grasp("sfce", count, seed), "l1")
    worst = wd.worst_direction(support)
    interval = bracket(support, worst)
    assert interval.upper - interval.lower <= WIDTH * interval.upper
    assert interval.lower == pytest.approx(interval.upper * (1 - sphere_cover.COVER_SHARE * WIDTH), rel=1e-14)
    directions = np.random.default_rng(seed).normal(size=(20000, 6))
    assert support.values(directions / np.linalg.norm(directions, axis=1)[:, None]).min() >= interval.lower
    assert 0 < interval.lower <= _dense_sphere_minimum(support) * (1 + 1e-12)
    monkeypatch.setattr(sphere_cover, "COVER", False)
    placed = bracket(support, worst)
    assert placed.lower <= interval.upper and interval.lower <= placed.upper


def test_an_evaluation_names_the_cover_as_its_bounds_method():
    """The epsilon's details say how the bracket was found: the cover's method for four contacts,
    the inradius for three (the enumerated hulls)."""
    from epsilon_helpers import closed_grasp

    from graspplan.quality.epsilon.functions import BOUNDS_METHOD, COVER_BOUNDS_METHOD, EpsilonL1

    four = EpsilonL1(bounds=True).evaluate(closed_grasp("pcwf", 4), gradient=False)
    three = EpsilonL1(bounds=True).evaluate(closed_grasp("pcwf", 3), gradient=False)
    assert four.details["bounds_method"] == COVER_BOUNDS_METHOD
    assert three.details["bounds_method"] == BOUNDS_METHOD
    lower, upper = four.details["bounds"]
    assert lower == pytest.approx(upper * (1 - sphere_cover.COVER_SHARE * WIDTH), rel=1e-14)


def test_a_four_finger_job_reports_cover_brackets_that_verify_rechecks(tmp_path):
    """A g2 job with four PCWF contacts, from the command line: its grasps' brackets are the
    cover's (0.9e-3 wide, the reported value at the upper end of epsilon_l1's), and `verify`
    re-checks every certificate and bracket of the file."""
    import json

    import yaml
    from typer.testing import CliRunner

    from graspplan.cli.main import app

    job = tmp_path / "four.yaml"
    job.write_text(yaml.safe_dump({
        "name": "four-fingers", "object": {"ellipsoid": {"radii": [1.0, 1.5, 2.0]}},
        "contacts": {"count": 4, "model": "pcwf", "mu": 0.6}, "quality": "max_normal_force",
        "search": {"starts": 2, "seed": 3, "max_iterations": 30}, "output": {"keep": 2},
    }))  # fmt: skip
    out = tmp_path / "four.json"
    result = CliRunner().invoke(app, ["optimize", str(job), "-o", str(out)])
    assert result.exit_code == 0, result.output
    grasps = json.loads(out.read_text())["grasps"]
    assert grasps
    for grasp in grasps:
        lower, upper = grasp["bounds"]["epsilon_l1"]
        assert upper == grasp["metrics"]["epsilon_l1"]
        assert (upper - lower) / upper == pytest.approx(sphere_cover.COVER_SHARE * WIDTH, rel=1e-6)
    verified = CliRunner().invoke(app, ["verify", str(out)])
    assert verified.exit_code == 0, verified.output
