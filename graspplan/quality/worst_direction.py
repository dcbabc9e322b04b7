"""The worst-case direction ``r = min_{|d| = 1} h(d)`` (MATH.md section 4), a nonconvex problem.

Strategy (measured in ``benchmarks/bench_epsilon.py``):

1. *Screening*: h is evaluated in closed form at a fixed set of seed directions at once (warm
   starts given by the caller, plus or minus the left singular vectors of G, plus or minus the
   axes, 128 fixed random directions).
2. *Tangent-plane iteration* from the best few mutually distant seeds:
   ``d <- y / |y|`` with ``y = argmin { h(y) : d . y = 1 }``, an SOCP with exact cones solved by
   Clarabel. As h is convex and 1-homogeneous and d is feasible, ``h(y/|y|) <= h(y) <= h(d)``:
   every step decreases h, and d stays put only where it is stationary on the sphere (the
   subproblem's multiplier is then ``h(d)`` and its dual solution a subgradient ``G x*`` with
   ``G x* = h(d) d``). In practice two or three steps reach the value to 1e-10 relative,
   including at kinks (several contacts active, or a contact at its cone's apex, where no
   smooth Newton method applies).

The subproblem's dual gives the maximising force ``x*`` in ``FC ∩ U`` with ``d*^T G x* = r``,
from which Danskin's theorem gives the gradient of r (see ``epsilon.py``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..contacts import ContactModel
from ..errors import SolverError
from .support import Budget, SupportFunction


@dataclass(frozen=True, eq=False)
class WorstDirection:
    """A worst unit direction, locally optimal and the best of the screened seeds.

    Attributes
    ----------
    value : float
        ``h(d*)`` in closed form at ``direction``: an upper bound on r, equal to r at the global
        minimiser (see :mod:`graspplan.quality.hull` for the certified lower bound).
    direction : (6,) float
        Unit wrench direction d*.
    force : (n,) float
        A maximising force ``x*`` in ``FC ∩ U`` with ``G x* ~ value d*`` (from the dual).
    steps : int
        Tangent-plane steps over all refined seeds.
    stationarity : float
        ``|G x* - value d*|`` (0 at an exact stationary point).
    """

    value: float
    direction: np.ndarray
    force: np.ndarray
    steps: int
    stationarity: float


@functools.lru_cache(maxsize=1)
def _fixed_directions(count: int = 128) -> np.ndarray:
    rng = np.random.default_rng(20260101)
    directions = rng.normal(size=(count, 6))
    return directions / np.linalg.norm(directions, axis=1)[:, None]


def seed_directions(support: SupportFunction, starts=None) -> np.ndarray:
    """Candidate unit directions: warm starts, +-left singular vectors of G, +-axes, fixed ones."""
    U = np.linalg.svd(support.G, full_matrices=True)[0]
    blocks = [U.T[::-1], -U.T[::-1], np.eye(6), -np.eye(6), _fixed_directions()]
    if starts is not None:
        blocks.insert(0, np.atleast_2d(np.asarray(starts, dtype=float)))
    seeds = np.vstack(blocks)
    return seeds / np.linalg.norm(seeds, axis=1)[:, None]


def _not_closed(support: SupportFunction, d: np.ndarray) -> bool:
    """True when every contact's slice support at d is <= 0: h(d) = 0 for every budget."""
    return bool(np.all(support.raw(d[None, :])[0] <= 0.0))


