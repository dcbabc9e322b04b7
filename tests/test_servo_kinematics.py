"""Contact kinematics of graspplan.servo: forms against finite differences and closed forms,
the rolling inversion against Montana's forward equations, and the forward equations against
the geometry of a sphere rolling on a sphere."""

import numpy as np
import pytest

from graspplan.errors import SurfaceError
from graspplan.servo.kinematics import (
    chart_forms,
    contact_forms,
    contact_rates,
    contact_rotation,
    contact_rotation3,
    coordinate_gradient,
    rolling_velocity,
    sphere_forms,
)
from graspplan.servo.motion import rotation_exp
from graspplan.surfaces import Ellipsoid, Sphere

COORDS = np.array([[0.3, 0.2], [-0.4, 2.0], [0.7, -1.1]])
SURFACES = [Sphere(93.0), Ellipsoid([1.0, 1.5, 3.0]), Ellipsoid([2.0, 2.0, 1.0])]


def _frames(surface, coords):
    return contact_forms(surface, coords).frames


@pytest.mark.parametrize("surface", SURFACES, ids=["sphere", "ellipsoid", "spheroid"])
def test_forms_agree_with_finite_differences(surface):
    forms = contact_forms(surface, COORDS)
    h = 1e-6
    E = forms.frames
    tangent = E[:, :, :2]
    # Gauss frames are orthonormal and right-handed, n outward
    assert np.allclose(np.einsum("kai,kaj->kij", E, E), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(E), 1.0)
    assert np.all(np.sum(forms.normals * forms.points, axis=1) > 0)
    assert np.allclose(forms.metric_inverse @ forms.metric, np.eye(2), atol=1e-12)
    for j in range(2):
        step = np.zeros(2)
        step[j] = h
        plus, minus = contact_forms(surface, COORDS + step), contact_forms(surface, COORDS - step)
        dX = (plus.points - minus.points) / (2 * h)
        dn = (plus.normals - minus.normals) / (2 * h)
        dx = (plus.frames[:, :, 0] - minus.frames[:, :, 0]) / (2 * h)
        M_j = forms.metric[:, :, j]
        # dX/dalpha = [x y] M, dn/dalpha = [x y] K M (Weingarten), y . dx/dalpha = T M
        assert np.allclose(dX, np.einsum("kai,ki->ka", tangent, M_j), rtol=1e-7, atol=1e-7 * surface.size)
        KM = np.einsum("kij,kj->ki", forms.curvature, M_j)
        assert np.allclose(dn, np.einsum("kai,ki->ka", tangent, KM), atol=1e-7)
        TM = np.sum(forms.torsion * M_j, axis=1)
        assert np.allclose(np.sum(forms.frames[:, :, 1] * dx, axis=1), TM, atol=1e-7)


def test_sphere_closed_form_matches_the_chart():
    sphere = Sphere(122.0)
    fast, slow = sphere_forms(122.0, COORDS), chart_forms(sphere, COORDS)
    for name in ("points", "frames", "jacobian", "metric", "metric_inverse", "curvature", "torsion"):
        assert np.allclose(getattr(fast, name), getattr(slow, name), atol=1e-12 * 122.0), name
    u = COORDS[:, 0]
    assert np.allclose(fast.metric[:, 1, 1], -122.0 * np.cos(u))
    assert np.allclose(fast.curvature, np.eye(2) / 122.0)
    assert np.allclose(fast.torsion[:, 1], -np.tan(u) / 122.0)


@pytest.mark.parametrize("surface", SURFACES, ids=["sphere", "ellipsoid", "spheroid"])
def test_coordinate_gradient_matches_the_surface(surface):
    rng = np.random.default_rng(3)
    gp, gn = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    mine = coordinate_gradient(contact_forms(surface, COORDS), gp, gn)
    assert np.allclose(mine, surface.coordinate_gradient(COORDS, gp, gn), rtol=1e-9, atol=1e-9)


def test_poles_are_refused_loudly():
    with pytest.raises(SurfaceError, match="pole"):
        contact_forms(Sphere(1.0), [[np.pi / 2, 0.3]], "object")
    with pytest.raises(SurfaceError, match="pole"):
        contact_forms(Ellipsoid([1.0, 2.0, 3.0]), [[-np.pi / 2 + 1e-4, 0.3]], "fingertip")


def test_contact_rotation_is_the_papers_reflection():
    psi = np.array([0.3, -2.0])
    R = contact_rotation(psi)
    assert np.allclose(R[0], [[np.cos(0.3), -np.sin(0.3)], [-np.sin(0.3), -np.cos(0.3)]])
    assert np.allclose(R @ R, np.eye(2))
    R3 = contact_rotation3(psi)
    assert np.allclose(np.linalg.det(R3), 1.0)


