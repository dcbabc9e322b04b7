"""A small conic interior-point solver compiled with numba: :func:`conic_solve` and its helpers.

The conic programs graspplan solves in a loop (the tangent-plane steps of the worst-direction
search, :mod:`graspplan.quality.epsilon.kernels`) have 7 to about 20 variables; a general solver
spends most of its time in set-up and in Python around each call, so this one runs compiled,
called from other compiled code. Clarabel (:mod:`graspplan.solvers.clarabel_adapter`) stays the
reference and takes over where a compiled solve fails: the tests compare both.

Conic form (Clarabel's, :mod:`graspplan.solvers.conic_form`): ``min q.x  s.t.  A x + s = b,
s in K``, K a product of cones listed in order by ``kinds`` (ZERO: equations, first; NONNEG;
SOC: ``s_0 >= |s_1:|``) and ``sizes``.

:func:`conic_solve` is a primal-dual interior-point method with Nesterov-Todd scaling and
Mehrotra's predictor-corrector (Vandenberghe, "The CVXOPT linear and quadratic cone program
solvers", 2010; the SOC scaling as in ECOS, Domahidi, Chu and Boyd, 2013), started from a
strictly feasible primal point the caller supplies and the cones' identities as duals. The
normal equations ``A^T W^-2 A`` lose accuracy as the gap closes, so it is run to a relative gap
of about 1e-6 (``worst_direction.COMPILED_GAP``), which the tangent-plane iteration needs
(every step still lowers h: the step's end is feasible), and
:func:`graspplan.quality.epsilon.kernels.polish` then solves the L1 minimiser's optimality
conditions by Newton's method to rounding.

Statuses are the kernels' own int codes (``SOLVED``, ``ALMOST_SOLVED``, ``MAX_ITERATIONS``,
``NUMERICAL``): compiled callers branch on them; they never reach a result file. ``ALMOST_SOLVED``
is Clarabel's "almost solved": where the strict residuals are not reached (the normal equations'
accuracy runs out near a degenerate optimum, and the steps shrink to nothing), the iterate with the
smallest residuals among those within ``ALMOST_FEASIBILITY`` and the gap tolerance is returned.
"""


from __future__ import annotations

import numba
import numpy as np

from ..kernel_codes import ALMOST_SOLVED, MAX_ITERATIONS, NUMERICAL, SOLVED
from .conic_form import NONNEG, SOC, ZERO

__all__ = ["ZERO", "NONNEG", "SOC", "SOLVED", "ALMOST_SOLVED", "MAX_ITERATIONS", "NUMERICAL", "conic_solve"]

MAX_IPM = 60
STEP_SHARE = 0.99  # share of the step to the cone boundary taken
FEASIBILITY = 1e-8  # relative primal and dual residuals accepted
ABSOLUTE_GAP = 1e-14  # duality gap accepted whatever the objective (optimum 0 outside force closure)
ALMOST_FEASIBILITY = 1e-6  # relative residuals of an ALMOST_SOLVED iterate
STALLED_STEP = 1e-2  # a step shorter than this, with an ALMOST_SOLVED iterate in hand, ends the solve


@numba.njit(cache=True, error_model="numpy")
def _dot(u, v):
    """``u . v`` of two vectors (a loop: numba's ``@`` goes through BLAS wrappers that take
    seconds to compile and nothing to run at these sizes)."""
    total = 0.0
    for i in range(u.shape[0]):
        total += u[i] * v[i]
    return total


@numba.njit(cache=True, error_model="numpy")
def _norm(u):
    """``|u|`` of a vector."""
    return np.sqrt(_dot(u, u))


@numba.njit(cache=True, error_model="numpy")
def _interior(v, kinds, sizes):
    """True when v lies strictly inside the cone product."""
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        if kinds[j] == NONNEG:
            for r in range(row, row + m):
                if not v[r] > 0.0:
                    return False
        else:
            w = 0.0
            for r in range(row + 1, row + m):
                w += v[r] * v[r]
            if not v[row] > np.sqrt(w):
                return False
        row += m
    return True


