"""Certified upper bounds of the epsilon radius over boxes: ``epsilon_l1`` and ``max_normal_force``.

Both come from ``r(x) = min_{|d| = 1} h_x(d)``, the inradius (in the wrench metric A: torques
divided by the torque scale L, so ``|d| = 1`` is Euclidean) of the wrench set with the budget "sum
of normal forces <= 1", ``h_x(d) = max_i sigma_i(d; x)`` and ``sigma_i = max(0, raw_i)`` the support
of contact i's unit-normal-force slice (:meth:`ContactBehaviour.dual_slice_support`).

For every fixed d != 0, ``r(x) <= h_x(d / |d|) = h_x(d) / |d|`` at every x (h is 1-homogeneous), so
over a box and a finite set D of directions

    max_{x in box} r(x) <= min_{d in D} max_i max(0, upper bound of raw_i(d; x) over the box) / |d|

where each raw_i's upper bound is the smaller of its natural interval bound and its mean-value
bound ``raw_i(c) + sum_j max|G_j| h_j`` (docs/global.md, "epsilon_l1 and max_normal_force"). Any D
gives a valid bound; the search puts in D the worst direction of the box's centre and inherits its
parent's. ``epsilon_l1 = r`` is maximised; ``max_normal_force = 1 / r`` is minimised, its box bound
``1 / U`` (rounded down; ``+inf`` where ``U = 0``: no grasp of the box is force closure).

Plain numpy and interval arithmetic: ``verify`` re-checks kept boxes with it.
"""

from __future__ import annotations

import math

import numpy as np

from ..cones import slice_support
from ..contacts import ContactModel, ContactSet, grasp_map
from .domain import Domain
from .intervals import Dual, Interval, cross3

#: quality functions bounded through the radius r
RADIUS = ("epsilon_l1", "max_normal_force")
#: directions a box keeps (its centre's worst direction first, then its parent's)
MAX_DIRECTIONS = 3
#: the fallback directions where a centre's solve fails: the 12 signed axes of R^6
AXES = np.concatenate([np.eye(6), -np.eye(6)])


def _down(x):
    return np.nextafter(x, -np.inf)


def _up(x):
    return np.nextafter(x, np.inf)


def _rows(dual: Dual, index) -> Dual:
    return Dual(dual.lo[index], dual.hi[index])


def norm_lower(D: np.ndarray) -> np.ndarray:
    """(m,) lower bounds of ``|d|`` for the rows of D (interval arithmetic, rounded down)."""
    total = Interval(np.zeros(len(D)))
    for j in range(D.shape[1]):
        total = total + Interval(D[:, j]).square()
    return total.sqrt().lo


def slice_support_dual(along, vector):
    """``raw = along + |v|`` from :meth:`ContactBehaviour.dual_slice_parts` (numbers with
    ``.square()`` and ``.sqrt()``: Duals here)."""
    if not vector:
        return along
    total = vector[0].square()
    for component in vector[1:]:
        total = total + component.square()
    return along + total.sqrt()


def _shares(dual: Dual, half: np.ndarray, P: int) -> np.ndarray:
    """(P, d) ``max|G_j| h_j`` of a Dual's box rows (``inf`` where a derivative is unbounded)."""
    slope = np.maximum(np.abs(dual.lo[:P, 1:]), np.abs(dual.hi[:P, 1:]))
    with np.errstate(invalid="ignore"):
        shares = np.where(half > 0, slope * half, 0.0)
    return np.where(np.isnan(shares), np.inf, shares)


def _spread(shares: np.ndarray) -> np.ndarray:
    """The mean-value spread ``sum_j max|G_j| h_j``: the float sum of d terms, rounded up."""
    with np.errstate(over="ignore", invalid="ignore"):
        return _up(shares.sum(axis=1) * (1.0 + 1e-14))


