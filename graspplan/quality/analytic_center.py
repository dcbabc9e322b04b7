"""g3, the min-analytic-centre quality function (Problem 3 with the paper's linear term).

    g3 = max_{|w| = 1} phi(w),   phi(w) = min { F(x) : G x = w },
    F(x) = xi^T x - sum_i log D_i(x)

with ``D_i = c`` (FPC), ``mu^2 s^2 - |f_t|^2`` (PCWF), ``s^2 - |f_t|^2 / mu^2 - tau^2 / mu_t^2`` (SFCE):
``-log D_i`` is the log-det barrier of cone i (``log det P_i``, Helmke et al.), ``xi^T x`` the
linear term the paper adds after Fig. 13 so that the inner minimum is finite. Minimise g3.

Inner problem. ``F`` is self-concordant on the interior of the cones; :func:`analytic_center`
minimises it on ``G x = w`` by Newton's method with equality constraints from a strictly feasible
start (the margin SOCP's internal force scaled up plus the least-norm solution ``G^+ w``), and
returns the multiplier ``lambda`` of ``G x = w`` (``grad F(x*) = G^T lambda``, ``d phi / d w = lambda``).

Outer problem. ``phi`` is convex in w, so its maximum over the sphere is nonconvex. By duality
``phi(w) = max_lambda lambda^T w - F*(G^T lambda)`` and the two maxima merge:

    g3 = max_lambda  psi(lambda),   psi(lambda) = |lambda| - F*(G^T lambda),

where ``F*`` has a closed form (the conjugate of a Lorentz log-barrier): with
``u_i = xi_i - G_i^T lambda`` (which must lie inside the dual cone ``FC_i*``),
``-F_i* = log(u_i^T R_i u_i) + 2 - log 4`` (``R_i = Q_i^-1``, ``D_i(x) = x^T Q_i x``) and
``-F_i* = 1 + log u_i`` for FPC; the forces are ``x_i = 2 R_i u_i / (u_i^T R_i u_i)`` (``1 / u_i``).
Stationarity of psi is ``G x(lambda) = lambda / |lambda|``: the worst wrench ``w* = lambda / |lambda|``
is where ``d phi / d w = lambda`` is parallel to w, the fixed point of the projected ascent
``w <- lambda(w) / |lambda(w)|``. Each psi step is that ascent with the inner problem solved by one
dual Newton step in R^6 (the convex part ``|lambda|`` linearised), switching to the full Newton step
once the Hessian of psi is negative definite (quadratic convergence). 25 seeds are run (24 fixed
generic directions in the basis of G's left singular vectors, and the wrench the margin SOCP says
the grasp resists worst): a short ascent from each, then the 6 best to convergence; the best local
maximum is polished by the primal Newton solve at ``w*`` and reported.

Gradient (Danskin, envelope): ``d g3 = -lambda*^T dG x* + x*^T dxi + sum_i d(-log D_i)/d nu_i . d nu_i``
at the worst wrench (the Lagrangian's partial derivative; no null-space basis is differentiated).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..contacts import ContactModel, ContactSet, cone_axis, grasp_map, grasp_map_adjoint
from ..errors import SolverError
from ..tolerances import DEFAULT, Tolerances
from .base import Evaluation, QualityFunction, Sense, register
from .margin import solve_margin

_LOG4 = float(np.log(4.0))
_SHORT = 6  # iterations of the short ascent from every seed
_FINISHED = 6  # seeds run to convergence after the short ascent from all of them
_MERGE = float(np.cos(0.02))  # seeds this close in direction to a better one stop (same maximum)


def barrier_matrices(contacts: ContactSet):
    """``(Q_i, R_i = Q_i^-1)`` per contact with ``D_i(x_i) = x_i^T Q_i x_i`` (None for FPC)."""
    nu = contacts.inward
    out = []
    for i, model in enumerate(contacts.models):
        if model is ContactModel.FPC:
            out.append((None, None))
            continue
        axis = np.outer(nu[i], nu[i])
        plane = np.eye(3) - axis
        mu = contacts.mu[i]
        size = model.size
        Q = np.zeros((size, size))
        R = np.zeros((size, size))
        if model is ContactModel.PCWF:
            Q[:3, :3] = mu * mu * axis - plane
            R[:3, :3] = axis / (mu * mu) - plane
        else:
            mt = contacts.torsion_mu[i]
            Q[:3, :3] = axis - plane / (mu * mu)
            R[:3, :3] = axis - mu * mu * plane
            Q[3, 3] = -1.0 / (mt * mt)
            R[3, 3] = -mt * mt
        out.append((Q, R))
    return out


# -- the primal barrier F and its Newton solve -----------------------------------------------------
def barrier_value(contacts: ContactSet, x: np.ndarray, xi: np.ndarray, matrices, derivatives: bool = True):
    """``F(x) = xi^T x - sum log D_i(x)`` with gradient and block-diagonal Hessian.

    Returns ``(value, gradient, hessian)``, value ``+inf`` (and None, None) outside the cones."""
    offsets = contacts.offsets
    n = offsets[-1]
    value = float(xi @ x)
    gradient = xi.copy() if derivatives else None
    hessian = np.zeros((n, n)) if derivatives else None
    nu = contacts.inward
    for i, model in enumerate(contacts.models):
        j, size = offsets[i], model.size
        block = x[j : j + size]
        if model is ContactModel.FPC:
            c = block[0]
            if not c > 0:
                return np.inf, None, None
            value -= np.log(c)
            if derivatives:
                gradient[j] -= 1.0 / c
                hessian[j, j] = 1.0 / (c * c)
            continue
        Q = matrices[i][0]
        a = Q @ block
        D = float(block @ a)
        if not (D > 0 and nu[i] @ block[:3] > 0):
            return np.inf, None, None
        value -= np.log(D)
        if derivatives:
            gradient[j : j + size] -= 2.0 * a / D
            hessian[j : j + size, j : j + size] = -2.0 * Q / D + 4.0 * np.outer(a, a) / (D * D)
    return value, gradient, hessian


@dataclass(frozen=True, eq=False)
class AnalyticCenter:
    """The minimiser of F on ``G x = w``.

    Attributes
    ----------
    value : float
        ``phi(w) = F(x*)``.
    force : (n,) float
        x*, strictly inside the cones.
    multiplier : (6,) float
        lambda with ``grad F(x*) = G^T lambda`` (``d phi / d w``).
    decrements : list of float
        Newton decrement ``lambda(x)^2 / 2`` before each step (quadratic convergence shows here).
    """

    value: float
    force: np.ndarray
    multiplier: np.ndarray
    decrements: list


def feasible_start(contacts: ContactSet, w: np.ndarray, G: np.ndarray, internal: np.ndarray) -> np.ndarray:
    """A strictly feasible point of ``G x = w``: ``G^+ w + c x_int`` with c large enough that every
    block stays at least half the internal force's cone radius inside its cone."""
    from ..cones import inscribed_radius

    least_norm = np.linalg.lstsq(G, w, rcond=None)[0]
    radius = inscribed_radius(contacts, internal)
    if not np.all(radius > 0):
        raise SolverError("min_analytic_center: the internal force is not strictly inside the cones")
    offsets = contacts.offsets
    norms = np.array([np.linalg.norm(least_norm[offsets[i] : offsets[i + 1]]) for i in range(contacts.count)])
    xi = cone_axis(contacts)
    barrier_degree = sum(1 if m is ContactModel.FPC else 2 for m in contacts.models)
    scale = max(2.0 * float(np.max(norms / radius)), barrier_degree / float(xi @ internal))
    return least_norm + scale * internal


