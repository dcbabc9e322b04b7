"""The overhead cuts of the epsilon evaluation give the same numbers, bit for bit, as the code
they replaced (docs/speed.md, branch speed3). Each former computation is kept here, verbatim, as
the reference; every comparison is exact (``np.array_equal`` and the signs of zeros)."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan.contacts import ContactSet, grasp_map_adjoint
from graspplan.quality.epsilon import tangent_plane
from graspplan.quality.epsilon import worst_direction as wd
from graspplan.quality.epsilon.functions import epsilon_gradient
from graspplan.quality.epsilon.support_function import Budget, SupportFunction
from graspplan.vectors import cross, tangent_bases

MODEL_SETS = [("fpc",) * 7, ("pcwf",) * 3, ("pcwf",) * 5, ("sfce",) * 3, ("pcwf", "fpc", "sfce"),
              ("fpc", "pcwf", "pcwf", "sfce", "fpc"), ("pcwf",) * 18, ("sfce", "pcwf") * 9]  # fmt: skip


def _random_contacts(rng, models) -> ContactSet:
    k = len(models)
    points = rng.normal(size=(k, 3)) * rng.uniform(0.2, 2.0)
    normals = rng.normal(size=(k, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    return ContactSet(points, normals, models, rng.uniform(0.2, 1.5, k), rng.uniform(0.05, 0.6, k), rng.uniform(0.5, 2.0))


def _identical(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b))


# -- the former computations (main before branch speed3) ----------------------------------------
def _former_seed_directions(support, starts=None):
    U = np.linalg.svd(support.G, full_matrices=True)[0]
    blocks = [U.T[::-1], -U.T[::-1], np.eye(6), -np.eye(6), wd._fixed_directions()]
    blocks.append(wd.apex_directions(support))
    if starts is not None:
        blocks.insert(0, np.atleast_2d(np.asarray(starts, dtype=float)))
    seeds = np.vstack(blocks)
    return seeds / np.linalg.norm(seeds, axis=1)[:, None]


def _former_gradient(contacts, support, direction, force):
    grad_p, grad_n = grasp_map_adjoint(contacts, np.outer(direction, force))
    c = direction @ support.G
    nu = -contacts.normals
    offsets = contacts.offsets
    for i, model in enumerate(contacts.models):
        j, end = offsets[i], offsets[i + 1]
        # the models' former cone_rotation: zeros for FPC, (c_f x x_f) x nu for PCWF and SFCE
        grad_n[i] += np.zeros(3) if model.size == 1 else cross(cross(c[j:end][:3], force[j:end][:3]), nu[i])
    return grad_p, grad_n


def _former_support_arrays(contacts):
    """SupportFunction.__init__'s per-contact loop: (normal_parts, B, a, M)."""
    G = np.array(contacts.grasp)
    k, offsets, nu = contacts.count, contacts.offsets, -contacts.normals
    normal_parts, Bs, a, M = [], [], np.zeros((k, 6)), np.zeros((k, 3, 6))
    tangents = tangent_bases(nu)
    for i, model in enumerate(contacts.models):
        block = G[:, offsets[i] : offsets[i + 1]]
        mu, torsion_mu, size = contacts.mu[i], contacts.torsion_mu[i], model.size
        # the models' former normal_part and dual_norm_map (FPC size 1, PCWF 3, SFCE 4)
        normal_part = {1: np.ones(1), 3: np.array(nu[i], dtype=float), 4: np.concatenate([nu[i], [0.0]])}[size]
        B = {1: np.zeros((0, 1)), 3: mu * tangents[i].T, 4: np.zeros((3, 4))}[size]
        if size == 4:
            B[:2, :3] = mu * tangents[i].T
            B[2, 3] = torsion_mu
        normal_parts.append(normal_part)
        Bs.append(B)
        a[i] = block @ normal_part
        rows = B @ block.T
        M[i, : len(rows)] = rows
    return normal_parts, Bs, a, M


