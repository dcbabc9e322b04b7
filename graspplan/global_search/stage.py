"""The global search as one stage of the search pipeline (:func:`graspplan.pipeline.run_search`).

After the multi-start flows, the best admitted flow's value is the first incumbent of the branch
and bound; when the branch and bound finds a better point, a flow from it becomes one more start
(numbered after the random ones), so the best grasp is ranked, certified and written like every
other. The result's ``global`` section holds the bounds reached (:meth:`GlobalOutcome.record`).
"""

from __future__ import annotations

import math

from ..errors import SpecError
from ..flow import FlowSettings, StopReason, gradient_flow
from ..multistart import StartResult
from .radius import attained
from .search import KEPT, GlobalOutcome, run_global, unsupported


def check_global(job, problem, file: str, grasp_job: bool = True) -> None:
    """Refuse, before any work, a ``method: global`` job the global search cannot take."""
    if job.search.method != "global":
        return
    if not grasp_job:
        raise SpecError(file, "search.method", "the global search takes grasp jobs only, not fixture layouts")
    reason = unsupported(problem.surface, problem.quality.name, problem.template.count)
    if reason:
        raise SpecError(file, "search.method", f"the global search {reason}")


def global_stage(job, problem, admitted, settings: FlowSettings, first_index: int):
    """``(outcome, extra)``: the branch and bound from the best admitted start, and the StartResult
    of a flow from its incumbent when that beats every admitted start (else None)."""
    sign = problem.quality.loss_sign()
    finite = [r for r in admitted if math.isfinite(r.flow.evaluation.value)]
    best = min(finite, key=lambda r: sign * r.flow.evaluation.value, default=None)
    value = math.inf if best is None else sign * best.flow.evaluation.value
    sample = None if best is None else best.flow.sample
    outcome = run_global(problem, value, sample, job.search.global_gap, job.search.global_time_limit, settings, kept=KEPT)
    if outcome.radius:
        # the incumbent's value is its bracket's end (above the flows' own value): a point of the
        # boxes joins the grasps when it is not the flows' best and certified better than it
        if outcome.sample is None or outcome.sample is sample:
            return outcome, None
    else:
        tie = job.search.tolerance * max(1.0, abs(value)) if math.isfinite(value) else 0.0
        if outcome.sample is None or not outcome.upper < value - tie:
            return outcome, None
    flow = outcome.flow
    if flow is None or flow.sample is not outcome.sample:
        flow = gradient_flow(problem, outcome.sample, settings, record=True)
    if flow.reason is StopReason.FAILED or flow.evaluation is None:
        return outcome, None
    if not outcome.radius:
        outcome = _with_upper(outcome, min(outcome.upper, sign * flow.evaluation.value))
    return outcome, StartResult(first_index, flow)


def global_record(outcome: GlobalOutcome, quality_name: str, grasps: list) -> dict:
    """The result's ``global`` section, once the grasps are written: for the radius functions the
    attained end is the best bracket among the grasps (what ``verify`` can check), and the other
    end is the boxes' own bound (or that attained value, if lower)."""
    if outcome.radius:
        upper = attained(quality_name, grasps)
        outcome.lower = min(outcome.bound, upper)
        outcome = _with_upper(outcome, upper)
        outcome.proven = bool(outcome.proven and outcome.gap <= outcome.target_gap * max(1.0, abs(upper)))
    return outcome.record()


def _with_upper(outcome: GlobalOutcome, upper: float) -> GlobalOutcome:
    outcome.upper = upper
    tolerance = outcome.target_gap * max(1.0, abs(upper)) if math.isfinite(upper) else 0.0
    outcome.proven = bool(outcome.proven or (outcome.stopped != "time" and outcome.gap <= tolerance))
    return outcome
