"""A certified lower bound on the L1 radius by branch and bound over the sphere (numba).

The radius is ``r = min_{|u| = 1} h(u)``. Take points ``p_j`` of the wrench body K (the
inscribed polygons' wrenches, and exact support points of K added where they are needed). Then
``h(u) >= h_P(u) = max_j p_j . u``, so ``h_P >= L`` on the whole sphere proves ``r >= L``.

:func:`certify` proves it box by box. The boxes cover the 12 faces ``x_a = +-1`` of the cube
``[-1, 1]^6``, whose central projections cover the sphere. On a box of face coordinates ``c +- w``
(5 of them), with ``x_c`` its centre on the face and ``u_c = x_c / |x_c|``:

* ``h_P(x) >= L |x|`` on the box proves ``h_P(u) >= L`` on its projection (h_P is 1-homogeneous);
* ``|x| <= u_c . x + t`` on the box, with ``t`` the largest of ``|v| - u_c . v`` over the box's 32
  vertices v (:func:`_tangent_gap`: the function is convex, so its maximum on the box is at a
  vertex; t is second order in the box's size);
* for any weights ``lam`` on the simplex, ``h_P(x) >= (sum_j lam_j p_j) . x``.

So ``min_box (q - L u_c) . x >= L t`` with ``q = sum_j lam_j p_j`` proves the box, and the left side
has a closed form (a linear function's minimum on a box). The best weights are the dual of the
small linear program ``min_{x in box} max_j (p_j - L u_c) . x`` in 6 variables, which
:func:`_box_program` solves by the simplex method from a corner of the box, over the points whose
functions reach ``L t`` somewhere on the box (the others are never tight where the program's value
is at least that: its optimum, where it proves the box, is the same). A box that the program
cannot prove is split in two across its widest side. Where a box's centre shows ``h_P(u_c)``
clearly below the exact ``h(u_c)``, the exact support points at ``u_c`` of the contacts whose own
support there is above ``h_P(u_c)`` join P first (the others would not raise it); where the exact
``h(u_c)`` is below L, L is not a lower bound at all (the worst-direction search missed a lower
basin) and the search reports that direction.

Every bound is computed from the weights in closed form, whatever the simplex's rounding: the
simplex only chooses them. A margin of ``ROUNDING`` times the largest point's norm covers the
rounding of those closed forms.
"""

from __future__ import annotations

import numba
import numpy as np

from ...kernel_codes import BUDGET, CERTIFIED, LOWER, STALLED
from ...solvers.conic_kernels import _lu, _lu_solve

#: relative margin (of the largest point's norm) for the rounding of the closed-form bounds
ROUNDING = 1e-11
#: simplex pivots per box at most (a box whose program has not finished is split)
PIVOTS = 200
#: a box narrower than this (face coordinates) that is still not proved ends the search
SMALLEST = 1e-7
#: exact support points join P at a box centre where h_P is below h by more than this share
ADD_SHARE = 1e-4
#: ... and where h_P there is within this share of L above it
NEAR = 1e-3


@numba.njit(cache=True, error_model="numpy")
def _exact(a, M, rows, u, points, count, capacity, add, least):
    """Exact ``h(u)`` (L1) from the contacts, and, with ``add``, the slice maximiser at u of each
    contact whose slice support there is above ``least`` appended to ``points`` (while there is
    room: the others would not raise P's support at u). Returns (h, new count)."""
    best = 0.0
    for i in range(a.shape[0]):
        value = 0.0
        for c in range(6):
            value += a[i, c] * u[c]
        norm = 0.0
        md = np.zeros(3)
        for r in range(rows[i]):
            t = 0.0
            for c in range(6):
                t += M[i, r, c] * u[c]
            md[r] = t
            norm += t * t
        norm = np.sqrt(norm)
        value += norm
        best = max(best, value)
        if add and count < capacity and value > 0.0 and value > least:
            for c in range(6):
                total = a[i, c]
                if norm > 0.0:
                    for r in range(rows[i]):
                        total += M[i, r, c] * md[r] / norm
                points[count, c] = total
            count += 1
    return best, count