# -- the tests ----------------------------------------------------------------------------------
@pytest.mark.parametrize("models", MODEL_SETS, ids=lambda m: "-".join(sorted(set(m))) + f"-{len(m)}")
def test_seed_directions_are_the_former_ones(models):
    rng = np.random.default_rng(len(models))
    for _ in range(4):
        contacts = _random_contacts(rng, models)
        for budget in Budget:
            support = SupportFunction(contacts, budget)
            for starts in (None, rng.normal(size=6), rng.normal(size=(3, 6))):
                assert _identical(wd.seed_directions(support, starts), _former_seed_directions(support, starts))


def test_unit_rows_do_not_depend_on_the_rows_beside_them():
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(300, 6)) * rng.uniform(1e-3, 1e3, size=(300, 1))
    whole = wd._unit_rows(rows)
    assert _identical(np.vstack([wd._unit_rows(rows[i : i + 1]) for i in range(300)]), whole)
    assert _identical(np.vstack([wd._unit_rows(rows[:7]), wd._unit_rows(rows[7:])]), whole)
    fixed = wd._fixed_seeds()
    assert not fixed.flags.writeable and _identical(fixed, wd._unit_rows(np.vstack([np.eye(6), -np.eye(6), wd._fixed_directions()])))


def test_the_raced_seeds_distance_is_the_former_constant():
    assert wd._DISTINCT == np.cos(0.3)


@pytest.mark.parametrize("models", MODEL_SETS, ids=lambda m: "-".join(sorted(set(m))) + f"-{len(m)}")
def test_epsilon_gradient_is_the_former_per_contact_loop(models):
    rng = np.random.default_rng(10 + len(models))
    for trial in range(6):
        contacts = _random_contacts(rng, models)
        support = SupportFunction(contacts, Budget.L1)
        direction = rng.normal(size=6)
        direction /= np.linalg.norm(direction)
        force = rng.normal(size=contacts.offsets[-1])
        if trial == 0:
            force[::2] = 0.0  # exact zeros (and signed zeros) in the products
            direction[:3] = -0.0
        new, former = epsilon_gradient(contacts, support, direction, force), _former_gradient(contacts, support, direction, force)
        assert _identical(new[0], former[0]) and _identical(new[1], former[1])


@pytest.mark.parametrize("budget", list(Budget))
def test_refine_reference_without_steps_returns_the_closed_form_force(budget):
    rng = np.random.default_rng(5)
    contacts = _random_contacts(rng, ("pcwf", "sfce", "fpc", "pcwf"))
    support = SupportFunction(contacts, budget, compiled=False)
    d0 = rng.normal(size=6)
    value, direction, force, steps = wd.refine_reference(support, d0, max_steps=0)
    d = d0 / np.linalg.norm(d0)
    assert steps == 0 and _identical(direction, d) and value == float(support.values(d[None, :])[0])
    assert value > 0 and not wd._not_closed(support, d)  # the branch that returns a force
    assert _identical(force, support.support(d)[1])


def test_length_is_numpys_norm():
    rng = np.random.default_rng(8)
    vectors = [rng.normal(size=size) * scale for size in (1, 3, 6, 7, 9, 40) for scale in (1e-300, 1e-8, 1.0, 1e8, 1e120)]
    vectors += [np.zeros(6), -np.zeros(6), np.array([np.inf, 1.0]), np.array([np.nan, 1.0]), np.array([1e200, 1e200])]
    for v in vectors:
        with np.errstate(over="ignore"):  # the last one overflows to inf on both routes
            assert _identical(wd._length(v), np.linalg.norm(v)) or (np.isnan(wd._length(v)) and np.isnan(np.linalg.norm(v)))
    assert wd._length([3, 4]) == 5.0 and wd._length(np.arange(4).reshape(2, 2)) == np.linalg.norm(np.arange(4).reshape(2, 2))


