"""Task metrics: how well a grasp resists the wrenches of a task (``task:`` section, docs/quality.md).

Registered metrics a Dex-Net user expects, with exact cones; each applies only to a job with a
``task:`` section (it is built with the job's :class:`TaskWrenches`) and is reported, never
optimised (no gradient):

- ``wrench_resistance`` (minimise, N): for each task wrench w, the least largest contact normal
  force of contact forces in the exact cones that resist it (``G x = -w``), by the fixture's
  least-clamping-force program with every contact a clamp and the largest normal force as the
  budget (:func:`graspplan.fixture.forces.least_clamping_force`, ``budget="max"``); the metric is
  the worst over the wrenches, null with the wrench named where none can be resisted;
- ``partial_closure`` (maximise): the fraction of task wrenches resisted with every normal force
  within ``force_limit`` (resisted at all when there is no limit);
- ``wrench_volume`` (maximise): ``sqrt(det(G G^T))`` of the scaled grasp map, the volume of the
  ellipsoid of wrenches of unit-norm contact forces divided by the unit 6-ball's (Li and Sastry's
  grasp-ellipsoid volume; 0 below rank 6);
- ``isotropy`` (maximise): ``sigma_min / sigma_max`` of the scaled grasp map (1: every wrench
  direction equally easy; 0: one cannot be produced).

Forces are in N and moments about the centre of mass, scaled by the torque scale as every other
wrench is (:func:`graspplan.fixture.forces.scaled_wrench`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contacts import ContactSet, grasp_map
from ..fixture.forces import least_clamping_force, scaled_wrench
from ..tolerances import DEFAULT, Tolerances
from ..vectors import cross
from .base import Evaluation, QualityFunction, Sense, register


@dataclass(frozen=True, eq=False)
class TaskWrenches:
    """A job's task wrenches, about the centre of mass.

    Attributes
    ----------
    names : tuple of str
    forces, moments : (m, 3) float
        Forces (N) and moments about the centre of mass (N x length).
    force_limit : float or None
        Largest normal force of a contact (N); None: no limit.
    """

    names: tuple
    forces: np.ndarray
    moments: np.ndarray
    force_limit: float | None = None

    @classmethod
    def from_spec(cls, spec, center) -> "TaskWrenches":
        """From a :class:`graspplan.spec.TaskSpec`; a force applied at ``point`` adds its moment
        ``(point - center) x force`` about the centre of mass."""
        center = np.asarray(center, dtype=float)
        forces, moments = [], []
        for wrench in spec.wrenches:
            force = np.asarray(wrench.force, dtype=float)
            point = center if wrench.point is None else np.asarray(wrench.point, dtype=float)
            forces.append(force)
            moments.append(np.asarray(wrench.moment, dtype=float) + cross(point - center, force))
        return cls(tuple(spec.names), np.array(forces), np.array(moments), spec.force_limit)

    def scaled(self, torque_scale: float) -> np.ndarray:
        """(m, 6) wrenches in grasp-map units."""
        return np.array([scaled_wrench(f, m, torque_scale) for f, m in zip(self.forces, self.moments)])


class TaskMetric(QualityFunction):
    """A metric of a grasp for a task: applies only when built with the job's task wrenches."""

    uses_task = True

    def __init__(self, task: TaskWrenches | None = None):
        self.task = task

    def applicable(self, models) -> str:
        if self.task is None:
            return f"{self.name} needs the job's task: section (task wrenches)"
        return super().applicable(models)


def least_largest_normal_forces(contacts: ContactSet, task: TaskWrenches, tolerances: Tolerances = DEFAULT) -> list:
    """Per task wrench, the :class:`~graspplan.fixture.forces.ClampingForce` of the least largest
    normal force, solved with the run's ``tolerances`` (strict: an inaccurate solve is an error);
    solved once per contact set, task and tolerances (kept in ``contacts.derived``), so
    ``wrench_resistance`` and ``partial_closure`` of one grasp share the solves."""
    key = ("task least largest normal forces", id(task), tolerances)
    kept = contacts.derived.get(key)
    if kept is None or kept[0] is not task:
        every = np.ones(contacts.count, dtype=bool)
        solved = [least_clamping_force(contacts, every, w, budget="max", tolerances=tolerances)
                  for w in task.scaled(contacts.torque_scale)]
        kept = contacts.derived[key] = (task, solved)
    return kept[1]


@register
class WrenchResistance(TaskMetric):
    name = "wrench_resistance"
    sense = Sense.MINIMISE

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        solved = least_largest_normal_forces(contacts, self.task, self.tolerances)
        for name, solution in zip(self.task.names, solved):
            if not solution.holds:
                return Evaluation(np.inf, feasible=False, reason=f"no contact forces in the cones resist task wrench {name}")
        values = [s.total for s in solved]
        return Evaluation(float(max(values)), details={"per_wrench": dict(zip(self.task.names, values))})


@register
class PartialClosure(TaskMetric):
    name = "partial_closure"
    sense = Sense.MAXIMISE

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        solved = least_largest_normal_forces(contacts, self.task, self.tolerances)
        limit = np.inf if self.task.force_limit is None else self.task.force_limit
        resisted = [s.holds and s.total <= limit for s in solved]
        return Evaluation(float(np.mean(resisted)), details={"resisted": dict(zip(self.task.names, resisted))})


@register
class WrenchVolume(TaskMetric):
    name = "wrench_volume"
    sense = Sense.MAXIMISE

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        singular = np.linalg.svd(grasp_map(contacts), compute_uv=False)
        return Evaluation(float(np.prod(singular[:6])) if len(singular) >= 6 else 0.0)


@register
class Isotropy(TaskMetric):
    name = "isotropy"
    sense = Sense.MAXIMISE

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        singular = np.linalg.svd(grasp_map(contacts), compute_uv=False)
        if len(singular) < 6 or singular[0] == 0.0:
            return Evaluation(0.0)
        return Evaluation(float(singular[5] / singular[0]))
