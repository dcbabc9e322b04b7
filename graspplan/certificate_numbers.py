"""The numbers of a force-closure certificate, recomputed from the contacts with plain numpy.

:func:`positive_numbers` (an internal force x: residual, cone radii, the margin of x and the
epsilon lower bounds it implies) and :func:`negative_numbers` (a wrench direction d: the polar
margins of ``G^T d``) are the mathematics of :mod:`graspplan.verify`'s module docstring, steps 1-3
and the negative certificate; :mod:`graspplan.certificates` emits a certificate only when these
numbers hold, and ``verify`` recomputes them. :func:`epsilon_upper_estimates` bounds the epsilons
from above by closed-form support values at fixed directions.

Like ``verify``, this module imports no optimiser and no solver.
"""

from __future__ import annotations

import math

import numpy as np

from .cones import (
    components,
    cone_value,
    inscribed_radius,
    polar_margin,
    project,
    slice_support,
)
from .contacts import ContactSet, cone_axis, grasp_map
from .tolerances import DEFAULT, Tolerances

EPSILONS = ("epsilon_l1", "epsilon_l2", "epsilon_linf")


def cone_lipschitz(contacts: ContactSet) -> np.ndarray:
    """Lipschitz constant of ``cone_value`` (``s - N``) per contact, in the Euclidean norm."""
    return np.array(
        [model.behaviour.cone_lipschitz(contacts.mu[i], contacts.torsion_mu[i]) for i, model in enumerate(contacts.models)]
    )


def singular_values(G: np.ndarray) -> np.ndarray:
    """Singular values of G, six of them (zeros appended when G has fewer than six columns)."""
    values = np.linalg.svd(G, compute_uv=False)
    return np.concatenate([values, np.zeros(6 - len(values))])


def positive_numbers(contacts: ContactSet, x: np.ndarray, tolerances: Tolerances = DEFAULT) -> dict:
    """The numbers a positive certificate with internal force x implies (steps 1-3 above).

    Returns a JSON-ready dict: ``inscribed_radius`` (k,), ``residual``, ``sigma_min``,
    ``sigma_max``, ``delta``, ``margin`` (``min_i (s_i - N_i) / xi^T x``, the margin of x),
    ``margin_lower`` (the margin certified for the exact internal force x'),
    ``epsilon_lower_bounds`` {epsilon_l1, epsilon_l2, epsilon_linf} (0 where nothing is implied),
    ``holds`` (bool) and ``failure`` (why not).
    """
    G = grasp_map(contacts)
    xi = cone_axis(contacts)
    offsets = contacts.offsets
    singular = singular_values(G)
    sigma, sigma_max = float(singular[-1]), float(singular[0])
    residual = float(np.linalg.norm(G @ x))
    radius = inscribed_radius(contacts, x)
    numbers = {
        "inscribed_radius": radius.tolist(),
        "residual": residual,
        "sigma_min": sigma,
        "sigma_max": sigma_max,
        "margin": float(np.min(cone_value(contacts, x)) / (xi @ x)) if xi @ x > 0 else -math.inf,
        "holds": False,
        "strict": False,
        "failure": "",
    }
    bounds = {name: 0.0 for name in EPSILONS}
    numbers["epsilon_lower_bounds"] = bounds
    if not sigma > tolerances.rank * sigma_max:
        numbers["failure"] = f"G is rank deficient (sigma_min = {sigma:.3g})"
        return numbers
    delta = residual / sigma
    numbers["delta"] = delta
    shrunk = radius - delta
    if not np.all(shrunk > 0):
        i = int(np.argmin(shrunk))
        numbers["failure"] = (
            f"contact {i}: the internal force is not strictly inside its cone "
            f"(radius {radius[i]:.6g} - residual bound {delta:.3g} <= 0)"
        )
        return numbers
    pinv = np.linalg.pinv(G)  # (n, 6)
    block_norms = np.array(
        [np.linalg.norm(pinv[offsets[i] : offsets[i + 1]], 2) for i in range(contacts.count)]
    )
    kappa = float(np.max(block_norms / shrunk))
    s = components(contacts, x)[0]
    total = float(xi @ x)
    bounds["epsilon_l1"] = 1.0 / (float(np.linalg.norm(pinv.T @ xi)) + kappa * (total + np.linalg.norm(xi) * delta))
    per_contact = [
        float(np.linalg.norm(pinv[offsets[i] : offsets[i + 1]].T @ xi[offsets[i] : offsets[i + 1]])) + kappa * (s[i] + delta)
        for i in range(contacts.count)
    ]
    bounds["epsilon_linf"] = 1.0 / max(per_contact)
    bounds["epsilon_l2"] = 1.0 / (1.0 / sigma + kappa * (float(np.linalg.norm(x)) + delta))
    worst = np.min(cone_value(contacts, x) - cone_lipschitz(contacts) * delta)
    numbers["margin_lower"] = float(worst / (total + np.linalg.norm(xi) * delta))
    numbers["kappa"] = kappa
    numbers["holds"] = True
    return numbers