@numba.njit(cache=True, error_model="numpy")
def _box_program(g, B, w, need, lam):
    """``min_{|d_i| <= w_i} max_j g_j + B_j . d`` (B is (m, 5)) by the simplex method on the vertices
    of ``{(d, s) : s >= g_j + B_j . d, |d_i| <= w_i}``, from the corner best for the centre's best
    point. ``lam`` (m,) receives the optimal weights (the program's dual).

    Returns (status, value): 1 optimal; 0 a vertex came below ``need`` (the box cannot be proved
    with these points: no need to finish); -1 the pivots ran out or a basis was singular."""
    m = g.shape[0]
    best = 0
    for j in range(1, m):
        if g[j] > g[best]:
            best = j
    d = np.empty(5)
    for i in range(5):
        d[i] = -w[i] if B[best, i] >= 0.0 else w[i]
    s = -np.inf
    top = 0
    for j in range(m):
        value = g[j]
        for i in range(5):
            value += B[j, i] * d[i]
        if value > s:
            s = value
            top = j
    # constraints as n . (d, s) >= beta: j < m: s - B_j . d >= g_j; m + i: d_i >= -w_i; m + 5 + i: -d_i >= -w_i
    active = np.empty(6, dtype=np.int64)
    for i in range(5):
        active[i] = m + i if d[i] < 0.0 else m + 5 + i
    active[5] = top
    inverse = np.empty((6, 6))
    if not _basis_inverse(active, B, m, inverse):
        return -1, s
    fresh = True
    slack = np.empty(m)
    for j in range(m):
        value = s - g[j]
        for i in range(5):
            value -= B[j, i] * d[i]
        slack[j] = value
    row = np.empty(6)
    member = np.zeros(m + 10, dtype=np.bool_)
    for k in range(6):
        member[active[k]] = True
    degenerate = False  # after a step of length 0: Bland's rule (no cycling)
    for _ in range(PIVOTS):
        if s < need:
            return 0, s
        # multipliers mu = inverse^T e_s: the s row of the inverse
        leave = -1
        lowest = -1e-12
        for k in range(6):
            if inverse[5, k] < -1e-12:
                if degenerate:
                    if leave < 0 or active[k] < active[leave]:
                        leave = k
                elif inverse[5, k] < lowest:
                    lowest = inverse[5, k]
                    leave = k
        if leave < 0 and not fresh:
            # optimal by the updated inverse: factor the basis afresh (the updates drift), and
            # look again
            if not _basis_inverse(active, B, m, inverse):
                return -1, s
            fresh = True
            continue
        fresh = False
        if leave < 0:
            total = 0.0
            for j in range(m):
                lam[j] = 0.0
            for k in range(6):
                if active[k] < m:
                    value = max(inverse[5, k], 0.0)
                    lam[active[k]] = value
                    total += value
            if not total > 0.0:
                return -1, s
            for j in range(m):
                lam[j] /= total
            return 1, s
        p = inverse[:, leave]
        # ratio test over the constraints off the active set
        step = np.inf
        enter = -1
        for j in range(m):
            if member[j]:
                continue
            rate = p[5]
            for i in range(5):
                rate -= B[j, i] * p[i]
            if rate < -1e-14:
                ratio = max(slack[j], 0.0) / -rate
                if ratio < step:  # (ties: the lowest index, as Bland's rule asks)
                    step, enter = ratio, j
        for i in range(5):
            if p[i] < -1e-14 and not member[m + i]:  # d_i >= -w_i
                ratio = max(d[i] + w[i], 0.0) / -p[i]
                if ratio < step:
                    step, enter = ratio, m + i
            elif p[i] > 1e-14 and not member[m + 5 + i]:  # -d_i >= -w_i
                ratio = max(w[i] - d[i], 0.0) / p[i]
                if ratio < step:
                    step, enter = ratio, m + 5 + i
        if enter < 0:
            return -1, s
        degenerate = step <= 0.0
        for i in range(5):
            d[i] += step * p[i]
        s += step * p[5]
        for j in range(m):
            rate = p[5]
            for i in range(5):
                rate -= B[j, i] * p[i]
            slack[j] += step * rate
        if enter < m:
            slack[enter] = 0.0
        # the entering constraint replaces the leaving one: update the inverse's columns
        _normal(enter, B, m, row)
        pivot = 0.0
        for c in range(6):
            pivot += row[c] * p[c]
        if abs(pivot) < 1e-14:
            return -1, s
        for c in range(6):
            inverse[c, leave] = p[c] / pivot
        for k in range(6):
            if k == leave:
                continue
            factor = 0.0
            for c in range(6):
                factor += row[c] * inverse[c, k]
            for c in range(6):
                inverse[c, k] -= factor * inverse[c, leave]
        member[active[leave]] = False
        member[enter] = True
        active[leave] = enter
    return -1, s


