"""Re-check force-closure certificates from the contacts alone, with plain numpy linear algebra.

This module never imports the optimiser, Clarabel or ``scipy.optimize``: it rebuilds the grasp
map from the points, outward normals, contact models, friction, torque scale and centre of mass,
and checks (docs/certificates.md):

Positive certificate (``kind: force_closure``), an internal force x:
  1. ``r = G x`` and ``sigma = sigma_min(G) > rank * sigma_max(G)`` (rank 6);
  2. ``delta = |r| / sigma`` bounds the distance from x to the exact internal force
     ``x' = x - G^+ r``; every cone radius ``rho_i(x) - delta > 0`` (x' strictly inside the cones);
  3. the epsilon lower bounds: with ``kappa = max_i ||G^+_i|| / (rho_i - delta)`` every unit wrench w is
     ``G F`` for ``F = G^+ w + kappa x'`` in FC, so
     ``epsilon_l1 >= 1 / (|G^+T xi| + kappa (xi^T x + |xi| delta))``,
     ``epsilon_linf >= 1 / max_i (|G^+_i^T xi_i| + kappa (s_i(x) + delta))``,
     ``epsilon_l2 >= 1 / (1 / sigma + kappa (|x| + delta))``;
  4. the stored numbers (radii, residual, sigma, margin, bounds) equal the recomputed ones, and the
     grasp's reported metrics agree with them (fc_margin, epsilons >= their bounds).
Negative certificate (``kind: not_force_closure``), a unit wrench direction d:
  ``G_i^T d`` lies in the polar cone of every FC_i (``polar_margin >= -tol``): ``d^T G x <= 0`` for
  every admissible contact force x, so no grasp force produces a wrench along d and the external
  wrench ``-d`` cannot be resisted; or (``source: rank_deficiency``) ``|G^T d| <= rank * sigma_max``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cones import components, cone_value, inscribed_radius, polar_margin
from .contacts import ContactModel, ContactSet, cone_axis, grasp_map
from .tolerances import DEFAULT, Tolerances

EPSILONS = ("epsilon_l1", "epsilon_l2", "epsilon_linf")
#: relative agreement required between stored and recomputed numbers: result files keep 12
#: significant digits, and recomputing from rounded points and forces moves the last few
_MATCH = 1e-7


def cone_lipschitz(contacts: ContactSet) -> np.ndarray:
    """Lipschitz constant of ``cone_value`` (``s - N``) per contact, in the Euclidean norm."""
    out = np.ones(contacts.count)
    for i, model in enumerate(contacts.models):
        if model is ContactModel.PCWF:
            out[i] = math.sqrt(1.0 + 1.0 / contacts.mu[i] ** 2)
        elif model is ContactModel.SFCE:
            m = min(contacts.mu[i], contacts.torsion_mu[i])
            out[i] = math.sqrt(1.0 + 1.0 / m**2)
    return out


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
    ``G^T d``, ``holds`` and ``failure``."""
    G = grasp_map(contacts)
    singular = singular_values(G)
    c = G.T @ d
    margins = polar_margin(contacts, c)
    numbers = {
        "polar_margin": margins.tolist(),
        "sigma_min": float(singular[-1]),
        "sigma_max": float(singular[0]),
        "holds": False,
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
    for i in range(contacts.count):
        slack = tolerances.certificate * (1.0 + np.linalg.norm(c[offsets[i] : offsets[i + 1]]))
        if margins[i] < -slack:
            numbers["failure"] = (
                f"contact {i}: G_i^T d is not in the polar cone (polar margin {margins[i]:.6g} < -{slack:.3g})"
            )
            return numbers
    numbers["holds"] = True
    return numbers


# -- reading a result file ---------------------------------------------------------------------
@dataclass
class Report:
    """Outcome of :func:`verify_result`: ``ok`` and, when not, the first failure with numbers.

    ``uncertified`` lists the grasps marked as having no certificate (``certificate: null``,
    ``force_closure: null`` and ``reasons.certificate``): nothing to check, so they neither hold
    nor fail; ``checked`` counts the certificates that were checked.
    """

    ok: bool = True
    checked: int = 0
    failure: str = ""
    notes: list = field(default_factory=list)
    uncertified: list = field(default_factory=list)

    def fail(self, message: str) -> "Report":
        if self.ok:
            self.ok = False
            self.failure = message
        return self


class ResultFormatError(ValueError):
    """The file is not a readable result (exit code 2 in the CLI)."""


class CheckFailure(Exception):
    """A check failed while reading a grasp (a non-unit normal, for example)."""


def load_result(path) -> dict:
    """Read a result JSON file; unreadable input raises :class:`ResultFormatError`."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ResultFormatError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ResultFormatError(f"{path}: cannot read: {error}") from None
    except json.JSONDecodeError as error:
        raise ResultFormatError(f"{path}: not valid JSON (line {error.lineno})") from None
    if not isinstance(data, dict) or not isinstance(data.get("grasps"), list):
        raise ResultFormatError(f"{path}: grasps: a result needs a list of grasps")
    return data


def _contacts_of(grasp: dict, job: dict, frame: dict, certificate: dict, where: str) -> ContactSet:
    entries = grasp.get("contacts")
    if not isinstance(entries, list) or not entries:
        raise ResultFormatError(f"{where}.contacts: a list of contacts is needed")
    job_contacts = job.get("contacts", {}) if isinstance(job, dict) else {}
    try:
        center = np.asarray(frame.get("center_of_mass", [0.0, 0.0, 0.0]), dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ResultFormatError("frame.center_of_mass: three numbers are needed") from None
    points, normals, models, mu, torsion = [], [], [], [], []
    for i, entry in enumerate(entries):
        try:
            points.append([float(v) for v in entry["point"]])
            normals.append([float(v) for v in entry["normal"]])
            models.append(ContactModel(entry.get("model", job_contacts.get("model"))))
        except (KeyError, TypeError, ValueError):
            raise ResultFormatError(f"{where}.contacts[{i}]: needs point, normal and model") from None
        mu.append(float(entry.get("mu", job_contacts.get("mu")) or 0.0))
        torsion.append(float(entry.get("torsion_mu", job_contacts.get("torsion_mu")) or 0.0))
    scale = certificate.get("torque_scale")
    for recorded in (frame.get("torque_scale"), job.get("torque_scale") if isinstance(job, dict) else None):
        if isinstance(recorded, (int, float)) and not isinstance(recorded, bool):
            if scale is not None and not math.isclose(float(scale), float(recorded), rel_tol=1e-9):
                raise CheckFailure(f"certificate.torque_scale = {scale!r} differs from the job's {recorded!r}")
            scale = recorded
    if scale is None:
        raise ResultFormatError(f"{where}.certificate.torque_scale: missing")
    normals = np.asarray(normals, dtype=float)
    lengths = np.linalg.norm(normals, axis=1)
    if np.any(np.abs(lengths - 1.0) > 1e-9):
        i = int(np.argmax(np.abs(lengths - 1.0)))
        raise CheckFailure(f"contacts[{i}].normal is not a unit vector (|n| = {lengths[i]:.12g})")
    try:
        return ContactSet(np.asarray(points) - center, normals, tuple(models), mu, torsion, float(scale))
    except ValueError as error:
        raise ResultFormatError(f"{where}.contacts: {error}") from None


def _close(a, b) -> bool:
    if not isinstance(a, (int, float)) or isinstance(a, bool):
        return False
    return math.isclose(float(a), float(b), rel_tol=_MATCH, abs_tol=1e-10)


def check_certificate(contacts: ContactSet, grasp: dict, tolerances: Tolerances = DEFAULT) -> str:
    """Re-check one grasp's certificate; ``""`` when it holds, else the first failure."""
    certificate = grasp.get("certificate")
    if not isinstance(certificate, dict):
        return "no certificate"
    kind = certificate.get("kind")
    claimed = grasp.get("force_closure")
    metrics = grasp.get("metrics", {}) or {}
    if kind == "force_closure":
        if claimed is not True:
            return f"force_closure is {claimed!r} but the certificate is positive"
        try:
            x = np.concatenate([np.asarray(f, dtype=float) for f in certificate["internal_force"]])
        except (KeyError, TypeError, ValueError):
            return "certificate.internal_force is missing or malformed"
        if x.shape != (contacts.offsets[-1],):
            return f"certificate.internal_force has {x.size} numbers, the contacts need {contacts.offsets[-1]}"
        numbers = positive_numbers(contacts, x, tolerances)
        if not numbers["holds"]:
            return numbers["failure"]
        for key in ("sigma_min", "margin"):
            if key not in certificate or not _close(certificate[key], numbers[key]):
                return f"certificate.{key} = {certificate.get(key)!r} but the contacts give {numbers[key]!r}"
        scale = float(np.linalg.norm(x))
        stored_residual = certificate.get("residual")
        if not isinstance(stored_residual, (int, float)) or abs(stored_residual - numbers["residual"]) > 1e-9 * scale:
            return f"certificate.residual = {stored_residual!r} but the contacts give |G x| = {numbers['residual']!r}"
        stored = certificate.get("inscribed_radius", [])
        if len(stored) != contacts.count or not all(_close(a, b) for a, b in zip(stored, numbers["inscribed_radius"])):
            return f"certificate.inscribed_radius = {stored!r} but the contacts give {numbers['inscribed_radius']!r}"
        stored_bounds = certificate.get("epsilon_lower_bounds", {})
        for name in EPSILONS:
            recomputed = numbers["epsilon_lower_bounds"][name]
            if name not in stored_bounds or not _close(stored_bounds[name], recomputed):
                return f"certificate.epsilon_lower_bounds.{name} = {stored_bounds.get(name)!r} but the contacts give {recomputed!r}"
            value = metrics.get(name)
            if isinstance(value, (int, float)) and value < recomputed * (1 - 1e-7):
                return f"metrics.{name} = {value!r} is below its certified lower bound {recomputed!r}"
            interval = (grasp.get("bounds") or {}).get(name)
            upper = interval[1] if isinstance(interval, list) and len(interval) == 2 else None
            if isinstance(upper, (int, float)) and upper < recomputed * (1 - 1e-7):
                return f"bounds.{name} upper end {interval[1]!r} is below the certified lower bound {recomputed!r}"
        margin = metrics.get("fc_margin")
        if isinstance(margin, (int, float)) and not math.isclose(margin, numbers["margin"], rel_tol=1e-6, abs_tol=1e-8):
            return f"metrics.fc_margin = {margin!r} but the internal force has margin {numbers['margin']!r}"
        return ""
    if kind == "not_force_closure":
        if claimed is not False:
            return f"force_closure is {claimed!r} but the certificate is negative"
        try:
            d = np.asarray(certificate["direction"], dtype=float)
        except (KeyError, TypeError, ValueError):
            return "certificate.direction is missing or malformed"
        if d.shape != (6,):
            return "certificate.direction must have 6 numbers"
        source = certificate.get("source", "margin_dual")
        numbers = negative_numbers(contacts, d, source, tolerances)
        if not numbers["holds"]:
            return numbers["failure"]
        stored = certificate.get("polar_margin", [])
        if len(stored) != contacts.count or not all(_close(a, b) for a, b in zip(stored, numbers["polar_margin"])):
            return f"certificate.polar_margin = {stored!r} but the contacts give {numbers['polar_margin']!r}"
        margin = metrics.get("fc_margin")
        if source != "rank_deficiency" and isinstance(margin, (int, float)) and margin > 1e-7:
            return f"metrics.fc_margin = {margin!r} > 0 contradicts the negative certificate"
        for name in EPSILONS:
            value = metrics.get(name)
            if isinstance(value, (int, float)) and value > 1e-7:
                return f"metrics.{name} = {value!r} > 0 contradicts the negative certificate"
        g3 = metrics.get("min_analytic_center")
        if isinstance(g3, (int, float)) and not isinstance(g3, bool):
            return f"metrics.min_analytic_center = {g3!r} is finite but the grasp is not force closure"
        return ""
    return f"unknown certificate kind {kind!r}"


def marked_uncertified(grasp: dict) -> str:
    """The reason a grasp is marked as having no certificate (``""`` when it is not marked).

    Marked means ``certificate: null``, ``force_closure: null`` and a non-empty
    ``reasons.certificate`` (CONTRACT.md: a value that could not be computed is null with its
    reason). A certificate that is merely missing, or null beside a force-closure claim, is not
    marked and fails."""
    reasons = grasp.get("reasons")
    reason = reasons.get("certificate") if isinstance(reasons, dict) else None
    if grasp.get("certificate") is None and grasp.get("force_closure", False) is None and isinstance(reason, str):
        return reason.strip()
    return ""


def verify_result(data: dict, tolerances: Tolerances = DEFAULT) -> Report:
    """Re-check every grasp's certificate of a result (as loaded from JSON).

    A grasp marked as uncertified (:func:`marked_uncertified`) is listed in the report's
    ``uncertified`` and not checked; every other grasp must carry a certificate that holds."""
    report = Report()
    job = data.get("job", {})
    frame = data.get("frame", {}) if isinstance(data.get("frame"), dict) else {}
    for index, grasp in enumerate(data["grasps"]):
        where = f"grasps[{index}]"
        if not isinstance(grasp, dict):
            raise ResultFormatError(f"{where}: a grasp must be a mapping")
        reason = marked_uncertified(grasp)
        certificate = grasp.get("certificate") if isinstance(grasp.get("certificate"), dict) else {}
        try:
            contacts = _contacts_of(grasp, job, frame, certificate, where)  # marked grasps too: unit normals
            failure = "" if reason else check_certificate(contacts, grasp, tolerances)
        except CheckFailure as error:
            failure = str(error)
        if reason and not failure:
            report.uncertified.append(f"{where} (rank {grasp.get('rank', index + 1)}): {reason}")
            continue
        report.checked += 1
        if failure:
            rank = grasp.get("rank", index + 1)
            return report.fail(f"{where} (rank {rank}): {failure}")
    return report
