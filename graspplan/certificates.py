"""Force-closure certificates (MATH.md section 3): checkable evidence for or against force closure.

:func:`certify` solves the margin SOCP once and turns its primal or dual solution into a JSON-ready
certificate that :mod:`graspplan.verify` re-checks from the contacts alone:

- positive (``kind: force_closure``): the internal force x (per contact, projected exactly onto the
  null space of G with numpy), each contact's inscribed cone radius, ``|G x|``, ``sigma_min(G)``,
  the margin of x and the lower bounds on ``epsilon_l1``, ``epsilon_l2``, ``epsilon_linf`` they imply;
- negative (``kind: not_force_closure``): a unit wrench direction d with ``G_i^T d`` in the polar
  cone of every FC_i, from the dual of the margin SOCP (Farkas; ``source: margin_dual``), from its
  infeasibility certificate (``source: no_internal_force``), when the margin is positive but G
  has rank below 6, a null vector of ``G^T`` (``source: rank_deficiency``), or, before any SOCP,
  the direction an epsilon's worst-direction search ended at with radius 0
  (``source: worst_direction``).

A certificate is only emitted when it passes the same checks ``verify`` runs; force closure is
reported only when the positive certificate holds.
"""

from __future__ import annotations

import numpy as np

from .contacts import ContactSet, grasp_map
from .errors import SolverError
from .quality.margin import MarginSolution, MarginStatus, solve_margin
from .tolerances import DEFAULT, Tolerances
from .certificate_numbers import negative_numbers, positive_numbers


def _per_contact(contacts: ContactSet, x: np.ndarray) -> list:
    offsets = contacts.offsets
    return [[float(v) for v in x[offsets[i] : offsets[i + 1]]] for i in range(contacts.count)]


def _negative_certificate(frame: dict, source: str, d: np.ndarray, numbers: dict) -> dict:
    return {
        "kind": "not_force_closure",
        **frame,
        "source": source,
        "direction": [float(v) for v in d],
        "polar_margin": numbers["polar_margin"],
        "sigma_min": numbers["sigma_min"],
    }


def certify(contacts: ContactSet, margin: MarginSolution | None = None, tolerances: Tolerances = DEFAULT,
            separating=None):
    """Decide force closure with a checkable certificate.

    Parameters
    ----------
    contacts : ContactSet
        Points about the centre of mass.
    margin : MarginSolution, optional
        A margin solve already made for these contacts (saves one SOCP).
    separating : (6,) array, optional
        A wrench direction an epsilon's worst-direction search ended at with radius 0 (every slice's
        support there is 0). When ``G_i^T d`` lies strictly inside every polar cone (beyond the
        checks' slack) it is the certificate (``source: worst_direction``) and no SOCP is solved;
        otherwise (on a cone's boundary, where only the SOCP tells a rank deficiency from a
        positive margin) the margin SOCP decides as always.

    The certificate records the torque scale; the centre of mass the points were taken about is
    the result document's ``frame.center_of_mass``.

    Returns
    -------
    force_closure : bool
    certificate : dict
        JSON-ready (see the module docstring).
    """
    frame = {"torque_scale": float(contacts.torque_scale)}
    if separating is not None and margin is None:
        d = np.asarray(separating, dtype=float)
        length = float(np.linalg.norm(d))
        if np.isfinite(length) and length > 0:
            d = d / length
            numbers = negative_numbers(contacts, d, "worst_direction", tolerances)
            # strictly inside every polar cone (beyond the checks' slack): then no internal force can
            # have a positive margin (d^T G x < 0 for x inside the cones, yet G x = 0), so the margin
            # SOCP would agree; on a polar cone's boundary (a null vector of G^T, say) the SOCP decides
            if numbers["holds"] and numbers["strict"]:
                return False, _negative_certificate(frame, "worst_direction", d, numbers)
    margin = solve_margin(contacts, tolerances) if margin is None else margin
    G = grasp_map(contacts)
    if margin.force_closure:
        x = margin.force - np.linalg.pinv(G) @ (G @ margin.force)
        numbers = positive_numbers(contacts, x, tolerances)
        if numbers["holds"]:
            certificate = {
                "kind": "force_closure",
                **frame,
                "internal_force": _per_contact(contacts, x),
                "inscribed_radius": numbers["inscribed_radius"],
                "residual": numbers["residual"],
                "sigma_min": numbers["sigma_min"],
                "margin": numbers["margin"],
                "epsilon_lower_bounds": numbers["epsilon_lower_bounds"],
            }
            return True, certificate
    multiplier = margin.wrench_multiplier
    dual = []
    if np.linalg.norm(multiplier) > 0:
        source = "no_internal_force" if margin.status == MarginStatus.NO_INTERNAL_FORCE else "margin_dual"
        dual = [(source, -multiplier / np.linalg.norm(multiplier))]
    rank = [] if margin.full_rank else [("rank_deficiency", np.linalg.svd(G)[0][:, -1])]
    # a nonpositive margin has its Farkas direction; a positive one with rank < 6 a null vector;
    # a positive margin whose certificate failed (too close to the boundary) tries the dual last
    candidates = dual + rank if margin.value <= 0 else rank + dual
    failures = []
    for source, d in candidates:
        numbers = negative_numbers(contacts, d, source, tolerances)
        if numbers["holds"]:
            return False, _negative_certificate(frame, source, d, numbers)
        failures.append(f"{source}: {numbers['failure']}")
    raise SolverError(
        f"no certificate holds at fc_margin = {margin.value:.3g}, sigma_min = {margin.sigma_min:.3g}"
        + (f" ({'; '.join(failures)})" if failures else "")
    )
