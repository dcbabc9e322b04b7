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
