"""Contacts and the grasp map against the paper's closed forms, and the adjoint chain rule."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan.contacts import ContactModel, ContactSet, cone_axis, grasp_map, grasp_map_adjoint, normal_wrench_sum
from conftest import central_difference, normal_difference, random_contacts, tangential


def _paper_G(u, v, R, soft):
    """The paper's G_i for a sphere (Examples 4 and 5), columns in the local frame."""
    su, cu, sv, cv = np.sin(u), np.cos(u), np.sin(v), np.cos(v)
    G = np.array(
        [
            [-su * cv, sv, cu * cv, 0],
            [-su * sv, -cv, cu * sv, 0],
            [cu, 0, su, 0],
            [R * sv, R * su * cv, 0, cu * cv],
            [-R * cv, R * su * sv, 0, cu * sv],
            [0, -R * cu, 0, su],
        ]
    )
    return G if soft else G[:, :3]


@pytest.mark.parametrize("soft", [False, True])
def test_grasp_map_is_the_papers_up_to_the_local_frame(soft):
    """Ours uses world-frame forces: G_paper_i = G_ours_i diag(R_i, +-1) with R_i the local frame."""
    R = 100.0
    coords = [(0.0, 0.0), (0.3, 2.5), (-0.7, 3.3)]
    for u, v in coords:
        p = R * np.array([np.cos(u) * np.cos(v), np.cos(u) * np.sin(v), np.sin(u)])
        n = p / R
        model = "sfce" if soft else "pcwf"
        contacts = ContactSet.uniform([p], [n], model, 0.5, 0.1, torque_scale=1.0)
        G = grasp_map(contacts)
        paper = _paper_G(u, v, R, soft)
        frame = paper[:3, :3]  # the local frame's axes as columns (orthonormal)
        assert np.allclose(frame.T @ frame, np.eye(3))
        assert np.allclose(G[:, :3] @ frame, paper[:, :3])
        if soft:
            # the paper's torsion column is about the outward normal; ours about the inward one
            assert np.allclose(G[:, 3], -paper[:, 3])


def test_cone_axis_gives_the_normal_wrench_sum(rng):
    for model in ("fpc", "pcwf", "sfce"):
        points, normals = random_contacts(rng, 4)
        contacts = ContactSet.uniform(points, normals, model, 0.4, 0.2, torque_scale=2.5)
        assert np.allclose(grasp_map(contacts) @ cone_axis(contacts), normal_wrench_sum(contacts))


def test_offsets_and_sizes():
    contacts = ContactSet(
        np.eye(3), np.eye(3), (ContactModel.FPC, ContactModel.PCWF, ContactModel.SFCE), [0, 0.5, 0.5], [0, 0, 0.1], 1.0
    )
    assert list(contacts.offsets) == [0, 1, 4, 8]
    assert grasp_map(contacts).shape == (6, 8)


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_adjoint_matches_finite_differences(model, rng):
    points, normals = random_contacts(rng, 3)
    base = ContactSet.uniform(points, normals, model, 0.5, 0.1, torque_scale=1.7)
    n = base.offsets[-1]
    C = rng.normal(size=(6, n))
    c_xi = rng.normal(size=n)

    def f(contacts):
        return float(np.sum(C * grasp_map(contacts)) + c_xi @ cone_axis(contacts))

    grad_p, grad_n = grasp_map_adjoint(base, C, c_xi)
    numeric_p = central_difference(lambda p: f(base.replace(points=p)), points)
    numeric_n = normal_difference(lambda m: f(base.replace(normals=m)), normals)
    assert np.allclose(grad_p, numeric_p, atol=1e-7)
    assert np.allclose(tangential(grad_n, normals), numeric_n, atol=1e-7)


def test_contact_set_checks_its_input():
    with pytest.raises(ValueError, match="unit"):
        ContactSet.uniform([[1, 0, 0]], [[2, 0, 0]], "pcwf", 0.5)
    with pytest.raises(ValueError, match="mu"):
        ContactSet.uniform([[1, 0, 0]], [[1, 0, 0]], "pcwf", 0.0)
    with pytest.raises(ValueError, match="finite"):
        ContactSet.uniform([[np.nan, 0, 0]], [[1, 0, 0]], "fpc")
    with pytest.raises(ValueError, match="torque_scale"):
        ContactSet.uniform([[1, 0, 0]], [[1, 0, 0]], "fpc", torque_scale=0.0)
    contacts = ContactSet.uniform([[1, 0, 0]], [[1, 0, 0]], "fpc")
    with pytest.raises(ValueError):
        contacts.points[0, 0] = 5.0  # read-only
