"""Compiled kernels (numba) of the worst-direction search: the tangent-plane iteration of
:mod:`graspplan.quality.epsilon.worst_direction` for the L1 and LINF budgets, and a Newton polish
of the L1 minimiser.

Each tangent-plane step is a small conic program solved by the compiled interior-point method
:func:`graspplan.solvers.conic_kernels.conic_solve` (it has 7 to about 20 variables; a general
solver spends most of its time in set-up and in Python around each call, so the whole iteration
runs compiled). The numpy and Clarabel path in :mod:`graspplan.quality.epsilon.worst_direction` stays the reference, and
takes over where a compiled solve fails: the tests compare both.

The interior-point method is run to a relative gap of about 1e-6
(``worst_direction.COMPILED_GAP``), which the tangent-plane iteration needs (every step still
lowers h: the step's end is feasible), and :func:`polish` then solves the L1 minimiser's
optimality conditions by Newton's method to rounding.
"""


from __future__ import annotations

import numba
import numpy as np

from ...kernel_codes import L1, LINF  # budget codes (``Budget`` members in support_function.py)
from ...solvers.conic_form import NONNEG, SOC, ZERO
from ...solvers.conic_kernels import ALMOST_SOLVED, MAX_ITERATIONS, NUMERICAL, SOLVED, _dot, _lu, _lu_solve, _norm, conic_solve

__all__ = ["ZERO", "NONNEG", "SOC", "SOLVED", "MAX_ITERATIONS", "NUMERICAL", "L1", "LINF", "raw_values", "support_value",
           "support_values", "plane_start", "plane_step", "refine", "polish"]


# -- the tangent-plane iteration for L1 / LINF ---------------------------------------------------
@numba.njit(cache=True, error_model="numpy")
def raw_values(a, M, d):
    """``raw_i(d) = a_i . d + |M_i d|`` (k,) for one direction."""
    k = a.shape[0]
    out = np.empty(k)
    for i in range(k):
        value = 0.0
        for c in range(6):
            value += a[i, c] * d[c]
        norm = 0.0
        for r in range(M.shape[1]):
            t = 0.0
            for c in range(6):
                t += M[i, r, c] * d[c]
            norm += t * t
        out[i] = value + np.sqrt(norm)
    return out


@numba.njit(cache=True, error_model="numpy")
def support_value(a, M, d, budget):
    """h(d) for the L1 (max of the slice supports) or LINF (their sum) budget."""
    raw = raw_values(a, M, d)
    if budget == L1:
        best = 0.0
        for value in raw:
            best = max(best, value)
        return best
    total = 0.0
    for value in raw:
        total += max(value, 0.0)
    return total


@numba.njit(cache=True, error_model="numpy")
def support_values(a, M, D, budget):
    """h for a batch (m, 6) of directions."""
    out = np.empty(D.shape[0])
    for j in range(D.shape[0]):
        out[j] = support_value(a, M, D[j], budget)
    return out


@numba.njit(cache=True, error_model="numpy")
def plane_start(a, M, d, slack_count, x0):
    """Strictly feasible start of the tangent-plane program at d: y = d, each t above the slices."""
    raw = raw_values(a, M, d)
    scale = 0.0
    for i in range(a.shape[0]):
        scale = max(scale, _norm(a[i]))
    for c in range(6):  # (elementwise: no array slice assignment, see conic_kernels._stack)
        x0[c] = d[c]
    if slack_count == 1:
        best = 0.0
        for value in raw:
            best = max(best, value)
        x0[6] = best + 0.1 * scale + 1e-12
    else:
        for i in range(a.shape[0]):
            x0[6 + i] = max(raw[i], 0.0) + 0.1 * scale + 1e-12


@numba.njit(cache=True, error_model="numpy")
def plane_step(q, A, b, kinds, sizes, a, M, blocks, rows, normal_parts, B, offsets, d, tol):
    """One tangent-plane step ``argmin { h(y) : d . y = 1 }`` normalised, and the dual force.

    Returns status, direction (6,), force (n,), newton steps.
    """
    for c in range(6):
        A[0, c] = d[c]
    x0 = np.zeros(A.shape[1])
    plane_start(a, M, d, A.shape[1] - 6, x0)
    status, x, z, newton = conic_solve(q, A, b, kinds, sizes, x0, tol)
    if status == ALMOST_SOLVED:
        # a feasible point of the plane within the gap tolerance: a step (the caller checks its
        # decrease of h in closed form), its dual a force to within ALMOST_FEASIBILITY
        status = SOLVED
    force = np.zeros(offsets[-1])
    y = x[:6].copy()
    norm = _norm(y)
    if status != SOLVED or not norm > 0:
        return NUMERICAL if status == SOLVED else status, d.copy(), force, newton
    for i in range(a.shape[0]):
        row = blocks[i]
        size = offsets[i + 1] - offsets[i]
        for c in range(size):
            value = z[row] * normal_parts[i, c]
            for r in range(rows[i]):
                value -= B[i, r, c] * z[row + 1 + r]
            force[offsets[i] + c] = value
    return SOLVED, y / norm, force, newton