def analytic_center(
    contacts: ContactSet,
    w: np.ndarray,
    start: np.ndarray,
    G: np.ndarray | None = None,
    tolerance: float = 1e-13,
    max_iterations: int = 60,
) -> AnalyticCenter:
    """Minimise ``F`` on ``G x = w`` by Newton's method with equality constraints.

    Parameters
    ----------
    contacts : ContactSet
    w : (6,) float
        The wrench (forces, torques / L).
    start : (n,) float
        Strictly feasible: ``G start = w`` (to rounding) and inside every cone.
    tolerance : float
        Stop when the Newton decrement ``lambda^2 / 2`` is below ``tolerance * (1 + |F|)``.

    Raises
    ------
    SolverError
        When the start is not strictly feasible or Newton does not converge.
    """
    G = grasp_map(contacts) if G is None else G
    xi = cone_axis(contacts)
    matrices = barrier_matrices(contacts)
    n = G.shape[1]
    x = start.astype(float).copy()
    value, gradient, hessian = barrier_value(contacts, x, xi, matrices)
    if not np.isfinite(value):
        raise SolverError("min_analytic_center: the Newton start is not inside the cones")
    kkt = np.zeros((n + 6, n + 6))
    rhs = np.zeros(n + 6)
    decrements = []
    for _ in range(max_iterations):
        kkt[:n, :n] = hessian
        kkt[:n, n:] = G.T
        kkt[n:, :n] = G
        rhs[:n] = -gradient
        rhs[n:] = w - G @ x  # keeps the iterates on G x = w despite rounding
        step = np.linalg.solve(kkt, rhs)[:n]
        decrement = 0.5 * float(step @ hessian @ step)
        decrements.append(decrement)
        scale = 1.0 + abs(value)
        if decrement <= tolerance * scale:
            break
        t = 1.0
        while True:
            trial = x + t * step
            trial_value = barrier_value(contacts, trial, xi, matrices, derivatives=False)[0]
            if trial_value <= value - 0.25 * t * 2.0 * decrement:
                break
            t *= 0.5
            if t < 1e-12:
                break
        if t < 1e-12:
            if decrement <= 1e-8 * scale:
                break  # converged to rounding: no step decreases F any more
            raise SolverError("min_analytic_center: the Newton line search failed")
        x = trial
        value, gradient, hessian = barrier_value(contacts, x, xi, matrices)
    else:
        raise SolverError("min_analytic_center: Newton's method did not converge")
    multiplier = np.linalg.lstsq(G.T, gradient, rcond=None)[0]
    return AnalyticCenter(value, x, multiplier, decrements)


