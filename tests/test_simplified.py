"""Simplified and classical quality functions: the paper's closed forms and gradient checks."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan import quality
from graspplan.contacts import ContactSet, cone_axis, grasp_map
from graspplan.surfaces import Sphere
from conftest import central_difference, normal_difference, random_contacts, tangential

R = 100.0


def _sphere_contacts(coords, model, L=R):
    sample = Sphere(R).at_coords(coords)
    return ContactSet.uniform(sample.points, sample.normals, model, 0.5, 0.1, torque_scale=L)


def test_example4_closed_form_and_gradient(rng):
    """g3 = 2 (1 + s1 s2 + c1 c2 cos(v1 - v2)) and its Euclidean gradient (paper Example 4)."""
    g3 = quality.get("simplified_analytic_center")
    sphere = Sphere(R)
    for _ in range(5):
        (u1, v1), (u2, v2) = coords = rng.uniform([-1.5, -3], [1.5, 3], (2, 2))
        evaluation = g3.evaluate(_sphere_contacts(coords, "sfce"))
        s1, s2, c1, c2 = np.sin(u1), np.sin(u2), np.cos(u1), np.cos(u2)
        d = v1 - v2
        assert np.isclose(evaluation.value, 2 * (1 + s1 * s2 + c1 * c2 * np.cos(d)), atol=1e-12)
        paper = np.array(
            [
                2 * (c1 * s2 - s1 * c2 * np.cos(d)),
                -2 * c1 * c2 * np.sin(d),
                2 * (s1 * c2 - c1 * s2 * np.cos(d)),
                2 * c1 * c2 * np.sin(d),
            ]
        )
        ours = sphere.coordinate_gradient(coords, evaluation.grad_points, evaluation.grad_normals).ravel()
        assert np.allclose(ours, paper, atol=1e-12)


def test_example5_closed_form_and_gradient(rng):
    """g3 = 3 + 2 sum_{i<j} (s_i s_j + c_i c_j cos(v_i - v_j)) and the paper's gradient (Example 5)."""
    g3 = quality.get("simplified_analytic_center")
    sphere = Sphere(R)
    for _ in range(5):
        coords = rng.uniform([-1.5, -3], [1.5, 3], (3, 2))
        u, v = coords[:, 0], coords[:, 1]
        s, c = np.sin(u), np.cos(u)
        evaluation = g3.evaluate(_sphere_contacts(coords, "pcwf"))
        pairs = [(0, 1), (1, 2), (0, 2)]
        closed = 3 + 2 * sum(s[i] * s[j] + c[i] * c[j] * np.cos(v[i] - v[j]) for i, j in pairs)
        assert np.isclose(evaluation.value, closed, atol=1e-12)
        paper = []
        for i in range(3):
            others = [j for j in range(3) if j != i]
            paper.append(2 * (c[i] * sum(s[j] for j in others) - s[i] * sum(c[j] * np.cos(v[i] - v[j]) for j in others)))
            paper.append(-2 * c[i] * sum(c[j] * np.sin(v[i] - v[j]) for j in others))
        ours = sphere.coordinate_gradient(coords, evaluation.grad_points, evaluation.grad_normals).ravel()
        assert np.allclose(ours, paper, atol=1e-12)


def test_problem4_is_the_projection_of_xi_onto_the_row_space(rng):
    function = quality.get("simplified_max_transfer")
    points, normals = random_contacts(rng, 3)
    for L in (1.0, 7.0):
        contacts = ContactSet.uniform(points, normals, "pcwf", 0.5, torque_scale=L)
        G, xi = grasp_map(contacts), cone_axis(contacts)
        direct = xi @ G.T @ np.linalg.inv(G @ G.T) @ G @ xi
        assert np.isclose(function.evaluate(contacts).value, direct)
    # independent of the torque scale, and in [0, k]
    values = [function.evaluate(ContactSet.uniform(points, normals, "pcwf", 0.5, torque_scale=L)).value for L in (0.1, 1, 10)]
    assert np.allclose(values, values[0]) and 0 <= values[0] <= 3


def test_problem5_is_zero_exactly_at_antipodal_and_symmetric_grasps():
    g3 = quality.get("simplified_analytic_center")
    assert np.isclose(g3.evaluate(_sphere_contacts([[0.2, 0.1], [-0.2, 0.1 + np.pi]], "sfce")).value, 0, atol=1e-24)
    symmetric = [[0.0, 0.0], [0.0, 2 * np.pi / 3], [0.0, -2 * np.pi / 3]]
    assert np.isclose(g3.evaluate(_sphere_contacts(symmetric, "pcwf")).value, 0, atol=1e-24)
    assert g3.evaluate(_sphere_contacts([[0.0, 0.0], [0.0, 2.5]], "sfce")).value > 0.1


def test_triangle_area_and_distance_closed_forms():
    area = quality.get("triangle_area")
    contacts = ContactSet.uniform([[0, 0, 0], [3, 0, 0], [0, 4, 0]], np.eye(3), "pcwf", 0.5)
    assert np.isclose(area.evaluate(contacts).value, 6.0**2)
    distance = quality.get("distance")
    contacts = ContactSet.uniform([[1, 2, 3], [4, 6, 3]], np.eye(3)[:2], "pcwf", 0.5)
    assert np.isclose(distance.evaluate(contacts).value, 12.5)


CASES = [
    (name, model, k)
    for name in ("simplified_analytic_center", "simplified_max_transfer", "distance", "triangle_area")
    for model in ("fpc", "pcwf", "sfce")
    for k in (2, 3, 7)
    if not quality.get(name).applicable((model,) * k)
]


@pytest.mark.parametrize("name, model, k", CASES)
def test_gradients_match_central_differences(name, model, k, rng):
    function = quality.get(name)
    points, normals = random_contacts(rng, k)
    base = ContactSet.uniform(points, normals, model, 0.6, 0.2, torque_scale=1.3)
    evaluation = function.evaluate(base)
    numeric_p = central_difference(lambda p: function.evaluate(base.replace(points=p), gradient=False).value, points)
    numeric_n = normal_difference(lambda n: function.evaluate(base.replace(normals=n), gradient=False).value, normals)
    scale = max(1.0, np.abs(numeric_p).max(), np.abs(numeric_n).max())
    assert np.allclose(evaluation.grad_points, numeric_p, atol=1e-6 * scale)
    assert np.allclose(tangential(evaluation.grad_normals, normals), numeric_n, atol=1e-6 * scale)


def test_registry_is_explicit_and_rejects_unknown_names():
    assert {"simplified_analytic_center", "simplified_max_transfer", "distance", "triangle_area"} <= set(quality.names())
    with pytest.raises(KeyError):
        quality.get("no_such_function")
    assert "needs 2 contacts" in quality.get("distance").applicable(("pcwf",) * 3)
