"""The contact models' one home (graspplan/contact_models.py): every model implements every
operation, and each operation agrees with an independent computation of the same number."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from graspplan import cones
from graspplan.contact_models import MODELS, ContactBehaviour, ContactModel, groups
from graspplan.contacts import ContactSet, cone_axis, grasp_map, grasp_map_adjoint
from graspplan.cone_codes import NONNEG, SOC
from graspplan.vectors import tangent_bases, tangent_frames

FRICTION = {"fpc": {}, "pcwf": {"mu": 0.7}, "sfce": {"mu": 0.7, "torsion_mu": 0.4}}
OPERATIONS = sorted(ContactBehaviour.__abstractmethods__)
ATTRIBUTES = ("size", "frictions", "cone_kind", "barrier_degree", "l2_kernel_code", "l1_pyramid")


def contact_set(model: str, count: int = 3, seed: int = 0) -> ContactSet:
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(count, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return ContactSet.uniform(rng.normal(size=(count, 3)), normals, model, torque_scale=1.3, **FRICTION[model])


def test_every_model_implements_every_operation():
    assert set(MODELS) == set(ContactModel)
    assert len(OPERATIONS) >= 20
    for model in ContactModel:
        behaviour = model.behaviour
        assert behaviour is MODELS[model] and isinstance(behaviour, ContactBehaviour)
        cls = type(behaviour)
        assert not inspect.isabstract(cls), f"{cls.__name__} leaves {sorted(cls.__abstractmethods__)} open"
        for name in OPERATIONS:
            owner = next(k for k in cls.__mro__ if name in vars(k))
            assert owner is not ContactBehaviour, f"{cls.__name__}.{name} is the abstract declaration"
        for name in ATTRIBUTES:
            assert hasattr(behaviour, name), f"{cls.__name__} has no {name}"
        assert model.size == behaviour.size
        assert set(behaviour.frictions) <= {"mu", "torsion_mu"}
        assert behaviour.cone_kind in (NONNEG, SOC)


def test_the_models_state_the_papers_numbers():
    """Sizes, friction fields and cone kinds of MATH.md section 2."""
    table = {model.value: (b.size, b.frictions, b.cone_kind, b.barrier_degree) for model, b in MODELS.items()}
    assert table == {
        "fpc": (1, (), NONNEG, 1),
        "pcwf": (3, ("mu",), SOC, 2),
        "sfce": (4, ("mu", "torsion_mu"), SOC, 2),
    }


def test_friction_checks_name_the_missing_coefficient():
    with pytest.raises(ValueError, match="contact 0: mu must be > 0 for pcwf"):
        ContactSet.uniform(np.zeros((1, 3)), [[0.0, 0.0, 1.0]], "pcwf", mu=0.0)
    with pytest.raises(ValueError, match="contact 0: torsion_mu must be > 0 for sfce"):
        ContactSet.uniform(np.zeros((1, 3)), [[0.0, 0.0, 1.0]], "sfce", mu=0.5, torsion_mu=0.0)
    ContactSet.uniform(np.zeros((1, 3)), [[0.0, 0.0, 1.0]], "fpc", mu=0.0)  # no friction needed


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_grasp_map_columns_are_the_wrench_formula(model):
    """``G x`` is ``sum_i (f_i, (p_i x f_i + tau_i nu_i) / L)`` with forces read by the model."""
    contacts = contact_set(model)
    x = np.random.default_rng(1).normal(size=contacts.offsets[-1])
    force, torsion = cones.forces(contacts, x)
    nu = contacts.inward
    expected = np.concatenate([force.sum(0), (np.cross(contacts.points, force) + torsion[:, None] * nu).sum(0) / 1.3])
    assert np.allclose(grasp_map(contacts) @ x, expected, atol=1e-12)
    # xi^T x is the total normal force
    assert cone_axis(contacts) @ x == pytest.approx(float(np.sum(force * nu)), abs=1e-12)


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_the_adjoint_is_the_derivative_of_the_grasp_map(model):
    """``grasp_map_adjoint`` against central differences of ``<C, G> + c_xi . xi``."""
    contacts = contact_set(model)
    rng = np.random.default_rng(2)
    n = contacts.offsets[-1]
    C, c_xi = rng.normal(size=(6, n)), rng.normal(size=n)

    def f(points, normals):
        moved = ContactSet.trusted(points, normals, contacts.models, contacts.mu, contacts.torsion_mu, 1.3)
        return float(np.sum(C * grasp_map(moved)) + c_xi @ cone_axis(moved))

    grad_p, grad_n = grasp_map_adjoint(contacts, C, c_xi)
    h = 1e-6
    for i in range(contacts.count):
        for axis in range(3):
            e = np.zeros((contacts.count, 3))
            e[i, axis] = h
            dp = (f(contacts.points + e, contacts.normals) - f(contacts.points - e, contacts.normals)) / (2 * h)
            dn = (f(contacts.points, contacts.normals + e) - f(contacts.points, contacts.normals - e)) / (2 * h)
            assert grad_p[i, axis] == pytest.approx(dp, abs=1e-7)
            assert grad_n[i, axis] == pytest.approx(dn, abs=1e-7)


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_projection_is_the_moreau_decomposition(model):
    """``P(y)`` lies in FC, ``y - P(y)`` in the polar cone, and they are orthogonal per contact
    (the KKT conditions of the projection, checked with the cone's closed-form membership)."""
    contacts = contact_set(model, count=4)
    Y = 2.0 * np.random.default_rng(3).normal(size=(200, contacts.offsets[-1]))
    P = cones.project(contacts, Y)
    for y, p in zip(Y, P):
        assert np.all(cones.cone_value(contacts, p) >= -1e-9)
        assert np.all(cones.polar_margin(contacts, y - p) >= -1e-9)
        for j, end in zip(contacts.offsets[:-1], contacts.offsets[1:]):
            assert abs(p[j:end] @ (y - p)[j:end]) <= 1e-9 * (1 + y[j:end] @ y[j:end])
    assert np.allclose(cones.project(contacts, Y[7]), P[7], rtol=0, atol=1e-13)  # one vector or a batch alike


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_inscribed_radius_ball_lies_in_the_cone(model):
    contacts = contact_set(model)
    rng = np.random.default_rng(4)
    n = contacts.offsets[-1]
    x = cones.project(contacts, rng.normal(size=n)) + 0.5 * cone_axis(contacts)  # strictly inside
    radius = cones.inscribed_radius(contacts, x)
    assert np.all(radius > 0)
    for _ in range(200):
        step = rng.normal(size=n)
        for i, (j, end) in enumerate(zip(contacts.offsets[:-1], contacts.offsets[1:])):
            block = step[j:end]
            step[j:end] = 0.999 * radius[i] * block / np.linalg.norm(block)
        assert np.all(cones.cone_value(contacts, x + step) >= -1e-12)
    # and the Lipschitz constant bounds how fast s - N changes
    lipschitz = np.array([m.behaviour.cone_lipschitz(contacts.mu[i], contacts.torsion_mu[i]) for i, m in enumerate(contacts.models)])
    for _ in range(100):
        step = 1e-3 * rng.normal(size=n)
        change = np.abs(cones.cone_value(contacts, x + step) - cones.cone_value(contacts, x))
        lengths = np.array([np.linalg.norm(step[j:end]) for j, end in zip(contacts.offsets[:-1], contacts.offsets[1:])])
        assert np.all(change <= lipschitz * lengths * (1 + 1e-9))


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_slice_support_and_its_dual_norm_map_agree(model):
    """The slice's support in closed form, the maximiser the model returns, and ``nu~ . c + |B c|``
    with the model's dual-norm map: three routes to one number."""
    contacts = contact_set(model)
    rng = np.random.default_rng(5)
    bases = tangent_bases(contacts.inward)
    for _ in range(50):
        c = rng.normal(size=contacts.offsets[-1])
        value, argmax = cones.slice_support(contacts, c)
        for i, m in enumerate(contacts.models):
            j, end = contacts.offsets[i], contacts.offsets[i + 1]
            b = m.behaviour
            B = b.dual_norm_maps(bases[i : i + 1], contacts.mu[i : i + 1], contacts.torsion_mu[i : i + 1])[0]
            raw = b.normal_parts(contacts.inward[i : i + 1])[0] @ c[j:end] + np.linalg.norm(B @ c[j:end])
            assert value[i] == pytest.approx(max(raw, 0.0), abs=1e-12)
            if raw > 0:
                assert c[j:end] @ argmax[j:end] == pytest.approx(raw, abs=1e-12)
        inside = cones.components(contacts, argmax)
        assert np.all(cones.cone_value(contacts, argmax) >= -1e-12) and np.all(inside[0] <= 1 + 1e-12)


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_cone_map_membership_is_the_closed_form(model):
    """``M y`` in the standard cone exactly when ``s - N(y) >= 0``."""
    contacts = contact_set(model)
    frames = tangent_frames(contacts.inward)
    rng = np.random.default_rng(6)
    for i, m in enumerate(contacts.models):
        b = m.behaviour
        M = b.cone_map(contacts.inward[i], frames[i], contacts.mu[i], contacts.torsion_mu[i])
        one = ContactSet.trusted(contacts.points[i : i + 1], contacts.normals[i : i + 1], (m,), contacts.mu[i : i + 1],
                                 contacts.torsion_mu[i : i + 1], 1.3)
        for y in rng.normal(size=(300, b.size)):
            z = M @ y
            member = z[0] >= 0 if b.cone_kind == NONNEG else z[0] >= np.linalg.norm(z[1:])
            value = cones.cone_value(one, y)[0]
            if abs(value) > 1e-9:
                assert member == (value > 0)


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_barrier_is_the_log_det_with_its_derivatives(model):
    """``log D`` against MATH.md's table, its gradient and Hessian against central differences."""
    contacts = contact_set(model, count=1)
    b = contacts.models[0].behaviour
    nu, mu, mt = contacts.inward[0], contacts.mu[0], contacts.torsion_mu[0]
    Q, R = b.barrier_matrices(nu, mu, mt)
    x = cones.project(contacts, np.random.default_rng(7).normal(size=b.size)) + 0.8 * cone_axis(contacts)
    s, tangential, torsion = (v[0] for v in cones.components(contacts, x))
    t = np.linalg.norm(tangential)
    expected = {
        "fpc": lambda: np.log(s),
        "pcwf": lambda: np.log(mu**2 * s**2 - t**2),
        "sfce": lambda: np.log(s**2 - t**2 / mu**2 - torsion**2 / mt**2),
    }[model]()
    log_value, g, H = b.barrier(x, Q, nu)
    assert log_value == pytest.approx(expected, rel=1e-12)
    if Q is not None:
        assert np.allclose(Q @ R, np.eye(b.size), atol=1e-12)
    h = 1e-6
    for axis in range(b.size):
        e = np.zeros(b.size)
        e[axis] = h
        up, down = b.barrier(x + e, Q, nu), b.barrier(x - e, Q, nu)
        assert -g[axis] == pytest.approx(-(up[0] - down[0]) / (2 * h), abs=1e-6)  # d(-log D)
        assert np.allclose(H[:, axis], -(up[1] - down[1]) / (2 * h), atol=1e-5)
    assert b.barrier(-x, Q, nu) is None  # outside the cone


def test_groups_follow_the_model_order_and_cover_every_contact():
    models = (ContactModel.PCWF, ContactModel.FPC, ContactModel.SFCE, ContactModel.FPC)
    found = groups(models)
    assert [b for b, _, _ in found] == [MODELS[ContactModel.FPC], MODELS[ContactModel.PCWF], MODELS[ContactModel.SFCE]]
    assert [list(members) for _, members, _ in found] == [[1, 3], [0], [2]]
    assert [c.tolist() for _, _, c in found] == [[[3], [8]], [[0, 1, 2]], [[4, 5, 6, 7]]]


class _Number(float):
    """A float with the interval type's ``square`` (what dual_residual may use)."""

    def square(self):
        return _Number(self * self)

    def __add__(self, other):
        return _Number(float(self) + other)

    __radd__ = __add__

    def __sub__(self, other):
        return _Number(float(self) - other)

    def __rsub__(self, other):
        return _Number(other - float(self))

    def __mul__(self, other):
        return _Number(float(self) * other)

    __rmul__ = __mul__


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_the_dual_residual_is_the_grasp_maps(model):
    """|xi_i - G_i^T y|^2 from the model's closed form against the grasp map and cone axis."""
    contacts = contact_set(model, count=3, seed=7)
    rng = np.random.default_rng(8)
    y = rng.normal(size=6)
    G, xi = grasp_map(contacts), cone_axis(contacts)
    offsets = contacts.offsets
    behaviour = ContactModel(model).behaviour
    for i in range(contacts.count):
        block = slice(offsets[i], offsets[i + 1])
        expected = float(np.sum((xi[block] - G[:, block].T @ y) ** 2))
        p = [_Number(v) for v in contacts.points[i]]
        nu = [_Number(v) for v in -contacts.normals[i]]
        value = behaviour.dual_residual(p, nu, [_Number(v) for v in y[:3]], [_Number(v) for v in y[3:]], 1.0 / contacts.torque_scale)
        assert float(value) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce"])
def test_the_dual_slice_support_is_the_grasp_maps(model):
    """raw_i = q . nu + |v| from the model's parts against ``G_i^T d`` and the cones' slice
    support (another route: the stacked dual vector split by the model)."""
    contacts = contact_set(model, count=3, seed=9)
    rng = np.random.default_rng(10)
    behaviour = ContactModel(model).behaviour
    inverse = 1.0 / contacts.torque_scale
    for _ in range(5):
        d = rng.normal(size=6)
        expected = cones.slice_support(contacts, grasp_map(contacts).T @ d)[0]
        for i in range(contacts.count):
            p, nu = contacts.points[i], -contacts.normals[i]
            q = d[:3] + np.cross(d[3:], p) * inverse
            along, vector = behaviour.dual_slice_parts(list(q), list(nu), d[3:] @ nu * inverse, contacts.mu[i], contacts.torsion_mu[i])
            raw = along + np.sqrt(sum(v * v for v in vector))
            assert max(float(raw), 0.0) == pytest.approx(expected[i], rel=1e-10, abs=1e-12)
