"""Least clamping forces for machining wrenches, and the frictionless closure margin."""

from __future__ import annotations

import numpy as np
import pytest
from fixture_helpers import A, B, C, block_321
from scipy.optimize import linprog

from graspplan import quality as registry
from graspplan.contacts import ContactSet, grasp_map
from graspplan.fixture.forces import frictionless_margin, least_clamping_force, scaled_wrench

BOTTOM = [(-30.0, -15.0), (30.0, -15.0), (0.0, 15.0)]
SIDE = [(-25.0, 0.0), (25.0, 0.0)]
END = [(0.0, 0.0)]
CENTROID = (0.0, -5.0)
CLAMPS = [((0.0, -5.0, C), (0, 0, 1)), ((0.0, B, 0.0), (0, 1, 0)), ((A, 0.0, 0.0), (1, 0, 0))]
L = 50.0


def _fixture():
    contacts = block_321(BOTTOM, SIDE, END, CLAMPS, torque_scale=L)
    clamps = np.array([False] * 6 + [True] * 3)
    return contacts, clamps


def _wrench(force, point):
    return scaled_wrench(force, np.cross(point, force), L)


def test_a_lifting_force_above_the_top_clamp_needs_exactly_that_clamp_force():
    contacts, clamps = _fixture()
    solved = least_clamping_force(contacts, clamps, _wrench([0.0, 0.0, 300.0], [*CENTROID, C]))
    assert solved.holds and solved.total == pytest.approx(300.0, rel=1e-6)
    assert solved.residual < 1e-6
    assert np.all(solved.normal_forces >= -1e-6)


def test_a_force_onto_the_locators_needs_no_clamping():
    contacts, clamps = _fixture()
    solved = least_clamping_force(contacts, clamps, _wrench([0.0, 0.0, -300.0], [*CENTROID, C]))
    assert solved.holds and solved.total == pytest.approx(0.0, abs=1e-5)


def test_clamping_force_matches_an_independent_linear_program():
    contacts, clamps = _fixture()
    G = grasp_map(contacts)
    rng = np.random.default_rng(2)
    for _ in range(5):
        force = rng.normal(size=3) * 200
        wrench = _wrench(force, rng.uniform([-A, -B, -C], [A, B, C]))
        solved = least_clamping_force(contacts, clamps, wrench)
        reference = linprog(clamps.astype(float), A_eq=G, b_eq=-wrench, bounds=[(0, None)] * 9, method="highs")
        assert reference.status == 0 and solved.holds
        assert solved.total == pytest.approx(reference.fun, rel=1e-6, abs=1e-5)


def test_locators_alone_cannot_hold_a_lifting_force():
    locators = block_321(BOTTOM, SIDE, END, torque_scale=L)
    solved = least_clamping_force(locators, np.zeros(6, dtype=bool), _wrench([0.0, 0.0, 10.0], [0.0, 0.0, 0.0]))
    assert not solved.holds and solved.total == np.inf and solved.status == "infeasible"


def test_friction_at_a_clamp_resists_a_sideways_force():
    # the top clamp with friction holds a force along +y (off the back locators) that no
    # frictionless contact of this fixture resists
    frictionless = block_321(BOTTOM, SIDE, END, CLAMPS[:1], torque_scale=L)
    models = ("fpc",) * 6 + ("pcwf",)
    contacts = ContactSet(frictionless.points, frictionless.normals, models, [0.0] * 6 + [0.5], 0.0, L)
    clamps = np.array([False] * 6 + [True])
    wrench = _wrench([0.0, 40.0, 0.0], [*CENTROID, C])
    assert not least_clamping_force(frictionless, clamps, wrench).holds
    solved = least_clamping_force(contacts, clamps, wrench)
    assert solved.holds
    # the friction force must reach 40 N: normal force at least 40 / mu
    assert solved.total >= 40.0 / 0.5 - 1e-4
    tangential = solved.forces[6] - solved.normal_forces[6] * contacts.inward[6]
    assert np.linalg.norm(tangential) <= 0.5 * solved.normal_forces[6] + 1e-6


def _margin_by_linprog(contacts):
    G = grasp_map(contacts)
    k = G.shape[1]
    A_eq = np.vstack([np.hstack([G, np.zeros((6, 1))]), np.r_[np.ones(k), 0.0][None]])
    b_eq = np.r_[np.zeros(6), 1.0]
    A_ub = np.hstack([-np.eye(k), np.ones((k, 1))])
    result = linprog(np.r_[np.zeros(k), -1.0], A_ub=A_ub, b_ub=np.zeros(k), A_eq=A_eq, b_eq=b_eq,
                     bounds=[(None, None)] * (k + 1), method="highs")
    return -np.inf if result.status == 2 else result.x[-1]