def negative_numbers(contacts: ContactSet, d: np.ndarray, source: str, tolerances: Tolerances = DEFAULT) -> dict:
    """The checks of a negative certificate with wrench direction d: ``polar_margin`` (k,) of
    ``G^T d``, ``holds`` and ``failure``; ``strict`` when, beyond that, every ``G_i^T d`` lies
    inside its polar cone by more than the checks' slack."""
    G = grasp_map(contacts)
    singular = singular_values(G)
    c = G.T @ d
    margins = polar_margin(contacts, c)
    numbers = {
        "polar_margin": margins.tolist(),
        "sigma_min": float(singular[-1]),
        "sigma_max": float(singular[0]),
        "holds": False,
        "strict": False,
        "failure": "",
    }
    length = float(np.linalg.norm(d))
    if abs(length - 1.0) > 1e-9:
        numbers["failure"] = f"the direction is not a unit vector (|d| = {length:.12g})"
        return numbers
    if source == "rank_deficiency":
        size = float(np.linalg.norm(c))
        if size > 10 * tolerances.rank * singular[0]:
            numbers["failure"] = f"|G^T d| = {size:.3g} is not zero: d is not a null vector of G^T"
            return numbers
    offsets = contacts.offsets
    slacks = [tolerances.certificate * (1.0 + np.linalg.norm(c[offsets[i] : offsets[i + 1]])) for i in range(contacts.count)]
    for i, slack in enumerate(slacks):
        if margins[i] < -slack:
            numbers["failure"] = (
                f"contact {i}: G_i^T d is not in the polar cone (polar margin {margins[i]:.6g} < -{slack:.3g})"
            )
            return numbers
    numbers["holds"] = True
    numbers["strict"] = all(m > slack for m, slack in zip(margins, slacks))
    return numbers


def epsilon_upper_estimates(contacts: ContactSet, samples: int = 64) -> dict:
    """Upper bounds on the three epsilons: ``epsilon = min_{|d| = 1} h(d) <= h(d)`` for any unit
    wrench direction d, with the support functions in closed form (MATH.md section 4):
    ``h_l1 = max_i S_i(G^T d)``, ``h_linf = sum_i S_i(G^T d)`` (S_i the support of contact i's
    unit-normal-force slice) and ``h_l2 = |Proj_FC(G^T d)|``. The directions are the 12 signed
    axes and ``samples`` fixed pseudo-random ones (seed 0), so the numbers are reproducible.
    Computed once per contact set (kept in ``contacts.derived``): verify asks for the metrics' and
    the brackets' checks.
    """
    key = ("epsilon upper estimates", samples)
    if key in contacts.derived:
        return dict(contacts.derived[key])
    G = grasp_map(contacts)
    rng = np.random.default_rng(0)
    directions = np.concatenate([np.eye(6), -np.eye(6), rng.normal(size=(samples, 6))])
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    best = {name: math.inf for name in EPSILONS}
    with np.errstate(all="ignore"):  # the elliptic projection's bisection may touch its pole
        C = directions @ G  # row j: G^T d_j
        projected = np.linalg.norm(project(contacts, C), axis=1)  # every direction projected in one batch
        for c, l2 in zip(C, projected):
            support = slice_support(contacts, c)[0]
            for name, value in (
                ("epsilon_l1", np.max(support)),
                ("epsilon_linf", np.sum(support)),
                ("epsilon_l2", l2),
            ):
                if np.isfinite(value):
                    best[name] = min(best[name], float(value))
    contacts.derived[key] = dict(best)
    return best
