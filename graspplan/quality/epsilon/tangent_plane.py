"""The tangent-plane step of the worst-direction search (MATH.md section 4), the reference path:
``argmin { h(y) : d . y = 1 }`` as an exact SOCP solved by Clarabel, and the dense conic data of
that program, which the compiled L1 / LINF kernels solve too
(:mod:`graspplan.quality.epsilon.kernels`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import SolverError
from ...solvers.clarabel_adapter import ConicProblem
from ...solvers.conic_form import NONNEG, SOC, ZERO
from .support_function import Budget, SupportFunction


def _length(v) -> float:
    """``|v|`` of a vector: what ``numpy.linalg.norm(v)`` computes for a 1-D float array (the
    square root of ``v.dot(v)``), without its argument handling (a few microseconds a call,
    thousands of calls a job); anything else goes to ``numpy.linalg.norm``."""
    if type(v) is np.ndarray and v.ndim == 1 and v.dtype == np.float64:
        return math.sqrt(v.dot(v))
    return float(np.linalg.norm(v))


# -- one exact tangent-plane step (SOCP) ---------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _PlaneProblem:
    """Clarabel data of ``min h(y) s.t. d . y = 1`` with d in row 0 (set per step), built once."""

    problem: ConicProblem
    positions: np.ndarray  # entries of A.data holding row 0 (the plane's normal d)
    blocks: list  # per contact: first row of its cone block


_PLANE_RADIUS = 10.0  # |y| <= 10 on the plane d . y = 1: inactive near a minimiser (y ~ d)


@dataclass(frozen=True, eq=False)
class PlaneData:
    """Dense conic data of the tangent-plane program (row 0, the plane's normal, set per step).

    ``min q.z  s.t.  A z + s = b,  s in K`` with K listed by ``kinds`` (ZERO, NONNEG,
    SOC) and ``sizes``; ``blocks`` holds each contact's first row (L1/LINF) or the norm cone's
    (L2).
    """

    q: np.ndarray
    A: np.ndarray
    b: np.ndarray
    kinds: np.ndarray
    sizes: np.ndarray
    blocks: np.ndarray


def plane_data(support: SupportFunction) -> PlaneData:
    """Build the tangent-plane SOCP.

    L1 / LINF: ``z = (y, t)`` or ``(y, t_1..t_k)``, cones ``|M_i y| <= t_i - a_i . y`` and t >= 0.
    L2: ``z = (y, v, s)`` with ``|G^T y - v| <= s`` and v in the polar cone of FC (Moreau:
    ``|Proj_FC(c)| = dist(c, FC°)``). Both add the trust region ``|y| <= 10``, which keeps the
    problem bounded where h vanishes on an unbounded part of the plane (no force closure); the
    step still never increases h, as ``|y| >= 1`` on the plane.
    """
    if support.budget is not Budget.L2:
        return _slice_plane_data(support)
    contacts = support.contacts
    n = support.G.shape[1]
    rows, kinds, sizes, blocks = [], [], [], []
    count = [0]

    def add(block, kind):
        rows.append(block)
        kinds.append(kind)
        sizes.append(len(block))
        count[0] += len(block)

    nz = 6 + n + 1
    q = np.zeros(nz)
    q[-1] = 1.0
    head = np.zeros((1, nz))
    head[0, :6] = 1.0  # placeholder for d
    add(head, ZERO)
    region = np.zeros((7, nz))  # |y| <= radius: keeps the problem bounded outside force closure
    region[1:, :6] = -np.eye(6)
    add(region, SOC)
    block = np.zeros((1 + n, nz))
    block[0, -1] = -1.0
    block[1:, :6] = -support.G.T
    block[1:, 6 : 6 + n] = np.eye(n)
    blocks.append(count[0])
    add(block, SOC)
    for i, model in enumerate(contacts.models):
        j = 6 + contacts.offsets[i]
        # v_i in the dual cone: nu~ . v_i >= |B_i v_i| (FPC: v_i >= 0, B empty)
        block = np.zeros((1 + len(support.B[i]), nz))
        block[0, j : j + model.size] = support.normal_parts[i]  # cone value -nu . v_f
        block[1:, j : j + model.size] = -support.B[i]  # dual norm of v's tangential part
        add(block, model.behaviour.cone_kind)
    b = np.zeros(count[0])
    b[0] = 1.0
    b[1] = _PLANE_RADIUS
    return PlaneData(q, np.vstack(rows), b, np.array(kinds, dtype=np.int64), np.array(sizes, dtype=np.int64), np.array(blocks, dtype=np.int64))


def _slice_plane_data(support: SupportFunction) -> PlaneData:
    """:func:`plane_data` for L1 / LINF, written row by row into one array: the placeholder row 0
    for d, the trust region (7 rows), per contact ``(a_i . y - t_i, -M_i y)`` (1 + m_i rows; a
    half-line for FPC, m_i = 0) and ``t >= 0`` (the same entries, signed zeros included, as
    stacking one block per cone: tests/test_worst_direction_data.py)."""
    k = support.contacts.count
    ts = k if support.budget is Budget.LINF else 1
    nz = 6 + ts
    q = np.zeros(nz)
    q[6:] = 1.0
    m = [len(B) for B in support.B]
    total = 8 + k + sum(m) + ts
    A = np.zeros((total, nz))
    A[0, :6] = 1.0  # placeholder for d
    A[2:8, :6] = -np.eye(6)  # |y| <= radius: keeps the problem bounded outside force closure
    kinds, sizes, blocks = [ZERO, SOC], [1, 7], []
    row = 8
    for i in range(k):
        A[row, :6] = support.a[i]
        A[row, 6 + (i if ts > 1 else 0)] = -1.0
        A[row + 1 : row + 1 + m[i], :6] = -support.M[i, : m[i]]
        blocks.append(row)
        kinds.append(SOC if m[i] else NONNEG)
        sizes.append(1 + m[i])
        row += 1 + m[i]
    A[row:, 6:] = -np.eye(ts)
    kinds.append(NONNEG)
    sizes.append(ts)
    b = np.zeros(total)
    b[0] = 1.0
    b[1] = _PLANE_RADIUS
    return PlaneData(q, A, b, np.array(kinds, dtype=np.int64), np.array(sizes, dtype=np.int64), np.array(blocks, dtype=np.int64))


def _plane_problem(support: SupportFunction) -> _PlaneProblem:
    """The Clarabel form of :func:`plane_data`, and the entries of ``A.data`` holding row 0."""
    data = plane_data(support)
    problem = ConicProblem(data.q, data.A, data.b.copy(), data.kinds, data.sizes, tolerance=1e-10)
    positions = problem.A.indptr[:6].copy()
    if not np.all(problem.A.indices[positions] == 0):  # pragma: no cover - guaranteed by the dense row 0
        raise SolverError("tangent-plane problem: row 0 is not first in its columns")
    return _PlaneProblem(problem, positions, list(data.blocks))


def tangent_plane_step(support: SupportFunction, d: np.ndarray):
    """``argmin { h(y) : d . y = 1 }`` normalised, and the maximising force from the dual.

    Returns
    -------
    direction : (6,) float
    force : (n,) float
        ``x*`` in ``FC ∩ U`` with ``G x* = eta d`` (eta the plane's multiplier, ``h`` at a stationary
        point): L1/LINF ``x_i = z0_i nu~_i - B_i^T zr_i`` from contact i's cone dual ``(z0_i, zr_i)``;
        L2 the dual of the norm cone.

    Raises
    ------
    SolverError
        When the step is not solved (the adapter's status map; the search has no strict mode, so
        ``AlmostSolved`` is accepted).
    """
    plane = support.cache.get("plane")
    if plane is None:
        plane = support.cache["plane"] = _plane_problem(support)
    plane.problem.A.data[plane.positions] = d
    solution = plane.problem.solve().require("tangent-plane step of the worst direction")
    x = solution.x
    z = solution.z
    y = x[:6]
    contacts = support.contacts
    offsets = contacts.offsets
    if support.budget is Budget.L2:
        start = plane.blocks[0] + 1
        force = -z[start : start + offsets[-1]]
    else:
        force = np.zeros(offsets[-1])
        for i, row in enumerate(plane.blocks):
            m = len(support.B[i])
            x_i = z[row] * support.normal_parts[i]
            if m:
                x_i = x_i - support.B[i].T @ z[row + 1 : row + 1 + m]
            force[offsets[i] : offsets[i + 1]] = x_i
    return y / _length(y), force