@numba.njit(cache=True, error_model="numpy")
def _max_step(v, dv, kinds, sizes):
    """The largest alpha with ``v + alpha dv`` in the cone product (v interior), or +inf."""
    best = np.inf
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        if kinds[j] == NONNEG:
            for r in range(row, row + m):
                if dv[r] < 0.0:
                    best = min(best, -v[r] / dv[r])
        else:
            # (v0 + a d0)^2 - |v1 + a d1|^2 >= 0 with v0 + a d0 >= 0
            d0 = dv[row]
            qa = d0 * d0
            qb = v[row] * d0
            qc = v[row] * v[row]
            for r in range(row + 1, row + m):
                qa -= dv[r] * dv[r]
                qb -= v[r] * dv[r]
                qc -= v[r] * v[r]
            qb *= 2.0
            if d0 < 0.0:
                best = min(best, -v[row] / d0)
            if qa == 0.0:
                if qb < 0.0:
                    best = min(best, -qc / qb)
            else:
                disc = qb * qb - 4.0 * qa * qc
                if disc >= 0.0:
                    root = np.sqrt(disc)
                    # stable roots of qa t^2 + qb t + qc (qc > 0)
                    t = -0.5 * (qb + root) if qb >= 0.0 else -0.5 * (qb - root)
                    for candidate in (t / qa, qc / t if t != 0.0 else np.inf):
                        if candidate > 0.0:
                            best = min(best, candidate)
        row += m
    return best


@numba.njit(cache=True, error_model="numpy")
def _scaling(s, z, kinds, sizes, inverse_square, lam, w_bar, eta):
    """Nesterov-Todd scaling of each cone at (s, z): ``lambda = W z = W^-1 s`` (in lam) and
    ``W^-2`` (block diagonal, in inverse_square); SOC blocks keep w-bar and eta for W."""
    inverse_square[:, :] = 0.0
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        if kinds[j] == NONNEG:
            for r in range(row, row + m):
                inverse_square[r, r] = z[r] / s[r]
                lam[r] = np.sqrt(s[r] * z[r])
        else:
            ss = s[row] * s[row]
            zz = z[row] * z[row]
            for r in range(row + 1, row + m):
                ss -= s[r] * s[r]
                zz -= z[r] * z[r]
            ns = np.sqrt(ss)
            nz = np.sqrt(zz)
            dot = 0.0  # s-bar . z-bar
            for r in range(row, row + m):
                dot += s[r] * z[r]
            dot /= ns * nz
            gamma = np.sqrt(0.5 * (1.0 + dot))
            w_bar[row] = (s[row] / ns + z[row] / nz) / (2.0 * gamma)
            for r in range(row + 1, row + m):
                w_bar[r] = (s[r] / ns - z[r] / nz) / (2.0 * gamma)
            # W = e [[w0, w1^T], [w1, I + w1 w1^T / (1 + w0)]] (Domahidi et al., ECOS, 2013) is
            # e (2 v v^T - J) with v = (sqrt((1 + w0) / 2), w1 / sqrt(2 (1 + w0))): keep v
            w0 = w_bar[row]
            head = np.sqrt(0.5 * (1.0 + w0))
            for r in range(row + 1, row + m):
                w_bar[r] /= 2.0 * head
            w_bar[row] = head
            e = np.sqrt(ns / nz)
            eta[j] = e
            # W = e (2 w w^T - J); W^-1 = (1/e) (2 J w w^T J - J); W^-2 = (1/e^2)(2 Jw (Jw)^T - J)^2
            # (2 Jw (Jw)^T - J)^2 = 4 Jw (w^T J J w) (Jw)^T - 2 Jw w^T - 2 w (Jw)^T + I
            #                    = 4 (w.w) Jw (Jw)^T - 2 (Jw w^T + w (Jw)^T) + I   (J J = I)
            ww = 0.0
            for r in range(row, row + m):
                ww += w_bar[r] * w_bar[r]
            for a in range(m):
                jwa = w_bar[row + a] if a == 0 else -w_bar[row + a]
                for c in range(m):
                    jwc = w_bar[row + c] if c == 0 else -w_bar[row + c]
                    value = 4.0 * ww * jwa * jwc - 2.0 * (jwa * w_bar[row + c] + w_bar[row + a] * jwc)
                    if a == c:
                        value += 1.0
                    inverse_square[row + a, row + c] = value / (e * e)
            # lambda = W z = e (2 w (w . z) - J z)
            wz = 0.0
            for r in range(row, row + m):
                wz += w_bar[r] * z[r]
            lam[row] = e * (2.0 * w_bar[row] * wz - z[row])
            for r in range(row + 1, row + m):
                lam[r] = e * (2.0 * w_bar[r] * wz + z[r])
        row += m