def test_frictionless_margin_matches_an_independent_linear_program():
    contacts, _ = _fixture()
    assert frictionless_margin(contacts) == pytest.approx(_margin_by_linprog(contacts), abs=1e-8)
    assert frictionless_margin(contacts) > 0
    six = block_321(BOTTOM, SIDE, END, torque_scale=L)
    assert frictionless_margin(six) == -np.inf == _margin_by_linprog(six)
    seven = block_321(BOTTOM, SIDE, END, CLAMPS[:1], torque_scale=L)
    assert frictionless_margin(seven) == pytest.approx(_margin_by_linprog(seven), abs=1e-8)


@pytest.mark.skipif("fc_margin" not in registry.names(), reason="fc_margin lands with the certificates")
def test_frictionless_margin_is_the_registered_fc_margin_for_frictionless_contacts():
    contacts, _ = _fixture()
    value = registry.get("fc_margin").evaluate(contacts, gradient=False).value
    assert value == pytest.approx(frictionless_margin(contacts), rel=1e-6, abs=1e-8)


def test_the_form_closure_margin_gradient_matches_finite_differences():
    from conftest import central_difference, normal_difference, tangential

    from graspplan.fixture.closure import FormClosureMargin

    contacts, _ = _fixture()
    rng = np.random.default_rng(8)
    points = contacts.points + rng.normal(size=contacts.points.shape)
    normals = contacts.normals + 0.05 * rng.normal(size=contacts.normals.shape)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    function = FormClosureMargin()

    def value(p, n):
        return function.evaluate(ContactSet.uniform(p, n, "fpc", torque_scale=L), gradient=False).value

    evaluation = function.evaluate(ContactSet.uniform(points, normals, "fpc", torque_scale=L))
    # the smooth margin lies within tau log k below the LP margin
    exact = _margin_by_linprog(ContactSet.uniform(points, normals, "fpc", torque_scale=L))
    assert exact - function.tau * np.log(9) - 1e-9 <= evaluation.value <= exact + 1e-9
    scale = np.abs(evaluation.grad_points).max()
    assert np.allclose(evaluation.grad_points, central_difference(lambda p: value(p, normals), points, 1e-5), atol=1e-5 * scale + 1e-9)
    fd = normal_difference(lambda n: value(points, n), normals, 1e-6)
    assert np.allclose(tangential(evaluation.grad_normals, normals), fd, atol=1e-5 * np.abs(fd).max())


def test_the_smooth_margin_is_within_tau_log_k_of_the_lp_margin_on_random_layouts():
    """Random frictionless layouts of 7-12 contacts, most of them not in form closure: the smooth
    margin must lie in [t* - tau log k, t*] of the LP margin (HiGHS). Newton's method from the
    least-squares point used to stall where one force dominates (178 of 300 such layouts were off,
    -0.357 where t* = 0.0156 on a fixture_block iterate)."""
    from graspplan.fixture.closure import FormClosureMargin

    function = FormClosureMargin()
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(60):
        k = int(rng.integers(7, 13))
        normals = rng.normal(size=(k, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        points = -normals * rng.uniform(0.5, 1.5, size=(k, 1)) + rng.normal(scale=0.3, size=(k, 3))
        contacts = ContactSet.uniform(points, normals, "fpc", torque_scale=1.0)
        exact = _margin_by_linprog(contacts)
        value = function.evaluate(contacts, gradient=False).value
        assert exact - function.tau * np.log(k) - 1e-9 <= value <= exact + 1e-9, (k, exact, value)
        checked += 1
    assert checked == 60


def test_the_highs_fallback_gives_the_same_margin_and_multiplier():
    from graspplan.fixture import forces

    contacts, _ = _fixture()
    rng = np.random.default_rng(8)  # a generic layout: unique optimum and multiplier
    normals = contacts.normals + 0.05 * rng.normal(size=contacts.normals.shape)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    contacts = ContactSet.uniform(contacts.points + rng.normal(size=contacts.points.shape), normals, "fpc", torque_scale=L)
    margin, c, multiplier = forces.margin_solution(contacts)
    G = grasp_map(contacts)
    k = G.shape[1]
    A = np.zeros((7 + k, k + 1))
    A[:6, :k], A[6, :k], A[7:, :k], A[7:, k] = G, 1.0, -np.eye(k), 1.0
    b = np.zeros(7 + k)
    b[6] = 1.0
    cost = np.zeros(k + 1)
    cost[k] = -1.0
    again, c_again, multiplier_again = forces._margin_by_highs(cost, A, b, k, "test")
    assert again == pytest.approx(margin, abs=1e-9)
    # the gradient -multiplier c^T is what matters (the optimal c may not be unique)
    assert np.allclose(np.outer(multiplier_again, c_again), np.outer(multiplier, c), atol=1e-6)
