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

The numbers of steps 1-3 and of the negative certificate are computed in
:mod:`graspplan.certificate_numbers`; reading a result file and rebuilding each grasp's contacts is
:mod:`graspplan.result_reading`. This module compares, reports and checks the contacts' places.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .certificate_numbers import (
    EPSILONS,
    epsilon_upper_estimates,
    negative_numbers,
    positive_numbers,
    singular_values,
)
from .contacts import ContactSet, grasp_map
from .errors import SurfaceError
from .global_check import check_global, check_pruned
from .gripper_check import GripperCheck
from .quality import (  # closed forms only: the registry would load every solver
    classical,
    positioning,
    simplified,
)
from .certificate_numbers import cone_lipschitz  # noqa: F401  (public here too, as before the split)
from .result_reading import CheckFailure, ResultFormatError, _contacts_of, _number, _vector
from .result_reading import load_result  # noqa: F401  (public: the CLI reads results through verify)
from .surfaces.build import surface_deviation, tolerance_size
from .tolerances import DEFAULT, Tolerances
#: relative agreement required between stored and recomputed numbers: result files keep 12
#: significant digits, and recomputing from rounded points and forces moves the last few
_MATCH = 1e-7


# -- reading a result file ---------------------------------------------------------------------
#: metric names a result may state (CONTRACT.md's table, and the fixtures' d_optimality)
KNOWN_METRICS = (
    "max_transfer", "max_normal_force", "min_analytic_center", "simplified_max_transfer",
    "simplified_analytic_center", "distance", "triangle_area", "epsilon_l1", "epsilon_l2",
    "epsilon_linf", "fc_margin", "min_singular_value", "d_optimality",
    "wrench_resistance", "partial_closure", "wrench_volume", "isotropy",
)  # fmt: skip
#: closed-form metrics recomputed by their own (solver-free) quality class
RECOMPUTED = {
    "simplified_max_transfer": simplified.SimplifiedMaxTransfer,
    "simplified_analytic_center": simplified.SimplifiedAnalyticCenter,
    "distance": classical.Distance,
    "triangle_area": classical.TriangleArea,
    "d_optimality": positioning.DOptimality,
}
#: what a negative certificate's direction may come from (docs/certificates.md)
SOURCES = ("margin_dual", "no_internal_force", "rank_deficiency", "worst_direction")
_POSITIVE_KEYS = ("kind", "torque_scale", "internal_force", "inscribed_radius", "residual", "sigma_min", "margin", "epsilon_lower_bounds")
_NEGATIVE_KEYS = ("kind", "torque_scale", "source", "direction", "polar_margin", "sigma_min")
#: metrics that are +inf outside force closure: the upper end of their bracket may be null
_INFINITE_UPPER = ("max_normal_force", "min_analytic_center")
#: at most this many contacts per grasp are read (a guard against absurd files)


@dataclass
class Report:
    """Outcome of :func:`verify_result`: ``ok`` and, when not, the first failure with numbers.

    ``uncertified`` lists the grasps marked as having no certificate (``certificate: null``,
    ``force_closure: null`` and ``reasons.certificate``): nothing to check, so they neither hold
    nor fail; ``checked`` counts the certificates that were checked; ``not_checked`` names what
    the result states but verify could not re-check (a g3 value needs a solver; an object that
    cannot be rebuilt leaves the contacts' places unchecked).
    """

    ok: bool = True
    checked: int = 0
    failure: str = ""
    notes: list = field(default_factory=list)
    uncertified: list = field(default_factory=list)
    not_checked: list = field(default_factory=list)

    def fail(self, message: str) -> "Report":
        if self.ok:
            self.ok = False
            self.failure = message
        return self

    def skip(self, what: str) -> None:
        if what not in self.not_checked:
            self.not_checked.append(what)


def _close(a, b) -> bool:
    if not isinstance(a, (int, float)) or isinstance(a, bool):
        return False
    return math.isclose(float(a), float(b), rel_tol=_MATCH, abs_tol=1e-10)