@numba.njit(cache=True, error_model="numpy")
def _apply_w(v, kinds, sizes, w_bar, eta, s_nonneg, z_nonneg, out, inverse):
    """``out = W v`` (or ``W^-1 v`` with inverse) blockwise."""
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        if kinds[j] == NONNEG:
            for r in range(row, row + m):
                scale = np.sqrt(s_nonneg[r] / z_nonneg[r])
                out[r] = v[r] / scale if inverse else v[r] * scale
        else:
            e = eta[j]
            if not inverse:  # W v = e (2 w (w . v) - J v)
                wv = 0.0
                for r in range(row, row + m):
                    wv += w_bar[r] * v[r]
                out[row] = e * (2.0 * w_bar[row] * wv - v[row])
                for r in range(row + 1, row + m):
                    out[r] = e * (2.0 * w_bar[r] * wv + v[r])
            else:  # W^-1 v = (1/e) (2 Jw ((Jw) . v) - J v)
                jwv = w_bar[row] * v[row]
                for r in range(row + 1, row + m):
                    jwv -= w_bar[r] * v[r]
                out[row] = (2.0 * w_bar[row] * jwv - v[row]) / e
                for r in range(row + 1, row + m):
                    out[r] = (-2.0 * w_bar[r] * jwv + v[r]) / e
        row += m


@numba.njit(cache=True, error_model="numpy")
def _jordan_divide(lam, r, kinds, sizes, out):
    """``out = lam \\ r`` (solve ``lam o out = r`` in the Jordan algebra of each cone)."""
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        if kinds[j] == NONNEG:
            for i in range(row, row + m):
                out[i] = r[i] / lam[i]
        else:
            l0 = lam[row]
            det = l0 * l0
            dot = 0.0
            for i in range(row + 1, row + m):
                det -= lam[i] * lam[i]
                dot += lam[i] * r[i]
            x0 = (l0 * r[row] - dot) / det
            out[row] = x0
            for i in range(row + 1, row + m):
                out[i] = (r[i] - x0 * lam[i]) / l0
        row += m


@numba.njit(cache=True, error_model="numpy")
def _jordan_product(u, v, kinds, sizes, out):
    """``out = u o v`` per cone (NONNEG: elementwise; SOC: ``(u . v, u0 v1 + v0 u1)``)."""
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        if kinds[j] == NONNEG:
            for i in range(row, row + m):
                out[i] = u[i] * v[i]
        else:
            dot = 0.0
            for i in range(row, row + m):
                dot += u[i] * v[i]
            out[row] = dot
            for i in range(row + 1, row + m):
                out[i] = u[row] * v[i] + v[row] * u[i]
        row += m


@numba.njit(cache=True, error_model="numpy")
def _lu(M, pivots):
    """LU factorisation with partial pivoting in place; False if singular."""
    size = M.shape[0]
    for col in range(size):
        pivot = col
        best = abs(M[col, col])
        for r in range(col + 1, size):
            if abs(M[r, col]) > best:
                best = abs(M[r, col])
                pivot = r
        pivots[col] = pivot
        if not best > 0.0:
            return False
        if pivot != col:
            for c in range(size):
                M[col, c], M[pivot, c] = M[pivot, c], M[col, c]
        for r in range(col + 1, size):
            M[r, col] /= M[col, col]
            factor = M[r, col]
            if factor != 0.0:
                for c in range(col + 1, size):
                    M[r, c] -= factor * M[col, c]
    return True


@numba.njit(cache=True, error_model="numpy")
def _lu_solve(M, pivots, rhs):
    """Solve with the factors of :func:`_lu`; the solution overwrites rhs."""
    size = M.shape[0]
    for col in range(size):  # the row interchanges, in order (they moved whole rows of L too)
        p = pivots[col]
        if p != col:
            rhs[col], rhs[p] = rhs[p], rhs[col]
    for col in range(size):
        for r in range(col + 1, size):
            rhs[r] -= M[r, col] * rhs[col]
    for col in range(size - 1, -1, -1):
        total = rhs[col]
        for c in range(col + 1, size):
            total -= M[col, c] * rhs[c]
        rhs[col] = total / M[col, col]


@numba.njit(cache=True, error_model="numpy")
def _block_product(blocks, kinds, sizes, v, out):
    """``out = blocks v`` for a block-diagonal matrix stored densely (blocks of the cones)."""
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        if kinds[j] == NONNEG:
            for r in range(row, row + m):
                out[r] = blocks[r, r] * v[r]
        else:
            for r in range(row, row + m):
                total = 0.0
                for t in range(row, row + m):
                    total += blocks[r, t] * v[t]
                out[r] = total
        row += m