@pytest.mark.parametrize("model", ["fpc", "pcwf", "sfce", None])
def test_support_function_arrays_are_the_former_per_contact_ones(model):
    """One model: the batched products (one BLAS call per contact on the same views of G); mixed
    models (None): the per-contact loop itself."""
    rng = np.random.default_rng({"fpc": 1, "pcwf": 2, "sfce": 3, None: 4}[model])
    for k in list(range(1, 13)) + [16, 17, 30]:
        for _ in range(6):
            models = (model,) * k if model is not None else tuple(rng.choice(["fpc", "pcwf", "sfce"], size=k))
            contacts = _random_contacts(rng, models)
            if rng.random() < 0.3:  # normals along the axes and zero coordinates: exact zeros in G
                contacts = ContactSet(np.round(contacts.points), np.eye(3)[rng.integers(0, 3, k)] * rng.choice([-1.0, 1.0], (k, 1)),
                                      contacts.models, contacts.mu, contacts.torsion_mu, 1.0)
            support = SupportFunction(contacts, Budget.L1)
            normal_parts, Bs, a, M = _former_support_arrays(contacts)
            assert _identical(support.a, a) and _identical(support.M, M) and support.a.flags.c_contiguous
            assert len(support.normal_parts) == len(support.B) == k
            for i in range(k):
                assert _identical(support.normal_parts[i], normal_parts[i]) and _identical(support.B[i], Bs[i])


def _former_slice_plane_data(support):
    """plane_data's L1 / LINF branch as it was: one block per cone, stacked."""
    from graspplan.solvers.conic_form import NONNEG, SOC, ZERO

    k = support.contacts.count
    rows, kinds, sizes, blocks = [], [], [], []
    count = [0]

    def add(block, kind):
        rows.append(block)
        kinds.append(kind)
        sizes.append(len(block))
        count[0] += len(block)

    ts = k if support.budget is Budget.LINF else 1
    nz = 6 + ts
    q = np.zeros(nz)
    q[6:] = 1.0
    head = np.zeros((1, nz))
    head[0, :6] = 1.0
    add(head, ZERO)
    region = np.zeros((7, nz))
    region[1:, :6] = -np.eye(6)
    add(region, SOC)
    for i in range(k):
        m = len(support.B[i])
        block = np.zeros((1 + m, nz))
        block[0, :6] = support.a[i]
        block[0, 6 + (i if ts > 1 else 0)] = -1.0
        block[1:, :6] = -support.M[i, :m]
        blocks.append(count[0])
        add(block, SOC if m else NONNEG)
    block = np.zeros((ts, nz))
    block[:, 6:] = -np.eye(ts)
    add(block, NONNEG)
    b = np.zeros(count[0])
    b[0] = 1.0
    b[1] = tangent_plane._PLANE_RADIUS
    return q, np.vstack(rows), b, kinds, sizes, blocks


@pytest.mark.parametrize("models", MODEL_SETS, ids=lambda m: "-".join(sorted(set(m))) + f"-{len(m)}")
def test_the_slice_budgets_plane_data_is_the_former_stack(models):
    rng = np.random.default_rng(20 + len(models))
    for _ in range(3):
        contacts = _random_contacts(rng, models)
        for budget in (Budget.L1, Budget.LINF):
            support = SupportFunction(contacts, budget)
            data, former = wd.plane_data(support), _former_slice_plane_data(support)
            for new, old in zip((data.q, data.A, data.b, data.kinds, data.sizes, data.blocks), former):
                assert _identical(new, np.asarray(old, dtype=np.asarray(new).dtype))
            assert data.A.flags.c_contiguous and data.kinds.dtype == data.sizes.dtype == data.blocks.dtype == np.int64


@pytest.mark.parametrize("models", MODEL_SETS[:6], ids=lambda m: "-".join(sorted(set(m))) + f"-{len(m)}")
def test_one_contacts_cone_rotation_is_its_former_formula(models):
    """cone_rotation (the margin's per-contact term) is now cone_rotations of one row."""
    rng = np.random.default_rng(30 + len(models))
    contacts = _random_contacts(rng, models)
    nu, offsets = -contacts.normals, contacts.offsets
    c, y = rng.normal(size=offsets[-1]), rng.normal(size=offsets[-1])
    for i, model in enumerate(contacts.models):
        j, end = offsets[i], offsets[i + 1]
        former = np.zeros(3) if model.size == 1 else cross(cross(c[j:end][:3], y[j:end][:3]), nu[i])
        assert _identical(model.behaviour.cone_rotation(c[j:end], y[j:end], nu[i]), former)