def _numbers_match(stored, recomputed, key: str) -> str:
    """``""`` when a stored list of numbers equals the recomputed one, else the failure."""
    if not isinstance(stored, list) or len(stored) != len(recomputed):
        return f"{key} = {stored!r} but the contacts give {recomputed!r}"
    for i, (a, b) in enumerate(zip(stored, recomputed)):
        if not _close(_number(a, f"{key}[{i}]"), b):
            return f"{key} = {stored!r} but the contacts give {recomputed!r}"
    return ""


def _unknown_key(certificate: dict, allowed) -> str:
    extra = sorted(set(certificate) - set(allowed))
    return f"certificate.{extra[0]}: unknown key (not checkable)" if extra else ""


def _positive(contacts: ContactSet, certificate: dict, tolerances: Tolerances):
    """Check a positive certificate: ``(failure, numbers)``."""
    failure = _unknown_key(certificate, _POSITIVE_KEYS)
    if failure:
        return failure, None
    forces = certificate.get("internal_force")
    if not isinstance(forces, list) or not all(isinstance(f, list) for f in forces):
        return "certificate.internal_force is missing or malformed", None
    x = np.array([_number(v, f"certificate.internal_force[{i}][{j}]") for i, f in enumerate(forces) for j, v in enumerate(f)])
    if x.shape != (contacts.offsets[-1],) or len(forces) != contacts.count:
        return f"certificate.internal_force has {x.size} numbers, the contacts need {contacts.offsets[-1]}", None
    numbers = positive_numbers(contacts, x, tolerances)
    if not numbers["holds"]:
        return numbers["failure"], None
    for key in ("sigma_min", "margin"):
        if key not in certificate or not _close(_number(certificate[key], f"certificate.{key}"), numbers[key]):
            return f"certificate.{key} = {certificate.get(key)!r} but the contacts give {numbers[key]!r}", None
    scale = float(np.linalg.norm(x))
    stored = _number(certificate.get("residual"), "certificate.residual", nonnegative=True)
    if abs(stored - numbers["residual"]) > 1e-9 * scale:
        return f"certificate.residual = {stored!r} but the contacts give |G x| = {numbers['residual']!r}", None
    failure = _numbers_match(certificate.get("inscribed_radius"), numbers["inscribed_radius"], "certificate.inscribed_radius")
    if failure:
        return failure, None
    stored_bounds = certificate.get("epsilon_lower_bounds")
    if not isinstance(stored_bounds, dict) or sorted(stored_bounds) != sorted(EPSILONS):
        return f"certificate.epsilon_lower_bounds must give exactly {', '.join(EPSILONS)}", None
    for name in EPSILONS:
        recomputed = numbers["epsilon_lower_bounds"][name]
        value = _number(stored_bounds[name], f"certificate.epsilon_lower_bounds.{name}")
        if not _close(value, recomputed):
            return f"certificate.epsilon_lower_bounds.{name} = {value!r} but the contacts give {recomputed!r}", None
    return "", numbers


def _negative(contacts: ContactSet, certificate: dict, tolerances: Tolerances):
    """Check a negative certificate: ``(failure, numbers)``."""
    failure = _unknown_key(certificate, _NEGATIVE_KEYS)
    if failure:
        return failure, None
    if "direction" not in certificate:
        return "certificate.direction is missing", None
    d = _vector(certificate["direction"], 6, "certificate.direction")
    source = certificate.get("source")
    if source not in SOURCES:
        return f"certificate.source: unknown source {source!r} (one of {', '.join(SOURCES)})", None
    numbers = negative_numbers(contacts, d, source, tolerances)
    if not numbers["holds"]:
        return numbers["failure"], None
    failure = _numbers_match(certificate.get("polar_margin"), numbers["polar_margin"], "certificate.polar_margin")
    if failure:
        return failure, None
    if "sigma_min" in certificate:
        stored = _number(certificate["sigma_min"], "certificate.sigma_min", nonnegative=True)
        if not math.isclose(stored, numbers["sigma_min"], rel_tol=_MATCH, abs_tol=1e-10 * max(1.0, numbers["sigma_max"])):
            return f"certificate.sigma_min = {stored!r} but the contacts give {numbers['sigma_min']!r}", None
    numbers["source"] = source
    return "", numbers