class Objective:
    """The job's quality as a function of r, in the search's minimised form ``f``.

    ``epsilon_l1``: ``f = -r``; ``max_normal_force``: ``f = 1 / r`` (``+inf`` at ``r = 0``). ``sign``
    turns ``f`` into the quality's own value (``-1`` for the maximised epsilon)."""

    def __init__(self, name: str):
        if name not in RADIUS:
            raise ValueError(f"no radius bound for {name}")
        self.name = name
        self.inverse = name == "max_normal_force"
        self.sign = 1.0 if self.inverse else -1.0

    def lower_of(self, U: np.ndarray) -> np.ndarray:
        """Certified lower bounds of f from upper bounds U of r."""
        U = np.asarray(U, dtype=float)
        if not self.inverse:
            return -U
        with np.errstate(divide="ignore", over="ignore"):
            return np.where(U > 0, _down(1.0 / np.where(U > 0, U, 1.0)), np.inf)

    def upper_of(self, r_lower: float) -> float:
        """A certified upper bound of f at a grasp from a certified lower bound of its r."""
        if not self.inverse:
            return -float(r_lower)
        with np.errstate(over="ignore"):
            return float(_up(1.0 / r_lower)) if r_lower > 0 else np.inf

    def of(self, r: float) -> float:
        """f at a grasp of radius r (as the solver gives it: not certified)."""
        if not self.inverse:
            return -float(r)
        return 1.0 / r if r > 0 else np.inf


