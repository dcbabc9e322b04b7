"""The one door to Clarabel: conic data in, a solution with graspplan's own status out.

Every conic program graspplan hands to Clarabel (the force-closure margin, the tangent-plane
steps of the worst direction, the fixture's clamping forces and frictionless margin) goes through
:class:`ConicProblem`, in the form of :mod:`graspplan.solvers.conic_form`:

    minimise  q . x + x^T P x / 2   subject to   A x + s = b,   s in K

with K listed by cone kinds (``ZERO``, ``NONNEG``, ``SOC``) and sizes. The adapter builds the
cones, the matrices (always CSC with sorted indices: Clarabel's Rust core panics, with a
``BaseException``, on a CSR matrix) and the settings, and maps Clarabel's status in one place,
:data:`STATUS_MAP`, to :class:`SolveStatus` (the statuses of cvxpy's Clarabel interface,
``cvxpy/reductions/solvers/conic_solvers/clarabel_conif.py``):

==========================================  ==========================
Clarabel                                    graspplan
==========================================  ==========================
Solved                                      ``OPTIMAL``
AlmostSolved                                ``OPTIMAL_INACCURATE``
PrimalInfeasible / AlmostPrimalInfeasible   ``INFEASIBLE`` / ``INFEASIBLE_INACCURATE``
DualInfeasible / AlmostDualInfeasible       ``UNBOUNDED`` / ``UNBOUNDED_INACCURATE``
MaxIterations, MaxTime, CallbackTerminated  ``USER_LIMIT``
NumericalError, InsufficientProgress,       ``SOLVER_ERROR``
Unsolved, any status not listed
==========================================  ==========================

An inaccurate status counts as its accurate one only outside strict mode
(:meth:`ConicSolution.accepted`). A solve that is not accepted is a :class:`SolverError`
(:meth:`ConicSolution.require`), never a value: callers that give infeasibility a meaning (a
fixture that cannot resist a wrench) test :meth:`ConicSolution.infeasible` first.

Only this module imports ``clarabel`` (tests/test_architecture_solvers.py checks it), and only
when it solves, so importing graspplan loads no solver.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..errors import SolverError
from .conic_form import NONNEG, SOC, ZERO


class SolveStatus(str, enum.Enum):
    """graspplan's own name for the outcome of a conic solve (the values go into result files)."""

    OPTIMAL = "solved"
    OPTIMAL_INACCURATE = "solved_inaccurate"
    INFEASIBLE = "infeasible"
    INFEASIBLE_INACCURATE = "infeasible_inaccurate"
    UNBOUNDED = "unbounded"
    UNBOUNDED_INACCURATE = "unbounded_inaccurate"
    USER_LIMIT = "user_limit"
    SOLVER_ERROR = "solver_error"


#: Clarabel's status (its ``str``) -> graspplan's; a status missing here is a SOLVER_ERROR
STATUS_MAP = {
    "Solved": SolveStatus.OPTIMAL,
    "AlmostSolved": SolveStatus.OPTIMAL_INACCURATE,
    "PrimalInfeasible": SolveStatus.INFEASIBLE,
    "AlmostPrimalInfeasible": SolveStatus.INFEASIBLE_INACCURATE,
    "DualInfeasible": SolveStatus.UNBOUNDED,
    "AlmostDualInfeasible": SolveStatus.UNBOUNDED_INACCURATE,
    "MaxIterations": SolveStatus.USER_LIMIT,
    "MaxTime": SolveStatus.USER_LIMIT,
    "CallbackTerminated": SolveStatus.USER_LIMIT,
    "NumericalError": SolveStatus.SOLVER_ERROR,
    "InsufficientProgress": SolveStatus.SOLVER_ERROR,
    "Unsolved": SolveStatus.SOLVER_ERROR,
}

#: each inaccurate status and the accurate one it stands for outside strict mode
_ACCURATE = {
    SolveStatus.OPTIMAL_INACCURATE: SolveStatus.OPTIMAL,
    SolveStatus.INFEASIBLE_INACCURATE: SolveStatus.INFEASIBLE,
    SolveStatus.UNBOUNDED_INACCURATE: SolveStatus.UNBOUNDED,
}


def status_of(clarabel_status) -> SolveStatus:
    """graspplan's status for one of Clarabel's (its ``SolverStatus`` or that status's ``str``)."""
    return STATUS_MAP.get(str(clarabel_status), SolveStatus.SOLVER_ERROR)


def effective_status(status: SolveStatus, strict: bool = False) -> SolveStatus:
    """The status a caller acts on: an inaccurate status counts as the accurate one outside
    strict mode, and as a ``SOLVER_ERROR`` in strict mode."""
    if status in _ACCURATE:
        return SolveStatus.SOLVER_ERROR if strict else _ACCURATE[status]
    return status