def _stated_metrics(grasp: dict) -> dict:
    """The grasp's metrics as finite floats; a null needs its reason."""
    metrics = grasp.get("metrics", {})
    metrics = {} if metrics is None else metrics
    if not isinstance(metrics, dict):
        raise CheckFailure("metrics: must be a mapping of metric names to numbers")
    reasons = grasp.get("reasons") if isinstance(grasp.get("reasons"), dict) else {}
    values = {}
    for name, value in metrics.items():
        if name not in KNOWN_METRICS:
            raise CheckFailure(f"metrics.{name}: unknown metric (not checkable)")
        if value is None:
            if not isinstance(reasons.get(name), str) or not reasons[name].strip():
                raise CheckFailure(f"metrics.{name} is null without a reason (reasons.{name})")
            continue
        values[name] = _number(value, f"metrics.{name}")
    return values


def _agrees(a: float, b: float, rel: float = 1e-7, scale: float = 1.0) -> bool:
    return math.isclose(a, b, rel_tol=rel, abs_tol=1e-12 * scale)


def _check_metrics(contacts: ContactSet, grasp: dict, values: dict, positive: dict | None, negative: dict | None, report: Report) -> str:
    """Every stated metric against what the certificate and the contacts determine."""
    if positive is not None:
        lower = positive["epsilon_lower_bounds"]
        for name in EPSILONS:
            if name in values and values[name] < lower[name] * (1 - 1e-7):
                return f"metrics.{name} = {values[name]!r} is below its certified lower bound {lower[name]!r}"
        if "max_transfer" in values and values["max_transfer"] < lower["epsilon_l2"] ** 2 * (1 - 1e-7):
            return f"metrics.max_transfer = {values['max_transfer']!r} is below its certified lower bound {lower['epsilon_l2'] ** 2!r}"
        if "max_normal_force" in values and not 0 < values["max_normal_force"] <= (1 + 1e-7) / lower["epsilon_l1"]:
            return f"metrics.max_normal_force = {values['max_normal_force']!r} is not in (0, {1 / lower['epsilon_l1']!r}], the certified upper bound"
        if "fc_margin" in values and not math.isclose(values["fc_margin"], positive["margin"], rel_tol=1e-6, abs_tol=1e-8):
            return f"metrics.fc_margin = {values['fc_margin']!r} but the internal force has margin {positive['margin']!r}"
        if "min_analytic_center" in values:
            report.skip("metrics.min_analytic_center (g3 needs a solver)")
    if negative is not None:
        margin = values.get("fc_margin")
        if negative["source"] != "rank_deficiency" and margin is not None and margin > 1e-7:
            return f"metrics.fc_margin = {margin!r} > 0 contradicts the negative certificate"
        for name in EPSILONS + ("max_transfer",):
            if name in values and values[name] > 1e-7:
                return f"metrics.{name} = {values[name]!r} > 0 contradicts the negative certificate"
        for name in ("max_normal_force", "min_analytic_center"):
            if name in values:
                return f"metrics.{name} = {values[name]!r} is finite but the grasp is not force closure"
    for name in EPSILONS:
        if name in values and values[name] < -1e-12:
            return f"metrics.{name} = {values[name]!r} is negative"
    upper = epsilon_upper_estimates(contacts)
    upper["max_transfer"] = upper["epsilon_l2"] ** 2
    for name in EPSILONS + ("max_transfer",):
        if name in values and values[name] > upper[name] * (1 + 1e-7) + 1e-12:
            return f"metrics.{name} = {values[name]!r} is above {upper[name]!r}, the value of its support function at a sampled direction"
    if "max_normal_force" in values and upper["epsilon_l1"] > 0 and values["max_normal_force"] < (1 - 1e-7) / upper["epsilon_l1"]:
        return f"metrics.max_normal_force = {values['max_normal_force']!r} is below {1 / upper['epsilon_l1']!r}, 1 / the support function at a sampled direction"
    if "epsilon_l2" in values and "max_transfer" in values and not _agrees(values["max_transfer"], values["epsilon_l2"] ** 2):
        return f"metrics.max_transfer = {values['max_transfer']!r} but epsilon_l2 squared is {values['epsilon_l2'] ** 2!r}"
    if "epsilon_l1" in values and "max_normal_force" in values and not _agrees(values["max_normal_force"] * values["epsilon_l1"], 1.0):
        return f"metrics.max_normal_force = {values['max_normal_force']!r} but 1 / epsilon_l1 is {1 / values['epsilon_l1']!r}"
    if "min_singular_value" in values:
        singular = singular_values(grasp_map(contacts))
        expected = float(singular[-1]) if contacts.offsets[-1] >= 6 else 0.0
        if not _agrees(values["min_singular_value"], expected, scale=1e2 * max(1.0, float(singular[0]))):
            return f"metrics.min_singular_value = {values['min_singular_value']!r} but the contacts give {expected!r}"
    reach = float(np.max(np.linalg.norm(contacts.points, axis=1))) or 1.0
    for name, quality_class in RECOMPUTED.items():
        if name not in values:
            continue
        function = quality_class()
        reason = function.applicable(contacts.models)
        if reason:
            return f"metrics.{name}: {reason}"
        expected = float(function.evaluate(contacts, gradient=False).value)
        scale = {"distance": reach**2, "triangle_area": reach**4}.get(name, 1.0)
        if not math.isfinite(expected) or not math.isclose(values[name], expected, rel_tol=_MATCH, abs_tol=1e-9 * scale):
            return f"metrics.{name} = {values[name]!r} but the contacts give {expected!r}"
    return ""


