"""The compiled worst-direction path (graspplan.quality.epsilon.kernels, on the conic solver of
graspplan.solvers.conic_kernels) against the reference path (numpy and Clarabel in
worst_direction.py): the conic solver, the Newton polish, the whole search, its fallbacks, and
the cone algebra it is built on."""

from __future__ import annotations

import numpy as np
import pytest
from epsilon_helpers import closed_grasp, poor_minimum

from graspplan import cones
from graspplan.quality.epsilon import kernels as compiled
from graspplan.solvers import conic_kernels
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon.support_function import SupportFunction

MODELS = [("pcwf", 3), ("pcwf", 5), ("sfce", 3), ("fpc", 7)]


def _inside(rng, kinds, sizes):
    v = []
    for kind, size in zip(kinds, sizes):
        block = rng.normal(size=size)
        if kind == conic_kernels.NONNEG:
            block = np.abs(block) + 0.1
        else:
            block[0] = np.linalg.norm(block[1:]) + rng.uniform(0.05, 1.0)
        v.append(block)
    return np.concatenate(v)


def _matrix(apply, rows):
    out = np.zeros((rows, rows))
    for j in range(rows):
        column = np.zeros(rows)
        apply(np.eye(rows)[j].copy(), column)
        out[:, j] = column
    return out


def test_nesterov_todd_scaling_and_jordan_algebra(rng):
    kinds = np.array([conic_kernels.SOC, conic_kernels.NONNEG, conic_kernels.SOC])
    sizes = np.array([3, 2, 4])
    rows = int(sizes.sum())
    for _ in range(5):
        s, z = _inside(rng, kinds, sizes), _inside(rng, kinds, sizes)
        square, lam, w, eta = np.zeros((rows, rows)), np.zeros(rows), np.zeros(rows), np.ones(3)
        conic_kernels._scaling(s, z, kinds, sizes, square, lam, w, eta)
        W = _matrix(lambda v, out: conic_kernels._apply_w(v, kinds, sizes, w, eta, s, z, out, False), rows)
        W_inverse = _matrix(lambda v, out: conic_kernels._apply_w(v, kinds, sizes, w, eta, s, z, out, True), rows)
        np.testing.assert_allclose(W @ W_inverse, np.eye(rows), atol=1e-12)
        np.testing.assert_allclose(W @ z, lam, atol=1e-12)  # lambda = W z = W^-1 s
        np.testing.assert_allclose(W_inverse @ s, lam, atol=1e-12)
        np.testing.assert_allclose(W_inverse @ W_inverse, square, atol=1e-12)
        np.testing.assert_allclose(W, W.T, atol=1e-12)
        r, quotient, back = rng.normal(size=rows), np.zeros(rows), np.zeros(rows)
        conic_kernels._jordan_divide(lam, r, kinds, sizes, quotient)
        conic_kernels._jordan_product(lam, quotient, kinds, sizes, back)
        np.testing.assert_allclose(back, r, atol=1e-12)


def test_max_step_reaches_the_cone_boundary(rng):
    kinds = np.array([conic_kernels.SOC, conic_kernels.NONNEG, conic_kernels.SOC])
    sizes = np.array([3, 2, 4])
    for _ in range(20):
        v = _inside(rng, kinds, sizes)
        dv = rng.normal(size=len(v)) * 3
        alpha = conic_kernels._max_step(v, dv, kinds, sizes)
        if np.isfinite(alpha):
            assert conic_kernels._interior(v + (1 - 1e-9) * alpha * dv, kinds, sizes)
            assert not conic_kernels._interior(v + (1 + 1e-9) * alpha * dv, kinds, sizes)
        else:
            assert conic_kernels._interior(v + 1e6 * dv, kinds, sizes)


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("budget", ["l1", "linf"])
def test_conic_solver_matches_clarabel_on_tangent_plane_programs(model, count, budget, rng):
    support = SupportFunction(closed_grasp(model, count), budget)
    data = wd.plane_data(support)
    for _ in range(4):
        d = rng.normal(size=6)
        d /= np.linalg.norm(d)
        A = data.A.copy()
        A[0, :6] = d
        start = np.zeros(A.shape[1])
        compiled.plane_start(support.a, support.M, d, A.shape[1] - 6, start)
        status, x, z, iterations = conic_kernels.conic_solve(data.q, A, data.b, data.kinds, data.sizes, start, wd.COMPILED_GAP)
        assert status == conic_kernels.SOLVED and iterations < conic_kernels.MAX_IPM
        # the same optimum as Clarabel: the value of the normalised step over d . y
        direction, _ = wd.tangent_plane_step(support, d)
        reference = support.values(direction[None])[0] / (d @ direction)
        assert data.q @ x == pytest.approx(reference, rel=1e-6, abs=1e-9)
        # primal feasible, dual feasible (q + A^T z = 0, z in the dual cones), small gap
        s = data.b - A @ x
        assert abs(s[0]) < 1e-9
        assert conic_kernels._interior(s[1:] + 1e-12, data.kinds[1:], data.sizes[1:])
        assert np.abs(data.q + A.T @ z).max() < 1e-7
        assert conic_kernels._interior(z[1:] + 1e-12, data.kinds[1:], data.sizes[1:])
        assert s[1:] @ z[1:] <= wd.COMPILED_GAP * abs(data.q @ x) + conic_kernels.ABSOLUTE_GAP