@dataclass(frozen=True, eq=False)
class ConicSolution:
    """One solve's outcome.

    Attributes
    ----------
    status : SolveStatus
        Clarabel's status mapped by :data:`STATUS_MAP`.
    clarabel_status : str
        Clarabel's own status, for messages.
    x : (n,) float
        Primal solution (meaningful when accepted).
    z : (m,) float
        Dual solution, the multipliers of ``A x + s = b`` (meaningful when accepted).
    iterations : int
    """

    status: SolveStatus
    clarabel_status: str
    x: np.ndarray
    z: np.ndarray
    iterations: int

    def accepted(self, strict: bool = False) -> bool:
        """True when x and z are an optimum: ``OPTIMAL``, or ``OPTIMAL_INACCURATE`` when not strict."""
        return effective_status(self.status, strict) is SolveStatus.OPTIMAL

    def infeasible(self, strict: bool = False) -> bool:
        """True when the program has no feasible point (``INFEASIBLE``, or its inaccurate form
        when not strict)."""
        return effective_status(self.status, strict) is SolveStatus.INFEASIBLE

    def require(self, what: str, strict: bool = False) -> ConicSolution:
        """This solution when accepted; else :class:`SolverError` naming ``what`` and the status."""
        if not self.accepted(strict):
            raise SolverError(f"{what}: Clarabel stopped with status {self.clarabel_status}")
        return self


@dataclass(frozen=True, eq=False)
class CscMatrix:
    """A matrix in compressed-sparse-column form, as Clarabel's Python binding reads one: it takes
    ``data``, ``indices``, ``indptr``, ``shape`` and ``has_canonical_format`` from the object it is
    given, scipy's or this one. The adapter builds its own so that a solve needs no scipy.sparse,
    whose import (scipy's array-API layer) is 0.2-0.5 s of a fresh process that otherwise uses no
    scipy (Example 3). Tested to give Clarabel's solution bit for bit as scipy's matrix does.

    ``data`` may be changed in place between solves (the same sparsity pattern)."""

    data: np.ndarray  # (nnz,) float
    indices: np.ndarray  # (nnz,) int64: row indices, ascending within each column
    indptr: np.ndarray  # (columns + 1,) int64
    shape: tuple
    format = "csc"
    has_sorted_indices = True
    has_canonical_format = True  # sorted indices and no duplicates

    @property
    def nnz(self) -> int:
        return len(self.data)

    def toarray(self) -> np.ndarray:
        out = np.zeros(self.shape)
        columns = np.repeat(np.arange(self.shape[1]), np.diff(self.indptr))
        out[self.indices, columns] = self.data
        return out


def _zeros(n: int) -> CscMatrix:
    return CscMatrix(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(n + 1, dtype=np.int64), (n, n))


def csc(matrix) -> CscMatrix:
    """``matrix`` (dense array or any scipy sparse matrix) in CSC form with sorted indices
    (:class:`CscMatrix`). Exact zeros of a dense matrix are left out. Clarabel takes CSC only: a
    CSR matrix makes its Rust core panic."""
    if type(matrix).__module__.startswith("scipy.sparse"):  # scipy is imported only when given its matrices
        import scipy.sparse as sparse

        matrix = sparse.csc_matrix(matrix)
        matrix.sum_duplicates()  # sorts the indices too
        return CscMatrix(np.asarray(matrix.data, dtype=float), np.asarray(matrix.indices, dtype=np.int64),
                         np.asarray(matrix.indptr, dtype=np.int64), tuple(int(v) for v in matrix.shape))  # fmt: skip
    dense = np.asarray(matrix, dtype=float)
    if dense.ndim != 2:
        raise ValueError(f"a conic program's matrix must be 2-D, got shape {dense.shape}")
    rows, cols = dense.shape
    columns, indices = np.nonzero(dense.T)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(columns, minlength=cols))]).astype(np.int64)
    return CscMatrix(dense.T[columns, indices], indices.astype(np.int64), indptr, (rows, cols))


def cones(kinds, sizes) -> list:
    """Clarabel's cone objects for cone kinds (``ZERO``, ``NONNEG``, ``SOC``) and sizes."""
    import clarabel

    makers = {ZERO: clarabel.ZeroConeT, NONNEG: clarabel.NonnegativeConeT, SOC: clarabel.SecondOrderConeT}
    if len(kinds) != len(sizes):
        raise ValueError(f"{len(kinds)} cone kinds but {len(sizes)} sizes")
    try:
        return [makers[int(kind)](int(size)) for kind, size in zip(kinds, sizes)]
    except KeyError as error:
        raise ValueError(f"unknown cone kind {error.args[0]} (ZERO, NONNEG or SOC)") from None


