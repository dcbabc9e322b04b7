"""Independent routes to the epsilon qualities (Clarabel programs written from the definitions)."""

from __future__ import annotations

import functools

import clarabel
import numpy as np
import scipy.sparse as sparse

from graspplan.contacts import ContactModel, ContactSet, grasp_map
from graspplan.surfaces import Ellipsoid


def _cone_rows(contacts: ContactSet, n_extra: int = 0):
    """Rows (A, b, cones) stating x in FC for the variable layout (x, extra)."""
    n = contacts.offsets[-1]
    rows, cones = [], []
    nu = -contacts.normals
    for i, model in enumerate(contacts.models):
        j = contacts.offsets[i]
        if model is ContactModel.FPC:
            row = np.zeros((1, n + n_extra))
            row[0, j] = -1.0
            rows.append(row)
            cones.append(clarabel.NonnegativeConeT(1))
            continue
        basis = np.linalg.svd(nu[i][:, None])[0][:, 1:]
        size = 3 if model is ContactModel.PCWF else 4
        block = np.zeros((size, n + n_extra))
        # s = (nu . f, (T^T f) / mu [, tau / mu_t]) in the second-order cone
        block[0, j : j + 3] = -nu[i]
        block[1:3, j : j + 3] = -basis.T / contacts.mu[i]
        if model is ContactModel.SFCE:
            block[3, j + 3] = -1.0 / contacts.torsion_mu[i]
        rows.append(block)
        cones.append(clarabel.SecondOrderConeT(size))
    return rows, cones


def _normal_rows(contacts: ContactSet, n_total: int):
    """(k, n_total) matrix of the normal forces s_i of x."""
    S = np.zeros((contacts.count, n_total))
    nu = -contacts.normals
    for i, model in enumerate(contacts.models):
        j = contacts.offsets[i]
        if model is ContactModel.FPC:
            S[i, j] = 1.0
        else:
            S[i, j : j + 3] = nu[i]
    return S


def _solve(q, rows, b, cones):
    A = sparse.csc_matrix(np.vstack(rows))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solution = clarabel.DefaultSolver(sparse.csc_matrix((len(q), len(q))), q, A, np.asarray(b, float), cones, settings).solve()
    assert str(solution.status) == "Solved", solution.status
    return solution


def support_by_program(contacts: ContactSet, budget: str, d: np.ndarray) -> float:
    """``max d^T G x s.t. x in FC, x in U`` by Clarabel."""
    G = grasp_map(contacts)
    n = G.shape[1]
    rows, cones = _cone_rows(contacts)
    b = [0.0] * sum(len(r) for r in rows)
    S = _normal_rows(contacts, n)
    if budget == "l1":
        rows.append(S.sum(axis=0)[None, :])
        cones.append(clarabel.NonnegativeConeT(1))
        b += [1.0]
    elif budget == "linf":
        rows.append(S)
        cones.append(clarabel.NonnegativeConeT(contacts.count))
        b += [1.0] * contacts.count
    else:
        block = np.zeros((1 + n, n))
        block[1:] = -np.eye(n)
        rows.append(block)
        cones.append(clarabel.SecondOrderConeT(1 + n))
        b += [1.0] + [0.0] * n
    solution = _solve(-(G.T @ d), rows, b, cones)
    return -solution.obj_val


def gauge_by_program(contacts: ContactSet, budget: str, w: np.ndarray) -> float:
    """``min budget(x) s.t. G x = w, x in FC`` (the gauge of K_U at w) by Clarabel."""
    G = grasp_map(contacts)
    n = G.shape[1]
    k = contacts.count
    if budget == "l1":
        extra = 0
    elif budget == "linf":
        extra = 1  # t >= s_i
    else:
        extra = 1  # t >= |x|
    rows, cones = _cone_rows(contacts, extra)
    b = [0.0] * sum(len(r) for r in rows)
    equality = np.zeros((6, n + extra))
    equality[:, :n] = G
    rows.insert(0, equality)
    cones.insert(0, clarabel.ZeroConeT(6))
    b = list(w) + b
    q = np.zeros(n + extra)
    S = _normal_rows(contacts, n + extra)
    if budget == "l1":
        q = S.sum(axis=0)
    elif budget == "linf":
        q[-1] = 1.0
        block = S.copy()
        block[:, -1] = -1.0
        rows.append(block)
        cones.append(clarabel.NonnegativeConeT(k))
        b += [0.0] * k
    else:
        q[-1] = 1.0
        block = np.zeros((1 + n, n + 1))
        block[0, -1] = -1.0
        block[1:, :n] = -np.eye(n)
        rows.append(block)
        cones.append(clarabel.SecondOrderConeT(1 + n))
        b += [0.0] * (1 + n)
    return _solve(q, rows, b, cones).obj_val


@functools.lru_cache(maxsize=None)
def closed_grasp(model: str, count: int, seed: int = 0, mu: float = 0.6, torque_scale: float = 1.5):
    """A force-closure contact set on the ellipsoid (1, 1.5, 2): random, found by a seeded search."""
    from graspplan.quality.epsilon.support_function import SupportFunction
    from graspplan.quality.epsilon.worst_direction import worst_direction

    rng = np.random.default_rng(seed)
    surface = Ellipsoid([1.0, 1.5, 2.0])
    for _ in range(2000):
        sample = surface.random(rng, count)
        contacts = ContactSet.uniform(sample.points, sample.normals, model, mu=mu, torsion_mu=0.3, torque_scale=torque_scale)
        if worst_direction(SupportFunction(contacts, "l1")).value > 0.02:
            return contacts
    raise AssertionError("no force-closure grasp found")


def poor_minimum(support, best, rng, seeds: int = 200, above: float = 1.02):
    """A local minimum of h more than ``above`` times ``best.value``, refined from random seeds
    (the first found); the test fails when none of ``seeds`` seeds reaches one."""
    from graspplan.quality.epsilon import worst_direction as wd

    for seed in rng.normal(size=(seeds, 6)):
        value, direction, force, steps = wd.refine(support, seed)
        if value > best.value * above:
            return wd.WorstDirection(value, direction, force, steps, 0.0)
    raise AssertionError(f"no second local minimum from {seeds} seeds")
