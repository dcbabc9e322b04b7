"""The compiled worst-direction path (graspplan.quality.epsilon.kernels, on the conic solver of
graspplan.solvers.conic_kernels) against the reference path (numpy and Clarabel in
worst_direction.py): the conic solver, the Newton polish, the whole search, its fallbacks, and
the cone algebra it is built on."""

from __future__ import annotations

import numpy as np
import pytest
from epsilon_helpers import closed_grasp

from graspplan import cones
from graspplan.quality.epsilon import kernels as compiled
from graspplan.solvers import conic_kernels
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon.support_function import SupportFunction

MODELS = [("pcwf", 3), ("pcwf", 5), ("sfce", 3), ("fpc", 7)]


def _inside(rng, kinds, sizes):
    v = []
    for kind, size in zip(kinds, sizes):
        block = rng.normal(size=size)
        if kind == conic_kernels.NONNEG:
            block = np.abs(block) + 0.1
        else:
            block[0] = np.linalg.norm(block[1:]) + rng.uniform(0.05, 1.0)
        v.append(block)
    return np.concatenate(v)


def _matrix(apply, rows):
    out = np.zeros((rows, rows))
    for j in range(rows):
        column = np.zeros(rows)
        apply(np.eye(rows)[j].copy(), column)
        out[:, j] = column
    return out


def test_nesterov_todd_scaling_and_jordan_algebra(rng):
    kinds = np.array([conic_kernels.SOC, conic_kernels.NONNEG, conic_kernels.SOC])
    sizes = np.array([3, 2, 4])
    rows = int(sizes.sum())
    for _ in range(5):
        s, z = _inside(rng, kinds, sizes), _inside(rng, kinds, sizes)
        square, lam, w, eta = np.zeros((rows, rows)), np.zeros(rows), np.zeros(rows), np.ones(3)
        conic_kernels._scaling(s, z, kinds, sizes, square, lam, w, eta)
        W = _matrix(lambda v, out: conic_kernels._apply_w(v, kinds, sizes, w, eta, s, z, out, False), rows)
        W_inverse = _matrix(lambda v, out: conic_kernels._apply_w(v, kinds, sizes, w, eta, s, z, out, True), rows)
        np.testing.assert_allclose(W @ W_inverse, np.eye(rows), atol=1e-12)
        np.testing.assert_allclose(W @ z, lam, atol=1e-12)  # lambda = W z = W^-1 s
        np.testing.assert_allclose(W_inverse @ s, lam, atol=1e-12)
        np.testing.assert_allclose(W_inverse @ W_inverse, square, atol=1e-12)
        np.testing.assert_allclose(W, W.T, atol=1e-12)
        r, quotient, back = rng.normal(size=rows), np.zeros(rows), np.zeros(rows)
        conic_kernels._jordan_divide(lam, r, kinds, sizes, quotient)
        conic_kernels._jordan_product(lam, quotient, kinds, sizes, back)
        np.testing.assert_allclose(back, r, atol=1e-12)


def test_max_step_reaches_the_cone_boundary(rng):
    kinds = np.array([conic_kernels.SOC, conic_kernels.NONNEG, conic_kernels.SOC])
    sizes = np.array([3, 2, 4])
    for _ in range(20):
        v = _inside(rng, kinds, sizes)
        dv = rng.normal(size=len(v)) * 3
        alpha = conic_kernels._max_step(v, dv, kinds, sizes)
        if np.isfinite(alpha):
            assert conic_kernels._interior(v + (1 - 1e-9) * alpha * dv, kinds, sizes)
            assert not conic_kernels._interior(v + (1 + 1e-9) * alpha * dv, kinds, sizes)
        else:
            assert conic_kernels._interior(v + 1e6 * dv, kinds, sizes)


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("budget", ["l1", "linf"])
def test_conic_solver_matches_clarabel_on_tangent_plane_programs(model, count, budget, rng):
    support = SupportFunction(closed_grasp(model, count), budget)
    data = wd.plane_data(support)
    for _ in range(4):
        d = rng.normal(size=6)
        d /= np.linalg.norm(d)
        A = data.A.copy()
        A[0, :6] = d
        start = np.zeros(A.shape[1])
        compiled.plane_start(support.a, support.M, d, A.shape[1] - 6, start)
        status, x, z, iterations = conic_kernels.conic_solve(data.q, A, data.b, data.kinds, data.sizes, start, wd.COMPILED_GAP)
        assert status == conic_kernels.SOLVED and iterations < conic_kernels.MAX_IPM
        # the same optimum as Clarabel: the value of the normalised step over d . y
        direction, _ = wd.tangent_plane_step(support, d)
        reference = support.values(direction[None])[0] / (d @ direction)
        assert data.q @ x == pytest.approx(reference, rel=1e-6, abs=1e-9)
        # primal feasible, dual feasible (q + A^T z = 0, z in the dual cones), small gap
        s = data.b - A @ x
        assert abs(s[0]) < 1e-9
        assert conic_kernels._interior(s[1:] + 1e-12, data.kinds[1:], data.sizes[1:])
        assert np.abs(data.q + A.T @ z).max() < 1e-7
        assert conic_kernels._interior(z[1:] + 1e-12, data.kinds[1:], data.sizes[1:])
        assert s[1:] @ z[1:] <= wd.COMPILED_GAP * abs(data.q @ x) + conic_kernels.ABSOLUTE_GAP