@numba.njit(cache=True, error_model="numpy")
def _normal_matrix(K, blocks, kinds, sizes, H, scratch):
    """``H = K^T blocks K`` (n x n) for block-diagonal blocks; scratch is (rows, n)."""
    n = K.shape[1]
    row = 0
    for j in range(len(kinds)):
        m = sizes[j]
        for r in range(row, row + m):
            for c in range(n):
                if kinds[j] == NONNEG:
                    scratch[r, c] = blocks[r, r] * K[r, c]
                else:
                    total = 0.0
                    for t in range(row, row + m):
                        total += blocks[r, t] * K[t, c]
                    scratch[r, c] = total
        row += m
    for c in range(n):
        for f in range(c, n):
            total = 0.0
            for r in range(K.shape[0]):
                total += K[r, c] * scratch[r, f]
            H[c, f] = total
            H[f, c] = total


@numba.njit(cache=True, error_model="numpy")
def _search_direction(K, E, rows_k, n, equations, kinds, sizes, system, pivots, inverse_square, lam, w_bar, eta, s, z,
                      r_dual, r_eq, r_primal, r_comp, dx, dy, dz, ds, work, work2):
    """Newton direction of the scaled KKT system for the complementarity right side r_comp.

    ``lam o (W dz + W^-1 ds) = r_comp`` gives ``ds = W (lam \\ r_comp) - W^2 dz``; with
    ``A dx + ds = -r_primal`` that is ``dz = W^-2 (A dx + r_primal + W (lam \\ r_comp))``, and the
    dual equation becomes ``A^T W^-2 A dx + E^T dy = -r_dual - A^T W^-2 (r_primal + W (lam \\ r_comp))``.
    """
    _jordan_divide(lam, r_comp, kinds, sizes, work)
    _apply_w(work, kinds, sizes, w_bar, eta, s, z, work2, False)  # W (lam \ r_comp)
    for r in range(rows_k):
        work[r] = r_primal[r] + work2[r]
    # rhs
    rhs = np.zeros(n + equations)
    _block_product(inverse_square, kinds, sizes, work, work2)
    for c in range(n):
        total = -r_dual[c]
        for r in range(rows_k):
            total -= K[r, c] * work2[r]
        rhs[c] = total
    for e in range(equations):
        rhs[n + e] = -r_eq[e]
    _lu_solve(system, pivots, rhs)
    for c in range(n):
        dx[c] = rhs[c]
    for e in range(equations):
        dy[e] = rhs[n + e]
    # dz = W^-2 (K dx + work); ds = W (lam \ r_comp) - W^2 dz = work2 - (K dx + work) + ...
    for r in range(rows_k):
        total = work[r]
        for c in range(n):
            total += K[r, c] * dx[c]
        ds[r] = total  # K dx + r_primal + W (lam \ r_comp)
    _block_product(inverse_square, kinds, sizes, ds, dz)
    # ds = -r_primal - K dx
    for r in range(rows_k):
        total = -r_primal[r]
        for c in range(n):
            total -= K[r, c] * dx[c]
        ds[r] = total


@numba.njit(cache=True, error_model="numpy")
def _stack(y, z, out):
    """``out = (y, z)``, element by element: an array slice assignment would compile numba's
    shape-mismatch message (string formatting, seconds of compile time) into every kernel above."""
    for e in range(len(y)):
        out[e] = y[e]
    for r in range(len(z)):
        out[len(y) + r] = z[r]


@numba.njit(cache=True, error_model="numpy")
def _unless_almost(status, x, z, almost_x, almost_z, almost_residual, iteration):
    """How a solve that stops short of its strict residuals ends: ``ALMOST_SOLVED`` with the best
    iterate kept within ``ALMOST_FEASIBILITY`` and the gap tolerance, where there is one, else
    ``status`` with the current iterate."""
    if almost_residual <= ALMOST_FEASIBILITY:
        return ALMOST_SOLVED, almost_x, almost_z, iteration
    return status, x, z, iteration


