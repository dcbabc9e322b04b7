"""Everything reported about one contact set: metrics, certified brackets, force closure, certificate."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import quality as quality_registry
from .certificates import certify
from .contacts import ContactSet
from .errors import SolverError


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
        name -> why its value is ``None``.
    force_closure : bool
    certificate : dict
        Checkable evidence (``graspplan verify``).
    """

    metrics: dict
    bounds: dict
    reasons: dict
    force_closure: bool
    certificate: dict = field(default_factory=dict)


def applicable_metrics(models) -> list[str]:
    """Every registered metric that applies to contacts of these models."""
    return [name for name in quality_registry.names() if not quality_registry.get(name).applicable(models)]


def analyse(contacts: ContactSet, names=None) -> Analysis:
    """Every applicable metric (or those named), their brackets and the force-closure certificate."""
    names = applicable_metrics(contacts.models) if names is None else list(names)
    metrics, bounds, reasons = {}, {}, {}
    for name in names:
        function = quality_registry.get(name)
        try:
            evaluation = function.evaluate(contacts, gradient=False, bounds=True)
        except SolverError as error:
            metrics[name] = None
            reasons[name] = f"inner solve failed: {error}"
            continue
        value = evaluation.value
        if np.isfinite(value):
            metrics[name] = float(value)
        else:
            metrics[name] = None
            reasons[name] = evaluation.reason or "not finite"
        if "bounds" in evaluation.details:
            bounds[name] = [None if b is None else float(b) for b in evaluation.details["bounds"]]
    force_closure, certificate = certify(contacts)  # the only place that decides force closure
    return Analysis(metrics, bounds, reasons, bool(force_closure), certificate)
