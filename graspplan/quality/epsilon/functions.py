"""Epsilon qualities with exact cones, the paper's g1 and g2, and the smallest singular value.

``r_U = min_{|d| = 1} h_U(d)`` is the radius of the largest ball about the origin inside
``K_U = G(FC ∩ U)`` (torques divided by the torque scale, about the centre of mass); see
:mod:`graspplan.quality.epsilon.support_function` for the closed-form support functions and
:mod:`graspplan.quality.epsilon.worst_direction` for the minimisation over directions.

* ``epsilon_l1``, ``epsilon_l2``, ``epsilon_linf``: r for the three budgets (maximise).
* ``max_transfer`` (g1, Problem 1): ``r_L2^2`` (maximise). The ratio in (15) is homogeneous of
  degree 0 in w, so the paper's position-dependent normalisation of w does not change the value.
* ``max_normal_force`` (g2, Problem 2): ``1 / r_L1``, the worst-case least total normal force
  needed to resist a unit wrench (minimise); ``+inf`` outside force closure.
* ``min_singular_value``: the smallest (6th) singular value of G (maximise).

Gradients (Danskin, MATH.md section 5): at the worst direction d* with maximising force x*,
``r = d*^T G x*`` and ``dr = d*^T dG x*`` plus the rotation of the cones with their normals: for a
contact with friction, turning nu by ``omega x nu`` turns the cone and the budget with it, so
``dr = -omega . (c_f x x_f)`` with ``c = G^T d*``, i.e. a normal gradient ``(x_f x c_f) x nu``
(tangential; the normal part is irrelevant as normals stay unit).
"""

from __future__ import annotations

import numpy as np

from ...contact_models import groups
from ...contacts import ContactSet, grasp_map, grasp_map_adjoint
from ..base import Evaluation, QualityFunction, Sense, register
from .bracket import bracket, polytope_search
from .support_function import Budget, SupportFunction
from .worst_direction import worst_direction

WARM_RADIUS = 0.05  # warm start from the last d* when no contact moved more than 5 % of the size
RECHECK = 12  # seeds raced by the search that checks a flow's end (and apex seeds)
MEMORY = 3  # worst directions remembered along a flow, each raced at every evaluation
RECHECK_FINALISTS = 4
NOT_CLOSED = "not force closure: a wrench direction the grasp cannot resist exists"
METHOD = "closed-form support function; screened seeds and tangent-plane SOCP iteration (compiled: interior point and L1 Newton polish, L2 semismooth Newton and Newton on the sphere for FPC/PCWF; Clarabel for SFCE L2)"
BOUNDS_METHOD = "lower: inradius of the convex hull of points of K (inscribed polygons focused at the worst force for l1 PCWF/FPC, else support points placed near the worst direction; Qhull); upper: h(d*)"
#: the same for a bracket of the sphere cover (``Bracket.method`` ``"cover"``)
COVER_BOUNDS_METHOD = (
    "lower: a level proved on the whole sphere by branch and bound over the cube's faces, each box by a linear program's "
    "weights on points of K (inscribed polygons focused at the worst force, and exact support points); upper: h(d*)"
)


class WarmStart:
    """The worst directions one flow has found: the warm start of its next evaluations.

    A flow owns one (:meth:`Epsilon.memory`; :func:`graspplan.flow.gradient_flow` creates it and
    keeps it in its result, so a recheck and the continued flow share it) and passes it to
    :meth:`Epsilon.evaluate` and :meth:`Epsilon.recheck`. An evaluation without one (metrics,
    ``evaluate``, ``verify``) starts cold, so its value depends on the contacts alone.
    """

    def __init__(self):
        self.points = None  # the contacts of the last call
        self.directions = None  # the remembered worst directions, newest first

    def starts(self, contacts: ContactSet):
        """The remembered worst directions when the contacts moved little since the last call (a
        flow's next iterate or line-search trial), else None."""
        if self.points is None or self.points.shape != contacts.points.shape:
            return None
        size = max(float(np.abs(contacts.points).max()), 1e-300)
        if float(np.abs(self.points - contacts.points).max()) > WARM_RADIUS * size:
            return None
        return self.directions

    def remember(self, contacts: ContactSet, direction: np.ndarray, starts) -> None:
        """Keep ``direction`` and up to ``MEMORY - 1`` older, mutually distinct ones: along a
        flow every basin once found stays watched (near a max-min optimum several are nearly
        tied, and a flow that loses one of them overshoots into it)."""
        kept = [direction]
        for other in starts if starts is not None else ():
            if len(kept) >= MEMORY:
                break
            if all(other @ known < np.cos(0.05) for known in kept):
                kept.append(other)
        self.points, self.directions = np.array(contacts.points), np.array(kept)


