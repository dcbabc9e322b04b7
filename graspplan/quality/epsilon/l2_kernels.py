"""Compiled local search of the L2 worst direction (FPC and PCWF contacts): Newton's method on
the sphere with the closed-form support function, its gradient and its Hessian.

For the L2 budget ``h(d) = |p|`` with ``p = Proj_FC(G^T d)``, and the maximising force is
``x* = p / h`` in closed form (MATH.md section 4). Half the squared norm of a projection onto a
closed convex cone is continuously differentiable with gradient the projection itself (Moreau:
``|Proj_K(c)|^2 / 2 = dist(c, K°)^2 / 2``), and ``c . Proj_K(c) = |Proj_K(c)|^2``; so where
``h > 0``

- the gradient is ``grad h = G p / h = G x*``, and its part tangent to the sphere is
  ``G x* - h d``: the search's stationarity ``|G x* - h d|``, 0 exactly where the tangent-plane
  iteration of :mod:`graspplan.quality.epsilon.worst_direction` stops;
- the Hessian is ``G (J / h - p p^T / h^3) G^T`` with ``J`` the Jacobian of the projection, which
  is block-diagonal and piecewise constant in form: per FPC contact 1 or 0; per PCWF contact with
  ``c = s nu + t e`` (``|e| = 1``, ``e`` orthogonal to the normal ``nu``) ``I`` inside the cone, 0
  in its polar, and on the projection onto the boundary ray
  ``(u u^T) / (1 + mu^2) + (s + mu t) mu / ((1 + mu^2) t) (I - nu nu^T - e e^T)``, ``u = nu + mu e``.

h is C^1 and piecewise C^2 (the Hessian jumps where a contact's ``c_i`` crosses its cone's
boundary or its polar's), so Newton's method is safeguarded: the Riemannian Newton step
(the Hessian minus ``h I`` on the tangent space; MATH.md's reading of the sphere), a gradient
step where that is not a descent direction, and a backtracking (Armijo) search on the exact h
along the retraction ``(d + t eta) / |d + t eta|``. Every accepted step lowers h, as the
tangent-plane iteration's do, so a race between seeds compares the same kind of values.

SFCE contacts project onto an elliptic cone without a closed form (bisection, in numpy): their
L2 searches stay on the reference path (Clarabel tangent-plane steps).
"""

from __future__ import annotations

import numba
import numpy as np

from ...contact_models import L2_FRICTION, L2_FRICTIONLESS
from ...kernel_codes import L2_FAILED as FAILED
from ...kernel_codes import L2_SOLVED as SOLVED
from ...solvers.conic_kernels import _lu, _lu_solve

#: model codes of the compiled projection, from the contact models (``l2_kernel_code``; a model
#: without one, SFCE, projects in numpy)
FPC_CODE, PCWF_CODE = L2_FRICTIONLESS, L2_FRICTION

ARMIJO = 1e-4
BACKTRACKS = 40
PLANE_NEWTON = 60  # semismooth Newton iterations of one tangent-plane step at most
PLANE_RADIUS = 10.0  # as the reference's trust region: |y| beyond it, the step is not bounded
SWITCH = 1e-6  # the tangent-plane steps end when one lowers h by this relative (Newton goes on)