def _pair(k=3, seed=0):
    rng = np.random.default_rng(seed)
    obj = contact_forms(Ellipsoid([90.0, 110.0, 70.0]), rng.uniform([-1, -3], [1, 3], (k, 2)))
    tip = contact_forms(Sphere(20.0), rng.uniform([-1, -3], [1, 3], (k, 2)))
    return obj, tip, rng.uniform(-np.pi, np.pi, k), rng


def test_rolling_inversion_round_trips_through_montanas_equations():
    obj, tip, psi, rng = _pair()
    rates = rng.normal(size=(3, 2))
    omega = rolling_velocity(obj, tip, psi, rates)
    twist = np.zeros((3, 6))
    twist[:, 3:5] = omega  # B_c: pure rolling, no slip, no spin
    object_rates, finger_rates, angle_rate = contact_rates(obj, tip, psi, twist)
    assert np.allclose(object_rates, rates, rtol=1e-10, atol=1e-12)
    # on the fingertip: M_f alpha_f_dot = R_psi M_o alpha_o_dot (the two contact points move together)
    R = contact_rotation(psi)
    Mo_a = np.einsum("kij,kj->ki", obj.metric, rates)
    assert np.allclose(np.einsum("kij,kj->ki", tip.metric, finger_rates), np.einsum("kij,kj->ki", R, Mo_a))
    expected = np.sum(tip.torsion * np.einsum("kij,kj->ki", tip.metric, finger_rates), 1) + np.sum(obj.torsion * Mo_a, 1)
    assert np.allclose(angle_rate, expected)


def test_rolling_inversion_is_the_papers_formula_rotated():
    """(-omega_y, omega_x) = R_psi (K_o + K~_f) M_o alpha_o_dot, the paper's right side."""
    obj, tip, psi, rng = _pair(seed=1)
    rates = rng.normal(size=(3, 2))
    R = contact_rotation(psi)
    paper = np.einsum("kij,kj->ki", R @ (obj.curvature + R @ tip.curvature @ R) @ obj.metric, rates)
    omega = rolling_velocity(obj, tip, psi, rates)
    assert np.allclose(np.stack([-omega[:, 1], omega[:, 0]], axis=1), paper)


def _sphere_contact(R, r, finger_rotation, finger_position):
    """Contact coordinates of a fingertip sphere (radius r, pose given) touching the ball of
    radius R at the origin, from the line of centres (independent of Montana's equations)."""
    direction = finger_position / np.linalg.norm(finger_position)
    point = R * direction
    obj_coords = np.array([np.arcsin(direction[2]), np.arctan2(direction[1], direction[0])])
    local = finger_rotation.T @ (-direction)
    tip_coords = np.array([np.arcsin(local[2]), np.arctan2(local[1], local[0])])
    obj = sphere_forms(R, obj_coords[None])
    tip = sphere_forms(r, tip_coords[None])
    x_f = finger_rotation @ tip.frames[0, :, 0]
    psi = np.arctan2(-x_f @ obj.frames[0, :, 1], x_f @ obj.frames[0, :, 0])
    return obj_coords, tip_coords, psi, point


def test_forward_equations_match_a_sphere_rolling_and_sliding_on_a_sphere():
    R, r = 93.0, 20.0
    alpha_o, alpha_f, psi = np.array([[0.4, 0.7]]), np.array([[-0.3, 1.2]]), np.array([0.9])
    obj, tip = sphere_forms(R, alpha_o), sphere_forms(r, alpha_f)
    # finger pose realising the contact with the ball fixed at the origin
    frame_f = obj.frames[0] @ contact_rotation3(psi)[0]  # L_f axes
    finger_rotation = frame_f @ tip.frames[0].T
    finger_position = obj.points[0] - finger_rotation @ tip.points[0]
    twist = np.array([[0.3, -0.2, 0.0, 0.05, -0.02, 0.04]])  # slide, roll and spin (L_f components)
    object_rates, finger_rates, angle_rate = contact_rates(obj, tip, psi, twist)

    def moved(h):
        # L_f moves with body twist `twist` (about the contact point, axes of L_f)
        v = frame_f @ twist[0, :3]
        w = frame_f @ twist[0, 3:]
        rotation = rotation_exp(h * w) @ finger_rotation
        # the finger point at the contact moves with v; the centre rotates about it
        position = obj.points[0] + h * v + rotation_exp(h * w) @ (finger_position - obj.points[0])
        return _sphere_contact(R, r, rotation, position)

    h = 1e-5
    plus, minus = moved(h), moved(-h)
    assert np.allclose((plus[0] - minus[0]) / (2 * h), object_rates[0], rtol=1e-6, atol=1e-9)
    assert np.allclose((plus[1] - minus[1]) / (2 * h), finger_rates[0], rtol=1e-6, atol=1e-9)
    assert np.isclose((plus[2] - minus[2]) / (2 * h), angle_rate[0], rtol=1e-6, atol=1e-9)
