"""What every reported grasp carries: metrics, the brackets asked for, the certificate."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan.analysis import BRACKETED, analyse
from graspplan.contacts import ContactSet
from graspplan.surfaces import Sphere


def _symmetric_grasp():
    sample = Sphere(100.0).at_coords([[0.0, 0.0], [0.0, 2 * np.pi / 3], [0.0, -2 * np.pi / 3]])
    return ContactSet.uniform(sample.points, sample.normals, "pcwf", 0.5, torque_scale=100.0)


@pytest.mark.parametrize("brackets", ["epsilon_l1", "all"])
def test_brackets_asked_for_contain_their_values(brackets):
    analysis = analyse(_symmetric_grasp(), brackets=brackets)
    expected = set(BRACKETED) if brackets == "epsilon_l1" else {
        "epsilon_l1", "epsilon_l2", "epsilon_linf", "max_transfer", "max_normal_force"}
    assert set(analysis.bounds) == expected
    for name, (lower, upper) in analysis.bounds.items():
        value = analysis.metrics[name]
        assert lower <= value * (1 + 1e-9) and value <= upper * (1 + 1e-9), name
    assert analysis.force_closure and analysis.certificate["kind"] == "force_closure"
    # g2 = 1 / epsilon_l1 and g1 = epsilon_l2^2, whichever brackets were asked for
    assert np.isclose(analysis.metrics["max_normal_force"], 1 / analysis.metrics["epsilon_l1"])
    assert np.isclose(analysis.metrics["max_transfer"], analysis.metrics["epsilon_l2"] ** 2)


def test_a_singular_inner_system_is_a_failure_not_a_value(monkeypatch):
    from graspplan.quality import analytic_center

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(analytic_center, "worst_wrench", singular)
    analysis = analyse(_symmetric_grasp())
    assert analysis.metrics["min_analytic_center"] is None
    assert "inner solve failed" in analysis.reasons["min_analytic_center"]
    assert analysis.metrics["fc_margin"] > 0  # the other metrics are unaffected


def test_a_grasp_proven_not_closed_has_zero_radius_whatever_the_search_rounded_to(monkeypatch):
    """Two PCWF contacts cannot resist the torque about their axis: the certificate proves it,
    so every epsilon is 0 and g2 is infinite, even where the worst-direction search ended at a
    rounding-level r (about 1e-17: g2 would be a finite 1e17, which verify rightly refuses)."""
    import json

    from graspplan.optimize import run_job
    from graspplan.quality.epsilon import functions
    from graspplan.result import to_json
    from graspplan.spec import parse_job
    from graspplan.verify import verify_result

    solve = functions.Epsilon._solve

    def rounded(self, contacts, certified, memory):
        r, support, worst, details = solve(self, contacts, certified, memory)
        return (1e-17 if r == 0 else r), support, worst, details  # what the search can end at

    monkeypatch.setattr(functions.Epsilon, "_solve", rounded)
    sample = Sphere(1.0).at_coords([[0.3, 0.2], [-0.3, 0.2 + np.pi]])
    contacts = ContactSet.uniform(sample.points, sample.normals, "pcwf", 0.5)
    analysis = analyse(contacts, brackets="all")
    assert analysis.force_closure is False and analysis.certificate["kind"] != "force_closure"
    for name in ("epsilon_l1", "epsilon_l2", "epsilon_linf", "max_transfer"):
        assert analysis.metrics[name] == 0.0 and analysis.bounds[name] == [0.0, 0.0], name
        assert "certificate" in analysis.reasons[name]
    assert analysis.metrics["max_normal_force"] is None and analysis.bounds["max_normal_force"] == [None, None]
    job = {
        "name": "two",
        "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}},
        "contacts": {"count": 2, "model": "pcwf", "mu": 0.5},
        "quality": "simplified_max_transfer",
        "search": {"starts": 2, "seed": 1, "max_iterations": 40},
    }
    document = json.loads(to_json(run_job(parse_job(job, "two.yaml"), "two.yaml").document))
    assert all(g["force_closure"] is False for g in document["grasps"])
    report = verify_result(document)
    assert report.ok, report


def test_a_g2_grasp_proven_not_closed_reports_an_infinite_value_not_the_flows_rounding(monkeypatch):
    """A max_normal_force job whose best grasp the certificate proves not force closure: its
    quality value is g2 = inf (null with the certificate's reason in the file), not the 1e16 the
    flow's rounding-level r gave (seen on a 200k-face ellipsoid mesh); the flow's number stays in
    search.flow_value, and verify accepts the grasp."""
    import json

    from graspplan.optimize import run_job
    from graspplan.quality.epsilon import functions
    from graspplan.result import to_json
    from graspplan.spec import parse_job
    from graspplan.verify import verify_result

    solve = functions.Epsilon._solve

    def rounded(self, contacts, certified, memory):
        r, support, worst, details = solve(self, contacts, certified, memory)
        return (1e-16 if r == 0 else r), support, worst, details

    monkeypatch.setattr(functions.Epsilon, "_solve", rounded)
    job = {
        "name": "two",
        "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}},
        "contacts": {"count": 2, "model": "pcwf", "mu": 0.5},  # two point contacts: never force closure
        "quality": "max_normal_force",
        "search": {"starts": 2, "seed": 1, "max_iterations": 10},
    }
    document = json.loads(to_json(run_job(parse_job(job, "two.yaml"), "two.yaml").document))
    for grasp in document["grasps"]:
        assert grasp["force_closure"] is False and grasp["metrics"]["max_normal_force"] is None
        assert grasp["quality"]["value"] is None and "certificate" in grasp["quality"]["reason"]
        assert grasp["search"]["flow_value"] > 1e15  # what the flow saw, kept apart
    assert verify_result(document).ok


def test_the_jobs_own_quality_is_bracketed_with_the_default_bounds():
    """``output.bounds: epsilon_l1`` (the default) brackets epsilon_l1 and g2, and the job's own
    quality with the metric that is the same computation (g1 and epsilon_l2): the value reported
    as the grasp's quality is certified, and g1 stays epsilon_l2 squared (verify checks it)."""
    from epsilon_helpers import closed_grasp

    contacts = closed_grasp("pcwf", 3, 0)
    names = ["epsilon_l1", "epsilon_l2", "max_transfer", "max_normal_force"]
    plain = analyse(contacts, names)
    assert set(plain.bounds) == {"epsilon_l1", "max_normal_force"}
    own = analyse(contacts, names, quality="max_transfer")
    assert set(own.bounds) == set(names)
    assert own.metrics["max_transfer"] == pytest.approx(own.metrics["epsilon_l2"] ** 2, rel=1e-12)
    lower, upper = own.bounds["max_transfer"]
    assert lower <= own.metrics["max_transfer"] == upper
    assert analyse(contacts, names, brackets="none", quality="max_transfer").bounds == {}