def _reciprocal(a: float, b: float) -> bool:
    """``a = 1 / b`` (to 1e-7), with ``1 / 0 = inf``."""
    if b <= 0 or a == math.inf:
        return b <= 0 and a == math.inf
    return _agrees(a * b, 1.0)


def _check_quality(grasp: dict, values: dict, report: Report) -> str:
    quality = grasp.get("quality")
    if quality is None:
        return ""
    if not isinstance(quality, dict):
        return "quality: must be a mapping with name, value and sense"
    name = quality.get("name")
    if name not in KNOWN_METRICS:
        return f"quality.name: unknown quality function {name!r}"
    value = quality.get("value")
    if value is None:
        if name in values:
            return f"quality.value is null but metrics.{name} = {values[name]!r}"
        return "" if isinstance(quality.get("reason"), str) else "quality.value is null without a reason"
    value = _number(value, "quality.value")
    if name in values:
        if not math.isclose(value, values[name], rel_tol=1e-9, abs_tol=1e-300):
            return f"quality.value = {value!r} but metrics.{name} = {values[name]!r}"
    else:
        report.skip(f"quality.value of {name} (not among the metrics)")
    return ""


def _check_bounds(contacts: ContactSet, grasp: dict, values: dict, positive: dict | None, negative: dict | None, report: Report) -> str:
    """Every stated ``[lower, upper]`` bracket: numbers, order, the metric inside, the certificate's
    bounds inside, and the derived brackets (max_normal_force = 1/epsilon_l1, max_transfer =
    epsilon_l2^2) consistent with the epsilon brackets."""
    bounds = grasp.get("bounds", {})
    if bounds is None:
        # evaluate --no-bounds: the values are not bracketed, and say so; the metrics were still
        # checked against the certificate's lower bounds and the sampled upper estimates
        reasons = grasp.get("reasons") if isinstance(grasp.get("reasons"), dict) else {}
        reason = reasons.get("bounds")
        if not isinstance(reason, str) or not reason.strip():
            return "bounds is null without a reason (reasons.bounds)"
        report.skip(f"bounds: {reason.strip()}")
        bounds = {}
    if not isinstance(bounds, dict):
        return "bounds: must be a mapping of metric names to [lower, upper]"
    metrics = grasp.get("metrics") if isinstance(grasp.get("metrics"), dict) else {}
    brackets = {}
    for name, interval in bounds.items():
        key = f"bounds.{name}"
        if name not in KNOWN_METRICS:
            return f"{key}: unknown metric (not checkable)"
        if not isinstance(interval, list) or len(interval) != 2:
            return f"{key}: must be [lower, upper]"
        if interval == [None, None] and name in metrics and metrics[name] is None:
            if name in _INFINITE_UPPER:
                brackets[name] = (math.inf, math.inf)  # outside force closure: 1 / 0, null with the metric's reason
            continue
        if name in _INFINITE_UPPER and interval[1] is None:
            lower, upper = _number(interval[0], f"{key}[0]"), math.inf  # 1 / 0: written as null
        else:
            lower, upper = (_number(v, f"{key}[{i}]") for i, v in enumerate(interval))
        if not lower <= upper + 1e-12 * max(1.0, abs(upper)):
            return f"{key} = [{lower!r}, {upper!r}] is not an interval (lower end above the upper)"
        if lower < 0.0:  # the epsilons, g1 and g2 are never below 0
            return f"{key}: lower end {lower!r} is negative (the metric is never below 0)"
        value = values.get(name)
        slack = 1e-9 * max(abs(lower), abs(upper)) + 1e-15
        if value is not None and not lower - slack <= value <= upper + slack:
            return f"metrics.{name} = {value!r} lies outside bounds.{name} = [{lower!r}, {upper!r}]"
        brackets[name] = (lower, upper)
    if positive is not None:
        certified = dict(positive["epsilon_lower_bounds"])
        certified["max_transfer"] = certified["epsilon_l2"] ** 2
        for name, (lower, upper) in brackets.items():
            if name in certified and upper < certified[name] * (1 - 1e-7):
                return f"bounds.{name} upper end {upper!r} is below the certified lower bound {certified[name]!r}"
        if "max_normal_force" in brackets:
            lower, upper = brackets["max_normal_force"]
            if not 0 < upper or lower > (1 + 1e-7) / certified["epsilon_l1"]:
                return f"bounds.max_normal_force = [{lower!r}, {upper!r}] misses the certified upper bound {1 / certified['epsilon_l1']!r}"
    upper = epsilon_upper_estimates(contacts)
    upper["max_transfer"] = upper["epsilon_l2"] ** 2
    for name, (lower, _) in brackets.items():
        if name in upper and lower > upper[name] * (1 + 1e-7) + 1e-12:
            return f"bounds.{name} lower end {lower!r} is above {upper[name]!r}, the value of its support function at a sampled direction"
    if "max_normal_force" in brackets and upper["epsilon_l1"] > 0 and brackets["max_normal_force"][1] < (1 - 1e-7) / upper["epsilon_l1"]:
        return f"bounds.max_normal_force upper end {brackets['max_normal_force'][1]!r} is below 1 / the support function at a sampled direction"
    if negative is not None:
        for name in EPSILONS + ("max_transfer",):
            if name in brackets and brackets[name][0] > 1e-7:
                return f"bounds.{name} lower end {brackets[name][0]!r} > 0 contradicts the negative certificate"
        if "max_normal_force" in brackets and brackets["max_normal_force"][0] < math.inf:
            return "bounds.max_normal_force is finite but the grasp is not force closure"
    if "epsilon_l1" in brackets and "max_normal_force" in brackets:
        (lower, upper), (g_lower, g_upper) = brackets["epsilon_l1"], brackets["max_normal_force"]
        if not (_reciprocal(g_lower, upper) and _reciprocal(g_upper, lower)):
            return f"bounds.max_normal_force = [{g_lower!r}, {g_upper!r}] but 1 / bounds.epsilon_l1 is [{1 / upper!r}, {1 / lower if lower > 0 else math.inf!r}]"
    if "epsilon_l2" in brackets and "max_transfer" in brackets:
        (lower, upper), (t_lower, t_upper) = brackets["epsilon_l2"], brackets["max_transfer"]
        if not (_agrees(t_lower, lower**2, scale=1.0) and _agrees(t_upper, upper**2, scale=1.0)):
            return f"bounds.max_transfer = [{t_lower!r}, {t_upper!r}] but bounds.epsilon_l2 squared is [{lower**2!r}, {upper**2!r}]"
    return ""