@pytest.mark.parametrize("model,count", MODELS)
def test_polish_reaches_the_local_minimum_exactly(model, count, rng):
    """From the same seed, compiled refinement + Newton polish and the Clarabel reference reach
    the same local minimum (the polish more exactly: the reference stops on a small decrease);
    the polished force is an exact maximiser in FC ∩ U and no tangent-plane step improves on it."""
    contacts = closed_grasp(model, count)
    support = SupportFunction(contacts, "l1")
    for _ in range(3):
        seed = rng.normal(size=6)
        value, direction, force, _ = wd.refine(support, seed)
        reference = wd.refine_reference(support, seed)
        if abs(direction @ reference[1]) < 0.999:
            continue  # the two paths took different basins from this seed
        assert value <= reference[0] * (1 + 1e-10)
        assert value == pytest.approx(reference[0], rel=1e-5)
        step, _ = wd.tangent_plane_step(support, direction)  # Clarabel: a local minimum
        assert support.values(step[None])[0] >= value * (1 - 1e-9)
        assert np.linalg.norm(support.G @ force - value * direction) < 1e-10
        assert cones.components(contacts, force)[0].sum() == pytest.approx(1.0, abs=1e-10)
        assert np.all(cones.cone_value(contacts, force) >= -1e-10)
        # and the value is h in closed form at the unit direction
        assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-14)
        assert value == pytest.approx(support.values(direction[None])[0], rel=1e-14)


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("budget", ["l1", "linf"])
def test_compiled_search_agrees_with_the_reference_search(model, count, budget, monkeypatch):
    contacts = closed_grasp(model, count)
    compiled_worst = wd.worst_direction(SupportFunction(contacts, budget))
    monkeypatch.setattr(wd, "COMPILED", False)
    reference = wd.worst_direction(SupportFunction(contacts, budget))
    # the same minimum, or a lower one (both values are h at a unit direction: upper bounds)
    assert compiled_worst.value <= reference.value * (1 + 1e-8)
    assert compiled_worst.value == pytest.approx(reference.value, rel=1e-6)
    assert compiled_worst.stationarity <= max(1e-8, 2 * reference.stationarity)


@pytest.mark.parametrize("budget, compiled, stationarity", [("l1", "_refine_compiled", 1e-8), ("l2", "_refine_l2", 1e-6)])
def test_failed_compiled_solves_fall_back_to_the_reference_path(budget, compiled, stationarity, monkeypatch):
    contacts = closed_grasp("pcwf", 4)
    expected = wd.worst_direction(SupportFunction(contacts, budget))
    calls = []

    def failing(support, d0, max_steps):
        calls.append(max_steps)
        return None

    monkeypatch.setattr(wd, compiled, failing)
    fallback = wd.worst_direction(SupportFunction(contacts, budget))
    assert calls  # the compiled path was asked first
    assert fallback.value == pytest.approx(expected.value, rel=1e-7)
    assert fallback.stationarity < stationarity


def test_failed_polish_falls_back_to_reference_steps(monkeypatch):
    contacts = closed_grasp("pcwf", 3)
    support = SupportFunction(contacts, "l1")
    polished = wd.worst_direction(support)
    monkeypatch.setattr(wd, "_newton_polish", lambda *args: None)
    fallback = wd.worst_direction(SupportFunction(contacts, "l1"))
    assert fallback.value == pytest.approx(polished.value, rel=1e-8)
    assert fallback.stationarity < 1e-8


@pytest.mark.parametrize("model,count", [("pcwf", 3), ("pcwf", 6), ("fpc", 7)])
def test_compiled_l2_values_match_the_numpy_projection(model, count, rng):
    from graspplan.cones import project

    contacts = closed_grasp(model, count)
    support = SupportFunction(contacts, "l2")
    assert support._l2_codes is not None  # the compiled values apply
    D = rng.normal(size=(300, 6))
    expected = np.linalg.norm(project(contacts, D @ support.G), axis=1)
    np.testing.assert_allclose(support.values(D), expected, rtol=1e-13, atol=1e-15)
    # SFCE contacts keep the numpy projection
    assert SupportFunction(closed_grasp("sfce", 3), "l2")._l2_codes is None


@pytest.mark.parametrize("model,count", [("pcwf", 3), ("sfce", 3)])
def test_apex_directions_make_a_whole_friction_disk_supporting(model, count):
    support = SupportFunction(closed_grasp(model, count), "l1")
    directions = wd.apex_directions(support)
    per_contact = wd.APEX_SEEDS
    assert directions.shape == (2 * count * per_contact, 6)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
    for i in range(count):
        rows = len(support.B[i])
        for block in (directions[i * per_contact : (i + 1) * per_contact], directions[(count + i) * per_contact : (count + i + 1) * per_contact]):
            assert np.abs(block @ support.M[i, :rows].T).max() < 1e-12  # M_i d = 0
            assert np.abs(block @ support.M[(i + 1) % count, : len(support.B[(i + 1) % count])].T).max() > 1e-3


def test_bracket_search_from_facets_recovers_a_missed_minimum(rng):
    """Handed a poor local minimum, the L1 bracket's search from the inner polytope's nearest
    facets finds the global one (the full search's value) and keeps the bracket certified."""
    from graspplan.quality.epsilon.bracket import bracket

    support = SupportFunction(closed_grasp("pcwf", 4), "l1")
    best = wd.worst_direction(support)
    poor = None
    for seed in rng.normal(size=(200, 6)):
        value, direction, force, steps = wd.refine(support, seed)
        if value > best.value * 1.02:
            poor = wd.WorstDirection(value, direction, force, steps, 0.0)
            break
    assert poor is not None, "no second local minimum from 200 seeds"
    interval = bracket(support, poor)
    assert interval.upper == pytest.approx(best.value, rel=1e-9)
    assert interval.lower <= interval.upper
    assert interval.worst.value == interval.upper