@numba.njit(cache=True, error_model="numpy")
def _basis_inverse(active, B, m, inverse):
    """The inverse of the active constraints' normals (its columns are the edges' directions),
    by LU (np.linalg's LAPACK wrappers take seconds to compile); False where singular."""
    A = np.zeros((6, 6))
    for k in range(6):
        _normal(active[k], B, m, A[k])
    pivots = np.empty(6, dtype=np.int64)
    if not _lu(A, pivots):
        return False
    unit = np.empty(6)
    for k in range(6):
        unit[:] = 0.0
        unit[k] = 1.0
        _lu_solve(A, pivots, unit)
        for c in range(6):  # (elementwise: no array slice assignment, see conic_kernels._stack)
            inverse[c, k] = unit[c]
    return True


@numba.njit(cache=True, error_model="numpy")
def _normal(index, B, m, out):
    out[:] = 0.0
    if index < m:
        for i in range(5):
            out[i] = -B[index, i]
        out[5] = 1.0
    elif index < m + 5:
        out[index - m] = 1.0
    else:
        out[index - m - 5] = -1.0


@numba.njit(cache=True, error_model="numpy")
def _box_bound(q, axis, sign, centre, w, L, uc):
    """``min over the box of (q - L u_c) . x`` in closed form (x on the face ``x_axis = sign``)."""
    value = (q[axis] - L * uc[axis]) * sign
    position = 0
    for c in range(6):
        if c == axis:
            continue
        coefficient = q[c] - L * uc[c]
        value += coefficient * centre[position] - abs(coefficient) * w[position]
        position += 1
    return value


@numba.njit(cache=True, error_model="numpy")
def _reaching(g, B, spread, count, need, gk, Bk, index):
    """The points whose functions ``g_j + B_j . d`` reach ``need`` somewhere on the box (``g_j +
    spread_j >= need``), copied into ``gk``, ``Bk`` (their indices into ``index``); returns their
    number. The others are never tight where the box program's value is at least ``need``, so
    the program over these has the same optimum wherever that proves the box."""
    kept = 0
    for j in range(count):
        if g[j] + spread[j] >= need:
            index[kept] = j
            gk[kept] = g[j]
            for i in range(5):
                Bk[kept, i] = B[j, i]
            kept += 1
    return kept


@numba.njit(cache=True, error_model="numpy")
def _tangent_gap(x, axis, w, uc):
    """``max over the box of |v| - u_c . v``: at a vertex, as the function is convex (the centre
    ``x``, half-widths ``w`` across the face ``x_axis = +-1``)."""
    v = np.empty(6)
    gap = 0.0
    for corner in range(32):
        position = 0
        for c in range(6):
            if c == axis:
                v[c] = x[c]
            else:
                v[c] = x[c] + (w[position] if (corner >> position) & 1 else -w[position])
                position += 1
        length = 0.0
        along = 0.0
        for c in range(6):
            length += v[c] * v[c]
            along += v[c] * uc[c]
        gap = max(gap, np.sqrt(length) - along)
    return gap