@numba.njit(cache=True, error_model="numpy")
def l2_state(G, nu, mu, codes, offsets, d, p, jacobian, with_jacobian=True):
    """``h(d) = |Proj_FC(G^T d)|`` (the closed forms of the models' ``project``,
    :func:`graspplan.cones.project`), with ``p = Proj_FC(G^T d)`` (n,) and (``with_jacobian``)
    the projection's Jacobian (n, n), dense, written into the arrays given."""
    n = G.shape[1]
    c = np.zeros(n)
    for col in range(n):
        total = 0.0
        for r in range(6):
            total += G[r, col] * d[r]
        c[col] = total
    if with_jacobian:
        jacobian[:, :] = 0.0
    square = 0.0
    for i in range(len(codes)):
        start = offsets[i]
        if codes[i] == FPC_CODE:
            if c[start] > 0.0:
                p[start] = c[start]
                if with_jacobian:
                    jacobian[start, start] = 1.0
                square += c[start] * c[start]
            else:
                p[start] = 0.0
            continue
        s = c[start] * nu[i, 0] + c[start + 1] * nu[i, 1] + c[start + 2] * nu[i, 2]
        e = np.zeros(3)
        t = 0.0
        for axis in range(3):
            e[axis] = c[start + axis] - s * nu[i, axis]
            t += e[axis] * e[axis]
        t = np.sqrt(t)
        m = mu[i]
        if t <= m * s:  # inside the cone
            for axis in range(3):
                p[start + axis] = c[start + axis]
                if with_jacobian:
                    jacobian[start + axis, start + axis] = 1.0
            square += s * s + t * t
        elif m * t <= -s:  # in the polar cone
            for axis in range(3):
                p[start + axis] = 0.0
        else:  # onto the boundary ray u = nu + mu e
            for axis in range(3):
                e[axis] /= t
            alpha = (s + m * t) / (1.0 + m * m)
            tangential = alpha * m / t
            for r in range(3):
                u_r = nu[i, r] + m * e[r]
                p[start + r] = alpha * u_r
                if not with_jacobian:
                    continue
                for q in range(3):
                    u_q = nu[i, q] + m * e[q]
                    value = u_r * u_q / (1.0 + m * m) - tangential * (nu[i, r] * nu[i, q] + e[r] * e[q])
                    if r == q:
                        value += tangential
                    jacobian[start + r, start + q] = value
            square += alpha * alpha * (1.0 + m * m)
    return np.sqrt(square)


@numba.njit(cache=True, error_model="numpy")
def l2_value(G, nu, mu, codes, offsets, d):
    """``h(d)`` alone."""
    return l2_state(G, nu, mu, codes, offsets, d, np.zeros(G.shape[1]), np.zeros((1, 1)), False)


@numba.njit(cache=True, error_model="numpy")
def l2_values(G, nu, mu, codes, offsets, D):
    """``h`` for a batch (m, 6) of directions (the support function's compiled L2 values)."""
    out = np.empty(D.shape[0])
    p = np.zeros(G.shape[1])
    jacobian = np.zeros((1, 1))
    for j in range(D.shape[0]):
        out[j] = l2_state(G, nu, mu, codes, offsets, D[j], p, jacobian, False)
    return out


@numba.njit(cache=True, error_model="numpy")
def l2_derivatives(G, nu, mu, codes, offsets, d):
    """``(h, grad h (6,), Hessian of h (6, 6), x* (n,))`` at d (h > 0)."""
    n = G.shape[1]
    p = np.zeros(n)
    jacobian = np.zeros((n, n))
    h = l2_state(G, nu, mu, codes, offsets, d, p, jacobian)
    w = np.zeros(6)
    for r in range(6):
        for col in range(n):
            w[r] += G[r, col] * p[col]
    hessian = np.zeros((6, 6))
    gj = np.zeros((6, n))
    for r in range(6):
        for col in range(n):
            total = 0.0
            for f in range(n):
                total += G[r, f] * jacobian[f, col]
            gj[r, col] = total
    for r in range(6):
        for q in range(6):
            total = 0.0
            for col in range(n):
                total += gj[r, col] * G[q, col]
            hessian[r, q] = total / h - w[r] * w[q] / (h * h * h)
    gradient = w / h
    return h, gradient, hessian, p / h


@numba.njit(cache=True, error_model="numpy")
def _plane_basis(d):
    """An orthonormal basis (6, 5) of the plane orthogonal to the unit vector d (a Householder
    reflection that maps e_0 to -+d: its other columns)."""
    v = d.copy()
    v[0] += 1.0 if d[0] >= 0.0 else -1.0
    scale = 2.0 / np.sum(v * v)
    basis = np.zeros((6, 5))
    for col in range(5):
        for r in range(6):
            basis[r, col] = -scale * v[r] * v[col + 1]
        basis[col + 1, col] += 1.0
    return basis


