"""fc_margin: closed form, a second route (direct maximisation), gradient, statuses, invariance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from graspplan import quality
from graspplan.cones import cone_value
from graspplan.contacts import ContactSet, cone_axis, grasp_map
from graspplan.errors import SolverError
from graspplan.solvers import clarabel_adapter
from graspplan.quality.margin import MarginStatus, solve_margin
from graspplan.tolerances import Tolerances
from margin_helpers import (
    contacts_with,
    directional_difference,
    directional_gradient,
    ellipsoid_contacts,
    random_direction,
    random_rotation,
)

fc_margin = quality.get("fc_margin")


def _tilted_pair(theta, mu, model="pcwf", radius=2.0):
    """Two fingers at +-R e_x whose normals are tilted by theta from the line joining them."""
    tilt = np.array([np.cos(theta), np.sin(theta), 0.0])
    points = np.array([[radius, 0, 0], [-radius, 0, 0]])
    normals = np.array([tilt, -tilt])
    return ContactSet.uniform(points, normals, model, mu, 0.2, 1.0)


@pytest.mark.parametrize("theta", [0.0, 0.2, 0.4, 0.6])
@pytest.mark.parametrize("mu", [0.3, 0.5, 1.0])
def test_two_fingers_margin_has_its_closed_form(theta, mu):
    # The only internal force is the squeeze along the line: s = a cos(theta), |f_t| = a sin(theta)
    # per finger with 2 a cos(theta) = 1, so m = s - |f_t| / mu = (1 - tan(theta) / mu) / 2,
    # positive exactly when the line joining the fingers lies inside both friction cones.
    value = fc_margin.evaluate(_tilted_pair(theta, mu), gradient=False).value
    assert value == pytest.approx(0.5 * (1 - np.tan(theta) / mu), abs=1e-8)


def test_two_point_fingers_are_never_force_closure():
    solution = solve_margin(_tilted_pair(0.1, 0.5))
    assert solution.value > 0 and not solution.full_rank and not solution.force_closure


def _direct_margin(contacts):
    """The margin by another route: ``max min_i (s_i - N_i)(x)`` over the internal forces with unit
    total normal force, a concave function of the free coordinates, maximised by Nelder-Mead
    (with restarts) over an explicit parametrisation ``x = x0 + B b`` of that affine set."""
    G, xi = grasp_map(contacts), cone_axis(contacts)
    _, singular, Vt = np.linalg.svd(G)
    N = Vt[6:].T
    a = N.T @ xi
    x0 = N @ a / (a @ a)
    B = N @ np.linalg.svd(a[None, :])[2][1:].T  # null(G) and xi^T x = 0

    def negative(b):
        return -np.min(cone_value(contacts, x0 + B @ b))

    b = np.zeros(B.shape[1])
    for _ in range(6):
        b = minimize(negative, b, method="Nelder-Mead", options={"xatol": 1e-12, "fatol": 1e-14, "maxiter": 20000}).x
    return -negative(b)


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("fpc", 8)])  # 2 and 1 free coordinates
def test_margin_agrees_with_a_direct_maximisation(rng, model, k):
    for force_closure in (True, False, True, False):
        contacts = contacts_with(rng, k, model, force_closure)
        value, direct = solve_margin(contacts).value, _direct_margin(contacts)
        assert direct <= value + 1e-9  # the SOCP's optimum is the maximum
        assert value == pytest.approx(direct, abs=1e-6)


def test_the_internal_force_attains_the_margin(rng):
    for model in ("pcwf", "sfce", "fpc"):
        contacts = contacts_with(rng, 7 if model == "fpc" else 4, model, True)
        solution = solve_margin(contacts)
        x = solution.force
        assert np.linalg.norm(grasp_map(contacts) @ x) < 1e-8
        assert cone_axis(contacts) @ x == pytest.approx(1.0, abs=1e-9)
        assert np.min(cone_value(contacts, x)) == pytest.approx(solution.value, abs=1e-7)
        assert solution.normal_multiplier == pytest.approx(solution.value, abs=1e-7)  # no duality gap


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("pcwf", 5), ("sfce", 3), ("sfce", 4), ("fpc", 7), ("fpc", 9)])
def test_margin_gradient_matches_central_differences(rng, model, k):
    for force_closure in (True, False):
        try:
            contacts = contacts_with(rng, k, model, force_closure)
        except AssertionError:
            continue  # (9 frictionless contacts are almost always force closure)
        evaluation = fc_margin.evaluate(contacts)
        for _ in range(2):
            dp, dn = random_direction(rng, contacts)
            numeric = directional_difference(lambda c: fc_margin.evaluate(c, gradient=False).value, contacts, dp, dn)
            analytic = directional_gradient(evaluation, dp, dn)
            assert analytic == pytest.approx(numeric, rel=2e-4, abs=2e-6)


def test_a_single_contact_has_no_internal_force():
    contacts = ContactSet.uniform([[1.0, 0, 0]], [[1.0, 0, 0]], "pcwf", 0.5)
    evaluation = fc_margin.evaluate(contacts)
    assert evaluation.value == -np.inf and not evaluation.feasible and "no internal force" in evaluation.reason
    assert solve_margin(contacts).status == MarginStatus.NO_INTERNAL_FORCE


def test_an_unsolved_status_is_a_solver_error_never_a_value(monkeypatch, rng):
    contacts = ellipsoid_contacts(rng, 3)
    monkeypatch.setattr(clarabel_adapter, "STATUS_MAP", {})  # every Clarabel status now counts as a failure
    with pytest.raises(SolverError, match="Clarabel stopped with status Solved"):
        fc_margin.evaluate(contacts)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), model=st.sampled_from(["pcwf", "sfce"]))
def test_margin_is_invariant_under_rigid_motion_and_permutation(seed, model):
    rng = np.random.default_rng(seed)
    contacts = ellipsoid_contacts(rng, 4, model)
    value = solve_margin(contacts).value
    R = random_rotation(rng)
    moved = contacts.replace(contacts.points @ R.T, contacts.normals @ R.T)
    order = rng.permutation(4)
    permuted = contacts.replace(contacts.points[order], contacts.normals[order])
    assert solve_margin(moved).value == pytest.approx(value, abs=1e-7)
    assert solve_margin(permuted).value == pytest.approx(value, abs=1e-7)


def test_a_margin_that_clarabel_solves_only_inaccurately_at_first_is_solved_by_the_retry(monkeypatch):
    """Hypothesis found it (test_analytic_center's invariance test, seed 81): an ordinary 4-contact
    PCWF grasp whose rotated copy ends AlmostSolved at the 1e-10 tolerance, which strict mode (the
    suite's) refuses. The adapter's retry (clarabel_adapter.RETRIES) solves it, to the margin of
    the grasp as it was."""
    rng = np.random.default_rng(81)
    contacts = contacts_with(rng, 4, "pcwf", True)
    R = random_rotation(rng)
    moved = contacts.replace(contacts.points @ R.T, contacts.normals @ R.T)
    strict = Tolerances(strict=True)
    value = solve_margin(contacts, strict).value
    assert solve_margin(moved, strict).value == pytest.approx(value, rel=1e-9)
    monkeypatch.setattr(clarabel_adapter, "RETRIES", ())
    with pytest.raises(SolverError, match="fc_margin: Clarabel stopped with status AlmostSolved"):
        solve_margin(moved, strict)  # without the retry: the case is still the one it was
