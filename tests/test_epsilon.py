"""Epsilon qualities, g1, g2 and the smallest singular value: values by independent routes,
gradients by finite differences, invariances, brackets and the hull baseline."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import central_difference, normal_difference, tangential
from epsilon_helpers import closed_grasp, gauge_by_program, support_by_program
from hypothesis import given, settings
from hypothesis import strategies as st

from graspplan import cones, quality
from graspplan.contacts import ContactSet
from graspplan.quality.epsilon.bracket import bracket
from graspplan.quality.epsilon.inscribed import pyramid_epsilon
from graspplan.quality.epsilon.support_function import Budget, SupportFunction
from graspplan.quality.epsilon.worst_direction import worst_direction

MODELS = [("pcwf", 3), ("sfce", 3), ("fpc", 7)]
BUDGETS = ["l1", "l2", "linf"]
EPSILONS = {"l1": "epsilon_l1", "l2": "epsilon_l2", "linf": "epsilon_linf"}


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("budget", BUDGETS)
def test_support_function_matches_its_conic_program(model, count, budget, rng):
    contacts = closed_grasp(model, count)
    support = SupportFunction(contacts, budget)
    for d in rng.normal(size=(4, 6)):
        d /= np.linalg.norm(d)
        value, force = support.support(d)
        assert value == pytest.approx(support_by_program(contacts, budget, d), rel=1e-6, abs=1e-8)
        assert d @ support.G @ force == pytest.approx(value, rel=1e-9, abs=1e-12)
        # the maximiser is admissible: inside the cones and the budget
        assert np.all(cones.cone_value(contacts, force) >= -1e-9)
        s = cones.components(contacts, force)[0]
        limit = {"l1": s.sum(), "linf": s.max(), "l2": np.linalg.norm(force)}[budget]
        assert limit <= 1 + 1e-9


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("budget", BUDGETS)
def test_epsilon_matches_the_gauge_program(model, count, budget, rng):
    """r d* lies on the boundary of K_U (gauge 1/r), and no unit wrench has a larger gauge."""
    contacts = closed_grasp(model, count)
    evaluation = quality.get(EPSILONS[budget]).evaluate(contacts, gradient=False)
    r = evaluation.value
    d = np.array(evaluation.details["direction"])
    assert gauge_by_program(contacts, budget, d) == pytest.approx(1.0 / r, rel=1e-6)
    for w in rng.normal(size=(20, 6)):
        w /= np.linalg.norm(w)
        assert 1.0 / gauge_by_program(contacts, budget, w) >= r * (1 - 1e-7)


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("budget", BUDGETS)
def test_bracket_contains_the_value(model, count, budget):
    contacts = closed_grasp(model, count)
    support = SupportFunction(contacts, budget)
    worst = worst_direction(support)
    interval = bracket(support, worst, max_rounds=4)
    assert 0 < interval.lower <= interval.upper <= worst.value * (1 + 1e-12)
    evaluation = quality.get(EPSILONS[budget]).evaluate(contacts, gradient=False, bounds=True)
    lower, upper = evaluation.details["bounds"]
    assert lower <= evaluation.value <= upper


def test_bracket_is_tight_for_three_fingers_linf():
    contacts = closed_grasp("pcwf", 3)
    support = SupportFunction(contacts, "linf")
    interval = bracket(support, worst_direction(support))
    assert interval.upper - interval.lower <= 1e-3 * interval.upper


def test_hull_epsilon_converges_from_below():
    contacts = closed_grasp("pcwf", 3)
    exact = quality.get("epsilon_l1").evaluate(contacts, gradient=False).value
    values = [pyramid_epsilon(contacts, m) for m in (4, 8, 16, 32)]
    assert all(a <= b + 1e-12 for a, b in zip(values, values[1:]))
    assert values[-1] <= exact * (1 + 1e-9)
    # an inscribed m-gon of the cone's base circle shrinks radii by at most cos(pi / m)
    assert values[-1] >= exact * np.cos(np.pi / 32) * 0.999
    assert exact - values[-1] < 0.5 * (exact - values[0])


@pytest.mark.parametrize(
    "name", ["epsilon_l1", "epsilon_l2", "epsilon_linf", "max_transfer", "max_normal_force", "min_singular_value"]
)
@pytest.mark.parametrize("model,count", MODELS)
def test_gradients_match_finite_differences(name, model, count):
    contacts = closed_grasp(model, count)
    function = quality.get(name)
    evaluation = function.evaluate(contacts)

    def at_points(points):
        return function.evaluate(contacts.replace(points=points), gradient=False).value

    def at_normals(normals):
        return function.evaluate(contacts.replace(normals=normals), gradient=False).value

    scale = max(1.0, float(np.abs(evaluation.grad_points).max()))
    grad_p = central_difference(at_points, contacts.points, 1e-6)
    grad_n = normal_difference(at_normals, contacts.normals, 1e-6)
    assert np.abs(grad_p - evaluation.grad_points).max() <= 2e-4 * scale
    expected_n = tangential(evaluation.grad_normals, contacts.normals)
    assert np.abs(tangential(grad_n, contacts.normals) - expected_n).max() <= 2e-4 * scale


def test_g1_and_g2_are_the_epsilons_read_as_in_math_md():
    contacts = closed_grasp("pcwf", 3)
    r1 = quality.get("epsilon_l1").evaluate(contacts, gradient=False).value
    r2 = quality.get("epsilon_l2").evaluate(contacts, gradient=False).value
    assert quality.get("max_transfer").evaluate(contacts, gradient=False).value == pytest.approx(r2**2, rel=1e-12)
    assert quality.get("max_normal_force").evaluate(contacts, gradient=False).value == pytest.approx(1 / r1, rel=1e-12)
    assert quality.get("max_normal_force").sense.value == "minimise"


def test_outside_force_closure():
    # three fingers on one side of a sphere cannot resist a pull to that side
    points = np.array([[1.0, 0, 0], [0.8, 0.6, 0], [0.8, 0, 0.6]])
    contacts = ContactSet.uniform(points, points, "pcwf", mu=0.5)
    for name in ("epsilon_l1", "epsilon_l2", "epsilon_linf", "max_transfer"):
        evaluation = quality.get(name).evaluate(contacts)
        assert evaluation.value == 0.0 and not evaluation.feasible and evaluation.reason
        assert evaluation.grad_points is None
    g2 = quality.get("max_normal_force").evaluate(contacts)
    assert g2.value == float("inf") and not g2.feasible and "force closure" in g2.reason
    # the direction reported is a wrench the grasp cannot resist: every slice support <= 0
    d = np.array(quality.get("epsilon_l1").evaluate(contacts).details["direction"])
    support = SupportFunction(contacts, Budget.L1)
    assert np.all(support.raw(d[None, :])[0] <= 0)


def test_min_singular_value_is_the_sixth_singular_value():
    contacts = closed_grasp("sfce", 3)
    G = SupportFunction(contacts, "l1").G
    value = quality.get("min_singular_value").evaluate(contacts, gradient=False).value
    assert value == pytest.approx(np.linalg.svd(G, compute_uv=False)[5], rel=1e-12)


def _rotation(angles):
    a, b, c = angles
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


METRICS = ["epsilon_l1", "epsilon_l2", "epsilon_linf", "max_transfer", "max_normal_force", "min_singular_value"]


def _values(contacts):
    return np.array([quality.get(name).evaluate(contacts, gradient=False).value for name in METRICS])


@settings(max_examples=6, deadline=None)
@given(
    angles=st.tuples(*[st.floats(-np.pi, np.pi)] * 3),
    order=st.permutations([0, 1, 2]),
    scale=st.floats(0.2, 5.0),
)
def test_rigid_motion_permutation_and_scaling_leave_metrics_unchanged(angles, order, scale):
    contacts = closed_grasp("pcwf", 3)
    reference = _values(contacts)
    R = _rotation(angles)
    order = list(order)
    moved = ContactSet.uniform(contacts.points[order] @ R.T, contacts.normals[order] @ R.T, "pcwf", mu=0.6, torque_scale=1.5)
    assert np.allclose(_values(moved), reference, rtol=1e-6, atol=1e-10)
    # scaling the object by s with the torque scale scaled by s: every wrench is unchanged
    scaled = ContactSet.uniform(contacts.points * scale, contacts.normals, "pcwf", mu=0.6, torque_scale=1.5 * scale)
    assert np.allclose(_values(scaled), reference, rtol=1e-6, atol=1e-10)


def test_examples_1_and_2_goldens_improve_from_the_papers_start():
    """The paper's start (mu = 1.5) is barely force closure; both flows end near the symmetric
    grasp of three fingers about 120 degrees apart on the equator."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "tests" / "golden"
    for name, better in (("example1_max_transfer", np.greater), ("example2_max_normal_force", np.less)):
        document = json.loads((root / f"{name}.json").read_text())
        history = document["runs"][0]["flow"]["value"]
        assert better(history[-1], history[0])
        coords = np.array([c["coords"] for c in document["grasps"][0]["contacts"]])
        longitudes = np.sort(np.mod(coords[:, 1], 2 * np.pi))
        gaps = np.diff(np.append(longitudes, longitudes[0] + 2 * np.pi))
        assert np.all(np.abs(gaps - 2 * np.pi / 3) < 0.15)
        assert np.all(np.abs(coords[:, 0]) < 0.15)
        lower, upper = document["grasps"][0]["bounds"]["epsilon_l1"]
        assert 0 < lower <= document["grasps"][0]["metrics"]["epsilon_l1"] <= upper
