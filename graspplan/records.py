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
    """

    start: int
    iterations: int
    converged: bool
    reason: str
    phase_one_iterations: int | None = None
    flow_value: float | None = None

    def to_dict(self) -> dict:
        record = {"start": self.start, "iterations": self.iterations, "converged": self.converged, "reason": self.reason}
        if self.phase_one_iterations is not None:
            record["phase_one_iterations"] = self.phase_one_iterations
        if self.flow_value is not None:
            record["flow_value"] = self.flow_value
        return record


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

    def with_rank(self, rank: int) -> "GraspRecord":
        return replace(self, rank=rank)

    def to_dict(self) -> dict:
        """The record in the result's shape, keys in the order of CONTRACT.md."""
        quality = {"name": self.quality, "value": self.value, "sense": self.sense}
        if self.reason or not math.isfinite(self.value):
            quality["reason"] = self.reason or "not finite"
        record = {
            "rank": self.rank,
            "quality": quality,
            "contacts": self.contacts,
            "metrics": self.metrics,
            "bounds": self.bounds,
            "force_closure": self.force_closure,
            "certificate": self.certificate,
            "search": self.search.to_dict(),
        }
        if self.reasons:
            record["reasons"] = self.reasons
        for key, section in self.sections:
            record[key] = section
        return record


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