def check_grasp(contacts: ContactSet, grasp: dict, tolerances: Tolerances = DEFAULT, report: Report | None = None) -> str:
    """Re-check one grasp: its certificate, then every metric, bracket and the quality it states.
    ``""`` when everything holds, else the first failure."""
    report = Report() if report is None else report
    certificate = grasp.get("certificate")
    if not isinstance(certificate, dict):
        return "no certificate"
    kind = certificate.get("kind")
    claimed = grasp.get("force_closure")
    positive = negative = None
    if kind == "force_closure":
        if claimed is not True:
            return f"force_closure is {claimed!r} but the certificate is positive"
        failure, positive = _positive(contacts, certificate, tolerances)
    elif kind == "not_force_closure":
        if claimed is not False:
            return f"force_closure is {claimed!r} but the certificate is negative"
        failure, negative = _negative(contacts, certificate, tolerances)
    else:
        return f"certificate.kind: unknown certificate kind {kind!r} (force_closure or not_force_closure)"
    if failure:
        return failure
    values = _stated_metrics(grasp)
    return (
        _check_metrics(contacts, grasp, values, positive, negative, report)
        or _check_bounds(contacts, grasp, values, positive, negative, report)
        or _check_quality(grasp, values, report)
    )


def check_certificate(contacts: ContactSet, grasp: dict, tolerances: Tolerances = DEFAULT) -> str:
    """Re-check one grasp's certificate (and what it states); ``""`` when it holds, else the first failure."""
    try:
        return check_grasp(contacts, grasp, tolerances)
    except CheckFailure as error:
        return str(error)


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


