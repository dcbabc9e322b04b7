"""Everything reported about one contact set: metrics, certified brackets, force closure, certificate."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import quality as quality_registry
from .certificates import certify
from .contacts import ContactSet
from .errors import SolverError
from .tolerances import DEFAULT, Tolerances


@dataclass(frozen=True)
class Analysis:
    """Metrics of one contact set.

    Attributes
    ----------
    metrics : dict
        name -> value (``None`` where the value is not finite or could not be computed).
    bounds : dict
        name -> ``[lower, upper]`` certified bracket, for metrics found by a nonconvex search.
    reasons : dict
        name -> why its value is ``None`` (``"certificate"`` and ``"force_closure"`` when the
        certificate could not be computed).
    force_closure : bool or None
        None when the certificate could not be computed (a marked failure, never a guess).
    certificate : dict or None
        Checkable evidence (``graspplan verify``); None with ``reasons["certificate"]`` when its
        inner solve failed.
    """

    metrics: dict
    bounds: dict
    reasons: dict
    force_closure: bool | None
    certificate: dict | None = field(default_factory=dict)


def applicable_metrics(models, task=None) -> list[str]:
    """Every registered metric that applies to contacts of these models (the task metrics only
    with the job's ``task`` wrenches)."""
    return [name for name in quality_registry.names() if not quality_registry.get(name, task=task).applicable(models)]


#: metrics whose certified bracket every result carries (``output.bounds: epsilon_l1``, the
#: default), beside the job's own quality metric; ``output.bounds: all`` brackets every metric
#: found by a nonconvex search.
BRACKETED = ("epsilon_l1", "max_normal_force")


def analyse(
    contacts: ContactSet,
    names=None,
    brackets: str = "epsilon_l1",
    compiled: bool = True,
    tolerances: Tolerances = DEFAULT,
    task=None,
    quality: str | None = None,
) -> Analysis:
    """Every applicable metric (or those named), their brackets and the force-closure certificate.

    A metric whose inner solve fails is ``None`` with its reason; a certificate that cannot be
    computed makes ``force_closure`` and ``certificate`` ``None`` with the reason under
    ``reasons["certificate"]`` (and ``reasons["force_closure"]``): a marked failure of this grasp
    alone, which ``graspplan verify`` reports as uncertified.

    Parameters
    ----------
    brackets : {"epsilon_l1", "all", "none"}
        Which metrics get a certified ``[lower, upper]`` bracket: those of ``BRACKETED`` (the L1
        epsilon and g2 = 1 / epsilon_l1, one computation), every one that offers it, or none
        (``evaluate --no-bounds``: the values are then the searches' own, not bracketed).
    compiled : bool
        Whether the epsilons run on the compiled kernels or on the reference path (the job's
        choice, :func:`graspplan.quality.compiling.uses_kernels`).
    tolerances : Tolerances
        The run's: every metric and the certificate are computed with them (strict mode included).
    task : TaskWrenches or None
        The job's task wrenches (:mod:`graspplan.quality.task`): the task metrics apply with them.
    quality : str or None
        The job's quality function: its metric is bracketed too unless ``brackets`` is "none" (the
        value a search reports as the grasp's quality is then always certified, whatever
        ``output.bounds`` adds).
    """
    names = applicable_metrics(contacts.models, task) if names is None else list(names)
    # the epsilons of the quality's budget are one computation (g1 is epsilon_l2 squared, g2 is
    # 1 / epsilon_l1): all are bracketed with it, so that their values stay consistent (verify
    # checks that they are)
    budget = None if quality is None else getattr(quality_registry.get(quality, compiled=compiled, tolerances=tolerances, task=task), "budget", None)
    metrics, bounds, reasons = {}, {}, {}
    functions = {}
    separating = None  # an epsilon's worst direction at radius 0: a candidate negative certificate
    for name in names:
        function = functions[name] = quality_registry.get(name, compiled=compiled, tolerances=tolerances, task=task)
        try:
            own = name == quality or (budget is not None and getattr(function, "budget", None) == budget)
            bracket = brackets == "all" or (brackets != "none" and (name in BRACKETED or own))
            evaluation = function.evaluate(contacts, gradient=False, bounds=bracket)
        except (SolverError, np.linalg.LinAlgError) as error:
            metrics[name] = None
            reasons[name] = f"inner solve failed: {error}"
            continue
        value = evaluation.value
        if separating is None and hasattr(function, "of_radius") and not evaluation.feasible and "direction" in evaluation.details:
            separating = evaluation.details["direction"]
        if np.isfinite(value):
            metrics[name] = float(value)
        else:
            metrics[name] = None
            reasons[name] = evaluation.reason or "not finite"
        if "bounds" in evaluation.details:
            bounds[name] = [None if b is None else float(b) for b in evaluation.details["bounds"]]
    try:  # the only place that decides force closure
        force_closure, certificate = certify(contacts, tolerances=tolerances, separating=separating)
    except (SolverError, np.linalg.LinAlgError) as error:
        reason = f"certificate failed: {error}"
        reasons.update(certificate=reason, force_closure=reason)
        return Analysis(metrics, bounds, reasons, None, None)
    if not force_closure:
        _radius_is_zero(functions, metrics, bounds, reasons)
    return Analysis(metrics, bounds, reasons, bool(force_closure), certificate)


def _radius_is_zero(functions: dict, metrics: dict, bounds: dict, reasons: dict) -> None:
    """A grasp the certificate proves not force closure has r = 0 for every budget: the epsilons'
    values and brackets say so, whatever positive rounding the worst-direction search reached
    (two PCWF contacts leave the torque about their axis unresisted, and the search can end at
    r ~ 1e-17 there: g2 = 1 / r would be a finite 1e17)."""
    for name, function in functions.items():
        if not hasattr(function, "of_radius") or metrics.get(name) is None and name in reasons:
            continue
        if metrics.get(name) == function.outside:
            continue
        outside = function.outside
        metrics[name] = float(outside) if np.isfinite(outside) else None
        reasons.setdefault(name, "not force closure (the certificate): the radius of the largest resisted wrench ball is 0")
        if name in bounds:
            bounds[name] = [None if not np.isfinite(b) else float(b) for b in function.bracket_of(0.0, 0.0)]
