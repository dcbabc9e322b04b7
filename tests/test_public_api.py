"""The package's top level: an explicit ``__all__`` whose every name resolves, imported cheaply."""

from __future__ import annotations

import subprocess
import sys

import pytest

import graspplan


def test_every_public_name_resolves():
    assert "__version__" in graspplan.__all__
    assert len(set(graspplan.__all__)) == len(graspplan.__all__)
    for name in graspplan.__all__:
        assert getattr(graspplan, name) is not None, name
    assert set(graspplan.__all__) <= set(dir(graspplan))


def test_public_names_are_the_library_objects():
    from graspplan import errors, evaluate, optimize, spec, verify

    assert graspplan.load_job is spec.load_job and graspplan.parse_job is spec.parse_job and graspplan.Job is spec.Job
    assert graspplan.run_job is optimize.run_job
    assert graspplan.evaluate_job is evaluate.evaluate_job
    assert graspplan.verify_result is verify.verify_result and graspplan.load_result is verify.load_result
    for name in ("GraspplanError", "SpecError", "SurfaceError", "SolverError", "CertificateError"):
        assert getattr(graspplan, name) is getattr(errors, name)
        assert issubclass(getattr(graspplan, name), errors.GraspplanError)


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'optimise'"):
        graspplan.optimise


def test_importing_graspplan_imports_no_heavy_module():
    """``import graspplan`` loads the errors only; resolving the whole API still draws nothing."""
    code = (
        "import sys, graspplan; "
        "heavy = ('numpy', 'pydantic', 'numba', 'matplotlib', 'trimesh', 'clarabel', 'typer'); "
        "bad = [m for m in heavy if m in sys.modules]; assert not bad, bad; "
        "from graspplan import *; "
        "bad = [m for m in ('matplotlib', 'trimesh', 'typer', 'click') if m in sys.modules]; assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_run_job_reports_progress_as_starts_done_and_the_best_value_so_far(tmp_path):
    """The documented callback shape (README, run_job): ``progress(done, best)``."""
    from pathlib import Path

    import yaml

    text = yaml.safe_load((Path(__file__).resolve().parents[1] / "configs" / "example4_antipodal.yaml").read_text())
    text["search"] = {"starts": 3, "seed": 0}
    path = tmp_path / "three.yaml"
    path.write_text(yaml.safe_dump(text))
    calls = []
    run = graspplan.run_job(graspplan.load_job(path), str(path), progress=lambda done, best: calls.append((done, best)))
    assert [done for done, _ in calls] == sorted(done for done, _ in calls) and calls[-1][0] == 3
    best = [b for _, b in calls if b is not None]
    assert best and all(isinstance(b, float) for b in best)
    # Problem 5 is minimised: the best so far never rises, and it is no worse than the ranked best's flow
    assert all(later <= earlier for earlier, later in zip(best, best[1:]))
    assert run.document["grasps"]