@numba.njit(cache=True, error_model="numpy")
def l2_plane_step(G, nu, mu, codes, offsets, d):
    """The tangent-plane step ``argmin { h(y) : d . y = 1 }`` normalised (see
    ``tangent_plane.tangent_plane_step``), by semismooth Newton on the convex, continuously
    differentiable ``h(y)^2 / 2`` (gradient ``G p``, generalised Hessian ``G J G^T``) over the
    plane ``y = d + Z w``, with a backtracking search on the exact value.

    Returns status, direction (6,), and the maximising force ``x* = p / h`` at it.
    """
    n = G.shape[1]
    basis = _plane_basis(d)
    y = d.copy()
    p = np.zeros(n)
    jacobian = np.zeros((n, n))
    h = l2_state(G, nu, mu, codes, offsets, y, p, jacobian)
    scale = np.sqrt(np.sum(G * G))
    system = np.zeros((5, 5))
    pivots = np.zeros(5, dtype=np.int64)
    gz = np.zeros((n, 5))  # G^T Z
    for col in range(n):
        for c in range(5):
            total = 0.0
            for r in range(6):
                total += G[r, col] * basis[r, c]
            gz[col, c] = total
    for _ in range(PLANE_NEWTON):
        if not h > 0.0:
            break
        gradient = np.zeros(5)  # Z^T G p
        for c in range(5):
            total = 0.0
            for col in range(n):
                total += gz[col, c] * p[col]
            gradient[c] = total
        size = np.sqrt(np.sum(gradient * gradient))
        if size <= 1e-14 * scale * h:
            break
        trace = 0.0
        for c in range(5):
            for f in range(c, 5):
                total = 0.0
                for col in range(n):
                    for g in range(n):
                        if jacobian[col, g] != 0.0:
                            total += gz[col, c] * jacobian[col, g] * gz[g, f]
                system[c, f] = total
                system[f, c] = total
            trace += system[c, c]
        for c in range(5):
            system[c, c] += 1e-12 * trace + 1e-300
        step_w = -gradient
        if _lu(system, pivots):
            _lu_solve(system, pivots, step_w)
        slope = np.sum(step_w * gradient)
        if not (np.all(np.isfinite(step_w)) and slope < 0.0):
            step_w = -gradient / (scale * scale)
            slope = np.sum(step_w * gradient)
        direction = np.zeros(6)
        for r in range(6):
            for c in range(5):
                direction[r] += basis[r, c] * step_w[c]
        phi = 0.5 * h * h
        t = 1.0
        accepted = False
        for _ in range(BACKTRACKS):
            trial = y + t * direction
            value = l2_value(G, nu, mu, codes, offsets, trial)
            if 0.5 * value * value <= phi + ARMIJO * t * slope:
                accepted = True
                break
            t *= 0.5
        if not accepted or not value < h:
            break
        y = trial
        h = l2_state(G, nu, mu, codes, offsets, y, p, jacobian)
        if np.sqrt(np.sum(y * y)) > PLANE_RADIUS:
            return FAILED, d.copy(), np.zeros(n)
    norm = np.sqrt(np.sum(y * y))
    if not (h > 0.0 and np.isfinite(h)):
        return FAILED, d.copy(), np.zeros(n)
    return SOLVED, y / norm, p / h


