"""The shape of the house, solver side (issue 14): one module talks to Clarabel, through one status
map; modules stay small."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import clarabel
import numpy as np
import pytest

from graspplan.errors import SolverError
from graspplan.solvers import clarabel_adapter
from graspplan.solvers.clarabel_adapter import STATUS_MAP, ConicSolution, SolveStatus
from graspplan.solvers.conic_form import NONNEG, ZERO

ROOT = Path(__file__).resolve().parents[1]
#: the package's sources (``graspplan.cli`` lives in ``cli/``)
SOURCES = sorted((ROOT / "graspplan").rglob("*.py")) + sorted((ROOT / "cli").rglob("*.py"))
MAX_LINES = 600


def _imports(path: Path) -> set[str]:
    """Top-level names of every module ``path`` imports, at module level or inside functions."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def test_the_sources_are_found():
    assert len(SOURCES) > 50 and ROOT / "graspplan" / "solvers" / "clarabel_adapter.py" in SOURCES


def test_exactly_one_module_imports_clarabel():
    importers = [_name(path) for path in SOURCES if "clarabel" in _imports(path)]
    assert importers == ["graspplan/solvers/clarabel_adapter.py"]


def test_the_import_check_sees_function_level_imports(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    import clarabel\n\n\ndef g():\n    from clarabel import DefaultSolver\n")
    assert "clarabel" in _imports(probe)


def test_no_module_exceeds_600_lines():
    long = {_name(path): n for path in SOURCES if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert long == {}


def _clarabel_statuses() -> list[str]:
    members = [name for name in dir(clarabel.SolverStatus) if not name.startswith("_")]
    statuses = [str(getattr(clarabel.SolverStatus, name)) for name in members]
    assert "Solved" in statuses and "AlmostSolved" in statuses  # the enumeration was read
    return statuses


def test_the_status_map_covers_every_clarabel_status():
    statuses = _clarabel_statuses()
    assert sorted(set(statuses) - set(STATUS_MAP)) == []
    assert all(isinstance(STATUS_MAP[status], SolveStatus) for status in statuses)


@pytest.mark.parametrize(
    ("status", "ours"),
    [
        ("Solved", SolveStatus.OPTIMAL),
        ("AlmostSolved", SolveStatus.OPTIMAL_INACCURATE),
        ("MaxIterations", SolveStatus.USER_LIMIT),
        ("MaxTime", SolveStatus.USER_LIMIT),
        ("PrimalInfeasible", SolveStatus.INFEASIBLE),
        ("AlmostPrimalInfeasible", SolveStatus.INFEASIBLE_INACCURATE),
        ("DualInfeasible", SolveStatus.UNBOUNDED),
        ("AlmostDualInfeasible", SolveStatus.UNBOUNDED_INACCURATE),
        ("NumericalError", SolveStatus.SOLVER_ERROR),
        ("InsufficientProgress", SolveStatus.SOLVER_ERROR),
    ],
)
def test_the_status_map_follows_cvxpy(status, ours):
    assert clarabel_adapter.status_of(status) is ours
    assert clarabel_adapter.status_of(getattr(clarabel.SolverStatus, status)) is ours


def test_an_unknown_status_is_a_solver_error():
    assert clarabel_adapter.status_of("SomethingNew") is SolveStatus.SOLVER_ERROR


def _solution(status: str) -> ConicSolution:
    return ConicSolution(clarabel_adapter.status_of(status), status, np.zeros(1), np.zeros(1), 3)


def test_almost_solved_is_refused_in_strict_mode_only():
    almost = _solution("AlmostSolved")
    assert almost.accepted(strict=False) and not almost.accepted(strict=True)
    assert almost.require("probe") is almost
    with pytest.raises(SolverError, match="probe: Clarabel stopped with status AlmostSolved"):
        almost.require("probe", strict=True)
    solved = _solution("Solved")
    assert solved.accepted(strict=True) and solved.require("probe", strict=True) is solved


@pytest.mark.parametrize("status", [s for s in STATUS_MAP if STATUS_MAP[s] not in (SolveStatus.OPTIMAL, SolveStatus.OPTIMAL_INACCURATE)])
def test_every_other_status_is_a_solver_error_never_a_value(status):
    solution = _solution(status)
    assert not solution.accepted(strict=False) and not solution.accepted(strict=True)
    with pytest.raises(SolverError, match=f"Clarabel stopped with status {status}"):
        solution.require("probe")


class _Raw:
    """What clarabel's solve returns, as far as the adapter reads it."""

    def __init__(self, status, x=0.0):
        self.status, self.x, self.z, self.iterations = status, [x], [0.0], 7


def _retrying(monkeypatch, statuses):
    """A one-variable problem whose solves end with ``statuses`` in turn; the settings each saw."""
    problem = clarabel_adapter.ConicProblem(np.array([1.0]), np.array([[-1.0]]), np.array([-1.0]), [NONNEG], [1], tolerance=1e-10)
    seen, queue = [], list(statuses)

    def once():
        seen.append((problem.settings.iterative_refinement_reltol, problem.settings.equilibrate_enable))
        return _Raw(queue.pop(0), x=float(len(seen)))

    monkeypatch.setattr(problem, "_solve_once", once)
    return problem, seen


def test_an_almost_solved_solve_is_retried_and_the_settings_restored(monkeypatch):
    problem, seen = _retrying(monkeypatch, ["AlmostSolved", "AlmostSolved", "Solved"])
    default = (problem.settings.iterative_refinement_reltol, problem.settings.equilibrate_enable)
    solution = problem.solve()
    assert solution.status is SolveStatus.OPTIMAL and solution.x[0] == 3.0  # the third solve's
    assert seen == [default, (1e-14, True), (default[0], False)]  # each retry's own change only
    assert (problem.settings.iterative_refinement_reltol, problem.settings.equilibrate_enable) == default


def test_when_no_retry_solves_the_first_inaccurate_solve_is_returned(monkeypatch):
    problem, seen = _retrying(monkeypatch, ["AlmostSolved", "NumericalError", "AlmostSolved"])
    solution = problem.solve()
    assert solution.status is SolveStatus.OPTIMAL_INACCURATE and solution.x[0] == 1.0 and len(seen) == 3
    problem, seen = _retrying(monkeypatch, ["Solved"])
    assert problem.solve().x[0] == 1.0 and len(seen) == 1  # a solved problem is solved once
    problem, seen = _retrying(monkeypatch, ["MaxIterations"])
    assert problem.solve().status is SolveStatus.USER_LIMIT and len(seen) == 1  # only AlmostSolved is retried


def test_almost_infeasible_counts_as_infeasible_outside_strict_mode_only():
    almost = _solution("AlmostPrimalInfeasible")
    assert almost.infeasible(strict=False) and not almost.infeasible(strict=True)
    assert _solution("PrimalInfeasible").infeasible(strict=True)


def test_a_small_program_is_solved_and_an_infeasible_one_reported():
    # min x  s.t.  x >= 1, written A x + s = b, s >= 0 with A = -1, b = -1
    solved = clarabel_adapter.solve(np.array([1.0]), np.array([[-1.0]]), np.array([-1.0]), [NONNEG], [1])
    assert solved.status is SolveStatus.OPTIMAL and solved.x[0] == pytest.approx(1.0, abs=1e-7)
    # x = 1 and x = 2
    infeasible = clarabel_adapter.solve(np.zeros(1), np.array([[1.0], [1.0]]), np.array([1.0, 2.0]), [ZERO], [2])
    assert infeasible.infeasible() and not infeasible.accepted()
    with pytest.raises(SolverError):
        infeasible.require("probe")


def test_matrices_reach_clarabel_as_csc_whatever_their_format():
    import scipy.sparse as sparse

    dense = np.array([[1.0, 0.0, 2.0], [0.0, 3.0, 0.0]])
    for given in (dense, sparse.csr_matrix(dense), sparse.coo_matrix(dense), sparse.csc_matrix(dense)):
        matrix = clarabel_adapter.csc(given)
        assert matrix.format == "csc" and matrix.has_sorted_indices
        assert np.array_equal(matrix.toarray(), dense)
    # a CSR matrix given to the adapter is solved, not a panic in Clarabel's core
    A = sparse.csr_matrix(np.array([[-1.0]]))
    assert clarabel_adapter.solve(np.array([1.0]), A, np.array([-1.0]), [NONNEG], [1]).accepted(strict=True)


def test_the_adapters_matrices_give_clarabel_scipys_solution_bit_for_bit(rng):
    """The adapter hands Clarabel its own CSC objects (no scipy.sparse): the solution is the one
    scipy's csc_matrix gives, to the bit, on tangent-plane programs (SOC, zero and nonnegative
    cones) and on a program with a quadratic cost."""
    import clarabel
    import scipy.sparse as sparse
    from epsilon_helpers import closed_grasp

    from graspplan.quality.epsilon import worst_direction as wd
    from graspplan.quality.epsilon.support_function import SupportFunction

    for budget in ("l1", "l2"):
        data = wd.plane_data(SupportFunction(closed_grasp("pcwf", 4), budget))
        A = data.A.copy()
        A[0, :6] = rng.normal(size=6) / 3.0
        ours = clarabel_adapter.solve(data.q, A, data.b, data.kinds, data.sizes, tolerance=1e-10)
        n = len(data.q)
        theirs = clarabel.DefaultSolver(sparse.csc_matrix((n, n)), data.q, sparse.csc_matrix(A), data.b,
                                        clarabel_adapter.cones(data.kinds, data.sizes), clarabel_adapter.settings(1e-10)).solve()  # fmt: skip
        assert ours.accepted(strict=True)
        assert np.array_equal(ours.x, np.asarray(theirs.x)) and np.array_equal(ours.z, np.asarray(theirs.z))
    P = np.array([[2.0, 0.5], [0.5, 1.0]])
    ours = clarabel_adapter.solve(np.array([1.0, -1.0]), -np.eye(2), np.zeros(2), [NONNEG], [2], P=np.triu(P))
    theirs = clarabel.DefaultSolver(sparse.csc_matrix(np.triu(P)), np.array([1.0, -1.0]), sparse.csc_matrix(-np.eye(2)), np.zeros(2),
                                    clarabel_adapter.cones([NONNEG], [2]), clarabel_adapter.settings()).solve()  # fmt: skip
    assert np.array_equal(ours.x, np.asarray(theirs.x)) and ours.x[1] > 0


def test_a_solve_imports_no_scipy():
    """scipy's import (its array-API layer) is 0.2-0.5 s of a fresh process: a job that needs no
    other scipy (Example 3) does not pay it for Clarabel's matrices."""
    code = (
        "import sys, numpy as np\n"
        "from graspplan.solvers import clarabel_adapter\n"
        "from graspplan.solvers.conic_form import SOC\n"
        "solution = clarabel_adapter.solve(np.array([0.0, 1.0]), np.array([[0.0, -1.0], [-1.0, 0.0]]), np.array([0.0, 1.0]), [SOC], [2])\n"
        "assert solution.accepted(strict=True) and abs(solution.x[1]) < 1e-7 and abs(solution.x[0] + 1.0) < 1e-6, solution.x\n"
        "assert 'scipy' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_bad_cone_data_is_refused_before_the_solver():
    with pytest.raises(ValueError, match="cones have 2 rows, b has 1"):
        clarabel_adapter.ConicProblem(np.zeros(1), np.ones((1, 1)), np.ones(1), [NONNEG], [2])
    with pytest.raises(ValueError, match="unknown cone kind 7"):
        clarabel_adapter.cones([7], [1])