def epsilon_gradient(contacts: ContactSet, support: SupportFunction, direction, force):
    """Danskin gradient ``(dr/dp, dr/dn)`` of ``r = d^T G x`` at the worst direction and force."""
    grad_p, grad_n = grasp_map_adjoint(contacts, np.outer(direction, force))
    c = direction @ support.G
    nu = -contacts.normals
    for behaviour, members, columns in groups(contacts.models):
        grad_n[members] += behaviour.cone_rotations(c[columns], force[columns], nu[members])  # (c x x) x nu; n = -nu
    return grad_p, grad_n


class Epsilon(QualityFunction):
    """``r_U`` with exact cones; options: ``bounds`` (compute the certified bracket on every call)."""

    budget: Budget = Budget.L1
    sense = Sense.MAXIMISE
    needs_force_closure = True

    #: takes ``compiled`` (the kernels or the reference path, :mod:`graspplan.quality.compiling`)
    kernels = True

    def __init__(self, bounds: bool = False, tolerance: float = 1e-6, warm_start: bool = True, compiled: bool = True):
        self.bounds = bounds
        self.compiled = compiled
        self.tolerance = tolerance
        self.warm_start = warm_start

    def memory(self) -> WarmStart | None:
        """A flow's warm-start memory (None when ``warm_start`` is off)."""
        return WarmStart() if self.warm_start else None

    def recheck(self, contacts: ContactSet, evaluation, memory: WarmStart | None = None) -> bool:
        """A more thorough solve (a wider race, then, where the race alone finds nothing lower, the
        bracket's search from the inner polytope's nearest facets,
        :func:`~graspplan.quality.epsilon.bracket.polytope_search`): True when it finds a worst
        direction lower than the flow's ``evaluation`` saw by more than ``tolerances.recheck``
        relative; that direction goes into the flow's ``memory``, the warm start of the continued
        flow (whose own recheck runs the polytope search again where its race finds nothing)."""
        seen = evaluation.details.get(f"epsilon_{self.budget.value}", evaluation.value) if evaluation.details else evaluation.value
        if not (np.isfinite(seen) and seen > 0):
            return False
        support = SupportFunction(contacts, self.budget, self.compiled)
        starts = None if memory is None else memory.starts(contacts)
        thorough = worst_direction(support, starts=starts, refinements=RECHECK, finalists=RECHECK_FINALISTS, apex_racers=RECHECK)
        lower = seen * (1.0 - self.tolerances.recheck)
        worst = thorough if thorough.value < lower else polytope_search(support, thorough)
        if not worst.value < lower:
            return False
        if memory is not None:
            memory.remember(contacts, worst.direction, starts)
        return True

    def solve(self, contacts: ContactSet, bounds: bool | None = None, memory: WarmStart | None = None):
        """``(r, support, worst, details)`` with details JSON-ready (bracket when asked for).

        A solve with its bracket is kept on the contact set (:meth:`ContactSet.derived`: the set
        is frozen, so what is derived from it stays true), so the functions of one budget
        (``epsilon_l1`` and ``max_normal_force``, ``epsilon_l2`` and ``max_transfer``) compute it
        once per reported grasp. Only a cold solve (no ``memory``) is kept: a warm one depends on
        the flow's history, and a flow never evaluates one contact set twice."""
        certified = self.bounds if bounds is None else bounds
        if not certified or memory is not None:
            return self._solve(contacts, certified, memory)
        # the two paths agree to about 1e-11, not to the bit: never hand one's solve to the other
        key = ("certified epsilon", self.budget, self.compiled)
        kept = contacts.derived.get(key)
        if kept is None:
            kept = contacts.derived[key] = self._solve(contacts, True, None)
        r, support, worst, details = kept
        return r, support, worst, dict(details)

    def _solve(self, contacts: ContactSet, certified: bool, memory: WarmStart | None):
        support = SupportFunction(contacts, self.budget, self.compiled)
        starts = None if memory is None else memory.starts(contacts)
        worst = worst_direction(support, starts=starts)
        if worst.value > 0 and memory is not None:
            memory.remember(contacts, worst.direction, starts)
        details = {"budget": self.budget.value, "method": METHOD, "steps": worst.steps}
        if certified:
            interval = bracket(support, worst, self.tolerance)
            worst = interval.worst
            details["bounds"] = [interval.lower, interval.upper]
            details["bounds_method"] = COVER_BOUNDS_METHOD if interval.method == "cover" else BOUNDS_METHOD
            details["bounds_points"] = interval.points
        details["direction"] = [float(v) for v in worst.direction]
        details["stationarity"] = worst.stationarity
        return worst.value, support, worst, details

    def radius(self, contacts: ContactSet, gradient: bool, bounds: bool | None, memory: WarmStart | None = None):
        r, support, worst, details = self.solve(contacts, bounds, memory)
        if r <= 0:
            return r, None, None, details
        if not gradient:
            return r, None, None, details
        grad_p, grad_n = epsilon_gradient(contacts, support, worst.direction, worst.force)
        return r, grad_p, grad_n, details

    #: the value outside force closure
    outside = 0.0
    #: g1, g2: the value is a function of r (:meth:`of_radius`); details also keep r and its bracket
    transformed = False

    def of_radius(self, r: float):
        """The function's value at radius r > 0 and its derivative in r."""
        return r, 1.0

    def bracket_of(self, lower: float, upper: float) -> list:
        """The value's bracket from r's."""
        return [lower, upper]

    def evaluate(
        self, contacts: ContactSet, gradient: bool = True, bounds: bool | None = None, memory: WarmStart | None = None
    ) -> Evaluation:
        r, grad_p, grad_n, details = self.radius(contacts, gradient, bounds, memory)
        if self.transformed:
            details[f"epsilon_{self.budget.value}"] = r
            if "bounds" in details:
                details["epsilon_bounds"] = details["bounds"]
                details["bounds"] = self.bracket_of(*details["bounds"])
        if r <= 0:
            return Evaluation(self.outside, feasible=False, reason=NOT_CLOSED, details=details)
        value, slope = self.of_radius(r)
        if grad_p is None:
            return Evaluation(value, details=details)
        return Evaluation(value, slope * grad_p, slope * grad_n, details=details)