def refine(support: SupportFunction, d0: np.ndarray, max_steps: int = 20, tolerance: float = 1e-10, memory: int = 3):
    """Tangent-plane iteration from ``d0`` until h stops decreasing (relative ``tolerance``).

    Near a smooth or symmetric minimiser the iteration converges linearly (like inverse
    iteration), so it is accelerated by Anderson mixing of the last ``memory`` steps: the
    combination of the step images with the smallest combined residual is tried, and kept only
    when it lowers h below the plain step (h is exact, so the safeguard is sound).

    Returns
    -------
    value, direction, force, steps
    """
    d = d0 / np.linalg.norm(d0)
    h = float(support.values(d[None, :])[0])
    force = support.support(d)[1]
    steps = 0
    images, residuals = [], []
    while steps < max_steps and h > 0:
        image, image_force = tangent_plane_step(support, d)
        steps += 1
        image_value = float(support.values(image[None, :])[0])
        if not image_value < h:
            # d is stationary to the solver's precision: keep d, take the subgradient found there
            force = image_force
            break
        start_value = h
        images.append(image)
        residuals.append(image - d)
        images, residuals = images[-memory:], residuals[-memory:]
        d, h, force = image, image_value, image_force
        if len(images) > 1:
            R = np.array(residuals)
            # min |sum a_i r_i| with sum a_i = 1
            gram = R @ R.T + 1e-14 * np.eye(len(R)) * float(np.trace(R @ R.T))
            weights = np.linalg.solve(gram, np.ones(len(R)))
            weights /= weights.sum()
            mixed = weights @ np.array(images)
            norm = np.linalg.norm(mixed)
            if norm > 0:
                mixed /= norm
                mixed_value = float(support.values(mixed[None, :])[0])
                if mixed_value < h:
                    d, h = mixed, mixed_value
                    force = None  # the dual force of the next step will belong to d
        if start_value - h <= tolerance * h:
            break
    if h <= 0 or _not_closed(support, d):
        return 0.0, d, np.zeros(support.G.shape[1]), steps
    if force is None:
        image, force = tangent_plane_step(support, d)
        steps += 1
        image_value = float(support.values(image[None, :])[0])
        if image_value < h:
            d, h = image, image_value
    return h, d, force, steps


def worst_direction(support: SupportFunction, starts=None, refinements: int = 4, trial_steps: int = 3) -> WorstDirection:
    """Minimise h over the unit sphere: screening of seed directions, then local refinement.

    The best screened seed is refined fully; the next ``refinements - 1`` mutually distant seeds
    (angle above 0.3 rad) get ``trial_steps`` steps first and are refined fully only if they
    then beat the best value found (a race that keeps the cost near one refinement).

    Parameters
    ----------
    support : SupportFunction
    starts : (m, 6) float, optional
        Warm-start directions (a previous d*), screened with the others.
    refinements : int
    trial_steps : int
    """
    seeds = seed_directions(support, starts)
    values = support.values(seeds)
    order = np.argsort(values, kind="stable")
    if values[order[0]] <= 0 and _not_closed(support, seeds[order[0]]):
        d = seeds[order[0]]
        return WorstDirection(0.0, d, np.zeros(support.G.shape[1]), 0, 0.0)
    chosen = []
    for index in order:
        if all(seeds[index] @ seeds[j] < np.cos(0.3) for j in chosen):
            chosen.append(index)
        if len(chosen) >= refinements:
            break
    best = refine(support, seeds[chosen[0]])
    total = best[3]
    for index in chosen[1:]:
        if best[0] <= 0:
            break
        trial = refine(support, seeds[index], max_steps=trial_steps)
        total += trial[3]
        if trial[0] < best[0]:
            trial = refine(support, trial[1])
            total += trial[3]
            if trial[0] < best[0]:
                best = trial
    value, direction, force, _ = best
    stationarity = float(np.linalg.norm(support.G @ force - value * direction))
    return WorstDirection(value, direction, force, total, stationarity)


# -- one exact tangent-plane step (SOCP) ---------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _PlaneProblem:
    """Clarabel data of ``min h(y) s.t. d . y = 1`` with d in row 0 (set per step), built once."""

    P: object
    q: np.ndarray
    A: object
    b: np.ndarray
    cones: list
    settings: object
    positions: np.ndarray  # entries of A.data holding row 0 (the plane's normal d)
    blocks: list  # per contact: first row of its cone block


_PLANE_RADIUS = 10.0  # |y| <= 10 on the plane d . y = 1: inactive near a minimiser (y ~ d)


