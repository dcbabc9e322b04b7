"""One Tolerances object reaches every decision: quality functions, analysis, certificates,
contact sets; the suite runs strict."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from epsilon_helpers import closed_grasp

from graspplan import analysis as analysis_module
from graspplan import quality
from graspplan.contacts import ContactSet, grasp_map
from graspplan.errors import SolverError
from graspplan.optimize import run_job
from graspplan.quality import margin as margin_module
from graspplan.solvers.clarabel_adapter import SolveStatus
from graspplan.spec import load_job
from graspplan.tolerances import DEFAULT, Tolerances


def test_the_suite_runs_strict_and_so_do_its_subprocesses():
    assert DEFAULT.strict
    code = "from graspplan.tolerances import DEFAULT; print(DEFAULT.strict)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "True"
    plain = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env={"PATH": "/usr/bin:/bin", "GRASPPLAN_STRICT": "0"}
    )
    assert plain.stdout.strip() == "False"


def test_strict_mode_refuses_an_inaccurate_margin_solve(monkeypatch):
    grasp = closed_grasp("pcwf", 3, seed=5)
    solve = margin_module.solve_conic

    def inaccurate(*args, **kwargs):
        solution = solve(*args, **kwargs)
        object.__setattr__(solution, "status", SolveStatus.OPTIMAL_INACCURATE)
        return solution

    monkeypatch.setattr(margin_module, "solve_conic", inaccurate)
    lenient = quality.get("fc_margin", tolerances=Tolerances(strict=False)).evaluate(grasp, gradient=False)
    assert np.isfinite(lenient.value) and lenient.value > 0
    with pytest.raises(SolverError):
        quality.get("fc_margin", tolerances=Tolerances(strict=True)).evaluate(grasp, gradient=False)


def test_the_run_tolerances_reach_every_metric_and_the_certificate(monkeypatch):
    seen = []
    get = quality.get

    def recording(name, compiled=None, tolerances=None, **options):
        function = get(name, compiled=compiled, tolerances=tolerances, **options)
        evaluate = function.evaluate

        def evaluate_and_record(*args, **kwargs):  # what counts is what a computed metric used
            seen.append((name, function.tolerances))
            return evaluate(*args, **kwargs)

        function.evaluate = evaluate_and_record
        return function

    certify = analysis_module.certify
    certified = []

    def recording_certify(contacts, margin=None, tolerances=DEFAULT, separating=None):
        certified.append(tolerances)
        return certify(contacts, margin, tolerances, separating)

    monkeypatch.setattr(analysis_module.quality_registry, "get", recording)
    monkeypatch.setattr(analysis_module, "certify", recording_certify)
    mine = Tolerances(strict=True, rank=2e-10)
    path = "configs/example5_symmetric.yaml"
    job = load_job(path)
    run = run_job(job, path, tolerances=mine)
    assert run.problem.quality.tolerances is mine
    assert {name for name, _ in seen} >= {"simplified_analytic_center", "epsilon_l1", "fc_margin"}
    assert all(t is mine for _, t in seen)
    assert certified and all(t is mine for t in certified)


def test_the_rank_tolerance_decides_d_optimality():
    grasp = closed_grasp("fpc", 7, seed=0)
    singular = np.linalg.svd(grasp_map(grasp), compute_uv=False)
    ratio = singular[-1] / singular[0]
    below = quality.get("d_optimality", tolerances=Tolerances(rank=ratio * 0.5)).evaluate(grasp, gradient=False)
    above = quality.get("d_optimality", tolerances=Tolerances(rank=ratio * 2.0)).evaluate(grasp, gradient=False)
    assert below.feasible and np.isfinite(below.value)
    assert not above.feasible and above.value == -np.inf


def test_the_unit_normal_tolerance_is_read_and_nan_never_passes():
    points = np.eye(3)
    normals = np.eye(3) * (1 + 1e-5)
    with pytest.raises(ValueError, match="unit"):
        ContactSet(points, normals, ("fpc",) * 3, 0.0, 0.0, 1.0)
    loose = ContactSet(points, normals, ("fpc",) * 3, 0.0, 0.0, 1.0, unit_normal=1e-4)
    assert loose.count == 3
    with pytest.raises(ValueError):
        ContactSet(points, np.full((3, 3), np.nan), ("fpc",) * 3, 0.0, 0.0, 1.0, unit_normal=1e-4)
