"""Finely meshed sphere and ellipsoid against the parametric surfaces: same optima, same values."""

import numpy as np
import pytest

from graspplan.flow import FlowSettings, gradient_flow
from graspplan.problem import ContactTemplate, Problem, initial_sample
from graspplan.quality import get
from graspplan.spec import parse_job
from graspplan.surfaces import Ellipsoid, Sphere

from mesh_fixtures import ellipsoid_mesh, sphere_mesh, surface

R = 100.0


@pytest.fixture(scope="module")
def sphere_pair():
    return Sphere(R), surface(sphere_mesh(radius=R, subdivisions=4))


@pytest.fixture(scope="module")
def ellipsoid_pair():
    return Ellipsoid([1.0, 1.0, 3.0]), surface(ellipsoid_mesh((1.0, 1.0, 3.0), subdivisions=5))


def problem(surface, quality, count, model="pcwf", torque_scale="auto"):
    contacts = {"count": count, "model": model, "mu": 0.5}
    if model == "sfce":
        contacts["torsion_mu"] = 0.1
    job = parse_job({"object": {"sphere": {"radius": 1.0}}, "contacts": contacts, "quality": quality, "torque_scale": torque_scale})
    return Problem(surface, get(quality), ContactTemplate.from_job(job, surface))


def flow(surface, quality, start_points, count=None, model="pcwf", iterations=400, torque_scale="auto"):
    start_points = np.asarray(start_points, dtype=float)
    p = problem(surface, quality, len(start_points), model, torque_scale)
    return gradient_flow(p, surface.project(start_points), FlowSettings(max_iterations=iterations), record=False)


def perimeter(points):
    return sum(np.linalg.norm(points[i] - points[(i + 1) % len(points)]) for i in range(len(points)))


def test_example_5_three_fingers_on_a_meshed_sphere(sphere_pair):
    """Simplified g3, three PCWF fingers (paper Example 5): the symmetric grasp on both surfaces."""
    exact, mesh = sphere_pair
    start = R * np.array([[1.0, 0, 0], [np.cos(2.5), np.sin(2.5), 0], [np.cos(3.3), np.sin(3.3), 0]])
    reference = flow(exact, "simplified_analytic_center", start)
    ours = flow(mesh, "simplified_analytic_center", start)
    assert ours.converged
    assert perimeter(reference.sample.points) == pytest.approx(3 * np.sqrt(3) * R, rel=1e-6)
    assert perimeter(ours.sample.points) == pytest.approx(3 * np.sqrt(3) * R, rel=2e-3)
    assert ours.evaluation.value < 1e-4  # reference: 0; the mesh's normals are off by O(h^2)
    assert np.max(np.linalg.norm(ours.sample.points - reference.sample.points, axis=1)) < 0.02 * R


def test_example_4_two_soft_fingers_become_antipodal(sphere_pair):
    exact, mesh = sphere_pair
    start = R * np.array([[1.0, 0, 0], [np.cos(2.5), np.sin(2.5), 0]])
    reference = flow(exact, "simplified_analytic_center", start, model="sfce")
    ours = flow(mesh, "simplified_analytic_center", start, model="sfce")
    assert ours.converged
    # flat triangles lie inside the sphere by up to about (edge / 2)^2 / (2 R), 1e-3 R here
    assert np.linalg.norm(ours.sample.points[0] - ours.sample.points[1]) == pytest.approx(2 * R, rel=2e-3)
    assert np.max(np.linalg.norm(ours.sample.points - reference.sample.points, axis=1)) < 0.02 * R


def test_two_finger_distance_on_the_ellipsoid_reaches_the_poles(ellipsoid_pair):
    exact, mesh = ellipsoid_pair
    start = np.array([[0.3, 0.2, 1.0], [-0.2, 0.1, -0.5]])
    reference = flow(exact, "distance", start)
    ours = flow(mesh, "distance", start)
    assert reference.evaluation.value == pytest.approx(18.0, rel=1e-8)
    assert ours.evaluation.value == pytest.approx(18.0, rel=2e-3)
    assert np.max(np.linalg.norm(ours.sample.points - reference.sample.points, axis=1)) < 0.02 * 3


def test_simplified_max_transfer_on_the_ellipsoid(ellipsoid_pair):
    """Same start, same local optimum, same value to within the mesh resolution."""
    exact, mesh = ellipsoid_pair
    start = exact.at_coords(np.array([[0.0, 0.0], [0.0, 0.7854], [0.3927, -0.7854]])).points
    reference = flow(exact, "simplified_max_transfer", start, iterations=300)
    ours = flow(mesh, "simplified_max_transfer", start, iterations=300)
    assert ours.evaluation.value == pytest.approx(reference.evaluation.value, abs=5e-3)
    assert np.max(np.linalg.norm(ours.sample.points - reference.sample.points, axis=1)) < 0.05 * 3


@pytest.mark.parametrize(
    "quality, count",
    [("simplified_analytic_center", 3), ("simplified_max_transfer", 3), ("distance", 2), ("triangle_area", 3)],
)
def test_metric_values_agree_at_the_same_contacts(ellipsoid_pair, quality, count):
    exact, mesh = ellipsoid_pair
    rng = np.random.default_rng(11)
    for _ in range(5):
        points = exact.random(rng, count).points
        ours = mesh.project(points)
        theirs = exact.project(ours.points)
        a = problem(mesh, quality, count, torque_scale=3.0).evaluate(ours, gradient=False).value
        b = problem(exact, quality, count, torque_scale=3.0).evaluate(theirs, gradient=False).value
        assert a == pytest.approx(b, rel=5e-3, abs=5e-3)


def test_job_initial_points_are_projected_onto_the_mesh(sphere_pair):
    _, mesh = sphere_pair
    job = parse_job(
        {
            "object": {"sphere": {"radius": 1.0}},
            "contacts": {"count": 2, "model": "pcwf", "mu": 0.5},
            "quality": "distance",
            "search": {"initial": [[200.0, 0.0, 0.0], [0.0, 0.0, -50.0]]},
        }
    )
    sample = initial_sample(job, mesh)
    assert np.allclose(np.linalg.norm(sample.points, axis=1), R, rtol=1e-3)
    assert sample.points[0, 0] > 99.0 and sample.points[1, 2] < -99.0