@numba.njit(cache=True, error_model="numpy")
def certify(points, count, a, M, rows, L, max_boxes):
    """Prove ``h >= L`` on the sphere (module docstring). ``points`` (capacity, 6) holds P in its
    first ``count`` rows and receives the support points added.

    Returns
    -------
    status : int
        CERTIFIED; LOWER (``direction`` has ``h < L``); BUDGET (``max_boxes`` boxes examined);
        STALLED (a box narrower than ``SMALLEST`` could not be proved).
    boxes, programs : int
        Boxes examined, linear programs solved.
    count : int
        Rows of P at the end.
    direction : (6,) float
    """
    capacity = points.shape[0]
    scale = 0.0
    for j in range(count):
        norm = 0.0
        for c in range(6):
            norm += points[j, c] * points[j, c]
        scale = max(scale, np.sqrt(norm))
    margin = ROUNDING * max(scale, 1.0)
    depth = 12 + 5 * 64
    axes = np.empty(depth, dtype=np.int64)
    signs = np.empty(depth)
    centres = np.empty((depth, 5))
    widths = np.empty((depth, 5))
    inherited = np.zeros((depth, 6))
    has = np.zeros(depth, dtype=np.bool_)
    top = 0
    for axis in range(6):
        for sign in (1.0, -1.0):
            axes[top] = axis
            signs[top] = sign
            centres[top] = 0.0
            widths[top] = 1.0
            top += 1
    boxes = programs = 0
    x = np.empty(6)
    uc = np.empty(6)
    q = np.empty(6)
    direction = np.zeros(6)
    g = np.empty(capacity)
    B = np.empty((capacity, 5))
    lam = np.empty(capacity)
    spread = np.empty(capacity)
    gk = np.empty(capacity)
    Bk = np.empty((capacity, 5))
    index = np.empty(capacity, dtype=np.int64)
    while top > 0:
        top -= 1
        axis, sign = axes[top], signs[top]
        centre = centres[top].copy()
        w = widths[top].copy()
        parent = inherited[top].copy()
        had = has[top]
        boxes += 1
        if boxes > max_boxes:
            return BUDGET, boxes, programs, count, direction
        position = 0
        for c in range(6):
            if c == axis:
                x[c] = sign
            else:
                x[c] = centre[position]
                position += 1
        norm = np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4] + x[5] * x[5])
        for c in range(6):
            uc[c] = x[c] / norm
        need = L * _tangent_gap(x, axis, w, uc) + margin
        if had and _box_bound(parent, axis, sign, centre, w, L, uc) >= need:
            continue
        for attempt in range(2):
            # the points' linear functions on the box: g_j at the centre, B_j across the face, and
            # their ranges g_j -+ spread_j over the box
            low = 0
            for j in range(count):
                value = 0.0
                position = 0
                for c in range(6):
                    coefficient = points[j, c] - L * uc[c]
                    value += coefficient * x[c]
                    if c != axis:
                        B[j, position] = coefficient
                        position += 1
                g[j] = value
                total = 0.0
                for i in range(5):
                    total += abs(B[j, i]) * w[i]
                spread[j] = total
                if value - total > g[low] - spread[low]:
                    low = j
            single = g[low] - spread[low]
            proved = single >= need
            if proved:
                for c in range(6):
                    q[c] = points[low, c]
                break
            kept = _reaching(g, B, spread, count, need, gk, Bk, index)
            programs += 1
            status = 0
            if kept > 0:
                status, _ = _box_program(gk[:kept], Bk[:kept], w, need, lam[:kept])
            if status == 1:
                for c in range(6):
                    total = 0.0
                    for k in range(kept):
                        total += lam[k] * points[index[k], c]
                    q[c] = total
                proved = _box_bound(q, axis, sign, centre, w, L, uc) >= need
            else:
                for c in range(6):
                    q[c] = points[low, c]
            if proved or attempt == 1:
                break
            # not proved: is P the trouble at the centre, or L itself?
            h_points = -np.inf
            for j in range(count):
                value = 0.0
                for c in range(6):
                    value += points[j, c] * uc[c]
                h_points = max(h_points, value)
            h_exact, _ = _exact(a, M, rows, uc, points, count, capacity, False, 0.0)
            if h_exact < L:
                for c in range(6):
                    direction[c] = uc[c]
                return LOWER, boxes, programs, count, direction
            # P needs more points only where it is short of h at the centre and near L there
            # (elsewhere the box is too wide, and splitting it is what helps)
            if not (h_points < h_exact * (1.0 - ADD_SHARE) and (h_points - L) * norm < 2.0 * need + NEAR * L) or count >= capacity:
                break
            _, count = _exact(a, M, rows, uc, points, count, capacity, True, h_points)
        if proved:
            continue
        widest = 0
        for i in range(1, 5):
            if w[i] > w[widest]:
                widest = i
        if w[widest] < SMALLEST or top + 2 > depth:
            for c in range(6):
                direction[c] = uc[c]
            return STALLED, boxes, programs, count, direction
        w[widest] *= 0.5
        for side in (-1.0, 1.0):
            axes[top] = axis
            signs[top] = sign
            for i in range(5):
                centres[top, i] = centre[i]
                widths[top, i] = w[i]
            centres[top, widest] = centre[widest] + side * w[widest]
            for c in range(6):
                inherited[top, c] = q[c]
            has[top] = True
            top += 1
    return CERTIFIED, boxes, programs, count, direction