@numba.njit(cache=True, error_model="numpy")
def refine(q, A, b, kinds, sizes, a, M, blocks, rows, normal_parts, B, offsets, budget, d0, max_steps, tolerance, memory, tol):
    """The tangent-plane iteration with Anderson mixing (see ``worst_direction.refine``).

    Returns status, value, direction, force, steps.
    """
    d = d0 / _norm(d0)
    h = support_value(a, M, d, budget)
    n = offsets[-1]
    force = np.zeros(n)
    have_force = False
    steps = 0
    images = np.zeros((memory, 6))
    residuals = np.zeros((memory, 6))
    stored = 0
    while steps < max_steps and h > 0:
        status, image, image_force, _ = plane_step(q, A, b, kinds, sizes, a, M, blocks, rows, normal_parts, B, offsets, d, tol)
        if status != SOLVED:
            return status, h, d, force, steps
        steps += 1
        image_value = support_value(a, M, image, budget)
        if not image_value < h:
            force = image_force
            have_force = True
            break
        start_value = h
        if stored == memory:
            for j in range(memory - 1):
                for c in range(6):  # (elementwise: no array slice assignment, see conic_kernels._stack)
                    images[j, c] = images[j + 1, c]
                    residuals[j, c] = residuals[j + 1, c]
            stored -= 1
        for c in range(6):
            images[stored, c] = image[c]
            residuals[stored, c] = image[c] - d[c]
        stored += 1
        d, h, force = image, image_value, image_force
        have_force = True
        if stored > 1:
            gram = np.empty((stored, stored))
            for j in range(stored):
                for m in range(stored):
                    gram[j, m] = _dot(residuals[j], residuals[m])
            trace = 0.0
            for j in range(stored):
                trace += gram[j, j]
            for j in range(stored):
                gram[j, j] += 1e-14 * trace
            weights = np.ones(stored)
            pivots = np.empty(stored, dtype=np.int64)
            solved = _lu(gram, pivots)
            if solved:
                _lu_solve(gram, pivots, weights)
            total = weights.sum()
            if solved and total != 0.0 and np.all(np.isfinite(weights)):
                weights /= total
                mixed = np.zeros(images.shape[1])
                for j in range(stored):
                    for c in range(images.shape[1]):
                        mixed[c] += weights[j] * images[j, c]
                norm = _norm(mixed)
                if norm > 0:
                    mixed /= norm
                    mixed_value = support_value(a, M, mixed, budget)
                    if mixed_value < h:
                        d, h = mixed, mixed_value
                        have_force = False
        if start_value - h <= tolerance * h:
            break
    raw = raw_values(a, M, d)
    closed = False
    for value in raw:
        if value > 0.0:
            closed = True
    if h <= 0 or not closed:
        return SOLVED, 0.0, d, np.zeros(n), steps
    if not have_force:
        status, image, force, _ = plane_step(q, A, b, kinds, sizes, a, M, blocks, rows, normal_parts, B, offsets, d, tol)
        if status != SOLVED:
            return status, h, d, force, steps
        steps += 1
        image_value = support_value(a, M, image, budget)
        if image_value < h:
            d, h = image, image_value
    return SOLVED, h, d, force, steps


# -- Newton polish of an L1 worst direction on its active structure ----------------------------
POLISH_ACTIVE = 1e-5  # raw_i >= h (1 - POLISH_ACTIVE): contact i is active
POLISH_APEX = 1e-4  # |M_i d| <= POLISH_APEX |M_i|: contact i sits at its cone's apex
POLISH_STEPS = 30
POLISH_RADIUS = 0.1  # the polished direction stays this close to the refined one (in a flat valley the
# tangent-plane steps stop short of the minimum by up to 0.07 rad: docs/quality.md)


