"""The constrained surface: admissible starts, admissible steps, fixed contacts, spacing."""

from __future__ import annotations

import numpy as np
import pytest
from fixture_helpers import block_job

from graspplan.fixture.run import build_fixture
from graspplan.spec import parse_job


def _fixture(**section):
    return build_fixture(parse_job(block_job(clamps=True, **section)))


def test_starts_are_admissible_and_reproducible():
    surface = _fixture(spacing=15.0).problem.surface
    for seed in range(5):
        sample = surface.random(np.random.default_rng(seed), 9)
        assert np.all(surface.admissible(sample))
        again = surface.random(np.random.default_rng(seed), 9)
        assert np.array_equal(sample.points, again.points)


def test_random_steps_keep_every_contact_admissible():
    surface = _fixture(spacing=15.0, stay_out=[{"box": {"min": [-10, -10, 15], "max": [10, 10, 25]}}]).problem.surface
    rng = np.random.default_rng(4)
    sample = surface.random(rng, 9)
    moved = 0
    for _ in range(30):
        tangent = rng.normal(size=(9, 3)) * 8.0
        tangent -= np.sum(tangent * sample.normals, axis=1, keepdims=True) * sample.normals
        trial = surface.step(sample, tangent)
        assert np.all(surface.admissible(trial))
        moved += int(np.sum(np.linalg.norm(trial.points - sample.points, axis=1) > 1e-9))
        sample = trial
    assert moved > 100  # the rules do not simply freeze the contacts
    assert not np.any(np.all(np.abs(sample.points[:, :2]) <= 10.0, axis=1) & (sample.points[:, 2] > 15))


def test_fixed_contacts_never_move_and_carry_no_gradient():
    job = block_job(clamps=True)
    job["fixture"]["groups"][0]["fixed"] = [[0.0, 0.0, -20.0]]
    fixture = build_fixture(parse_job(job))
    problem, surface = fixture.problem, fixture.problem.surface
    sample = surface.random(np.random.default_rng(0), 9)
    assert np.allclose(sample.points[0], [0.0, 0.0, -20.0], atol=1e-6)
    _, tangent, _ = problem.loss(sample)
    assert np.all(tangent[0] == 0.0)
    trial = surface.step(sample, np.full((9, 3), 3.0))
    assert np.array_equal(trial.points[0], sample.points[0])
    # a fixed contact is its own group: it is never permuted with the free bottom locators
    assert len(set(problem.template.groups)) == 7


def test_the_gradient_points_along_box_faces_at_an_active_box_constraint():
    problem = _fixture().problem
    surface = problem.surface
    sample = surface.random(np.random.default_rng(1), 9)
    # put the first bottom locator on its box's corner, where D-optimality pushes it further out
    corner = surface.project(np.array([[30.0, 15.0, -20.0]]))
    points = sample.points.copy()
    points[0] = corner.points[0]
    moved = surface.project(points)
    _, tangent, _ = problem.loss(moved)
    descent = -tangent[0]
    assert descent[0] <= 1e-12 and descent[1] <= 1e-12


@pytest.mark.parametrize("spacing", [0.0, 20.0])
def test_spacing_holds_between_every_pair(spacing):
    surface = _fixture(spacing=spacing).problem.surface
    sample = surface.random(np.random.default_rng(9), 9)
    distance = np.linalg.norm(sample.points[:, None] - sample.points[None], axis=2)
    assert distance[~np.eye(9, dtype=bool)].min() >= spacing