@numba.njit(cache=True, error_model="numpy")
def l2_search(G, nu, mu, codes, offsets, d0, max_steps):
    """The tangent-plane iteration of the L2 worst direction from ``d0``
    (:func:`l2_plane_step`), at most ``max_steps`` steps, ending where a step lowers h by at most
    ``SWITCH`` relative (Newton's method on the sphere, :func:`l2_refine`, takes it from there
    to rounding: ``worst_direction``'s polish).

    Returns status, h, direction, force x* (closed form at the direction), steps.
    """
    n = G.shape[1]
    d = d0 / np.sqrt(np.sum(d0 * d0))
    h = l2_value(G, nu, mu, codes, offsets, d)
    force = np.zeros(n)
    have_force = False
    steps = 0
    while steps < max_steps and h > 0.0:
        status, image, image_force = l2_plane_step(G, nu, mu, codes, offsets, d)
        if status != SOLVED:
            return status, h, d, force, steps
        steps += 1
        value = l2_value(G, nu, mu, codes, offsets, image)
        if not value < h:
            break
        decrease = h - value
        d, h, force, have_force = image, value, image_force, True
        if decrease <= SWITCH * h:
            break
    if not h > 0.0:
        return SOLVED, 0.0, d, np.zeros(n), steps
    if not have_force:
        force = l2_derivatives(G, nu, mu, codes, offsets, d)[3]
    return SOLVED, h, d, force, steps


@numba.njit(cache=True, error_model="numpy")
def l2_refine(G, nu, mu, codes, offsets, d0, max_steps):
    """Safeguarded Riemannian Newton from ``d0`` (module docstring).

    Returns status, h, direction, force x*, steps; it stops after ``max_steps`` accepted steps,
    when the tangent gradient is at rounding (``1e-14 |G|``), or when no step along the search
    direction lowers h (d is stationary to rounding). Newton's method converges quadratically,
    so it is run to rounding: the flow's gradient (Danskin's, from d and x*) is then exact.
    """
    n = G.shape[1]
    norm = 0.0
    for r in range(6):
        norm += d0[r] * d0[r]
    d = d0 / np.sqrt(norm)
    h, gradient, hessian, force = l2_derivatives(G, nu, mu, codes, offsets, d)
    steps = 0
    scale = np.sqrt(np.sum(G * G))
    system = np.zeros((7, 7))
    pivots = np.zeros(7, dtype=np.int64)
    while steps < max_steps and h > 0.0:
        tangent = gradient - h * d  # the tangent part of grad h (d . grad h = h)
        size = np.sqrt(np.sum(tangent * tangent))
        if size <= 1e-14 * scale:
            break
        # Newton on the sphere: (Hess h - h I) eta + lambda d = -tangent, d . eta = 0
        for r in range(6):
            for q in range(6):
                system[r, q] = hessian[r, q]
            system[r, r] -= h
            system[r, 6] = d[r]
            system[6, r] = d[r]
        system[6, 6] = 0.0
        rhs = np.zeros(7)
        for r in range(6):
            rhs[r] = -tangent[r]
        eta = np.zeros(6)
        newton = _lu(system, pivots)
        if newton:
            _lu_solve(system, pivots, rhs)
            for r in range(6):
                eta[r] = rhs[r]
            slope = np.sum(eta * tangent)
            if not (np.all(np.isfinite(eta)) and slope < 0.0):
                newton = False
        if not newton:  # a gradient step, scaled to the curvature of the sphere
            eta = -tangent / h
            slope = -size * size / h
        step = 1.0
        accepted = False
        for _ in range(BACKTRACKS):
            trial = d + step * eta
            trial /= np.sqrt(np.sum(trial * trial))
            value = l2_value(G, nu, mu, codes, offsets, trial)
            if value <= h + ARMIJO * step * slope:
                accepted = True
                break
            step *= 0.5
        if not accepted or not value < h:
            break
        steps += 1
        d = trial
        h, gradient, hessian, force = l2_derivatives(G, nu, mu, codes, offsets, d)
    if not np.isfinite(h):
        return FAILED, h, d, force, steps
    if not h > 0.0:
        return SOLVED, 0.0, d, np.zeros(n), steps
    return SOLVED, h, d, force, steps
