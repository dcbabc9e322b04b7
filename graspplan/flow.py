"""The gradient flow of a quality function over the surface (paper Algorithms 1-2).

The contacts move in 3-D along the negative Riemannian gradient of the loss (the gradient in the
surface's own metric, see :func:`graspplan.surfaces.riemannian_gradient`) and are retracted onto
the surface after every step. Step sizes come from the Barzilai-Borwein rule and are cut back
until the Armijo condition holds, so the loss decreases monotonically: the flow is a descent
method whatever the step rule proposes. Inner solves that fail at a trial point reject that trial
point; a failure at the current point ends the flow with ``StopReason.FAILED``.

A flow with a target (phase one) and ``settings.sampling`` whose line search fails along the gradient is at a kink of its
objective (a non-unique inner optimum, or an edge of a triangle mesh, where the surface's tangent
plane and the normal field's derivative jump); one whose accepted step moves no contact by more
than ``SAMPLING_RADII[0]`` of the object's size is crawling along a ridge (a kink the gradient runs
across). In both cases it tries the gradient-sampling direction (Burke, Lewis and Overton 2005):
the negative of the shortest vector in the convex hull of the gradient and the gradients at
``4 k`` nearby points (each contact moved by ``+-radius`` along its two tangent axes, every
gradient projected onto the current tangent planes), with the same Armijo rule, for radii ``1e-3, 1e-5, 1e-7`` of the object's size (see :func:`sampled_descent`),
and takes it when the line search failed, or when it decreases the loss more than the short step.
At a kink the shortest vector is the steepest-descent direction of the nonsmooth function (it
runs along the crease), so the flow moves on. Where no sampled step is accepted, or after
``SHORT_STEPS`` consecutive short steps (sampled ones included), the point is taken as a
nonsmooth local optimum at the sampling's scale and the flow stops with ``line_search_failed``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .errors import SolverError, SurfaceError
from .problem import Problem
from .quality.base import Evaluation
from .surfaces import SurfaceSample
from .tolerances import DEFAULT, Tolerances
from .vectors import tangent_frames


class StopReason(str, enum.Enum):
    """Why a flow stopped (machine-readable; ``converged`` tells which count as convergence)."""

    GRADIENT = "gradient_tolerance"  # |grad| * size <= tolerance * max(1, |value|)
    VALUE = "value_tolerance"  # |value change| <= tolerance * max(1, |value|)
    TARGET = "target_reached"  # a phase-one flow reached its target
    MAX_ITERATIONS = "max_iterations"
    LINE_SEARCH = "line_search_failed"  # no step decreased the loss
    FAILED = "inner_solve_failed"  # the quality function could not be evaluated at the start

    @property
    def converged(self) -> bool:
        return self in (StopReason.GRADIENT, StopReason.VALUE, StopReason.TARGET)


@dataclass(frozen=True)
class FlowSettings:
    """How long and how precisely to flow.

    Attributes
    ----------
    max_iterations : int
    tolerance : float
        Relative tolerance of both stopping tests (gradient and value change).
    max_step : float
        Largest displacement of one contact in one step, as a fraction of the object's size.
    tolerances : Tolerances
    sampling : bool
        Whether a flow with a target uses the gradient-sampling direction after a failed line
        search or a short step (module docstring). The grasp planner's phase one switches it on
        (:func:`graspplan.multistart.phase_one`); other flows keep the plain rule.
    """

    max_iterations: int = 500
    tolerance: float = 1e-9
    max_step: float = 0.25
    tolerances: Tolerances = DEFAULT
    sampling: bool = False


@dataclass(frozen=True, eq=False)
class FlowResult:
    """End point of one flow.

    Attributes
    ----------
    sample : SurfaceSample
        Final contacts.
    evaluation : Evaluation
        Quality at the final contacts (its own sign, not the loss).
    iterations : int
        Accepted steps.
    reason : StopReason
    message : str
        For humans (the inner failure, for example).
    history : dict
        ``value`` (iterations + 1,), ``points`` (iterations + 1, k, 3) and, where the surface
        has them, ``coords`` (iterations + 1, k, 2): every accepted iterate, start included.
    memory : object or None
        The flow's warm-start memory (:meth:`QualityFunction.memory`), for its recheck and a
        continued flow.
    """

    sample: SurfaceSample
    evaluation: Evaluation | None
    iterations: int
    reason: StopReason
    message: str = ""
    history: dict = field(default_factory=dict)
    memory: object = None

    @property
    def converged(self) -> bool:
        return self.reason.converged


def _try_loss(problem: Problem, sample: SurfaceSample):
    try:
        loss, gradient, evaluation = problem.loss(sample)
    except (SolverError, SurfaceError) as error:
        return None, None, None, str(error)
    if not np.isfinite(loss) or gradient is None:
        return None, None, evaluation, evaluation.reason or "value is not finite"
    return loss, gradient, evaluation, ""


def gradient_flow(
    problem: Problem,
    start: SurfaceSample,
    settings: FlowSettings = FlowSettings(),
    target: float | None = None,
    record: bool = True,
    memory=None,
) -> FlowResult:
    """Follow the negative gradient of ``problem.loss`` from ``start``.

    Parameters
    ----------
    problem : Problem
    start : SurfaceSample
    settings : FlowSettings
    target : float, optional
        Stop as soon as the quality value (not the loss) reaches ``target`` in the direction
        of improvement (phase one: into force closure). Such a flow ignores the tolerance tests
        and ends only at the target, after ``max_iterations``, or when no step decreases the loss.
    record : bool
        Keep the history of accepted iterates.
    memory : object, optional
        The warm-start memory to go on with (a continued flow's); a new one
        (:meth:`QualityFunction.memory`) when not given. The flow owns it and returns it in its
        result.
    """
    size = problem.surface.size
    sign = problem.quality.loss_sign()
    if memory is None:
        memory = problem.quality.memory()
    if memory is not None:
        problem = problem.remembering(memory)
    history = _History(problem.surface, record, memory)
    loss, gradient, evaluation, message = _try_loss(problem, start)
    if loss is None:
        return history.finish(start, evaluation, 0, StopReason.FAILED, message)
    sample = start
    history.remember(sample, sign * loss)
    step = None
    short = 0  # consecutive short steps of a flow with a target (see SHORT_STEPS)
    for iteration in range(settings.max_iterations):
        if _reached_target(evaluation, target, sign):
            return history.finish(sample, evaluation, iteration, StopReason.TARGET)
        squares = (gradient * gradient).sum(axis=1)
        gnorm2 = float(squares.sum())
        largest = float(np.sqrt(squares).max())
        if _gradient_is_small(gnorm2, loss, size, settings.tolerance, target):
            return history.finish(sample, evaluation, iteration, StopReason.GRADIENT)
        step = _capped_step(step, largest, size, settings)
        accepted, step = _line_search(problem, sample, gradient, loss, gnorm2, largest, step, settings)
        if target is not None and settings.sampling:
            accepted, short = _with_sampling(problem, sample, gradient, loss, accepted, short, settings)
        if accepted is None:
            return history.finish(sample, evaluation, iteration, StopReason.LINE_SEARCH)
        trial, new_loss, new_gradient, new_evaluation = accepted
        step = _barzilai_borwein(sample, trial, gradient, new_gradient, step)
        change = loss - new_loss
        sample, loss, gradient, evaluation = trial, new_loss, new_gradient, new_evaluation
        history.remember(sample, sign * loss)
        if _value_has_settled(change, loss, settings.tolerance, target):
            return history.finish(sample, evaluation, iteration + 1, StopReason.VALUE)
    return history.finish(sample, evaluation, settings.max_iterations, StopReason.MAX_ITERATIONS)


class _History:
    """The accepted iterates of one flow (when recorded), and the flow's result."""

    def __init__(self, surface, record: bool, memory=None):
        self.surface, self.record, self.memory = surface, record, memory
        self.values, self.points = [], []

    def remember(self, sample: SurfaceSample, value: float) -> None:
        if self.record:
            self.values.append(value)
            self.points.append(sample.points)

    def finish(self, sample, evaluation, iterations: int, reason: StopReason, message: str = "") -> FlowResult:
        history = {}
        if self.record:
            history = {"value": np.array(self.values), "points": np.array(self.points)}
            if self.surface.has_coords:
                k = sample.count
                history["coords"] = self.surface.coords_of(history["points"].reshape(-1, 3)).reshape(-1, k, 2)
        return FlowResult(sample, evaluation, iterations, reason, message, history, self.memory)


def _reached_target(evaluation, target: float | None, sign: float) -> bool:
    """Whether a flow with a target has reached it (in the direction of improvement)."""
    return target is not None and sign * (evaluation.value - target) <= 0


def _gradient_is_small(gnorm2: float, loss: float, size: float, tolerance: float, target: float | None) -> bool:
    """The gradient test. A flow with a target (phase one) does not stop short of it on a small
    gradient: near a zero margin the gradient is small long before the target is reached."""
    floor = 0.0 if target is not None else tolerance * max(1.0, abs(loss))
    return np.sqrt(gnorm2) * size <= floor


def _value_has_settled(change: float, loss: float, tolerance: float, target: float | None) -> bool:
    """The value-change test (never for a flow with a target, as for the gradient test)."""
    return target is None and change <= tolerance * max(1.0, abs(loss))


def _capped_step(step: float | None, largest: float, size: float, settings: FlowSettings) -> float:
    """The trial step length: the previous one (first: a tenth of the size for the largest
    contact's gradient), capped so that no contact moves more than ``max_step`` of the size."""
    if step is None:
        step = 0.1 * size / largest
    return min(step, settings.max_step * size / largest)


def _line_search(problem, sample, gradient, loss: float, gnorm2: float, largest: float, step: float, settings):
    """Backtracking (Armijo) along ``-gradient`` from ``step``: ``(accepted, step)``, ``accepted``
    ``(trial, loss, gradient, evaluation)`` or None, ``step`` the last length tried. It gives up
    when the step reaches rounding, or when the trial losses stand above ``loss`` by a gap that
    does not close (:func:`_gap_stays_open`)."""
    size = problem.surface.size
    floor = settings.tolerance * max(1.0, abs(loss))
    rises = []
    for _ in range(60):
        trial = problem.surface.step(sample, -step * gradient)
        new_loss, new_gradient, new_evaluation, _ = _try_loss(problem, trial)
        if new_loss is not None and new_loss <= loss - settings.tolerances.armijo * step * gnorm2:
            return (trial, new_loss, new_gradient, new_evaluation), step
        rises.append(None if new_loss is None else new_loss - loss)
        if step * largest <= GAP_MOVE * size and _gap_stays_open(rises, floor):
            break
        step *= settings.tolerances.line_search_shrink
        if step * largest < 1e-15 * size:
            break
    return None, step


#: a line search gives up once the losses of ``GAP_TRIALS`` successive trials, each moving no
#: contact by more than ``GAP_MOVE`` of the object's size, all stand above the current loss by more
#: than the value tolerance, by rises within ``GAP_BAND`` of each other (one halving to the next).
#: The loss is continuous in the contacts, so along a short step its rise over the current loss
#: goes to 0 with the step (in proportion, or faster): a rise that stays put is a gap, and no
#: shorter step closes it. It is the usual end of a g2 flow at a kink: the current point's worst
#: direction is a local minimum only, and the trials' searches, warm-started from the flow's
#: memory, found a lower one (the current value is too good; the finishing recheck of a chosen
#: start, :func:`graspplan.multistart.rechecked`, evaluates it again and flows on). Before this
#: test such a search halved the step down to rounding, about 30 more evaluations each, for the
#: same end (benchmarks/bench_speed.py, docs/speed.md).
GAP_TRIALS = 4
GAP_MOVE = 1e-3
GAP_BAND = (0.9, 1.1)


def _gap_stays_open(rises: list, floor: float) -> bool:
    """Whether the last ``GAP_TRIALS`` rises of the trial losses over the current loss are all
    above ``floor`` and each within ``GAP_BAND`` of the one before."""
    last = rises[-GAP_TRIALS:]
    if len(last) < GAP_TRIALS or any(rise is None or not rise > floor for rise in last):
        return False
    low, high = GAP_BAND
    return all(low * before <= after <= high * before for before, after in zip(last, last[1:]))


def _with_sampling(problem, sample, gradient, loss: float, accepted, short: int, settings):
    """The gradient-sampling fallback of a flow with a target (module docstring): ``(accepted,
    short)`` after a failed line search or a short step, ``short`` the count of consecutive short
    steps (at ``SHORT_STEPS`` the flow is stationary at the sampling's scale: nothing is accepted)."""
    radius = SAMPLING_RADII[0] * problem.surface.size
    if accepted is None:
        accepted = sampled_descent(problem, sample, gradient, loss, settings)
    elif _longest_move(accepted[0], sample) < radius:
        # a short step: a ridge of the objective (a kink the gradient runs across)
        alternative = sampled_descent(problem, sample, gradient, loss, settings)
        if alternative is not None and alternative[1] < accepted[1]:
            accepted = alternative
    short = short + 1 if accepted is not None and _longest_move(accepted[0], sample) < radius else 0
    if short >= SHORT_STEPS:  # a nonsmooth local optimum
        accepted = None
    return accepted, short


def _barzilai_borwein(sample: SurfaceSample, trial: SurfaceSample, gradient, new_gradient, step: float) -> float:
    """The next iteration's step (Barzilai-Borwein, vector transport by re-projection); twice
    the last step where the curvature along the step is not positive."""
    s = trial.points - sample.points
    y = new_gradient - gradient
    sy = float((s * y).sum())
    return float((s * s).sum()) / sy if sy > 0 else 2.0 * step


#: radii (fractions of the object's size) of the gradient-sampling fallback, largest first
SAMPLING_RADII = (1e-3, 1e-5, 1e-7)
#: a flow with a target stops (``line_search_failed``) after this many consecutive steps that move
#: no contact by more than ``SAMPLING_RADII[0]`` of the size, the sampled direction included
SHORT_STEPS = 10


def _longest_move(trial: SurfaceSample, sample: SurfaceSample) -> float:
    return float(np.sqrt(((trial.points - sample.points) ** 2).sum(axis=1)).max())


def shortest_in_hull(vectors: np.ndarray) -> np.ndarray:
    """The point of smallest norm in the convex hull of the rows of ``vectors`` (m, d).

    ``min |V^T l|^2`` over the simplex, as a nonnegative least-squares problem with the row
    ``sum l = 1`` weighted heavily (exact up to ``1e-8`` relative here)."""
    from scipy.optimize import nnls  # local: keeps the CLI's start-up short

    scale = float(np.abs(vectors).max())
    if scale == 0.0:
        return np.zeros(vectors.shape[1])
    weight = 1e4
    system = np.vstack([vectors.T / scale, weight * np.ones((1, len(vectors)))])
    rhs = np.zeros(system.shape[0])
    rhs[-1] = weight
    combination = nnls(system, rhs)[0]
    combination /= combination.sum()
    return combination @ vectors


def sampled_descent(problem: Problem, sample: SurfaceSample, gradient: np.ndarray, loss: float, settings: FlowSettings):
    """A step along the gradient-sampling direction (module docstring), or None.

    Returns ``(trial, loss, gradient, evaluation)`` at the first accepted step: the Armijo
    condition ``loss(trial) <= loss - armijo * step * |g|^2`` along ``-g``, ``g`` the shortest
    vector in the hull of the sampled gradients, for the radii of ``SAMPLING_RADII`` in turn.
    """
    surface = problem.surface
    size = surface.size
    planes = sample.normals if sample.tangent_normals is None else sample.tangent_normals
    axes = tangent_frames(planes)
    k = sample.count
    for radius in SAMPLING_RADII:
        gradients = [gradient]
        for i in range(k):
            for axis in axes[i]:
                for sign in (1.0, -1.0):
                    displacement = np.zeros((k, 3))
                    displacement[i] = sign * radius * size * axis
                    _, nearby, _, _ = _try_loss(problem, surface.step(sample, displacement))
                    if nearby is not None:
                        gradients.append(nearby - np.sum(nearby * planes, axis=1, keepdims=True) * planes)
        direction = shortest_in_hull(np.array([g.ravel() for g in gradients])).reshape(k, 3)
        squared = float((direction * direction).sum())
        largest = float(np.sqrt((direction * direction).sum(axis=1)).max())
        if largest * size <= 1e-12 * max(1.0, abs(loss)):
            continue
        step = settings.max_step * size / largest
        while step * largest >= 1e-15 * size:
            trial = surface.step(sample, -step * direction)
            new_loss, new_gradient, new_evaluation, _ = _try_loss(problem, trial)
            if new_loss is not None and new_loss <= loss - settings.tolerances.armijo * step * squared:
                return trial, new_loss, new_gradient, new_evaluation
            step *= settings.tolerances.line_search_shrink
    return None