# -- the contacts on the object ------------------------------------------------------------------
@dataclass
class ObjectCheck:
    """The rebuilt object of a result's job, and the on-surface tolerances.

    ``surface`` is None when the object cannot be rebuilt; ``reason`` then says why (reported as
    "not checked", never a failure). ``distance`` is relative to :func:`tolerance_size`,
    ``angle`` in radians.
    """

    surface: object = None
    reason: str = ""
    distance: float = DEFAULT.surface_distance
    angle: float = math.radians(DEFAULT.surface_normal_degrees)

    def failure(self, points: np.ndarray, normals: np.ndarray, entries=()) -> str:
        """``""`` when every contact lies on the object with the surface's normal (and its
        ``coords``, where stated, give the same point), else the first that does not."""
        size = tolerance_size(self.surface)
        for i, entry in enumerate(entries):
            if "coords" not in entry:
                continue
            coords = _vector(entry["coords"], 2, f"contacts[{i}].coords")
            if not self.surface.has_coords:
                return f"contacts[{i}].coords: the object has no surface coordinates"
            there = self.surface.at_coords(coords[None, :]).points[0]
            gap = float(np.linalg.norm(there - points[i]))
            if not gap <= self.distance * size:
                return f"contacts[{i}].coords disagree with point: the surface point there is {gap:.6g} away"
        try:
            distance, angle = surface_deviation(self.surface, points, normals)
        except SurfaceError as error:
            return f"contacts: cannot be placed on the object ({error})"
        for i in range(len(points)):
            if not distance[i] <= self.distance * size:
                return (
                    f"contacts[{i}].point is {distance[i]:.6g} from the object's surface "
                    f"(tolerance {self.distance:g} x size {size:.6g})"
                )
            if not angle[i] <= self.angle:
                return (
                    f"contacts[{i}].normal is {math.degrees(angle[i]):.6g} degrees from the surface normal "
                    f"(tolerance {math.degrees(self.angle):g} degrees)"
                )
        return ""


def object_check(data: dict, path=None, distance: float = DEFAULT.surface_distance, degrees: float = DEFAULT.surface_normal_degrees,
                 base_dir=None) -> ObjectCheck:
    """Rebuild the object of a result's ``job`` (parametric surfaces, meshes and CSG workpieces; no
    optimiser and no solver). A relative mesh path is resolved against ``base_dir`` (the job file's
    folder) when given, else tried against the result file's folder and the working directory."""
    check = ObjectCheck(distance=distance, angle=math.radians(degrees))
    job = data.get("job")
    if not isinstance(job, dict) or "object" not in job:
        check.reason = "the result records no job object"
        return check
    from .errors import SpecError
    from .spec import parse_job
    from .surfaces.build import build_surface

    file = str(path) if path is not None else "<result>"
    try:
        spec = parse_job(job, file)
    except SpecError as error:
        check.reason = f"the job cannot be read ({error.key}: {error.message})"
        return check
    if base_dir is not None:
        folders = [Path(base_dir)]
    else:
        folders = ([Path(path).parent] if path is not None else []) + [Path.cwd()]
    last = ""
    for folder in folders:
        try:
            check.surface = build_surface(spec, file, folder)
            return check
        except SpecError as error:
            last = error.message
        except Exception as error:  # noqa: BLE001  (a mesh library's own error: reported, never a traceback)
            last = f"{type(error).__name__}: {error}"
    hint = "" if base_dir is not None else "; --job-dir names the job file's folder"
    check.reason = f"the object cannot be rebuilt ({last}{hint})"
    return check