@pytest.mark.parametrize("model,count", MODELS)
def test_polish_reaches_the_local_minimum_exactly(model, count, rng):
    """From the same seed, compiled refinement + Newton polish and the Clarabel reference reach
    the same local minimum (the polish more exactly: the reference stops on a small decrease);
    the polished force is an exact maximiser in FC ∩ U and no tangent-plane step improves on it."""
    contacts = closed_grasp(model, count)
    support = SupportFunction(contacts, "l1")
    for _ in range(3):
        seed = rng.normal(size=6)
        value, direction, force, _ = wd.refine(support, seed)
        reference = wd.refine_reference(support, seed)
        if abs(direction @ reference[1]) < 0.999:
            continue  # the two paths took different basins from this seed
        assert value <= reference[0] * (1 + 1e-10)
        assert value == pytest.approx(reference[0], rel=1e-5)
        step, _ = wd.tangent_plane_step(support, direction)  # Clarabel: a local minimum
        assert support.values(step[None])[0] >= value * (1 - 1e-9)
        assert np.linalg.norm(support.G @ force - value * direction) < 1e-10
        assert cones.components(contacts, force)[0].sum() == pytest.approx(1.0, abs=1e-10)
        assert np.all(cones.cone_value(contacts, force) >= -1e-10)
        # and the value is h in closed form at the unit direction
        assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-14)
        assert value == pytest.approx(support.values(direction[None])[0], rel=1e-14)


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("budget", ["l1", "linf"])
def test_compiled_search_agrees_with_the_reference_search(model, count, budget, monkeypatch):
    contacts = closed_grasp(model, count)
    compiled_worst = wd.worst_direction(SupportFunction(contacts, budget))
    monkeypatch.setattr(wd, "COMPILED", False)
    reference = wd.worst_direction(SupportFunction(contacts, budget))
    # the same minimum, or a lower one (both values are h at a unit direction: upper bounds)
    assert compiled_worst.value <= reference.value * (1 + 1e-8)
    assert compiled_worst.value == pytest.approx(reference.value, rel=1e-6)
    assert compiled_worst.stationarity <= max(1e-8, 2 * reference.stationarity)


@pytest.mark.parametrize("budget, compiled, stationarity", [("l1", "_refine_compiled", 1e-8), ("l2", "_refine_l2", 1e-6)])
def test_failed_compiled_solves_fall_back_to_the_reference_path(budget, compiled, stationarity, monkeypatch):
    contacts = closed_grasp("pcwf", 4)
    expected = wd.worst_direction(SupportFunction(contacts, budget))
    calls = []

    def failing(support, d0, max_steps):
        calls.append(max_steps)
        return None

    monkeypatch.setattr(wd, compiled, failing)
    fallback = wd.worst_direction(SupportFunction(contacts, budget))
    assert calls  # the compiled path was asked first
    assert fallback.value == pytest.approx(expected.value, rel=1e-7)
    assert fallback.stationarity < stationarity


def test_failed_polish_falls_back_to_reference_steps(monkeypatch):
    contacts = closed_grasp("pcwf", 3)
    support = SupportFunction(contacts, "l1")
    polished = wd.worst_direction(support)
    monkeypatch.setattr(wd, "_newton_polish", lambda *args: None)
    fallback = wd.worst_direction(SupportFunction(contacts, "l1"))
    assert fallback.value == pytest.approx(polished.value, rel=1e-8)
    assert fallback.stationarity < 1e-8


