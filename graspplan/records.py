"""Result records of one search: a ranked grasp (or layout) and one start's iteration history.

:class:`GraspRecord` is the one construction of a ranked grasp in a result document
(CONTRACT.md); :meth:`GraspRecord.to_dict` gives its JSON keys in their fixed order, so golden files
stay byte-stable. Records are frozen: re-ranking makes new ones (:meth:`GraspRecord.with_rank`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace


@dataclass(frozen=True)
class SearchRecord:
    """How the search reached a grasp.

    Attributes
    ----------
    start : int
        Index of the start whose flow ended there.
    iterations : int
        Iterations of the start, phase one and continued flows included.
    converged : bool
    reason : str
        The flow's stop reason (:class:`graspplan.flow.StopReason` value).
    phase_one_iterations : int or None
        Iterations of the phase-one flow, when the start needed one.
    flow_value : float or None
        The flow's own last value, when the certified metric differs from it (else None).
    stationarity : float or None
        For a flow that did not converge: the norm of the loss's surface gradient at its end times
        the object's size over ``max(1, |value|)`` (the number the flow's gradient test compares
        with ``search.tolerance``); None when converged or when it cannot be evaluated.
    """

    start: int
    iterations: int
    converged: bool
    reason: str
    phase_one_iterations: int | None = None
    flow_value: float | None = None
    stationarity: float | None = None

    def to_dict(self) -> dict:
        record = {"start": self.start, "iterations": self.iterations, "converged": self.converged, "reason": self.reason}
        if self.phase_one_iterations is not None:
            record["phase_one_iterations"] = self.phase_one_iterations
        if self.flow_value is not None:
            record["flow_value"] = self.flow_value
        if not self.converged:
            record["hint"] = convergence_hint(self.reason, self.stationarity)
        return record


#: stationarity below which a flow that did not converge counts as nearly stationary (docs/jobs.md,
#: "When the best grasp did not converge"): to first order, moving the contacts by 1 % of the
#: object's size then changes the value by less than 1e-5 of ``max(1, |value|)``
NEARLY_STATIONARY = 1e-3


def convergence_hint(reason: str, stationarity: float | None) -> dict:
    """Whether to worry about a grasp whose flow did not converge: ``{"stationarity", "verdict",
    "reading"}`` (docs/jobs.md). The grasp's metrics and certificate are computed at its contacts
    either way; the question is only whether a better grasp lies further along the flow."""
    if stationarity is None or not math.isfinite(stationarity):
        verdict = "unknown"
        reading = "the gradient at the end could not be evaluated; the metrics and certificate hold for these contacts"
    elif stationarity <= NEARLY_STATIONARY:
        verdict = "nearly_stationary"
        reading = "nearly stationary: usable as reported; more iterations would change the value little"
    elif reason == "line_search_failed":
        verdict = "kink"
        reading = ("no step decreased the value though the gradient is not small: a kink of the quality "
                   "function, or (g1, g2, the epsilons) a last value too good, its worst direction one the "
                   "flow's search missed; the metrics and certificate hold for these contacts")
    else:
        verdict = "still_moving"
        reading = "still improving: raise search.max_iterations for a better grasp; the metrics and certificate hold"
    return {"stationarity": stationarity, "verdict": verdict, "reading": reading}


@dataclass(frozen=True)
class GraspRecord:
    """One ranked grasp (or fixture layout) of a result.

    Attributes
    ----------
    rank : int
        1 for the best.
    quality : str
        Name of the job's quality function.
    sense : str
        ``"maximise"`` or ``"minimise"``.
    value : float
        The reported value: the certified metric where it is finite, else the flow's.
    reason : str
        Why the value is not a plain number ("" when it is).
    contacts : list of dict
        CONTRACT.md contact records (:func:`graspplan.result.contact_records`).
    metrics, bounds, certificate : dict
        From :func:`graspplan.analysis.analyse`.
    force_closure : bool
    search : SearchRecord
    reasons : dict
        Why metrics are missing (empty when none is).
    sections : tuple of (str, dict)
        Sections a job kind adds after the grasp's own (fixture layouts: ``("fixture", {...})``).
    tied_with : tuple of int
        Ranks of the other grasps whose value ties with this one's under the job's tie rule
        (:func:`tie_groups`); empty when none does.
    rank_note : str
        Why tied grasps stand in the order they do ("" when the grasp ties with none).
    """

    rank: int
    quality: str
    sense: str
    value: float
    reason: str
    contacts: list
    metrics: dict
    bounds: dict
    force_closure: bool
    certificate: dict
    search: SearchRecord
    reasons: dict
    sections: tuple = ()
    tied_with: tuple = ()
    rank_note: str = ""

    def with_rank(self, rank: int) -> "GraspRecord":
        return replace(self, rank=rank)

    def to_dict(self) -> dict:
        """The record in the result's shape, keys in the order of CONTRACT.md."""
        quality = {"name": self.quality, "value": self.value, "sense": self.sense}
        if self.reason or not math.isfinite(self.value):
            quality["reason"] = self.reason or "not finite"
        record = {"rank": self.rank}
        if self.tied_with:
            record["tied_with"] = list(self.tied_with)
            record["rank_note"] = self.rank_note
        record.update({
            "quality": quality,
            "contacts": self.contacts,
            "metrics": self.metrics,
            "bounds": self.bounds,
            "force_closure": self.force_closure,
            "certificate": self.certificate,
            "search": self.search.to_dict(),
        })
        if self.reasons:
            record["reasons"] = self.reasons
        for key, section in self.sections:
            record[key] = section
        return record