@numba.njit(cache=True, error_model="numpy")
def conic_solve(q, A, b, kinds, sizes, x0, tol):
    """Solve the conic program by a primal-dual interior-point method (Mehrotra
    predictor-corrector, Nesterov-Todd scaling; Vandenberghe, "The CVXOPT linear and quadratic
    cone program solvers", 2010), from ``x0``, whose slack ``b - A x0`` must lie inside K
    (the builders supply one) and which satisfies the equations.

    Returns
    -------
    status : int
        SOLVED, ALMOST_SOLVED (the best iterate within ``ALMOST_FEASIBILITY``, where the strict
        residuals were not reached), MAX_ITERATIONS or NUMERICAL.
    x : (n,) float
    z : (rows,) float
        Dual variables (Clarabel's sign convention: ``q + A^T z = 0``, equations included).
    iterations : int
    """
    rows, n = A.shape
    x = x0.copy()
    z_out = np.zeros(rows)
    equations = np.int64(0)  # not the literal 0: one compiled signature of _search_direction, not two
    leading = 0  # the equations are the leading cones (the builders put them first)
    degree = 0.0
    for j in range(len(kinds)):
        if kinds[j] == ZERO:
            if leading != j:
                return NUMERICAL, x, z_out, 0
            equations += sizes[j]
            leading += 1
        elif kinds[j] == NONNEG:
            degree += sizes[j]
        else:
            degree += 1.0
    E = A[:equations]
    K = A[equations:]
    cone_kinds = kinds[leading:]
    cone_sizes = sizes[leading:]
    bK = b[equations:]
    bE = b[:equations]
    rows_k = rows - equations
    s = bK.copy()
    for r in range(s.shape[0]):
        for c in range(n):
            s[r] -= K[r, c] * x[c]
    if not _interior(s, cone_kinds, cone_sizes):
        return NUMERICAL, x, z_out, 0
    # dual start: the cones' identities, scaled to the primal slack
    z = np.zeros(rows_k)
    scale = 0.0
    for r in range(rows_k):
        scale = max(scale, abs(s[r]))
    row = 0
    for j in range(len(cone_kinds)):
        m = cone_sizes[j]
        if cone_kinds[j] == NONNEG:
            for r in range(row, row + m):
                z[r] = 1.0
        else:
            z[row] = 1.0
        row += m
    y = np.zeros(equations)
    inverse_square = np.zeros((rows_k, rows_k))
    lam = np.zeros(rows_k)
    w_bar = np.zeros(rows_k)
    eta = np.ones(len(cone_kinds))
    size = n + equations
    system = np.zeros((size, size))
    H = np.zeros((n, n))
    scratch = np.zeros((rows_k, n))
    pivots = np.zeros(size, dtype=np.int64)
    r_dual = np.zeros(n)
    r_eq = np.zeros(equations)
    r_primal = np.zeros(rows_k)
    r_comp = np.zeros(rows_k)
    dx = np.zeros(n)
    dy = np.zeros(equations)
    dz = np.zeros(rows_k)
    ds = np.zeros(rows_k)
    dx2 = np.zeros(n)
    dy2 = np.zeros(equations)
    dz2 = np.zeros(rows_k)
    ds2 = np.zeros(rows_k)
    work = np.zeros(rows_k)
    work2 = np.zeros(rows_k)
    scaled_ds = np.zeros(rows_k)
    scaled_dz = np.zeros(rows_k)
    product = np.zeros(rows_k)
    norm_q = _norm(q)
    norm_b = 0.0
    for r in range(rows):
        norm_b = max(norm_b, abs(b[r]))
    # the best iterate within the gap tolerance and ALMOST_FEASIBILITY (its residual, relative)
    almost_x = np.zeros(n)
    almost_z = np.zeros(rows)
    almost_residual = np.inf
    for iteration in range(MAX_IPM):
        # residuals
        for c in range(n):
            total = q[c]
            for e in range(equations):
                total += E[e, c] * y[e]
            for r in range(rows_k):
                total += K[r, c] * z[r]
            r_dual[c] = total
        for e in range(equations):
            total = -bE[e]
            for c in range(n):
                total += E[e, c] * x[c]
            r_eq[e] = total
        for r in range(rows_k):
            total = s[r] - bK[r]
            for c in range(n):
                total += K[r, c] * x[c]
            r_primal[r] = total
        gap = _dot(s, z)
        primal = _dot(q, x)
        dual_residual = _norm(r_dual)
        primal_residual = max(_norm(r_primal), _norm(r_eq) if equations > 0 else 0.0)
        if (
            gap <= tol * abs(primal) + ABSOLUTE_GAP
            and dual_residual <= FEASIBILITY * (1.0 + norm_q)
            and primal_residual <= FEASIBILITY * (1.0 + norm_b)
        ):
            _stack(y, z, z_out)
            return SOLVED, x, z_out, iteration
        residual = max(dual_residual / (1.0 + norm_q), primal_residual / (1.0 + norm_b))
        if gap <= tol * abs(primal) + ABSOLUTE_GAP and residual <= ALMOST_FEASIBILITY and residual < almost_residual:
            almost_residual = residual
            for c in range(n):
                almost_x[c] = x[c]
            _stack(y, z, almost_z)
        mu = gap / degree
        _scaling(s, z, cone_kinds, cone_sizes, inverse_square, lam, w_bar, eta)
        # H = K^T W^-2 K
        _normal_matrix(K, inverse_square, cone_kinds, cone_sizes, H, scratch)
        for c in range(n):
            for f in range(n):
                system[c, f] = H[c, f]
            for e in range(equations):
                system[c, n + e] = E[e, c]
                system[n + e, c] = E[e, c]
        for e in range(equations):
            for f in range(equations):
                system[n + e, n + f] = 0.0
        if not _lu(system, pivots):
            return _unless_almost(NUMERICAL, x, z_out, almost_x, almost_z, almost_residual, iteration)
        # affine (predictor) direction: r_comp = -lam o lam
        _jordan_product(lam, lam, cone_kinds, cone_sizes, r_comp)
        for r in range(rows_k):
            r_comp[r] = -r_comp[r]
        _search_direction(K, E, rows_k, n, equations, cone_kinds, cone_sizes, system, pivots, inverse_square, lam, w_bar,
                          eta, s, z, r_dual, r_eq, r_primal, r_comp, dx, dy, dz, ds, work, work2)
        alpha = min(1.0, _max_step(s, ds, cone_kinds, cone_sizes), _max_step(z, dz, cone_kinds, cone_sizes))
        affine_gap = 0.0
        for r in range(rows_k):
            affine_gap += (s[r] + alpha * ds[r]) * (z[r] + alpha * dz[r])
        sigma = max(0.0, min(1.0, affine_gap / gap)) ** 3
        # combined direction: r_comp = -lam o lam + sigma mu e - (W^-1 ds_a) o (W dz_a)
        _apply_w(ds, cone_kinds, cone_sizes, w_bar, eta, s, z, scaled_ds, True)
        _apply_w(dz, cone_kinds, cone_sizes, w_bar, eta, s, z, scaled_dz, False)
        _jordan_product(scaled_ds, scaled_dz, cone_kinds, cone_sizes, product)
        _jordan_product(lam, lam, cone_kinds, cone_sizes, r_comp)
        row = 0
        for j in range(len(cone_kinds)):
            m = cone_sizes[j]
            for r in range(row, row + m):
                r_comp[r] = -r_comp[r] - product[r]
                if cone_kinds[j] == NONNEG or r == row:
                    r_comp[r] += sigma * mu
            row += m
        _search_direction(K, E, rows_k, n, equations, cone_kinds, cone_sizes, system, pivots, inverse_square, lam, w_bar,
                          eta, s, z, r_dual, r_eq, r_primal, r_comp, dx2, dy2, dz2, ds2, work, work2)
        alpha = min(1.0, STEP_SHARE * min(_max_step(s, ds2, cone_kinds, cone_sizes), _max_step(z, dz2, cone_kinds, cone_sizes)))
        for _ in range(30):  # rounding can put the step's end just outside: shorten it
            for r in range(rows_k):
                work[r] = s[r] + alpha * ds2[r]
                work2[r] = z[r] + alpha * dz2[r]
            if _interior(work, cone_kinds, cone_sizes) and _interior(work2, cone_kinds, cone_sizes):
                break
            alpha *= 0.5
        else:
            return _unless_almost(NUMERICAL, x, z_out, almost_x, almost_z, almost_residual, iteration)
        if alpha < STALLED_STEP and almost_residual <= ALMOST_FEASIBILITY:
            return ALMOST_SOLVED, almost_x, almost_z, iteration
        for c in range(n):
            x[c] += alpha * dx2[c]
        for e in range(equations):
            y[e] += alpha * dy2[e]
        for r in range(rows_k):
            s[r] = work[r]
            z[r] = work2[r]
    return _unless_almost(MAX_ITERATIONS, x, z_out, almost_x, almost_z, almost_residual, MAX_IPM)