def verify_result(data: dict, tolerances: Tolerances = DEFAULT, objects: ObjectCheck | None = None) -> Report:
    """Re-check every grasp of a result (as loaded from JSON).

    A grasp marked as uncertified (:func:`marked_uncertified`) is listed in the report's
    ``uncertified`` and not checked; every other grasp must carry a certificate that holds and
    state only metrics, brackets and a quality that agree with it. With ``objects`` (see
    :func:`object_check`) every contact must also lie on the job's object; when the object could
    not be rebuilt this is listed in ``not_checked``.

    Raises
    ------
    ResultFormatError
        The document is not shaped like a result (no grasp objects, no contact lists).
    """
    report = Report()
    job = data.get("job") if isinstance(data.get("job"), dict) else {}
    frame = data.get("frame") if isinstance(data.get("frame"), dict) else {}
    if objects is not None and objects.surface is None:
        report.skip(f"contacts on the object: {objects.reason}")
    if objects is not None and objects.surface is not None and "center_of_mass" in frame:
        try:
            center = _vector(frame["center_of_mass"], 3, "frame.center_of_mass")
        except CheckFailure as error:
            return report.fail(str(error))
        expected = objects.surface.center_of_mass
        if np.linalg.norm(center - expected) > objects.distance * tolerance_size(objects.surface):
            return report.fail(f"frame.center_of_mass = {center.tolist()!r} but the object's is {expected.tolist()!r}")
    grippers = GripperCheck(job, objects, tolerance_size)
    for index, grasp in enumerate(data["grasps"]):
        where = f"grasps[{index}]"
        if not isinstance(grasp, dict):
            raise ResultFormatError(f"{where}: a grasp must be a mapping")
        if "fixture" in grasp:
            report.skip("grasps[].fixture (its own measures)")
        reason = marked_uncertified(grasp)
        certificate = grasp.get("certificate") if isinstance(grasp.get("certificate"), dict) else {}
        try:
            contacts = _contacts_of(grasp, job, frame, certificate, where)  # marked grasps too: unit normals
            failure = ""
            if objects is not None and objects.surface is not None:
                center = _vector(frame.get("center_of_mass", [0.0] * 3), 3, "frame.center_of_mass")
                failure = objects.failure(contacts.points + center, contacts.normals, grasp["contacts"])
            else:
                for i, entry in enumerate(grasp["contacts"]):
                    if "coords" in entry:
                        _vector(entry["coords"], 2, f"contacts[{i}].coords")
            if not failure and not reason:
                failure = check_grasp(contacts, grasp, tolerances, report)
            if not failure and "gripper" in grasp:
                failure = grippers.failure(grasp, report.skip)
        except CheckFailure as error:
            failure = str(error)
        if reason and not failure:
            report.uncertified.append(f"{where} (rank {grasp.get('rank', index + 1)}): {reason}")
            continue
        report.checked += 1
        if failure:
            rank = grasp.get("rank", index + 1)
            return report.fail(f"{where} (rank {rank!r}): {failure}")
    if "global" in data:  # docs/global.md: after the grasps, whose values are then recomputed
        failure = check_global(data) or check_pruned(data)
        if failure:
            return report.fail(failure)
        quality = (data["grasps"][0].get("quality") or {}) if data["grasps"] and isinstance(data["grasps"][0], dict) else {}
        bound = "global.upper" if quality.get("sense") == "maximise" else "global.lower"  # the end every box holds up
        report.skip(f"{bound} (only a sample of the branch and bound's boxes is kept)")
    return report