def tie_groups(values, sense_sign: float, tie: float) -> list[list[int]]:
    """Runs of consecutive grasps (indices, in rank order) whose values tie: within ``tie *
    max(1, |head|)`` of the first value of their run, ``head``, in the loss ``sense_sign * value`` (the
    rule :func:`graspplan.multistart.rank` orders starts by). Runs of one grasp are left out."""
    groups, current, head = [], [], None
    for index, value in enumerate(values):
        if not (isinstance(value, float) and math.isfinite(value)):
            head = None
            groups.append(current)
            current = []
            continue
        loss = sense_sign * value
        if head is not None and abs(loss - head) > tie * max(1.0, abs(head)):
            groups.append(current)
            current, head = [], None
        if head is None:
            head = loss
        current.append(index)
    groups.append(current)
    return [group for group in groups if len(group) > 1]


def with_ties(grasps: list, sense_sign: float, tie: float) -> list:
    """The ranked records with ``tied_with`` and ``rank_note`` set for each grasp of a tie (docs/jobs.md,
    "Ties")."""
    grasps = list(grasps)
    for group in tie_groups([g.value for g in grasps], sense_sign, tie):
        ranks = [grasps[i].rank for i in group]
        in_value_order = all(sense_sign * grasps[a].value <= sense_sign * grasps[b].value for a, b in zip(group, group[1:]))
        order = " (here they also stand in order of value)" if in_value_order else (
            ", and tied grasps keep the order of their starts, not of value")
        note = (f"ranks {', '.join(map(str, ranks))} tie: their values are within search.tolerance ({tie:g}) "
                f"x max(1, |value|) of each other, which counts as equal{order}")
        for i in group:
            grasps[i] = replace(grasps[i], tied_with=tuple(r for r in ranks if r != grasps[i].rank), rank_note=note)
    return grasps


def run_record(result) -> dict:
    """One start's iteration history (phase one first, when there was one), from a
    :class:`graspplan.multistart.StartResult`."""
    record = {"start": result.start, "ok": result.ok}
    if result.error:
        record["error"] = result.error
    for name, flow in (("phase_one", result.phase_one), ("flow", result.flow)):
        if flow is None:
            continue
        part = {"iterations": flow.iterations, "reason": flow.reason.value}
        for key in ("value", "coords", "points"):
            if key in flow.history:
                part[key] = flow.history[key]
        record[name] = part
    return record
