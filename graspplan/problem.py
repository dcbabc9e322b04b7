"""A problem binds a surface to a quality function and a contact template (pymanopt's Problem).

It is the only place where the job spec meets the surfaces and the quality functions: it builds
both from the spec, resolves the torque scale, and turns surface samples into contact sets.
"""

from __future__ import annotations

import copy

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import quality as quality_registry
from .contacts import ContactModel, ContactSet
from .errors import SolverError, SpecError, SurfaceError
from .quality.base import Evaluation, QualityFunction
from .spec import Job
from .spec.suggest import unknown_name
from .surfaces import Surface, SurfaceSample, riemannian_gradient
from .surfaces.build import build_surface
from .tolerances import DEFAULT, Tolerances


@dataclass(frozen=True)
class ContactTemplate:
    """Everything about the contacts but where they are."""

    models: tuple
    mu: np.ndarray
    torsion_mu: np.ndarray
    torque_scale: float
    groups: tuple  # contacts with equal group ids are identical fingers (may be permuted)

    @classmethod
    def from_job(cls, job: Job, surface: Surface) -> "ContactTemplate":
        spec = job.contacts
        k = spec.count
        scale = surface.size if job.torque_scale == "auto" else float(job.torque_scale)
        return cls(
            models=(ContactModel(spec.model),) * k,
            mu=np.full(k, spec.mu or 0.0),
            torsion_mu=np.full(k, spec.torsion_mu or 0.0),
            torque_scale=scale,
            groups=(0,) * k,
        )

    @property
    def count(self) -> int:
        return len(self.models)

    def contacts(self, points, normals, center=None) -> ContactSet:
        """A ContactSet with points taken about ``center`` (the centre of mass).

        Points and normals are trusted (they come from a surface: finite, unit normals)."""
        points = np.asarray(points, dtype=float)
        if center is not None:
            points = points - center
        return ContactSet.trusted(points, normals, self.models, self.mu, self.torsion_mu, self.torque_scale)


class Problem:
    """A quality function on contacts constrained to a surface.

    ``loss`` is the value to minimise: the quality itself, or its negative for functions to
    maximise. The Riemannian gradient of the loss is a (k, 3) array of tangent vectors.
    """

    #: the warm-start memory of the flow this problem is bound to (:meth:`remembering`), or None
    memory = None
    #: the job's task wrenches (:class:`graspplan.quality.task.TaskWrenches`), reported as task metrics
    task = None

    def __init__(self, surface: Surface, quality: QualityFunction, template: ContactTemplate):
        self.surface = surface
        self.quality = quality
        self.template = template

    def remembering(self, memory) -> "Problem":
        """The same problem bound to one flow's warm-start memory (:meth:`QualityFunction.memory`):
        every evaluation passes it to the quality function. A shallow copy; the problem itself
        stays without memory."""
        bound = copy.copy(self)
        bound.memory = memory
        return bound

    @property
    def compiled(self) -> bool:
        """Whether the job runs the compiled kernels, its search and its reported metrics alike: a
        quality function that has them and was not asked for the reference path
        (:func:`graspplan.quality.compiling.uses_kernels`)."""
        return bool(self.quality.kernels and getattr(self.quality, "compiled", True))

    def contacts(self, sample: SurfaceSample) -> ContactSet:
        return self.template.contacts(sample.points, sample.normals, self.surface.center_of_mass)

    def load_kernels(self, sample: SurfaceSample) -> None:
        """Load the compiled kernels into this process, where the job runs them
        (:attr:`compiled`), by one evaluation at ``sample`` whose result is dropped.

        :func:`graspplan.multistart.run_starts` calls it before it forks its worker processes: a
        forked process inherits the loaded kernels, so numba's first use (0.5-1 s of CPU, see
        docs/speed.md) is paid once in the parent instead of once in every worker of every pool.
        The evaluation has no memory and the quality function keeps no state (docs/architecture.md,
        "State and tolerances"), so nothing of it reaches a result; where it fails (a start the
        function cannot evaluate), the worker that runs the start reports why."""
        if not self.compiled:
            return
        try:
            self.quality.evaluate(self.contacts(sample), gradient=True)
        except (SolverError, SurfaceError):
            return

    def evaluate(self, sample: SurfaceSample, gradient: bool = True) -> Evaluation:
        if self.memory is None:
            return self.quality.evaluate(self.contacts(sample), gradient=gradient)
        return self.quality.evaluate(self.contacts(sample), gradient=gradient, memory=self.memory)

    def loss(self, sample: SurfaceSample, gradient: bool = True):
        """``(loss, tangent gradient or None, evaluation)``."""
        evaluation = self.evaluate(sample, gradient)
        sign = self.quality.loss_sign()
        if not gradient or evaluation.grad_points is None:
            return sign * evaluation.value, None, evaluation
        tangent = riemannian_gradient(sample, sign * evaluation.grad_points, sign * evaluation.grad_normals)
        return sign * evaluation.value, tangent, evaluation


