"""The gradient flow and the multi-start driver: the paper's Examples 4 and 5 and their invariants."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan.flow import FlowSettings, StopReason, gradient_flow
from graspplan.multistart import distinct_ranked, run_starts, same_grasp, start_samples
from graspplan.optimize import run_job
from graspplan.result import to_json
from graspplan.problem import build_problem, initial_sample
from graspplan.quality.epsilon.functions import WarmStart
from graspplan.spec import parse_job
from conftest import sphere_job


def _problem(job):
    spec = parse_job(job, "test.yaml")
    problem = build_problem(spec, "test.yaml")
    return spec, problem


def test_example4_from_the_papers_start_ends_antipodal():
    spec, problem = _problem(sphere_job(2, "sfce", initial=[[0.0, 0.0], [0.0, 2.5]]))
    result = gradient_flow(problem, initial_sample(spec, problem.surface))
    n = result.sample.normals
    assert result.converged
    assert n[0] @ n[1] < -0.99999
    values = result.history["value"]
    assert np.all(np.diff(values) <= 0)  # monotone descent
    assert np.isclose(values[0], 2 * (1 + np.cos(2.5))) and values[-1] < 1e-12
    # the contacts stay on the great circle u = 0 they started on
    assert np.allclose(result.history["coords"][:, :, 0], 0.0, atol=1e-12)


def test_example5_from_the_papers_start_ends_symmetric():
    spec, problem = _problem(sphere_job(3, "pcwf", initial=[[0.0, 0.0], [0.0, 2.5], [0.0, 3.3]]))
    result = gradient_flow(problem, initial_sample(spec, problem.surface))
    p = result.sample.points
    perimeter = sum(np.linalg.norm(p[i] - p[(i + 1) % 3]) for i in range(3))
    assert abs(perimeter - 3 * np.sqrt(3) * 100.0) < 0.1
    assert np.all(np.diff(result.history["value"]) <= 0)


@pytest.mark.parametrize("quality", ["simplified_max_transfer", "triangle_area"])
def test_other_functions_also_find_the_symmetric_grasp(quality):
    spec, problem = _problem(sphere_job(3, "pcwf", quality, initial=[[0.0, 0.0], [0.0, 2.5], [0.0, 3.3]]))
    result = gradient_flow(problem, initial_sample(spec, problem.surface))
    p = result.sample.points
    perimeter = sum(np.linalg.norm(p[i] - p[(i + 1) % 3]) for i in range(3))
    assert abs(perimeter - 3 * np.sqrt(3) * 100.0) < 0.1


def test_distance_flow_on_the_ellipsoid_finds_the_long_axis():
    job = {
        "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}},
        "contacts": {"count": 2, "model": "pcwf", "mu": 0.5},
        "quality": "distance",
        "search": {"initial": [[0.3, 0.0], [-0.2, 2.5]]},
    }
    spec, problem = _problem(job)
    result = gradient_flow(problem, initial_sample(spec, problem.surface))
    assert np.isclose(result.evaluation.value, 0.5 * 6.0**2, rtol=1e-8)  # poles to poles


def test_flow_through_the_pole():
    """A contact started at the pole of the chart moves off it (no chart singularity)."""
    spec, problem = _problem(sphere_job(2, "sfce", initial=[[np.pi / 2, 0.0], [0.2, 1.0]]))
    result = gradient_flow(problem, initial_sample(spec, problem.surface))
    assert result.converged and result.sample.normals[0] @ result.sample.normals[1] < -0.99999


def test_max_iterations_is_reported():
    spec, problem = _problem(sphere_job(3, initial=[[0.0, 0.0], [0.0, 2.5], [0.0, 3.3]]))
    result = gradient_flow(problem, initial_sample(spec, problem.surface), FlowSettings(max_iterations=2))
    assert result.reason is StopReason.MAX_ITERATIONS and not result.converged and result.iterations == 2


def test_phase_one_target_stops_the_flow():
    spec, problem = _problem(sphere_job(3, initial=[[0.0, 0.0], [0.0, 2.5], [0.0, 3.3]]))
    start = initial_sample(spec, problem.surface)
    value0 = problem.evaluate(start).value
    result = gradient_flow(problem, start, target=0.5 * value0)
    assert result.reason is StopReason.TARGET and result.evaluation.value <= 0.5 * value0


def test_starts_are_reproducible_and_independent_of_the_initial_start():
    _, problem = _problem(sphere_job(3))
    a = start_samples(problem, 5, seed=3)
    b = start_samples(problem, 5, seed=3, initial=problem.surface.at_coords([[0, 0], [0, 1], [0, 2]]))
    for i in range(1, 5):
        assert np.array_equal(a[i].points, b[i].points)  # start i replays alone
    c = start_samples(problem, 5, seed=4)
    assert not np.array_equal(a[1].points, c[1].points)


def test_results_do_not_depend_on_the_number_of_workers():
    spec = parse_job(sphere_job(3, starts=6, seed=1), "test.yaml")
    one = run_job(spec, "test.yaml", workers=1).document
    two = run_job(spec, "test.yaml", workers=2).document
    one["stats"].pop("seconds"), two["stats"].pop("seconds")
    assert to_json(one) == to_json(two)


def test_distinct_grasps_up_to_a_permutation_of_fingers():
    a = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    assert same_grasp(a, a[[2, 0, 1]], (0, 0, 0), 1e-6)
    assert not same_grasp(a, a[[2, 0, 1]], (0, 1, 1), 1e-6)  # finger 0 is not like the others
    assert not same_grasp(a, a + [0.1, 0, 0], (0, 0, 0), 1e-3)


def test_ranked_distinct_results_from_many_starts():
    spec, problem = _problem(sphere_job(2, "sfce", starts=12, seed=0))
    samples = start_samples(problem, 12, 0)
    results = run_starts(problem, samples, FlowSettings(), record=False)
    chosen = distinct_ranked(problem, results, keep=5, tolerance=1e-3)
    assert len(chosen) == 5
    values = [r.flow.evaluation.value for r in chosen]
    assert values == sorted(values)
    for i in range(5):
        for j in range(i):
            assert not same_grasp(chosen[i].flow.sample.points, chosen[j].flow.sample.points, (0, 0), 0.1)


def _g2_job(**search):
    data = sphere_job(3, "pcwf", "max_normal_force", **{"starts": 3, "seed": 2, "max_iterations": 25, **search})
    data["contacts"]["mu"] = 1.0
    data["output"] = {"keep": 2}
    return parse_job(data, "g2.yaml")


def test_a_warm_started_quality_gives_the_same_grasps_on_one_or_two_workers():
    """max_normal_force warm-starts along a flow: each flow owns its memory (flow.memory), so the
    pool's scheduling cannot change a result."""
    spec = _g2_job()
    one = run_job(spec, "g2.yaml", workers=1)
    two = run_job(spec, "g2.yaml", workers=2)
    for document in (one.document, two.document):
        document["stats"].pop("seconds")
    assert len(one.document["grasps"]) == 2
    assert to_json(one.document) == to_json(two.document)