@pytest.mark.parametrize("model,count", [("pcwf", 3), ("pcwf", 6), ("fpc", 7)])
def test_compiled_l2_values_match_the_numpy_projection(model, count, rng):
    from graspplan.cones import project

    contacts = closed_grasp(model, count)
    support = SupportFunction(contacts, "l2")
    assert support._l2_codes is not None  # the compiled values apply
    D = rng.normal(size=(300, 6))
    expected = np.linalg.norm(project(contacts, D @ support.G), axis=1)
    np.testing.assert_allclose(support.values(D), expected, rtol=1e-13, atol=1e-15)
    # SFCE contacts keep the numpy projection
    assert SupportFunction(closed_grasp("sfce", 3), "l2")._l2_codes is None


@pytest.mark.parametrize("model,count", [("pcwf", 3), ("sfce", 3)])
def test_apex_directions_make_a_whole_friction_disk_supporting(model, count):
    support = SupportFunction(closed_grasp(model, count), "l1")
    directions = wd.apex_directions(support)
    per_contact = wd.APEX_SEEDS
    assert directions.shape == (2 * count * per_contact, 6)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
    for i in range(count):
        rows = len(support.B[i])
        for block in (directions[i * per_contact : (i + 1) * per_contact], directions[(count + i) * per_contact : (count + i + 1) * per_contact]):
            assert np.abs(block @ support.M[i, :rows].T).max() < 1e-12  # M_i d = 0
            assert np.abs(block @ support.M[(i + 1) % count, : len(support.B[(i + 1) % count])].T).max() > 1e-3


def test_bracket_search_from_facets_recovers_a_missed_minimum(rng):
    """Handed a poor local minimum, the L1 bracket's search from the inner polytope's nearest
    facets finds the global one (the full search's value) and keeps the bracket certified."""
    from graspplan.quality.epsilon.bracket import bracket

    support = SupportFunction(closed_grasp("pcwf", 4), "l1")
    best = wd.worst_direction(support)
    poor = poor_minimum(support, best, rng)
    interval = bracket(support, poor)
    assert interval.upper == pytest.approx(best.value, rel=1e-9)
    assert interval.lower <= interval.upper
    assert interval.worst.value == interval.upper


def _example2_start_support():
    """The support function of the paper's Example 2 start (three PCWF contacts, mu 1.5, on the
    ellipsoid 1 x 1 x 3), built from its job file."""
    from pathlib import Path

    from graspplan.problem import build_problem, initial_sample
    from graspplan.spec import load_job

    job = load_job(Path(__file__).resolve().parents[1] / "configs" / "example2_max_normal_force.yaml")
    problem = build_problem(job)
    return SupportFunction(problem.contacts(initial_sample(job, problem.surface)), "l1")


def _cone_violation(v, kinds, sizes):
    """How far v lies outside the cone product past its equations (0 inside or on it)."""
    worst, row = 0.0, 0
    for kind, size in zip(kinds, sizes):
        block = v[row : row + size]
        if kind == conic_kernels.NONNEG:
            worst = max(worst, -block.min())
        elif kind == conic_kernels.SOC:
            worst = max(worst, np.linalg.norm(block[1:]) - block[0])
        row += size
    return worst


def _tangent_plane_program(support, d):
    data = wd.plane_data(support)
    A = data.A.copy()
    A[0, :6] = d
    start = np.zeros(A.shape[1])
    compiled.plane_start(support.a, support.M, d, A.shape[1] - 6, start)
    return data, A, start