def settings(tolerance: float | None = None):
    """Clarabel's settings, silent; ``tolerance`` (when given) sets the absolute and relative gap
    and the feasibility tolerances (Clarabel's defaults are 1e-8)."""
    import clarabel

    chosen = clarabel.DefaultSettings()
    chosen.verbose = False
    if tolerance is not None:
        chosen.tol_gap_abs = chosen.tol_gap_rel = chosen.tol_feas = tolerance
    return chosen


class ConicProblem:
    """The Clarabel data of one conic program, built once and solved any number of times.

    Parameters
    ----------
    q : (n,) float
    A : (m, n) float, dense or scipy sparse
        Stored as CSC (:func:`csc`, a :class:`CscMatrix`); a caller may change entries of
        ``self.A.data`` in place between solves (the same sparsity pattern).
    b : (m,) float
    kinds, sizes : sequences of int
        The cones of K in row order (:mod:`graspplan.solvers.conic_form`).
    P : (n, n) float, dense or scipy sparse, or None
        Quadratic cost (None: a linear or conic program).
    tolerance : float or None
        Gap and feasibility tolerances (:func:`settings`).
    """

    def __init__(self, q, A, b, kinds, sizes, P=None, tolerance: float | None = None):
        self.q = np.asarray(q, dtype=float)
        self.A = csc(A)
        self.b = np.asarray(b, dtype=float)
        n = len(self.q)
        if self.A.shape != (len(self.b), n):
            raise ValueError(f"A must be ({len(self.b)}, {n}) for b and q, got {self.A.shape}")
        if sum(int(size) for size in sizes) != len(self.b):
            raise ValueError(f"the cones have {sum(int(size) for size in sizes)} rows, b has {len(self.b)}")
        self.P = _zeros(n) if P is None else csc(P)
        self.cones = cones(kinds, sizes)
        self.settings = settings(tolerance)

    def solve(self) -> ConicSolution:
        """Solve with the current data; the status is mapped, never judged here. A solve that
        ends ``AlmostSolved`` (Clarabel met only its reduced tolerances) is tried again with each
        of :data:`RETRIES` in turn, and the first that ends ``Solved`` is returned; where none
        does, the first solve is (``OPTIMAL_INACCURATE``)."""
        solution = self._solve_once()
        if str(solution.status) != "AlmostSolved":
            return self._solution(solution)
        for changes in RETRIES:
            kept = {name: getattr(self.settings, name) for name in changes}
            try:
                for name, value in changes.items():
                    setattr(self.settings, name, value)
                retried = self._solve_once()
            finally:
                for name, value in kept.items():
                    setattr(self.settings, name, value)
            if str(retried.status) == "Solved":
                return self._solution(retried)
        return self._solution(solution)

    def _solve_once(self):
        import clarabel

        try:
            return clarabel.DefaultSolver(self.P, self.q, self.A, self.b, self.cones, self.settings).solve()
        except BaseException as error:  # a Rust panic arrives as pyo3's PanicException (a BaseException)
            if type(error).__name__ != "PanicException":
                raise
            raise SolverError(f"Clarabel failed: {error}") from None

    @staticmethod
    def _solution(solution) -> ConicSolution:
        raw = str(solution.status)
        return ConicSolution(status_of(raw), raw, np.asarray(solution.x, dtype=float),
                             np.asarray(solution.z, dtype=float), int(solution.iterations))


#: Clarabel settings tried, in order, on a problem whose solve ended ``AlmostSolved``. On 24,000
#: random margin problems (3-6 FPC, PCWF and SFCE contacts on ellipsoids, each also rotated) 9
#: ended so at the default 1e-10 tolerance (among them an ordinary 4-contact grasp that only a
#: rotation made inaccurate); the first retry, a tighter iterative refinement of each Newton
#: step's linear solve, solved all 9. Set as a default instead, it left 4 others inaccurate, so it
#: is a retry; the second (no equilibration) solved the 9 too.
RETRIES = (
    {"iterative_refinement_reltol": 1e-14, "iterative_refinement_abstol": 1e-14},
    {"equilibrate_enable": False},
)


def solve(q, A, b, kinds, sizes, P=None, tolerance: float | None = None) -> ConicSolution:
    """Build and solve one conic program (:class:`ConicProblem`)."""
    return ConicProblem(q, A, b, kinds, sizes, P, tolerance).solve()