def check_job(job: Job, surface: Surface, file: str = "<job>") -> None:
    """Cross-field checks the section models cannot make alone (quality name, initial)."""
    available = quality_registry.names()
    if job.quality not in available:
        raise SpecError(file, "quality", unknown_name("quality function", job.quality, available))
    quality = quality_registry.get(job.quality)
    if getattr(quality, "uses_task", False):
        raise SpecError(file, "quality", f"{job.quality} is a task metric: reported for jobs with a task: section, "
                                         "not optimised (docs/quality.md)")
    template = ContactTemplate.from_job(job, surface)
    reason = quality.applicable(template.models)
    if reason:
        raise SpecError(file, "quality", reason)
    if job.search.initial is not None:
        check_initial(job.search.initial, job.contacts.count, surface, file)


def check_initial(initial, count: int, surface: Surface, file: str = "<job>") -> None:
    """``search.initial`` must have one entry per contact (``count``), each ``[u, v]`` surface
    coordinates (where the surface has them) or an ``[x, y, z]`` point."""
    if len(initial) != count:
        raise SpecError(file, "search.initial", f"needs one entry per contact ({count}), got {len(initial)}")
    for i, entry in enumerate(initial):
        wanted = (2,) if surface.has_coords else (3,)
        if len(entry) not in wanted + (3,):
            what = "[u, v] surface coordinates or an [x, y, z] point" if surface.has_coords else "an [x, y, z] point"
            raise SpecError(file, f"search.initial[{i}]", f"must be {what}, got {len(entry)} numbers")


def initial_sample(job: Job, surface: Surface) -> SurfaceSample | None:
    """The job's ``initial`` start on the surface (coordinates, or points projected onto it)."""
    initial = job.search.initial
    if initial is None:
        return None
    entries = [list(e) for e in initial]
    if all(len(e) == 2 for e in entries):
        return surface.at_coords(np.array(entries))
    points = []
    for entry in entries:
        if len(entry) == 3:
            points.append(entry)
        else:
            points.append(surface.at_coords(np.array([entry])).points[0])
    return surface.project(np.array(points))


def build_problem(job: Job, file: str = "<job>", base_dir: Path | None = None, tolerances: Tolerances = DEFAULT) -> Problem:
    """Surface, quality function (with the run's ``tolerances``) and contacts of a validated job."""
    surface = build_surface(job, file, base_dir)
    check_job(job, surface, file)
    template = ContactTemplate.from_job(job, surface)
    return with_task(Problem(surface, quality_registry.get(job.quality, tolerances=tolerances), template), job)


def with_task(problem: Problem, job: Job) -> Problem:
    """``problem`` carrying the job's task wrenches (about its surface's centre of mass), if any."""
    if job.task is not None:
        from .quality.task import TaskWrenches

        problem.task = TaskWrenches.from_spec(job.task, problem.surface.center_of_mass)
    return problem