@numba.njit(cache=True, error_model="numpy")
def _polish_residual(a, M, rows, active, apex, X, F):
    """Residual of the stationarity system on a fixed structure (see :func:`polish`)."""
    d = X[:6]
    h = X[6]
    count = 0
    for i in range(len(active)):
        if active[i]:
            count += 1
    lam_at = 7
    v_at = 7 + count
    for c in range(6):
        F[c] = -h * d[c]
    position = 0
    vpos = v_at
    e = 6
    for i in range(len(active)):
        if not active[i]:
            continue
        lam = X[lam_at + position]
        position += 1
        md = np.zeros(3)
        rho = 0.0
        for r in range(rows[i]):
            for c in range(6):
                md[r] += M[i, r, c] * d[c]
            rho += md[r] * md[r]
        rho = np.sqrt(rho)
        ad = 0.0
        for c in range(6):
            ad += a[i, c] * d[c]
            F[c] += lam * a[i, c]
        if apex[i]:
            for r in range(rows[i]):
                v = X[vpos + r]
                for c in range(6):
                    F[c] += M[i, r, c] * v
            vpos += rows[i]
            F[e] = ad - h
            e += 1
            for r in range(rows[i]):
                F[e] = md[r]
                e += 1
        else:
            if rows[i] > 0:
                for r in range(rows[i]):
                    for c in range(6):
                        F[c] += lam * M[i, r, c] * md[r] / rho
            F[e] = ad + rho - h
            e += 1
    total = -1.0  # sum lam_i = 1 (with the rest it implies |d| = 1 and excludes lam = 0, h = 0)
    for j in range(count):
        total += X[lam_at + j]
    F[e] = total
    return e + 1


@numba.njit(cache=True, error_model="numpy")
def _polish_jacobian(a, M, rows, active, apex, X, J):
    """Jacobian of :func:`_polish_residual` in X = (d, h, lambda_active, v_apex)."""
    J[:, :] = 0.0
    d = X[:6]
    h = X[6]
    count = 0
    for i in range(len(active)):
        if active[i]:
            count += 1
    lam_at = 7
    for c in range(6):
        J[c, c] = -h
        J[c, 6] = -d[c]
    position = 0
    vpos = 7 + count
    e = 6
    for i in range(len(active)):
        if not active[i]:
            continue
        column = lam_at + position
        lam = X[column]
        position += 1
        m = rows[i]
        md = np.zeros(3)
        rho = 0.0
        for r in range(m):
            for c in range(6):
                md[r] += M[i, r, c] * d[c]
            rho += md[r] * md[r]
        rho = np.sqrt(rho)
        if apex[i]:
            for c in range(6):
                J[c, column] = a[i, c]
                J[e, c] = a[i, c]
            J[e, 6] = -1.0
            e += 1
            for r in range(m):
                for c in range(6):
                    J[c, vpos + r] = M[i, r, c]
                    J[e, c] = M[i, r, c]
                e += 1
            vpos += m
        else:
            gradient = np.zeros(6)  # a_i + M_i^T n
            for c in range(6):
                gradient[c] = a[i, c]
            if m > 0:
                n = md / rho
                for r in range(m):
                    for c in range(6):
                        gradient[c] += M[i, r, c] * n[r]
                # lam M^T (I - n n^T) M / rho
                P = np.eye(3)
                for r in range(m):
                    for s in range(m):
                        P[r, s] -= n[r] * n[s]
                for c in range(6):
                    for f in range(6):
                        total = 0.0
                        for r in range(m):
                            for s in range(m):
                                total += M[i, r, c] * P[r, s] * M[i, s, f]
                        J[c, f] += lam * total / rho
            for c in range(6):
                J[c, column] = gradient[c]
                J[e, c] = gradient[c]
            J[e, 6] = -1.0
            e += 1
    for j in range(count):
        J[e, lam_at + j] = 1.0


@numba.njit(cache=True, error_model="numpy")
def _polish_structure(a, M, rows, active, apex, d0, h0, forces_lam):
    """Newton's method on one structure; returns (converged, X)."""
    k = a.shape[0]
    count = 0
    apex_rows = 0
    for i in range(k):
        if active[i]:
            count += 1
            if apex[i]:
                apex_rows += rows[i]
    size = 7 + count + apex_rows
    X = np.zeros(size)
    for c in range(6):
        X[c] = d0[c]
    X[6] = h0
    position = 0
    for i in range(k):
        if active[i]:
            X[7 + position] = forces_lam[i]
            position += 1
    # v_i = lam_i u_i: start at 0 (the apex multipliers are determined linearly by Newton)
    F = np.zeros(size)
    J = np.zeros((size, size))
    scale = 0.0
    for i in range(k):
        scale = max(scale, _norm(a[i]))
    for _ in range(POLISH_STEPS):
        equations = _polish_residual(a, M, rows, active, apex, X, F)
        if equations != size:
            return False, X
        norm = _norm(F)
        if norm <= 1e-14 * max(scale, 1.0):
            return True, X
        _polish_jacobian(a, M, rows, active, apex, X, J)
        rhs = -F.copy()
        pivots = np.zeros(size, dtype=np.int64)
        if not _lu(J, pivots):
            return False, X
        _lu_solve(J, pivots, rhs)
        if not np.all(np.isfinite(rhs)):
            return False, X
        X = X + rhs
        # keep rho > 0 for the smooth contacts
    equations = _polish_residual(a, M, rows, active, apex, X, F)
    return _norm(F) <= 1e-12 * max(scale, 1.0), X


