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
from which Danskin's theorem gives the gradient of r (see ``functions.py``).

Two implementations of the same iteration (``COMPILED`` chooses; the tests compare them):

* *compiled* (L1, LINF; :mod:`graspplan.quality.epsilon.kernels`): screening, the steps (a small
  primal-dual interior-point method to a relative gap of ``COMPILED_GAP``) and, for L1, a
  Newton polish of the winner's optimality conditions, which gives r and x* to rounding; LINF
  ends with reference steps;
* *compiled L2* (FPC and PCWF contacts; :mod:`graspplan.quality.epsilon.l2_kernels`): the steps
  by semismooth Newton on the closed-form h over the plane, and Newton's method on the sphere as
  the polish;
* *reference* (SFCE L2, and wherever a compiled solve or the polish fails): numpy and one
  Clarabel SOCP per step (:func:`refine_reference`, :mod:`graspplan.quality.epsilon.tangent_plane`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ... import native
from ...kernel_codes import L1, L2_SOLVED, LINF, SOLVED
from .support_function import Budget, SupportFunction
from .tangent_plane import PlaneData, _length, plane_data, tangent_plane_step


@dataclass(frozen=True, eq=False)
class WorstDirection:
    """A worst unit direction, locally optimal and the best of the screened seeds.

    Attributes
    ----------
    value : float
        ``h(d*)`` in closed form at ``direction``: an upper bound on r, equal to r at the global
        minimiser (see :mod:`graspplan.quality.epsilon.bracket` for the certified lower bound).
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


@functools.lru_cache(maxsize=8)
def _fixed_coefficients(dimension: int, count: int) -> np.ndarray:
    rng = np.random.default_rng(20261212 + dimension)
    coefficients = rng.normal(size=(count, dimension))
    return coefficients / np.linalg.norm(coefficients, axis=1)[:, None]


#: cosine of the least angle (0.3 rad) between two raced seeds
_DISTINCT = float(np.cos(0.3))
APEX_SEEDS = 48  # directions per contact in the subspace where its cone's apex is supporting
APEX_RACERS = 1  # apex seeds raced beside the ``refinements`` best of the others


def apex_directions(support: SupportFunction) -> np.ndarray:
    """Unit directions d with ``M_i d = 0`` for a contact i: the supporting hyperplane then
    contains contact i's whole friction disk.

    Minima with a contact at its apex are typical (for 3 contacts nearly always) and their
    basins can be narrow: random directions on the 5-sphere miss them, while the subspace
    ``null(M_i)`` (4-dimensional for PCWF) is small enough to cover.
    """
    if support.budget is Budget.L2:
        return np.zeros((0, 6))
    rows = np.array([len(B) for B in support.B])
    blocks = [np.zeros((0, 6))]
    for count in (2, 3):  # PCWF and SFCE contacts, each group in one stacked SVD
        members = np.flatnonzero(rows == count)
        if len(members) == 0:
            continue
        vt = np.linalg.svd(support.M[members, :count], full_matrices=True)[2]  # (m, 6, 6)
        bases = vt[:, count:, :]  # rows span null(M_i) (M_i has full rank on a real contact)
        blocks.append((_fixed_coefficients(6 - count, APEX_SEEDS) @ bases).reshape(-1, 6))
    directions = np.vstack(blocks)
    return np.vstack([directions, -directions])


def _unit_rows(directions: np.ndarray) -> np.ndarray:
    """Each row divided by its length (row by row: the same numbers alone or stacked with others,
    tests/test_worst_direction_data.py)."""
    return directions / np.linalg.norm(directions, axis=1)[:, None]


@functools.lru_cache(maxsize=1)
def _fixed_seeds() -> np.ndarray:
    """The seeds every search screens: +-axes and the fixed random directions, as unit rows
    (read-only)."""
    seeds = _unit_rows(np.vstack([np.eye(6), -np.eye(6), _fixed_directions()]))
    seeds.setflags(write=False)
    return seeds


def seed_directions(support: SupportFunction, starts=None) -> np.ndarray:
    """Candidate unit directions: warm starts, +-left singular vectors of G, +-axes, fixed ones,
    and (L1, LINF) the apex directions of :func:`apex_directions`."""
    U = np.linalg.svd(support.G, full_matrices=True)[0]
    head = [U.T[::-1], -U.T[::-1]]
    if starts is not None:
        head.insert(0, np.atleast_2d(np.asarray(starts, dtype=float)))
    apex = support.cache.get("apex")
    if apex is None:
        apex = support.cache["apex"] = apex_directions(support)
    unit_apex = support.cache.get("unit apex")
    if unit_apex is None:
        unit_apex = support.cache["unit apex"] = _unit_rows(apex)
    return np.concatenate([_unit_rows(np.concatenate(head)), _fixed_seeds(), unit_apex])


def as_worst(support: SupportFunction, value, direction, force, steps) -> WorstDirection:
    """A local search's result as a :class:`WorstDirection` (its stationarity ``|G x - h d|``)."""
    return WorstDirection(value, direction, force, steps, float(_length(support.G @ force - value * direction)))


def _not_closed(support: SupportFunction, d: np.ndarray) -> bool:
    """True when every contact's slice support at d is <= 0: h(d) = 0 for every budget."""
    return bool(np.all(support.raw(d[None, :])[0] <= 0.0))


def refine_reference(support: SupportFunction, d0: np.ndarray, max_steps: int = 20, tolerance: float = 1e-10, memory: int = 3):
    """Tangent-plane iteration from ``d0`` until h stops decreasing (relative ``tolerance``), each
    step an exact SOCP solved by Clarabel: the reference path (and the L2 budget's).

    Near a smooth or symmetric minimiser the iteration converges linearly (like inverse
    iteration), so it is accelerated by Anderson mixing of the last ``memory`` steps: the
    combination of the step images with the smallest combined residual is tried, and kept only
    when it lowers h below the plain step (h is exact, so the safeguard is sound).

    Returns
    -------
    value, direction, force, steps
    """
    d = d0 / _length(d0)
    h = float(support.values(d[None, :])[0])
    force = None  # every step sets it; without a step it is the closed-form support's (below)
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
            products = R @ R.T
            gram = products + 1e-14 * np.eye(len(R)) * float(np.trace(products))
            weights = np.linalg.solve(gram, np.ones(len(R)))
            weights /= weights.sum()
            mixed = weights @ np.array(images)
            norm = _length(mixed)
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
    if steps == 0:  # no step was taken (max_steps < 1): the maximising force of h at d
        return h, d, support.support(d)[1], steps
    if force is None:  # the last d was a mixed one: its force comes from one more step
        image, force = tangent_plane_step(support, d)
        steps += 1
        image_value = float(support.values(image[None, :])[0])
        if image_value < h:
            d, h = image, image_value
    return h, d, force, steps


@dataclass(frozen=True, eq=False)
class KernelData:
    """Arrays of one support function for :mod:`graspplan.quality.epsilon.kernels` (L1 / LINF)."""

    plane: PlaneData
    normal_parts: np.ndarray  # (k, 4) nu~_i, zero-padded
    B: np.ndarray  # (k, 3, 4) B_i, zero-padded
    rows: np.ndarray  # (k,) rows of B_i (0 FPC, 2 PCWF, 3 SFCE)
    offsets: np.ndarray  # (k + 1,)
    budget: int
    head: tuple = ()  # the arguments of kernels.refine before the start direction, in order


def kernel_data(support: SupportFunction) -> KernelData:
    """The compiled path's arrays, built once per support function."""
    data = support.cache.get("kernel")
    if data is None:
        k = support.contacts.count
        normal_parts = np.zeros((k, 4))
        B = np.zeros((k, 3, 4))
        rows = np.zeros(k, dtype=np.int64)
        for i in range(k):
            normal_parts[i, : len(support.normal_parts[i])] = support.normal_parts[i]
            m, c = support.B[i].shape
            B[i, :m, :c] = support.B[i]
            rows[i] = m
        budget = L1 if support.budget is Budget.L1 else LINF
        offsets = np.asarray(support.contacts.offsets, dtype=np.int64)
        plane = plane_data(support)
        head = (plane.q, plane.A, plane.b, plane.kinds, plane.sizes, support.a, support.M, plane.blocks, rows, normal_parts, B, offsets, budget)
        data = support.cache["kernel"] = KernelData(plane, normal_parts, B, rows, offsets, budget, head)
    return data


#: relative duality gap of the compiled tangent-plane steps; the L1 Newton polish then takes the
#: value to rounding, and LINF ends with a reference (Clarabel) step
COMPILED_GAP = 1e-6
#: the compiled path is used for L1 and LINF, and for L2 with FPC / PCWF contacts (False: every
#: solve takes the reference path; the tests compare both)
COMPILED = True


def _compiled_path(support: SupportFunction):
    """``(refine, polish)`` of this support function's compiled search, or None where it runs on
    the reference path (``COMPILED`` off, the support function's own ``compiled`` off, or L2 with a
    contact whose projection has no closed form, SFCE). L1 and LINF: :func:`_refine_compiled`
    and :func:`_newton_polish` (which declines LINF: reference steps finish it); L2:
    :func:`_refine_l2` and :func:`_l2_newton` (:mod:`graspplan.quality.epsilon.l2_kernels`).
    ``polish(support, value, direction, force, steps)`` returns None where it fails."""
    if not (COMPILED and support.compiled):
        return None
    if support.budget is not Budget.L2:
        return _refine_compiled, _newton_polish
    if support.l2_kernel_arguments is None:
        return None
    return _refine_l2, _l2_newton


def _refine_l2(support: SupportFunction, d0: np.ndarray, max_steps: int):
    """The compiled L2 tangent-plane iteration (:func:`l2_kernels.l2_search`); None where it
    failed. Returns (value, direction, force, steps), the force exact (closed form)."""
    status, value, direction, force, steps = native.kernel("l2_search")(*support.l2_kernel_arguments, np.asarray(d0, dtype=float), max_steps)
    if status != L2_SOLVED:
        return None
    return float(value), direction, force, int(steps)


def _l2_newton(support: SupportFunction, value, direction, force, steps):
    """L2: Newton's method on the sphere (:func:`l2_kernels.l2_refine`) from a compiled
    refinement, to rounding; None where it fails or ends above the refinement's value."""
    status, h, d, x, more = native.kernel("l2_refine")(*support.l2_kernel_arguments, direction, L2_NEWTON_STEPS)
    if status != L2_SOLVED or not 0 < h <= value:
        return None
    return float(h), d, x, steps + int(more)


#: Newton steps of the L2 polish at most (it converges quadratically: a handful)
L2_NEWTON_STEPS = 30


def _refine_compiled(support: SupportFunction, d0: np.ndarray, max_steps: int):
    """The compiled tangent-plane iteration; None where it failed (then the caller uses the
    reference path). Returns (value, direction, force, steps) like :func:`refine_reference`,
    the force being the last step's approximate dual (see :func:`refine`)."""
    head = kernel_data(support).head
    status, value, direction, force, steps = native.kernel("refine")(*head, np.asarray(d0, dtype=float), max_steps, 1e-10, 3, COMPILED_GAP)
    if status != SOLVED:
        return None
    return float(value), direction, force, int(steps)


def _newton_polish(support: SupportFunction, value, direction, force, steps):
    """L1: Newton polish (:func:`kernels.polish`) of a compiled refinement: the value to
    rounding and the exact maximising force; None where the polish fails its checks."""
    if support.budget is not Budget.L1 or value <= 0:
        return None
    data = kernel_data(support)
    offsets = data.offsets
    k = support.contacts.count
    lam = np.array([force[offsets[i] : offsets[i + 1]] @ data.normal_parts[i, : offsets[i + 1] - offsets[i]] for i in range(k)])
    code, d, h, lam, u = native.kernel("polish")(support.a, support.M, data.rows, direction, np.maximum(lam, 0.0))
    if code != 1 or not h <= value * (1.0 + 1e-9):
        return None
    x = np.zeros(offsets[-1])
    for i in range(k):
        size = offsets[i + 1] - offsets[i]
        rows = data.rows[i]
        x[offsets[i] : offsets[i + 1]] = lam[i] * (data.normal_parts[i, :size] + data.B[i, :rows, :size].T @ u[i, :rows])
    return float(h), d, x, steps


def _polished(support: SupportFunction, value, direction, force, steps):
    """The compiled path's Newton polish (L1: on the active structure; L2: on the sphere), or
    (LINF, or a polish that fails) reference steps from the refined direction, for the exact
    value and force."""
    if value <= 0:
        return value, direction, force, steps
    polished = _compiled_path(support)[1](support, value, direction, force, steps)
    if polished is not None:
        return polished
    h, d, x, more = refine_reference(support, direction)
    return h, d, x, steps + more


def refine(support: SupportFunction, d0: np.ndarray, max_steps: int = 20, polish: bool = True):
    """Tangent-plane iteration from ``d0`` to a local minimum of h on the sphere.

    L1 and LINF run compiled (:mod:`graspplan.quality.epsilon.kernels`: barrier-method steps to a
    relative gap of ``COMPILED_GAP``, then, with ``polish``, :func:`_polished`); L2, and any
    compiled solve that fails, take :func:`refine_reference`. Without ``polish`` the returned
    force is only the last step's approximate dual (enough to compare seeds in a race).

    Returns
    -------
    value, direction, force, steps
    """
    path = _compiled_path(support)
    if path is not None:
        result = path[0](support, d0, max_steps)
        if result is not None:
            return _polished(support, *result) if polish else result
    return refine_reference(support, d0, max_steps=max_steps)


def _values(support: SupportFunction, directions: np.ndarray) -> np.ndarray:
    if support.budget is not Budget.L2 and _compiled_path(support) is not None:  # (L2: support.values is compiled)
        return native.kernel("support_values")(support.a, support.M, np.ascontiguousarray(directions), kernel_data(support).budget)
    return support.values(directions)


def _race(support: SupportFunction, seeds, trial_steps: int, finalists: int):
    """Two rounds: every seed gets ``trial_steps`` compiled steps, then the ``finalists`` lowest
    are refined to convergence; the lowest of those wins (unpolished)."""
    trials, total = [], 0
    for seed in seeds:
        trial = refine(support, seed, max_steps=trial_steps, polish=False)
        total += trial[3]
        if trial[0] <= 0:
            return trial, total
        trials.append(trial)
    trials.sort(key=lambda t: t[0])
    best = None
    for trial in trials[:finalists]:
        final = refine(support, trial[1], polish=False)
        total += final[3]
        if best is None or final[0] < best[0]:
            best = final
    return best, total


def worst_direction(
    support: SupportFunction, starts=None, refinements: int = 4, trial_steps: int = 3, finalists: int = 1, apex_racers: int | None = None
) -> WorstDirection:
    """Minimise h over the unit sphere: screening of seed directions, then local refinement.

    Reference path: the best screened seed is refined fully; the next ``refinements - 1``
    mutually distant seeds (angle above 0.3 rad) get ``trial_steps`` steps first and are refined
    fully only if they then beat the best value found. Compiled path (:func:`_race`): the
    ``refinements`` seeds all get ``trial_steps`` steps and the ``finalists`` lowest are refined
    fully; the seeds are the ``refinements`` best screened ones plus the ``APEX_RACERS`` best
    apex directions (:func:`apex_directions`). Either race keeps the cost near one refinement;
    neither is a global guarantee (on 160 random grasps of 3 to 12 contacts 4 searches ended in a
    local minimum above the global one, 6 without the apex seeds), which is why reported values
    carry the certified bracket, whose search from the inner polytope's nearest facets
    (:func:`graspplan.quality.epsilon.bracket.bracket`) found every missed minimum there.

    Parameters
    ----------
    support : SupportFunction
    starts : (m, 6) float, optional
        Warm-start directions (a previous d*), screened with the others.
    refinements : int
    trial_steps : int
    """
    seeds = seed_directions(support, starts)
    values = _values(support, seeds)
    order = np.argsort(values, kind="stable")
    if values[order[0]] <= 0 and _not_closed(support, seeds[order[0]]):
        d = seeds[order[0]]
        return WorstDirection(0.0, d, np.zeros(support.G.shape[1]), 0, 0.0)
    apex_start = len(seeds) - len(support.cache["apex"])
    warm = 0 if starts is None else len(np.atleast_2d(starts))
    chosen = [index for index in range(warm) if values[index] > 0]  # warm starts are always raced
    apex_count = APEX_RACERS if apex_racers is None else apex_racers
    rows = [seeds[j] for j in chosen]  # the chosen seeds' rows, for the distance test
    for pool, count in ((order[(order >= warm) & (order < apex_start)], refinements), (order[order >= apex_start], apex_count)):
        picked = 0
        for index in pool:
            if picked >= count:
                break
            row = seeds[index]
            if all(row @ other < _DISTINCT for other in rows):
                chosen.append(index)
                rows.append(row)
                picked += 1
    if _compiled_path(support) is not None:
        best, total = _race(support, [seeds[index] for index in chosen], trial_steps, finalists)
        best = _polished(support, *best[:3], total)
        total = best[3]
    else:
        best = refine(support, seeds[chosen[0]], polish=False)
        total = best[3]
        for index in chosen[1:]:
            if best[0] <= 0:
                break
            trial = refine(support, seeds[index], max_steps=trial_steps, polish=False)
            total += trial[3]
            if trial[0] < best[0]:
                trial = refine(support, trial[1], polish=False)
                total += trial[3]
                if trial[0] < best[0]:
                    best = trial
    value, direction, force, _ = best
    stationarity = float(_length(support.G @ force - value * direction))
    return WorstDirection(value, direction, force, total, stationarity)
