"""Parametric surfaces: closed-form derivatives, normals, normal derivative, retraction, sampling."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan.surfaces import Ellipsoid, Sphere, Superquadric, riemannian_gradient

SURFACES = [
    Sphere(2.0),
    Ellipsoid([1.0, 1.0, 3.0]),
    Ellipsoid([1.5, 0.7, 2.0]),
    Superquadric([1.0, 2.0, 3.0], [0.5, 0.7]),
    Superquadric([40.0, 25.0, 15.0], [0.2, 0.3]),
]


def _coords(rng, n=6):
    return np.stack([rng.uniform(-1.4, 1.4, n), rng.uniform(-3.1, 3.1, n)], axis=1)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: f"{s.kind}{tuple(s.radii)}")
def test_chart_derivatives_match_finite_differences(surface, rng):
    coords = _coords(rng)
    X, Xu, Xv, Xuu, Xuv, Xvv = surface.chart(coords)
    h = 1e-6
    du, dv = np.array([h, 0.0]), np.array([0.0, h])
    scale = surface.size
    for first, second, delta in ((Xu, Xuu, du), (Xv, Xvv, dv)):
        plus, minus = surface.chart(coords + delta), surface.chart(coords - delta)
        index = 1 if delta is du else 2
        assert np.allclose((plus[0] - minus[0]) / (2 * h), first, atol=1e-6 * scale)
        assert np.allclose((plus[index] - minus[index]) / (2 * h), second, atol=1e-5 * scale)
    plus, minus = surface.chart(coords + dv), surface.chart(coords - dv)
    assert np.allclose((plus[1] - minus[1]) / (2 * h), Xuv, atol=1e-5 * scale)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: f"{s.kind}{tuple(s.radii)}")
def test_normal_is_outward_and_orthogonal_to_the_chart(surface, rng):
    coords = _coords(rng)
    sample = surface.at_coords(coords)
    _, Xu, Xv, *_ = surface.chart(coords)
    assert np.allclose(np.linalg.norm(sample.normals, axis=1), 1.0)
    assert np.allclose(np.sum(sample.normals * Xu, axis=1), 0.0, atol=1e-9 * surface.size)
    assert np.allclose(np.sum(sample.normals * Xv, axis=1), 0.0, atol=1e-9 * surface.size)
    # outward: the point moves out along the normal (star-shaped about the origin)
    assert np.all(np.sum(sample.normals * sample.points, axis=1) > 0)
    # the chart's own normal, Xv x Xu with the paper's (u latitude, v longitude) ordering
    chart_normal = np.cross(Xv, Xu)
    chart_normal /= np.linalg.norm(chart_normal, axis=1, keepdims=True)
    assert np.allclose(chart_normal, sample.normals, atol=1e-9)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: f"{s.kind}{tuple(s.radii)}")
def test_normal_derivative_matches_finite_differences_of_the_normal(surface, rng):
    coords = _coords(rng)
    sample = surface.at_coords(coords)
    _, Xu, Xv, *_ = surface.chart(coords)
    h = 1e-6
    for tangent, delta in ((Xu, [h, 0.0]), (Xv, [0.0, h])):
        difference = (surface.at_coords(coords + delta).normals - surface.at_coords(coords - np.array(delta)).normals) / (2 * h)
        assert np.allclose(np.einsum("kij,kj->ki", sample.shape, tangent), difference, atol=1e-6)
    # Dn is the Weingarten map: symmetric, and zero along the normal
    assert np.allclose(sample.shape, np.transpose(sample.shape, (0, 2, 1)), atol=1e-9 / surface.size * 1e3)
    assert np.allclose(np.einsum("kij,kj->ki", sample.shape, sample.normals), 0.0, atol=1e-12)


def test_sphere_normal_derivative_is_identity_over_radius():
    sphere = Sphere(5.0)
    sample = sphere.at_coords([[0.3, 1.0]])
    n = sample.normals[0]
    assert np.allclose(sample.shape[0], (np.eye(3) - np.outer(n, n)) / 5.0)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: f"{s.kind}{tuple(s.radii)}")
def test_coordinates_round_trip_and_retraction_is_exact(surface, rng):
    coords = _coords(rng)
    X = surface.chart(coords)[0]
    assert np.allclose(surface.coords_of(X), coords, atol=1e-12)
    far = X * rng.uniform(0.3, 3.0, (len(X), 1))
    projected = surface.project(far).points
    assert np.allclose(projected, X, atol=1e-12 * surface.size)
    F, _, _ = surface.implicit(projected)
    assert np.allclose(F, 1.0, atol=1e-12)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: f"{s.kind}{tuple(s.radii)}")
def test_coordinate_gradient_chains_points_and_normals(surface, rng):
    coords = _coords(rng, 3)
    a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))

    def f(c):
        sample = surface.at_coords(c)
        return float(np.sum(a * sample.points) + np.sum(b * sample.normals))

    grad = surface.coordinate_gradient(coords, a, b)
    h = 1e-6
    numeric = np.zeros_like(coords)
    for index in np.ndindex(coords.shape):
        plus, minus = coords.copy(), coords.copy()
        plus[index] += h
        minus[index] -= h
        numeric[index] = (f(plus) - f(minus)) / (2 * h)
    assert np.allclose(grad, numeric, rtol=1e-5, atol=1e-6 * surface.size)


def test_riemannian_gradient_equals_natural_gradient_in_any_chart(rng):
    """P_T(grad_p + Dn^T grad_n) = J M^-1 (J^T grad_p + dn/dalpha^T grad_n)."""
    surface = Ellipsoid([1.0, 2.0, 3.0])
    coords = _coords(rng, 4)
    sample = surface.at_coords(coords)
    gp, gn = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    _, Xu, Xv, *_ = surface.chart(coords)
    J = np.stack([Xu, Xv], axis=2)
    euclidean = surface.coordinate_gradient(coords, gp, gn)
    M = np.einsum("kia,kib->kab", J, J)
    natural = np.einsum("kia,ka->ki", J, np.linalg.solve(M, euclidean[..., None])[..., 0])
    assert np.allclose(riemannian_gradient(sample, gp, gn), natural, atol=1e-10)


def test_poles_are_ordinary_points():
    surface = Ellipsoid([1.0, 1.0, 3.0])
    pole = surface.project(np.array([[0.0, 0.0, 5.0]]))
    assert np.allclose(pole.points, [[0.0, 0.0, 3.0]])
    assert np.allclose(pole.normals, [[0.0, 0.0, 1.0]])
    assert np.all(np.isfinite(pole.shape))
    # a step across the pole lands on the other side, on the surface
    moved = surface.step(pole, np.array([[0.2, 0.0, 0.0]]))
    assert moved.points[0, 0] > 0 and np.isclose(surface.implicit(moved.points)[0][0], 1.0)
    crossed = surface.step(surface.project(np.array([[-0.1, 0.0, 3.0]])), np.array([[0.3, 0.0, 0.0]]))
    assert crossed.points[0, 0] > 0
    assert np.allclose(surface.coords_of(pole.points), [[np.pi / 2, 0.0]])


def _area_fraction_below(surface, height, n=1500):
    """Fraction of the surface's area with |z| < height, from a fine chart triangulation.

    The chart grid's triangles are pieces of the surface whatever the parametrisation's speed, so
    the sum of their areas converges where the chart's area element is singular (superquadrics).
    """
    u = np.linspace(-np.pi / 2, np.pi / 2, n)
    v = np.linspace(-np.pi, np.pi, 2 * n)
    U, V = np.meshgrid(u, v, indexing="ij")
    X = surface.chart(np.stack([U.ravel(), V.ravel()], axis=1))[0].reshape(n, 2 * n, 3)
    a, b, c, d = X[:-1, :-1], X[1:, :-1], X[1:, 1:], X[:-1, 1:]
    total = below = 0.0
    for p, q, r in ((a, b, c), (a, c, d)):
        area = 0.5 * np.linalg.norm(np.cross(q - p, r - p), axis=2)
        total += area.sum()
        below += area[np.abs((p + q + r)[..., 2] / 3) < height].sum()
    return below / total


@pytest.mark.parametrize(
    "surface, tolerance",
    [(Ellipsoid([1.0, 1.0, 3.0]), 0.01), (Superquadric([1.0, 2.0, 3.0], [0.6, 0.8]), 0.012)],
    ids=["ellipsoid", "superquadric"],
)
def test_random_points_are_uniform_by_area(surface, tolerance):
    rng = np.random.default_rng(7)
    points = surface.random(rng, 20000).points
    height = 0.5 * surface.radii[2]
    expected = _area_fraction_below(surface, height)
    observed = np.mean(np.abs(points[:, 2]) < height)
    assert abs(observed - expected) < tolerance
    assert np.allclose(surface.implicit(points)[0], 1.0, atol=1e-9)


def test_random_points_are_reproducible():
    surface = Ellipsoid([1.0, 1.0, 3.0])
    a = surface.random(np.random.default_rng(3), 5).points
    b = surface.random(np.random.default_rng(3), 5).points
    assert np.array_equal(a, b)


@pytest.mark.parametrize("bad", [dict(radii=[1.0, -1.0, 1.0]), dict(radii=[1.0, 1.0])])
def test_bad_radii_are_refused(bad):
    from graspplan.errors import SurfaceError

    with pytest.raises(SurfaceError):
        Ellipsoid(**bad)
    with pytest.raises(SurfaceError):
        Superquadric(bad["radii"], [0.5, 0.5])


def test_superquadric_with_unit_exponents_is_the_ellipsoid(rng):
    coords = _coords(rng)
    a, b = Superquadric([1.0, 2.0, 3.0], [1.0, 1.0]), Ellipsoid([1.0, 2.0, 3.0])
    sa, sb = a.at_coords(coords), b.at_coords(coords)
    assert np.allclose(sa.points, sb.points) and np.allclose(sa.normals, sb.normals)
    assert np.allclose(sa.shape, sb.shape)


def test_superquadric_size_is_the_largest_distance():
    surface = Superquadric([40.0, 25.0, 15.0], [0.2, 0.3])
    points = surface.random(np.random.default_rng(0), 20000).points
    assert np.linalg.norm(points, axis=1).max() <= surface.size * (1 + 1e-9)
    assert surface.size <= np.sqrt(40.0**2 + 25.0**2 + 15.0**2)
    assert surface.size > 0.97 * np.linalg.norm(points, axis=1).max()