@numba.njit(cache=True, error_model="numpy")
def polish(a, M, rows, d, lam):
    """Newton polish of an approximate L1 worst direction d on its active structure.

    Unknowns: d (unit), h, the multipliers lam_i >= 0 of the active contacts and, for contacts
    at their cone's apex (``M_i d = 0``), ``v_i = lam_i u_i`` with ``|u_i| <= 1``. Equations:
    ``sum lam_i g_i = h d`` (g_i = ``a_i + M_i^T M_i d / |M_i d|``, or ``a_i + M_i^T u_i`` at an
    apex), ``raw_i(d) = h`` on the active contacts, ``M_i d = 0`` at an apex, ``sum lam_i = 1``
    (``|d| = 1`` follows: dot the first equation with d). The structure comes from d (and the approximate multipliers
    lam); a contact whose multiplier turns negative is dropped, an apex contact whose ``|u_i|``
    exceeds 1 is made smooth, and the result is accepted only if the closed-form h at the new d
    equals its h (no inactive contact above it).

    Returns
    -------
    code : int
        1 polished; 0 h <= 0 at d; -1 Newton did not converge; -2 an inactive contact rises
        above h; -3 worse than, or too far from, d; -4 no positive multiplier; -5 the structure
        kept changing. Only with 1 are the other outputs the polished ones.
    d : (6,) float
    h : float
    lam : (k,) float
    u : (k, 3) float
        ``u_i`` of the maximising slice force ``x_i = lam_i (nu~_i + B_i^T u_i)``.
    """
    k = a.shape[0]
    raw = raw_values(a, M, d)
    h = 0.0
    for value in raw:
        h = max(h, value)
    out_lam = np.zeros(k)
    out_u = np.zeros((k, 3))
    if not h > 0:
        return 0, d, h, out_lam, out_u
    active = np.zeros(k, dtype=np.bool_)
    apex = np.zeros(k, dtype=np.bool_)
    for i in range(k):
        active[i] = raw[i] >= h * (1.0 - POLISH_ACTIVE)
        if active[i] and rows[i] > 0:
            md = 0.0
            size = 0.0
            for r in range(rows[i]):
                t = 0.0
                for c in range(6):
                    t += M[i, r, c] * d[c]
                    size += M[i, r, c] * M[i, r, c]
                md += t * t
            apex[i] = np.sqrt(md) <= POLISH_APEX * np.sqrt(size)
    for _ in range(2 * k + 2):  # structure changes
        converged, X = _polish_structure(a, M, rows, active, apex, d, h, lam)
        if not converged:
            return -1, d, h, out_lam, out_u
        changed = False
        position = 0
        count = 0
        for i in range(k):
            if active[i]:
                count += 1
        vpos = 7 + count
        worst = 0.0
        worst_index = -1
        for i in range(k):
            if not active[i]:
                continue
            value = X[7 + position]
            position += 1
            if value < -1e-12:
                if value < worst:
                    worst = value
                    worst_index = i
            if apex[i]:
                v2 = 0.0
                for r in range(rows[i]):
                    v2 += X[vpos + r] * X[vpos + r]
                vpos += rows[i]
                if np.sqrt(v2) > max(value, 0.0) * (1.0 + 1e-9) + 1e-14:
                    apex[i] = False
                    changed = True
        if worst_index >= 0:
            active[worst_index] = False
            apex[worst_index] = False
            changed = True
        if changed:
            continue
        new_d = X[:6] / _norm(X[:6])
        new_h = X[6]
        closed = support_value(a, M, new_d, np.int64(L1))
        if not abs(closed - new_h) <= 1e-10 * abs(new_h):
            return -2, d, h, out_lam, out_u
        if not (closed <= h * (1.0 + 1e-9) and _norm(new_d - d) <= POLISH_RADIUS):
            return -3, d, h, out_lam, out_u
        position = 0
        vpos = 7 + count
        for i in range(k):
            if not active[i]:
                continue
            value = max(X[7 + position], 0.0)
            position += 1
            out_lam[i] = value
            m = rows[i]
            if apex[i]:
                for r in range(m):
                    out_u[i, r] = X[vpos + r] / value if value > 0 else 0.0
                vpos += m
            elif m > 0:
                md = np.zeros(3)
                rho = 0.0
                for r in range(m):
                    for c in range(6):
                        md[r] += M[i, r, c] * new_d[c]
                    rho += md[r] * md[r]
                rho = np.sqrt(rho)
                for r in range(m):
                    out_u[i, r] = md[r] / rho
        total = out_lam.sum()
        if not total > 0:
            return -4, d, h, out_lam, out_u
        return 1, new_d, closed, out_lam / total, out_u
    return -5, d, h, out_lam, out_u