def _plane_problem(support: SupportFunction) -> _PlaneProblem:
    """Build the tangent-plane SOCP.

    L1 / LINF: ``z = (y, t)`` or ``(y, t_1..t_k)``, cones ``|M_i y| <= t_i - a_i . y`` and t >= 0.
    L2: ``z = (y, v, s)`` with ``|G^T y - v| <= s`` and v in the polar cone of FC (Moreau:
    ``|Proj_FC(c)| = dist(c, FC°)``). Both add the trust region ``|y| <= 10``, which keeps the
    problem bounded where h vanishes on an unbounded part of the plane (no force closure); the
    step still never increases h, as ``|y| >= 1`` on the plane.
    """
    import clarabel
    import scipy.sparse as sparse

    contacts = support.contacts
    k = contacts.count
    n = support.G.shape[1]
    rows, cones, blocks = [], [], []
    count = [0]

    def add(block, cone):
        rows.append(block)
        cones.append(cone)
        count[0] += len(block)

    if support.budget is Budget.L2:
        nz = 6 + n + 1
        q = np.zeros(nz)
        q[-1] = 1.0
    else:
        ts = k if support.budget is Budget.LINF else 1
        nz = 6 + ts
        q = np.zeros(nz)
        q[6:] = 1.0
    head = np.zeros((1, nz))
    head[0, :6] = 1.0  # placeholder for d
    add(head, clarabel.ZeroConeT(1))
    region = np.zeros((7, nz))  # |y| <= radius: keeps the problem bounded outside force closure
    region[1:, :6] = -np.eye(6)
    add(region, clarabel.SecondOrderConeT(7))
    if support.budget is Budget.L2:
        block = np.zeros((1 + n, nz))
        block[0, -1] = -1.0
        block[1:, :6] = -support.G.T
        block[1:, 6 : 6 + n] = np.eye(n)
        blocks.append(count[0])
        add(block, clarabel.SecondOrderConeT(1 + n))
        nu = -contacts.normals
        for i, model in enumerate(contacts.models):
            j = 6 + contacts.offsets[i]
            if model is ContactModel.FPC:
                block = np.zeros((1, nz))
                block[0, j] = 1.0
                add(block, clarabel.NonnegativeConeT(1))
                continue
            block = np.zeros((1 + len(support.B[i]), nz))
            block[0, j : j + 3] = nu[i]  # cone value -nu . v_f
            block[1:, j : j + model.size] = -support.B[i]  # dual norm of v's tangential part
            add(block, clarabel.SecondOrderConeT(len(block)))
    else:
        for i in range(k):
            m = len(support.B[i])
            block = np.zeros((1 + m, nz))
            block[0, :6] = support.a[i]
            block[0, 6 + (i if ts > 1 else 0)] = -1.0
            block[1:, :6] = -support.M[i, :m]
            blocks.append(count[0])
            add(block, clarabel.SecondOrderConeT(1 + m) if m else clarabel.NonnegativeConeT(1))
        block = np.zeros((ts, nz))
        block[:, 6:] = -np.eye(ts)
        add(block, clarabel.NonnegativeConeT(ts))
    A = sparse.csc_matrix(np.vstack(rows))
    A.sort_indices()
    positions = A.indptr[:6].copy()
    if not np.all(A.indices[positions] == 0):  # pragma: no cover - guaranteed by the dense row 0
        raise SolverError("tangent-plane problem: row 0 is not first in its columns")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = 1e-10
    settings.tol_gap_rel = 1e-10
    settings.tol_feas = 1e-10
    b = np.zeros(A.shape[0])
    b[0] = 1.0
    b[1] = _PLANE_RADIUS
    return _PlaneProblem(sparse.csc_matrix((nz, nz)), q, A, b, cones, settings, positions, blocks)


def tangent_plane_step(support: SupportFunction, d: np.ndarray):
    """``argmin { h(y) : d . y = 1 }`` normalised, and the maximising force from the dual.

    Returns
    -------
    direction : (6,) float
    force : (n,) float
        ``x*`` in ``FC ∩ U`` with ``G x* = eta d`` (eta the plane's multiplier, ``h`` at a stationary
        point): L1/LINF ``x_i = z0_i nu~_i - B_i^T zr_i`` from contact i's cone dual ``(z0_i, zr_i)``;
        L2 the dual of the norm cone.
    """
    import clarabel

    problem = support.cache.get("plane")
    if problem is None:
        problem = support.cache["plane"] = _plane_problem(support)
    problem.A.data[problem.positions] = d
    solution = clarabel.DefaultSolver(
        problem.P, problem.q, problem.A, problem.b, problem.cones, problem.settings
    ).solve()
    status = str(solution.status)
    if status not in ("Solved", "AlmostSolved"):
        raise SolverError(f"tangent-plane step of the worst direction: Clarabel {status}")
    x = np.asarray(solution.x)
    z = np.asarray(solution.z)
    y = x[:6]
    contacts = support.contacts
    offsets = contacts.offsets
    if support.budget is Budget.L2:
        start = problem.blocks[0] + 1
        force = -z[start : start + offsets[-1]]
    else:
        force = np.zeros(offsets[-1])
        for i, row in enumerate(problem.blocks):
            m = len(support.B[i])
            x_i = z[row] * support.normal_parts[i]
            if m:
                x_i = x_i - support.B[i].T @ z[row + 1 : row + 1 + m]
            force[offsets[i] : offsets[i + 1]] = x_i
    return y / np.linalg.norm(y), force
