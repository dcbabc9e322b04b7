"""g3 (min_analytic_center): Newton's inner solve, the worst wrench against the paper's own outer
iteration, the Danskin gradient, the infinite value outside force closure, invariance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspplan import quality
from graspplan.contacts import ContactSet, grasp_map
from graspplan.quality.analytic_center import analytic_center, feasible_start
from graspplan.quality.margin import solve_margin
from margin_helpers import contacts_with, directional_difference, directional_gradient, random_direction, random_rotation

g3 = quality.get("min_analytic_center")


def _symmetric_sphere_grasp(k=3, model="pcwf", mu=0.5, latitude=0.0):
    angles = 2 * np.pi * np.arange(k) / k
    normals = np.stack([np.cos(latitude) * np.cos(angles), np.cos(latitude) * np.sin(angles), np.full(k, np.sin(latitude))], axis=1)
    return ContactSet.uniform(normals, normals, model, mu, 0.3, 1.0)


def _phi(contacts, w, internal):
    """phi(w) by Newton's method from the least-norm + internal-force start."""
    G = grasp_map(contacts)
    return analytic_center(contacts, w, feasible_start(contacts, w, G, internal), G)


def _paper_outer_iteration(contacts, rng, starts=4, iterations=100):
    """The worst wrench by the paper's route: projected ascent on the sphere, w <- lambda / |lambda|
    (monotone for a convex phi), each phi(w) by the primal Newton solve; best of random starts."""
    internal = solve_margin(contacts).force
    best = -np.inf
    for _ in range(starts):
        w = rng.normal(size=6)
        w /= np.linalg.norm(w)
        value = -np.inf
        for _ in range(iterations):
            center = _phi(contacts, w, internal)
            if center.value <= value + 1e-13:
                break
            value = center.value
            w = center.multiplier / np.linalg.norm(center.multiplier)
        best = max(best, value)
    return best


@pytest.mark.parametrize("k, model", [(3, "pcwf"), (4, "pcwf"), (3, "sfce")])
def test_g3_of_symmetric_sphere_grasps_matches_the_papers_outer_iteration(rng, k, model):
    contacts = _symmetric_sphere_grasp(k, model, latitude=0.2 if k == 4 else 0.0)
    evaluation = g3.evaluate(contacts, gradient=False)
    direct = _paper_outer_iteration(contacts, rng)
    assert direct <= evaluation.value + 1e-9  # g3 is the maximum over the sphere
    assert evaluation.value == pytest.approx(direct, rel=1e-8)
    assert abs(evaluation.details["duality_gap"]) < 1e-9  # closed-form dual and primal Newton agree


def test_g3_is_at_least_phi_of_every_sampled_wrench(rng):
    contacts = contacts_with(rng, 4, "pcwf", True)
    value = g3.evaluate(contacts, gradient=False).value
    internal = solve_margin(contacts).force
    for _ in range(100):
        w = rng.normal(size=6)
        assert _phi(contacts, w / np.linalg.norm(w), internal).value <= value + 1e-9


def test_newton_converges_quadratically(rng):
    contacts = contacts_with(rng, 4, "pcwf", True)
    w = rng.normal(size=6)
    w /= np.linalg.norm(w)
    center = _phi(contacts, w, solve_margin(contacts).force)
    decrements = center.decrements
    assert decrements[-1] <= 1e-13 and len(decrements) < 25
    tail = [d for d in decrements if 1e-14 < d < 1e-2]
    assert len(tail) >= 2
    for before, after in zip(tail, tail[1:]):
        assert after <= 5.0 * before**2  # the quadratic phase
    G = grasp_map(contacts)
    assert np.linalg.norm(G @ center.force - w) < 1e-10


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("pcwf", 5), ("sfce", 3), ("fpc", 8)])
def test_g3_gradient_matches_central_differences(rng, model, k):
    contacts = contacts_with(rng, k, model, True)
    evaluation = g3.evaluate(contacts)
    for _ in range(2):
        dp, dn = random_direction(rng, contacts)
        numeric = directional_difference(lambda c: g3.evaluate(c, gradient=False).value, contacts, dp, dn, h=1e-6)
        assert directional_gradient(evaluation, dp, dn) == pytest.approx(numeric, rel=1e-5, abs=1e-6)


def test_g3_is_infinite_outside_force_closure(rng):
    contacts = contacts_with(rng, 3, "pcwf", False)
    evaluation = g3.evaluate(contacts)
    assert evaluation.value == np.inf and not evaluation.feasible
    assert "not force closure" in evaluation.reason and evaluation.grad_points is None
    assert g3.needs_force_closure


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31))
def test_g3_is_invariant_under_rigid_motion_and_permutation(seed):
    rng = np.random.default_rng(seed)
    contacts = contacts_with(rng, 4, "pcwf", True)
    value = g3.evaluate(contacts, gradient=False).value
    R = random_rotation(rng)
    moved = contacts.replace(contacts.points @ R.T, contacts.normals @ R.T)
    order = rng.permutation(4)
    permuted = contacts.replace(contacts.points[order], contacts.normals[order])
    assert g3.evaluate(moved, gradient=False).value == pytest.approx(value, rel=1e-9)
    assert g3.evaluate(permuted, gradient=False).value == pytest.approx(value, rel=1e-9)