@register
class EpsilonL1(Epsilon):
    """Ferrari-Canny epsilon, sum of normal forces <= 1, exact cones."""

    name = "epsilon_l1"
    budget = Budget.L1


@register
class EpsilonL2(Epsilon):
    """Epsilon with the Euclidean unit ball of finger forces, exact cones."""

    name = "epsilon_l2"
    budget = Budget.L2


@register
class EpsilonLinf(Epsilon):
    """Ferrari-Canny Q_inf: each normal force <= 1, exact cones."""

    name = "epsilon_linf"
    budget = Budget.LINF


@register
class MaxTransfer(Epsilon):
    """g1 (Problem 1): ``epsilon_l2 ** 2`` (maximise); its bracket is the squared r bracket."""

    name = "max_transfer"
    budget = Budget.L2
    transformed = True

    def of_radius(self, r: float):
        return r * r, 2.0 * r

    def bracket_of(self, lower: float, upper: float) -> list:
        return [lower**2, upper**2]


@register
class MaxNormalForce(Epsilon):
    """g2 (Problem 2): ``1 / epsilon_l1``, the worst-case least total normal force (minimise)."""

    name = "max_normal_force"
    sense = Sense.MINIMISE
    budget = Budget.L1
    transformed = True
    outside = float("inf")

    def of_radius(self, r: float):
        return 1.0 / r, -1.0 / (r * r)

    def bracket_of(self, lower: float, upper: float) -> list:
        return [1.0 / upper if upper > 0 else float("inf"), 1.0 / lower if lower > 0 else float("inf")]


@register
class MinSingularValue(QualityFunction):
    """The smallest singular value of the 6 x n grasp map G (torques / L), maximise.

    0 when G has fewer than 6 columns. Its gradient ``u^T dG v`` uses the singular vectors of the
    smallest singular value (a subgradient where it is repeated).
    """

    name = "min_singular_value"
    sense = Sense.MAXIMISE

    def evaluate(self, contacts: ContactSet, gradient: bool = True, bounds: bool = False) -> Evaluation:
        G = grasp_map(contacts)
        if G.shape[1] < 6:
            zero = np.zeros((contacts.count, 3))
            return Evaluation(0.0, zero, zero.copy(), details={"reason": "fewer than 6 force variables"})
        U, S, Vt = np.linalg.svd(G, full_matrices=False)
        value = float(S[5])
        if not gradient:
            return Evaluation(value)
        grad_p, grad_n = grasp_map_adjoint(contacts, np.outer(U[:, 5], Vt[5]))
        return Evaluation(value, grad_p, grad_n)
