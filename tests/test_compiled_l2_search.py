"""The compiled L2 worst-direction search (graspplan.quality.epsilon.l2_kernels) against the
reference path (Clarabel tangent-plane steps in numpy) and against finite differences: its
closed-form derivatives, its tangent-plane step, its Newton polish, and the whole search (its
fallback to the reference path: tests/test_compiled_worst_direction.py)."""

from __future__ import annotations

import numpy as np
import pytest
from epsilon_helpers import closed_grasp

from graspplan.quality.epsilon import l2_kernels
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon.support_function import SupportFunction

MODELS = [("pcwf", 3), ("pcwf", 5), ("fpc", 7), ("pcwf", 10)]


def _support(model, count, seed=0):
    support = SupportFunction(closed_grasp(model, count, seed=seed), "l2")
    assert support.l2_kernel_arguments is not None
    return support


@pytest.mark.parametrize("model,count", MODELS)
def test_closed_form_gradient_and_hessian_match_central_differences(model, count, rng):
    support = _support(model, count)
    arguments = support.l2_kernel_arguments
    step = 1e-6
    for _ in range(5):
        d = rng.normal(size=6)
        d /= np.linalg.norm(d)
        h, gradient, hessian, force = l2_kernels.l2_derivatives(*arguments, d)
        assert h == pytest.approx(support.values(d[None])[0], rel=1e-14)
        assert h == pytest.approx(l2_kernels.l2_value(*arguments, d), rel=1e-15)
        fd_gradient = np.array([(l2_kernels.l2_value(*arguments, d + step * e) - l2_kernels.l2_value(*arguments, d - step * e)) / (2 * step) for e in np.eye(6)])
        fd_hessian = np.array([(l2_kernels.l2_derivatives(*arguments, d + step * e)[1] - l2_kernels.l2_derivatives(*arguments, d - step * e)[1]) / (2 * step) for e in np.eye(6)])
        np.testing.assert_allclose(gradient, fd_gradient, atol=1e-8 * max(1.0, np.abs(gradient).max()))
        np.testing.assert_allclose(hessian, fd_hessian, atol=1e-6 * max(1.0, np.abs(hessian).max()))
        # the gradient is G x*, x* the unit maximiser in closed form (Danskin)
        np.testing.assert_allclose(gradient, support.G @ force, atol=1e-14)
        assert np.linalg.norm(force) == pytest.approx(1.0, abs=1e-14)
        assert d @ support.G @ force == pytest.approx(h, rel=1e-13)


@pytest.mark.parametrize("model,count", MODELS)
def test_the_tangent_plane_step_reaches_clarabels_plane_minimum(model, count, rng):
    """The semismooth Newton step minimises h over the plane d . y = 1 as the Clarabel SOCP does
    (on the plane: the two normalised images may differ where the minimiser is not unique)."""
    support = _support(model, count)
    for _ in range(4):
        d = rng.normal(size=6)
        d /= np.linalg.norm(d)
        status, image, force = l2_kernels.l2_plane_step(*support.l2_kernel_arguments, d)
        reference, _ = wd.tangent_plane_step(support, d)
        assert status == l2_kernels.SOLVED
        ours, theirs = image / (image @ d), reference / (reference @ d)  # back onto the plane
        value = support.values(ours[None])[0]
        assert value <= support.values(theirs[None])[0] * (1 + 1e-8)
        assert value < support.values(d[None])[0]
        np.testing.assert_allclose(force, support.support(image)[1], atol=1e-12)


@pytest.mark.parametrize("model,count", MODELS)
def test_newton_on_the_sphere_polishes_to_rounding(model, count, rng):
    support = _support(model, count)
    arguments = support.l2_kernel_arguments
    for _ in range(3):
        status, value, direction, force, _ = l2_kernels.l2_search(*arguments, rng.normal(size=6), 20)
        assert status == l2_kernels.SOLVED and value > 0
        status, polished, d, x, _ = l2_kernels.l2_refine(*arguments, direction, 30)
        assert status == l2_kernels.SOLVED and polished <= value
        assert polished == pytest.approx(value, rel=1e-5)
        # stationary: G x* = h d (the tangent gradient vanishes), h never above a reference step's
        assert np.linalg.norm(support.G @ x - polished * d) < 1e-7
        step, _ = wd.tangent_plane_step(support, d)
        assert support.values(step[None])[0] >= polished * (1 - 1e-9)


@pytest.mark.parametrize("model,count", MODELS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_l2_search_agrees_with_the_reference_search(model, count, seed, monkeypatch):
    contacts = closed_grasp(model, count, seed=seed)
    compiled = wd.worst_direction(SupportFunction(contacts, "l2"))
    monkeypatch.setattr(wd, "COMPILED", False)
    reference = wd.worst_direction(SupportFunction(contacts, "l2"))
    # the same minimum, or a lower one (both are h at a unit direction: upper bounds on r)
    assert compiled.value <= reference.value * (1 + 1e-9)
    assert compiled.value == pytest.approx(reference.value, rel=1e-6)
    assert compiled.stationarity <= max(1e-7, 2 * reference.stationarity)


def test_soft_fingers_and_uncompiled_support_functions_keep_the_reference_path():
    assert SupportFunction(closed_grasp("sfce", 3), "l2").l2_kernel_arguments is None
    assert SupportFunction(closed_grasp("pcwf", 3), "l2", compiled=False).l2_kernel_arguments is None
    assert SupportFunction(closed_grasp("pcwf", 3), "l1").l2_kernel_arguments is None


def test_a_grasp_without_force_closure_is_zero_on_the_compiled_path():
    contacts = closed_grasp("pcwf", 3)
    # every normal on one side: h vanishes on a direction, the search reports 0
    from graspplan.contacts import ContactSet

    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    points = contacts.points.copy()
    open_contacts = ContactSet.uniform(points, normals, "pcwf", mu=0.3, torque_scale=1.5)
    worst = wd.worst_direction(SupportFunction(open_contacts, "l2"))
    assert worst.value == 0.0


def test_checked_and_trusted_contact_sets_give_the_kernels_the_same_argument_types():
    """numba compiles a kernel once per argument types, read-only arrays included: a checked
    ContactSet's mu is read-only where a flow's trusted one is not, and each kernel compiled twice
    in a process that saw both, until the support function passed copies of its own."""
    import numba

    checked = closed_grasp("pcwf", 3)
    trusted = type(checked).trusted(
        checked.points.copy(), checked.normals.copy(), checked.models, checked.mu.copy(), checked.torsion_mu.copy(), checked.torque_scale
    )
    assert not checked.mu.flags.writeable and trusted.mu.flags.writeable
    types = [[numba.typeof(a) for a in SupportFunction(c, "l2").l2_kernel_arguments] for c in (checked, trusted)]
    assert types[0] == types[1]
    assert SupportFunction(checked, "l2").l2_kernel_arguments[2].base is None  # a copy: never the set's own mu