# -- the dual function psi, for many seeds at once ------------------------------------------------
class _Dual:
    """``psi(lambda) = |lambda| - F*(G^T lambda)`` for a batch of lambdas (s, 6), vectorised over
    seeds and over the contacts of each model."""

    def __init__(self, contacts: ContactSet, G: np.ndarray, xi: np.ndarray, matrices):
        self.G = G
        self.xi = xi
        offsets = contacts.offsets
        self.groups = []
        for model in ContactModel:
            members = [i for i, m in enumerate(contacts.models) if m is model]
            if not members:
                continue
            columns = np.array([np.arange(offsets[i], offsets[i + 1]) for i in members])
            maps = G[:, columns].transpose(1, 0, 2)  # (kg, 6, size)
            R = None if model is ContactModel.FPC else np.array([matrices[i][1] for i in members])
            GRG = None if R is None else np.matmul(np.matmul(maps, R), maps.transpose(0, 2, 1))  # (kg, 6, 6)
            self.groups.append((columns, maps, R, contacts.inward[members], GRG))

    def value(self, lam: np.ndarray, hessian: bool = True):
        """``(psi (s,), x (s, n), concave Hessian part (s, 6, 6) or None)``; psi ``-inf`` outside
        the domain."""
        u = self.xi[None, :] - lam @ self.G
        psi = np.linalg.norm(lam, axis=1)
        x = np.empty_like(u)
        H = np.zeros((len(lam), 6, 6)) if hessian else None
        inside = np.ones(len(lam), dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            for columns, maps, R, nu, GRG in self.groups:
                block = u[:, columns]  # (s, kg, size)
                if R is None:
                    c = block[..., 0]
                    inside &= np.all(c > 0, axis=1)
                    psi = psi + np.sum(1.0 + np.log(c), axis=1)
                    x[:, columns[:, 0]] = 1.0 / c
                    if hessian:
                        scaled = maps[None, :, :, 0] / c[..., None]  # (s, kg, 6)
                        H -= np.matmul(scaled.transpose(0, 2, 1), scaled)
                    continue
                Ru = np.einsum("kab,skb->ska", R, block)
                q = np.sum(block * Ru, axis=2)
                inside &= np.all((q > 0) & (np.sum(nu[None] * block[..., :3], axis=2) > 0), axis=1)
                psi = psi + np.sum(np.log(q) + 2.0 - _LOG4, axis=1)
                x[:, columns] = 2.0 * Ru / q[..., None]
                if hessian:
                    # G_i K_i G_i^T with K_i = 2 R / q - 4 Ru Ru^T / q^2
                    GRu = np.einsum("kia,ska->ski", maps, Ru)  # (s, kg, 6)
                    H += 2.0 * np.einsum("sk,kij->sij", 1.0 / q, GRG)
                    scaled = GRu * (2.0 / q)[..., None]
                    H -= np.matmul(scaled.transpose(0, 2, 1), scaled)
        psi = np.where(inside, psi, -np.inf)
        return psi, x, H


def _solve_each(systems: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve a batch of 6 x 6 systems; a singular one gets a NaN step (its seed stops)."""
    try:
        return np.linalg.solve(systems, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full_like(rhs, np.nan)
        for i in range(len(rhs)):
            try:
                out[i] = np.linalg.solve(systems[i], rhs[i])
            except np.linalg.LinAlgError:
                pass
        return out


def _ascend(dual: _Dual, lam: np.ndarray, iterations: int, tolerance: float = 1e-13, merge: float | None = None):
    """Monotone ascent of psi from every row of lam (s, 6), until the predicted increase
    ``g^T step`` is below ``tolerance * (1 + |psi|)``.

    ``merge``: a seed whose direction ``lambda / |lambda|`` comes within this cosine of a seed with
    a larger psi stops (both are climbing to the same maximum; near the edge of force closure that
    climb along the horn of the domain is long).

    Returns ``(psi (s,), lam (s, 6), x (s, n), stationarity residual (s,))``."""
    value, x, H = dual.value(lam)
    count = len(lam)
    eye = np.eye(6)
    done = ~np.isfinite(value)
    residual = np.full(count, np.inf)
    for _ in range(iterations):
        norm = np.linalg.norm(lam, axis=1)
        w = lam / norm[:, None]
        g = w - x @ dual.G.T
        residual = np.linalg.norm(g, axis=1)
        full = H + (eye[None] - np.einsum("si,sj->sij", w, w)) / norm[:, None, None]
        healthy = np.all(np.isfinite(full), axis=(1, 2)) & ~done
        full[~healthy] = -eye
        H[~healthy] = -eye
        g[~healthy] = 0.0
        newton = np.all(np.linalg.eigvalsh(full) < 0, axis=1)
        system = np.where(newton[:, None, None], -full, -H)
        step = _solve_each(system, g)
        slope = np.sum(g * step, axis=1)
        done |= ~healthy | ~np.isfinite(slope)
        done |= slope <= tolerance * (1.0 + np.abs(value))
        if merge is not None:
            follows = (w @ w.T > merge) & (value[None, :] > value[:, None])
            done |= np.any(follows, axis=1)
        step[done] = 0.0
        active = ~done
        if not np.any(active):
            break
        t = np.ones(count)
        pending = active.copy()
        new_lam, new_value = lam.copy(), value.copy()
        for _ in range(40):
            rows = np.flatnonzero(pending)  # only the seeds still searching are evaluated
            trial = lam[rows] + t[rows, None] * step[rows]
            trial_value = dual.value(trial, hessian=False)[0]
            good = trial_value >= value[rows] + 1e-4 * t[rows] * slope[rows]
            accepted = rows[good]
            new_lam[accepted], new_value[accepted] = trial[good], trial_value[good]
            pending[accepted] = False
            if not np.any(pending):
                break
            t[pending] *= 0.5
        done |= pending  # no acceptable step: converged to rounding
        lam, value = new_lam, new_value
        moving = ~done
        if np.any(moving):
            _, x[moving], H[moving] = dual.value(lam[moving])
    return value, lam, x, residual


def ray_starts(dual: _Dual, directions: np.ndarray) -> np.ndarray:
    """For each unit direction w0, ``s* w0`` with s* the maximiser of psi along the ray.

    Along ``lambda = s w0`` psi is ``s`` plus a sum of logs of quadratics (FPC: of linear functions)
    in s: concave, so s* is found by bisection on its derivative over the ray's part of the domain.
    This puts every seed at the right scale, where Newton's method converges in a few steps."""
    count = len(directions)
    v = directions @ dual.G  # (s, n): u(s) = xi - s v
    a_terms, b_terms, c_terms, fpc_u, fpc_v = [], [], [], [], []
    limit = np.full(count, np.inf)
    for columns, maps, R, nu, _ in dual.groups:
        vb = v[:, columns]
        xb = dual.xi[columns][None]
        if R is None:
            fpc_u.append(np.broadcast_to(xb[..., 0], vb[..., 0].shape))
            fpc_v.append(vb[..., 0])
            with np.errstate(divide="ignore"):
                roots = np.where(vb[..., 0] > 0, 1.0 / vb[..., 0], np.inf)
            limit = np.minimum(limit, roots.min(axis=1))
            continue
        Rx = np.einsum("kab,kb->ka", R, xb[0])
        a = np.broadcast_to(np.sum(xb[0] * Rx, axis=1), vb.shape[:2])
        b = np.einsum("ska,ka->sk", vb, Rx)
        c = np.einsum("ska,kab,skb->sk", vb, R, vb)
        roots = _first_positive_root(a, b, c)
        limit = np.minimum(limit, roots.min(axis=1))
        a_terms.append(a)
        b_terms.append(b)
        c_terms.append(c)

    def slope(s):
        total = np.ones(count)
        for a, b, c in zip(a_terms, b_terms, c_terms):
            q = a - 2.0 * b * s[:, None] + c * s[:, None] ** 2
            total += np.sum((-2.0 * b + 2.0 * c * s[:, None]) / q, axis=1)
        for u0, vv in zip(fpc_u, fpc_v):
            total -= np.sum(vv / (u0 - s[:, None] * vv), axis=1)
        return total

    finite = np.isfinite(limit)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = _bisect_slope(slope, finite, limit)
    return directions * scale[:, None]


def _first_positive_root(a, b, c):
    """Smallest positive root of ``a - 2 b s + c s^2`` (a > 0), ``inf`` where there is none."""
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        quadratic = np.abs(c) > 1e-300
        first = np.where(quadratic, (b - root) / c, a / (2.0 * b))
        second = np.where(quadratic, (b + root) / c, np.inf)
    low, high = np.minimum(first, second), np.maximum(first, second)
    best = np.where(low > 0, low, np.where(high > 0, high, np.inf))
    return np.where(disc >= 0, best, np.inf)


def _bisect_slope(slope, finite, limit):
    """Bisection for the zero of a decreasing slope on (0, limit) (doubling where limit is inf)."""
    high = np.where(finite, limit, 1.0)
    while not np.all(finite | (slope(high) < 0)):
        high = np.where(finite | (slope(high) < 0), high, 2.0 * high)
    low = np.zeros(len(limit))
    for _ in range(30):  # 2^-30 of the interval: the ascent polishes the rest
        middle = 0.5 * (low + high)
        rising = slope(middle) > 0
        low = np.where(rising, middle, low)
        high = np.where(rising, high, middle)
    return np.maximum(low, 1e-6 * np.where(finite, limit, 1.0))


@functools.lru_cache(maxsize=1)
def _generic_directions() -> np.ndarray:
    """24 fixed, generic unit vectors of R^6 (a fixed generator seed: deterministic)."""
    directions = np.random.default_rng(20261212).normal(size=(24, 6))
    return directions / np.linalg.norm(directions, axis=1, keepdims=True)


def seed_directions(G: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """24 seed wrench directions: fixed generic directions expressed in the basis of the left
    singular vectors of G, each singular vector signed to have a nonnegative component along the
    normal wrench sum ``G xi``, so the seeds turn with the grasp (a rigid motion moves them along).

    Generic, not symmetric, seeds matter: from a seed in a symmetry plane of a symmetric grasp
    (``+-e_j`` for three fingers on a great circle) the ascent stays in that plane and stops at a
    stationary point that is not the maximum."""
    U = np.linalg.svd(G, full_matrices=False)[0]
    reference = G @ xi
    signs = np.where(reference @ U < 0, -1.0, 1.0)
    return _generic_directions() @ (U * signs).T


@dataclass(frozen=True, eq=False)
class WorstWrench:
    """The outer maximum: g3 with the worst wrench and the inner optimum there."""

    value: float
    wrench: np.ndarray
    center: AnalyticCenter
    dual_value: float


def worst_wrench(contacts: ContactSet, internal: np.ndarray, hard_direction: np.ndarray | None = None) -> WorstWrench:
    """Maximise phi over the unit sphere (see the module docstring).

    Parameters
    ----------
    internal : (n,) float
        A strictly feasible internal force (for the polishing Newton start when the ascent's own
        point is not inside the cones).
    hard_direction : (6,) float, optional
        A wrench direction the grasp resists worst, added as a seed: the negative of the margin
        SOCP's wrench multiplier. Near the edge of force closure the domain of psi is a long horn
        along it and the worst wrench lies far out in that horn.
    """
    G = grasp_map(contacts)
    xi = cone_axis(contacts)
    matrices = barrier_matrices(contacts)
    dual = _Dual(contacts, G, xi, matrices)
    directions = seed_directions(G, xi)
    if hard_direction is not None and np.linalg.norm(hard_direction) > 0:
        directions = np.concatenate([directions, [hard_direction / np.linalg.norm(hard_direction)]])
    # a short ascent from every seed, then the most promising ones to convergence
    values, lams, xs, residuals = _ascend(dual, ray_starts(dual, directions), _SHORT)
    keep = np.argsort(-values)[:_FINISHED]
    values, lams, xs, residuals = _ascend(dual, lams[keep], 150, merge=_MERGE)
    best = int(np.argmax(values))
    value, lam, x = float(values[best]), lams[best], xs[best]
    if not np.isfinite(value):
        raise SolverError("min_analytic_center: the outer ascent left the domain")
    w = lam / np.linalg.norm(lam)
    start = x + np.linalg.lstsq(G, w - G @ x, rcond=None)[0]
    if not np.isfinite(barrier_value(contacts, start, xi, matrices, derivatives=False)[0]):
        start = feasible_start(contacts, w, G, internal)
    center = analytic_center(contacts, w, start, G)
    return WorstWrench(center.value, w, center, value)


def analytic_center_gradient(contacts: ContactSet, center: AnalyticCenter):
    """``(dg3/dp, dg3/dn)`` at the worst wrench (tangential normal part), each (k, 3)."""
    x, lam = center.force, center.multiplier
    grad_p, grad_n = grasp_map_adjoint(contacts, -np.outer(lam, x), x.copy())
    nu = contacts.inward
    offsets = contacts.offsets
    matrices = barrier_matrices(contacts)
    for i, model in enumerate(contacts.models):
        if model is ContactModel.FPC:
            continue
        j, size = offsets[i], model.size
        Q = matrices[i][0]
        block = x[j : j + size]
        D = float(block @ Q @ block)
        f = block[:3]
        s = float(nu[i] @ f)
        mu = contacts.mu[i]
        axis_weight = 1.0 + mu * mu if model is ContactModel.PCWF else 1.0 + 1.0 / (mu * mu)
        grad_n[i] += 2.0 * axis_weight * s * f / D  # d/dn = -d/dnu of -log D
    normals = contacts.normals
    grad_n = grad_n - np.sum(grad_n * normals, axis=1, keepdims=True) * normals
    return grad_p, grad_n


@register
class MinAnalyticCenter(QualityFunction):
    """``min_analytic_center`` (g3, minimise); ``+inf`` with ``feasible=False`` outside force closure."""

    name = "min_analytic_center"
    sense = Sense.MINIMISE
    needs_force_closure = True

    def __init__(self, tolerances: Tolerances = DEFAULT):
        self.tolerances = tolerances

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        margin = solve_margin(contacts, self.tolerances)
        if not margin.force_closure:
            reason = (
                f"not force closure (fc_margin = {margin.value:.6g}, sigma_min = {margin.sigma_min:.3g}): "
                "g3 is +inf"
            )
            details = {"fc_margin": float(margin.value), "sigma_min": margin.sigma_min}
            return Evaluation(np.inf, feasible=False, reason=reason, details=details)
        worst = worst_wrench(contacts, margin.force, -margin.wrench_multiplier)
        details = {
            "worst_wrench": worst.wrench.tolist(),
            "multiplier": worst.center.multiplier.tolist(),
            "duality_gap": float(worst.dual_value - worst.value),
            "fc_margin": float(margin.value),
        }
        if not gradient:
            return Evaluation(worst.value, details=details)
        grad_p, grad_n = analytic_center_gradient(contacts, worst.center)
        return Evaluation(worst.value, grad_p, grad_n, details=details)