def test_the_starts_pool_is_forked_from_a_parent_with_the_kernels_loaded(monkeypatch):
    """run_starts loads the compiled kernels in the parent once, at the first start
    (Problem.load_kernels), before it forks the starts' pool; the finishing pool's subject is not
    a Problem and loads nothing. The grasps stay those of one process (the test above)."""
    from graspplan.problem import Problem

    calls = []
    original = Problem.load_kernels

    def spy(self, sample):
        calls.append((self.compiled, sample.points.copy()))
        original(self, sample)

    monkeypatch.setattr(Problem, "load_kernels", spy)
    spec = _g2_job()
    run_job(spec, "g2.yaml", workers=2)
    first = start_samples(build_problem(spec, "g2.yaml"), spec.search.starts, spec.search.seed)[0]
    assert len(calls) == 1 and calls[0][0] is True and np.array_equal(calls[0][1], first.points)


@pytest.mark.parametrize("compiled", [True, False])
def test_loading_the_kernels_is_one_evaluation_without_memory_only_where_they_run(compiled, monkeypatch):
    spec, problem = _problem(sphere_job(3, "pcwf", "max_normal_force", starts=2, seed=2))
    problem.quality.compiled = compiled
    seen = []
    original = type(problem.quality).evaluate

    def spy(quality, contacts, *args, **kwargs):
        seen.append((contacts.points.copy(), kwargs.get("memory")))
        return original(quality, contacts, *args, **kwargs)

    monkeypatch.setattr(type(problem.quality), "evaluate", spy)
    sample = start_samples(problem, 2, 2)[1]
    problem.load_kernels(sample)
    if compiled:
        assert len(seen) == 1 and seen[0][1] is None
        assert np.array_equal(seen[0][0], problem.contacts(sample).points)
    else:
        assert seen == []  # the reference path compiles nothing: nothing to load
    assert problem.memory is None and not any(isinstance(v, WarmStart) for v in vars(problem.quality).values())


def test_each_start_keeps_its_own_warm_starts_and_leaves_the_problem_alone():
    spec, problem = _problem(sphere_job(3, "pcwf", "max_normal_force", starts=2, seed=2, max_iterations=15))
    samples = start_samples(problem, 2, 2)
    results = run_starts(problem, samples, FlowSettings(max_iterations=15), record=False)
    assert problem.memory is None and not any(isinstance(v, WarmStart) for v in vars(problem.quality).values())
    memories = [result.flow.memory for result in results]
    assert all(isinstance(m, WarmStart) for m in memories) and memories[0] is not memories[1]
    for result in results:
        # the remembered points are the flow's last evaluated contacts, about the centre of mass
        assert np.max(np.abs(result.flow.memory.points - result.flow.sample.points)) < 0.05 * problem.surface.size
    alone = run_starts(problem, samples[1:], FlowSettings(max_iterations=15), record=False)[0]
    assert np.array_equal(alone.flow.sample.points, results[1].flow.sample.points)  # start 1 replays alone
