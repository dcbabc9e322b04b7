"""D-optimality, the 3-2-1 determinant in closed form, key-point accuracy, loading, form closure."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import central_difference, normal_difference, tangential
from fixture_helpers import A, B, C, block_321, block_job, closed_form_determinant

from graspplan import quality as registry
from graspplan.contacts import ContactSet, grasp_map
from graspplan.fixture.measures import (
    form_closure,
    key_point_map,
    loading,
    positioning,
    worst_displacement,
)
from graspplan.fixture.run import build_fixture
from graspplan.flow import FlowSettings, gradient_flow
from graspplan.spec import parse_job

BOTTOM = [(-30.0, -15.0), (30.0, -10.0), (5.0, 15.0)]
SIDE = [(-25.0, 5.0), (20.0, -5.0)]
END = [(3.0, 4.0)]
CLAMPS = [((0.0, 0.0, C), (0, 0, 1)), ((0.0, B, 0.0), (0, 1, 0)), ((A, 0.0, 0.0), (1, 0, 0))]


def test_the_321_determinant_has_the_closed_form():
    rng = np.random.default_rng(3)
    for _ in range(20):
        bottom = rng.uniform([-A, -B], [A, B], size=(3, 2))
        side = rng.uniform([-A, -C], [A, C], size=(2, 2))
        end = rng.uniform([-B, -C], [B, C], size=(1, 2))
        contacts = block_321(bottom, side, end, torque_scale=37.0)
        assert np.linalg.det(grasp_map(contacts)) == pytest.approx(closed_form_determinant(bottom, side, 37.0), rel=1e-9)


def test_d_optimality_is_twice_the_log_determinant_for_six_locators():
    contacts = block_321(BOTTOM, SIDE, END)
    value = registry.get("d_optimality").evaluate(contacts, gradient=False).value
    assert value == pytest.approx(2 * np.log(abs(closed_form_determinant(BOTTOM, SIDE, 50.0))), rel=1e-12)
    G = grasp_map(contacts)
    assert value == pytest.approx(np.linalg.slogdet(G @ G.T)[1], rel=1e-12)


def test_d_optimality_gradient_matches_finite_differences(rng):
    points = rng.normal(size=(8, 3))
    normals = rng.normal(size=(8, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    function = registry.get("d_optimality")

    def value(p, n):
        return function.evaluate(ContactSet.uniform(p, n, "fpc", torque_scale=1.3), gradient=False).value

    evaluation = function.evaluate(ContactSet.uniform(points, normals, "fpc", torque_scale=1.3))
    assert np.allclose(evaluation.grad_points, central_difference(lambda p: value(p, normals), points), atol=1e-6)
    fd_normals = normal_difference(lambda n: value(points, n), normals)
    assert np.allclose(tangential(evaluation.grad_normals, normals), fd_normals, atol=1e-6)


def test_d_optimality_is_minus_infinity_below_rank_six():
    contacts = block_321(BOTTOM, [(-25.0, 5.0), (-25.0, -5.0)], END)  # x4 = x5: no yaw stop
    evaluation = registry.get("d_optimality").evaluate(contacts)
    assert evaluation.value == -np.inf and not evaluation.feasible and evaluation.grad_points is None


def test_locators_position_deterministically_and_leave_the_part_loadable():
    locators = block_321(BOTTOM, SIDE, END)
    record = positioning(locators)
    assert record["deterministic"] and record["rank"] == 6
    assert record["determinant"] == pytest.approx(closed_form_determinant(BOTTOM, SIDE, 50.0))
    assert loading(locators)["accessible"]


def test_form_closure_needs_the_clamps():
    locators = block_321(BOTTOM, SIDE, END)
    alone = form_closure(locators)
    assert not alone["form_closure"] and "at least 7" in alone["reason"]
    whole = form_closure(block_321(BOTTOM, SIDE, END, CLAMPS))
    assert whole["form_closure"] and whole["margin"] > 0
    # one clamp cannot oppose three locator directions at once
    assert not form_closure(block_321(BOTTOM, SIDE, END, CLAMPS[:1]))["form_closure"]


def test_an_end_locator_error_shifts_every_point_along_x():
    locators = block_321(BOTTOM, SIDE, END)
    for point in ([0.0, 0.0, 0.0], [50.0, 30.0, 20.0]):
        B_q = key_point_map(locators, point)
        assert np.allclose(B_q[:, 5], [1.0, 0.0, 0.0], atol=1e-12)


def test_worst_key_point_displacement_is_the_worst_vertex_and_moves_the_part_consistently():
    locators = block_321(BOTTOM, SIDE, END)
    point = np.array([40.0, 25.0, 20.0])
    B_q = key_point_map(locators, point)
    worst = worst_displacement(B_q)
    rng = np.random.default_rng(1)
    inside = rng.uniform(-1, 1, size=(2000, 6))
    assert np.linalg.norm(inside @ B_q.T, axis=1).max() <= worst["box"] + 1e-12
    assert np.linalg.norm(B_q @ worst["errors"]) == pytest.approx(worst["box"])
    # independent route: the rigid motion that the worst errors force, checked on the locators
    G = grasp_map(locators)
    twist = np.linalg.solve(G.T, worst["errors"])
    L = locators.torque_scale
    moved = twist[:3] + np.cross(twist[3:] / L, point)
    assert np.allclose(moved, B_q @ worst["errors"])
    assert worst["ball"] == pytest.approx(np.linalg.svd(B_q, compute_uv=False)[0])


def test_the_flow_finds_the_closed_form_optimum_of_the_321_layout():
    job = parse_job(block_job(clamps=False, starts=1, max_iterations=300))
    fixture = build_fixture(job)
    problem = fixture.problem
    start = problem.surface.random(np.random.default_rng(5), 6)
    result = gradient_flow(problem, start, FlowSettings(300, 1e-10), record=False)
    points = result.sample.points
    bottom = points[:3, :2]
    side = points[3:5][:, [0, 2]]
    determinant = np.linalg.det(grasp_map(problem.contacts(result.sample)))
    # the closed form holds at the flow's end point (normals within 2 degrees of the axes)
    assert abs(determinant) == pytest.approx(abs(closed_form_determinant(bottom, side, 50.0)), rel=2e-3)
    # and reaches the optimum over the allowed boxes: half the bottom box's area times the
    # side box's width: |det| = 2 * (60 * 30 / 2) * 60 / L^3
    optimum = 2 * (60.0 * 30.0 / 2) * 60.0 / 50.0**3
    assert abs(determinant) == pytest.approx(optimum, rel=5e-3)
    assert np.all(problem.surface.admissible(result.sample))