class RadiusBounds:
    """Upper bounds of r over batches of boxes of ``domain`` (``template``: the contacts' models,
    friction and torque scale)."""

    def __init__(self, template, domain: Domain):
        self.template = template
        self.domain = domain

    def contacts(self, sample) -> ContactSet:
        t = self.template
        return ContactSet.trusted(sample.points, sample.normals, t.models, t.mu, t.torsion_mu, t.torque_scale)

    def support(self, samples, D: np.ndarray) -> np.ndarray:
        """(len(samples), m) the closed form ``h_x(d) / |d|`` at each sample for each row of D
        (through the grasp map: ``max_i sigma_i(G_i^T d)``, :func:`graspplan.cones.slice_support`)."""
        D = np.atleast_2d(np.asarray(D, dtype=float))
        out = np.empty((len(samples), len(D)))
        for b, sample in enumerate(samples):
            contacts = self.contacts(sample)
            G = grasp_map(contacts)
            for j, d in enumerate(D):
                out[b, j] = float(np.max(slice_support(contacts, G.T @ d)[0])) / float(np.linalg.norm(d))
        return out

    def upper(self, lo: np.ndarray, hi: np.ndarray, directions):
        """``(U, shares)``: (B,) certified upper bounds of r over the boxes ``[lo, hi]`` with each
        box's directions (a list of (m_b, 6) arrays), and (B, d) each coordinate's share of the
        mean-value spread of the term that sets the bound (``inf`` where unbounded)."""
        B, d = lo.shape
        counts = np.array([len(D) for D in directions])
        owner = np.repeat(np.arange(B), counts)  # the box of each (box, direction) pair
        D = np.concatenate([np.asarray(D, dtype=float) for D in directions])
        P = len(D)
        centre = 0.5 * (lo + hi)
        half = _up(np.maximum(centre - lo, hi - centre))
        points, normals = self.domain.geometry(np.concatenate([lo, centre]), np.concatenate([hi, centre]))
        index = np.concatenate([owner, B + owner])  # pair rows over the boxes, then over the centres
        points = [[_rows(c, index) for c in p] for p in points]
        normals = [[_rows(c, index) for c in n] for n in normals]
        both = np.concatenate([D, D])
        a = [both[:, c] for c in range(3)]
        b = [both[:, 3 + c] for c in range(3)]
        t = self.template
        inverse = 1.0 / float(t.torque_scale)
        best = np.full(P, -np.inf)
        best_shares = np.zeros((P, d))
        for i, (p, n) in enumerate(zip(points, normals)):
            nu = [-c for c in n]
            turned = cross3(b, p)  # b x p
            q = [turned[c] * inverse + a[c] for c in range(3)]
            spin = (nu[0] * b[0] + nu[1] * b[1] + nu[2] * b[2]) * inverse
            behaviour = ContactModel(t.models[i]).behaviour
            along, vector = behaviour.dual_slice_parts(q, nu, spin, float(t.mu[i]), float(t.torsion_mu[i]))
            raw = slice_support_dual(along, vector)
            natural = raw.hi[:P, 0]
            shares = _shares(raw, half[owner], P)
            mean_value = _up(raw.hi[P:, 0] + _spread(shares))
            # the norm's triangle inequality, where the root's derivative is unbounded (v near 0):
            # raw <= along(c) + spread(along) + |v(c)| + |(spread(v_1), spread(v_2), ...)|
            along_shares = _shares(along, half[owner], P)
            lipschitz = _up(along.hi[P:, 0] + _spread(along_shares))
            if vector:  # (huge spreads overflow to inf: still bounds)
                at_centre = Interval(np.zeros(P))
                moved = Interval(np.zeros(P))
                component_shares = np.zeros_like(along_shares)
                with np.errstate(over="ignore", invalid="ignore"):
                    for v in vector:
                        v_shares = _shares(v, half[owner], P)
                        component_shares = component_shares + v_shares
                        at_centre = at_centre + Interval(np.maximum(np.abs(v.lo[P:, 0]), np.abs(v.hi[P:, 0]))).square()
                        moved = moved + Interval(_spread(v_shares)).square()
                    lipschitz = _up(_up(lipschitz + at_centre.sqrt().hi) + moved.sqrt().hi)
                # where the root's derivative is unbounded, split by the parts' shares instead
                shares = np.where(np.isfinite(shares), shares, along_shares + component_shares)
            lipschitz = np.nan_to_num(lipschitz, nan=np.inf)
            mean_value = np.nan_to_num(mean_value, nan=np.inf)
            term = np.minimum(np.minimum(np.nan_to_num(natural, nan=np.inf), mean_value), lipschitz)
            larger = term > best
            best = np.where(larger, term, best)
            best_shares = np.where(larger[:, None], shares, best_shares)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            pair = _up(np.maximum(best, 0.0) / norm_lower(D))
        pair = np.where(np.isnan(pair), np.inf, pair)
        U = np.full(B, np.inf)
        np.minimum.at(U, owner, pair)
        # the shares of each box's bounding direction
        chosen = np.full(B, -1)
        for row in range(P):
            if pair[row] == U[owner[row]] and chosen[owner[row]] < 0:
                chosen[owner[row]] = row
        shares = np.where(chosen[:, None] >= 0, best_shares[np.maximum(chosen, 0)], np.inf)
        return U, shares


def attained(quality_name: str, grasps: list) -> float:
    """For ``epsilon_l1`` and ``max_normal_force``: the least certified f (``-epsilon_l1`` or g2)
    any of the result's grasps attains, from its bracket (``bounds``): ``-lower end`` of
    ``epsilon_l1``'s, the upper end of ``max_normal_force``'s (null: infinite). Without a
    bracket: ``-0`` (r >= 0 always) and ``inf``. ``verify`` recomputes it the same way."""
    best = math.inf
    for grasp in grasps:
        bracket = (grasp.get("bounds") or {}).get(quality_name) if isinstance(grasp, dict) else None
        if not isinstance(bracket, (list, tuple)) or len(bracket) != 2:
            continue
        end = bracket[0] if quality_name == "epsilon_l1" else bracket[1]
        if end is None or isinstance(end, bool) or not isinstance(end, (int, float)) or math.isnan(end):
            continue
        best = min(best, -float(end) if quality_name == "epsilon_l1" else float(end))
    if quality_name == "epsilon_l1":
        best = min(best, 0.0)
    return best