def test_stalled_tangent_plane_solves_return_their_almost_solved_iterate(monkeypatch):
    """At the paper's Example 2 start some seeds' tangent-plane programs stall: the normal
    equations' accuracy runs out with the strict residuals not met, and the steps shrink to
    nothing. Such a solve returns its best iterate within ALMOST_FEASIBILITY (ALMOST_SOLVED),
    which is Clarabel's optimum to the gap tolerance; before, it ran to MAX_IPM and the search
    fell back to the reference path from its seed. The whole search now stays compiled."""
    support = _example2_start_support()
    almost, failed = [], 0
    seeds = wd.seed_directions(support)
    for d in seeds:
        data, A, start = _tangent_plane_program(support, d)
        status, x, z, iterations = conic_kernels.conic_solve(data.q, A, data.b, data.kinds, data.sizes, start, wd.COMPILED_GAP)
        failed += status not in (conic_kernels.SOLVED, conic_kernels.ALMOST_SOLVED)
        if status == conic_kernels.ALMOST_SOLVED:
            almost.append(d)
            direction, _ = wd.tangent_plane_step(support, d)
            reference = support.values(direction[None])[0] / (d @ direction)
            assert data.q @ x == pytest.approx(reference, rel=1e-5, abs=1e-9)
            s = data.b - A @ x
            assert abs(s[0]) < 1e-9 and _cone_violation(s, data.kinds, data.sizes) < 1e-9
            assert _cone_violation(z, data.kinds, data.sizes) < 1e-9
            assert np.abs(data.q + A.T @ z).max() <= conic_kernels.ALMOST_FEASIBILITY * (1 + np.linalg.norm(data.q))
            assert s[1:] @ z[1:] <= wd.COMPILED_GAP * abs(data.q @ x) + conic_kernels.ABSOLUTE_GAP
    assert almost, "no seed's program stalled: the test no longer reaches ALMOST_SOLVED"
    # (a few seeds far from the minimum, h(d) ~ 1 against r ~ 6e-4, still end at MAX_IPM without
    # an iterate within the gap tolerance: 10 of 440 when this was written; the search refines
    # only the best screened seeds)
    assert failed < 0.05 * len(seeds)
    # without the almost-solved iterate (the solver's Python code, the constant patched) the
    # first stalled solve ends as it did before
    monkeypatch.setattr(conic_kernels, "ALMOST_FEASIBILITY", 0.0)
    data, A, start = _tangent_plane_program(support, almost[0])
    status = conic_kernels.conic_solve.py_func(data.q, A, data.b, data.kinds, data.sizes, start, wd.COMPILED_GAP)[0]
    assert status in (conic_kernels.MAX_ITERATIONS, conic_kernels.NUMERICAL)
    monkeypatch.undo()
    calls = []
    reference_refine = wd.refine_reference
    monkeypatch.setattr(wd, "refine_reference", lambda *args, **kwargs: calls.append(1) or reference_refine(*args, **kwargs))
    found = wd.worst_direction(support)
    assert calls == []
    monkeypatch.setattr(wd, "COMPILED", False)
    assert found.value == pytest.approx(wd.worst_direction(_example2_start_support()).value, rel=1e-9)


#: a grasp of Example 2's 12-start flows (three PCWF contacts, mu 1.5, torque scale 1) and a
#: direction where the compiled tangent-plane steps stopped (a step's decrease below 1e-10 of h)
#: 3.3e-5 of h above the minimum of a flat valley, 0.06 rad away, with the last step's multipliers
FLAT_VALLEY = {
    "points": [[-0.9861137212779871, -0.105032515666081, 0.3859159160247352], [0.4258982225138223, -0.894807678647557, 0.4017079793039128],
               [0.48581696078489595, 0.8740601411983092, -0.002598391630155455]],
    "normals": [[-0.9934472174273633, -0.10581361781746194, 0.04319843133968158], [0.4293332583406951, -0.9020246527315834, 0.044994212372575844],
                [0.48581712276328665, 0.8740604326225831, -0.00028871027738852764]],
    "direction": [0.33981786989223906, 0.5614069582430654, 0.21967748395788275, 0.6325505339161658, -0.3477634011451924, 0.005318312364461079],
    "lam": [0.2820447505745052, 0.29230296083151963, 0.425652280565785],
}  # fmt: skip


def test_polish_reaches_the_minimum_of_a_flat_valley():
    """The Newton polish may move the direction up to POLISH_RADIUS (0.1 rad): in a flat valley
    the tangent-plane steps (compiled, and Clarabel's) crawl and stop short, and the polish,
    which went 0.06 rad here, is what reaches the minimum; a polish capped at 1e-3 rad failed
    and sent the search to the reference path, which stopped above it."""
    from graspplan.contacts import ContactSet

    contacts = ContactSet.uniform(np.array(FLAT_VALLEY["points"]), np.array(FLAT_VALLEY["normals"]), "pcwf", mu=1.5, torque_scale=1.0)
    support = SupportFunction(contacts, "l1")
    start = np.array(FLAT_VALLEY["direction"])
    value = support.values(start[None])[0]
    code, direction, h, lam, u = compiled.polish(support.a, support.M, wd.kernel_data(support).rows, start, np.array(FLAT_VALLEY["lam"]))
    assert code == 1
    assert 1e-3 < np.linalg.norm(direction - start) <= compiled.POLISH_RADIUS
    assert h < value * (1 - 1e-5)
    assert h == pytest.approx(support.values(direction[None])[0], rel=1e-14)
    # a local minimum: Clarabel's steps from it do not go lower; from the stalled start they end above it
    assert wd.refine_reference(support, direction)[0] >= h * (1 - 1e-9)
    assert wd.refine_reference(support, start)[0] >= h * (1 - 1e-9)
    # and the search that meets this start polishes it there, without reference steps
    polished = wd._polished(support, value, start, np.zeros(contacts.offsets[-1]), 0)
    assert polished[0] <= h * (1 + 1e-12)
