"""Phase one: the floored margin (value, gradient, agreement with fc_margin above the floor), the
zero-margin plateau it removes, and the gradient-sampling fallback at kinks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspplan import quality
from graspplan.contacts import ContactModel
from graspplan.flow import FlowSettings, StopReason, gradient_flow, sampled_descent, shortest_in_hull
from graspplan.multistart import (
    PHASE_ONE_FLOOR,
    PHASE_ONE_TARGET,
    flow_into_closure,
    needs_phase_one,
    phase_one,
    start_samples,
)
from graspplan.problem import ContactTemplate, Problem, build_problem, initial_sample
from graspplan.quality.base import Evaluation, QualityFunction, Sense
from graspplan.quality.margin import Floor, PhaseOneMargin, solve_margin
from graspplan.spec import load_job
from graspplan.surfaces import Sphere
from margin_helpers import contacts_with, directional_difference, ellipsoid_contacts, random_direction

ROOT = Path(__file__).resolve().parents[1]
fc_margin = quality.get("fc_margin")


def plain_phase_one(problem, sample, settings, record=False):
    """The rule before the floored margin: plain fc_margin, no gradient-sampling fallback."""
    needed, error = needs_phase_one(problem, sample)
    if not needed:
        return None, error
    plain = Problem(problem.surface, fc_margin, problem.template)
    return flow_into_closure(plain, sample, settings, record)


def _floored(floor):
    function = PhaseOneMargin(floor)
    return function, lambda c: function.evaluate(c, gradient=False).value


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("pcwf", 4), ("sfce", 3), ("sfce", 4), ("fpc", 7)])
@pytest.mark.parametrize("floor", [PHASE_ONE_FLOOR, Floor(0.1, 10.0)])
def test_floored_margin_gradient_matches_central_differences(rng, model, k, floor):
    # rel 1e-3: where the floor binds, the optimal internal force can be pinned only to about 1e-5
    # (a nearly flat direction of the SOCP), and the envelope gradient inherits that; a missing
    # or wrong term is off by far more
    function, value = _floored(floor)
    active = 0
    for _ in range(6):
        contacts = ellipsoid_contacts(rng, k, model)
        solution = solve_margin(contacts, floor=floor)
        active += bool(np.any(solution.floor_multiplier > 1e-6))
        evaluation = function.evaluate(contacts)
        dp, dn = random_direction(rng, contacts)
        numeric = directional_difference(value, contacts, dp, dn)
        analytic = float(np.sum(evaluation.grad_points * dp) + np.sum(evaluation.grad_normals * dn))
        assert analytic == pytest.approx(numeric, rel=1e-3, abs=1e-5 * max(1.0, abs(evaluation.value)))
    if floor.level == 0.1:
        assert active  # the floor rows (and their gradient term) were exercised


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("sfce", 3), ("pcwf", 5), ("fpc", 7)])
def test_floored_margin_is_fc_margin_above_the_floor_and_below_it_elsewhere(rng, model, k):
    for force_closure in (True, False):
        for _ in range(3):
            try:
                contacts = contacts_with(rng, k, model, force_closure)
            except AssertionError:
                continue
            plain = solve_margin(contacts).value
            floored = solve_margin(contacts, floor=PHASE_ONE_FLOOR)
            assert floored.value <= plain + 1e-9
            if plain >= PHASE_ONE_FLOOR.level + 1e-7:  # then it reaches the target exactly when fc_margin does
                assert floored.value == pytest.approx(plain, abs=1e-8)
                assert floored.shift == pytest.approx(plain, abs=1e-8)
            x = floored.force.reshape(-1, ContactModel(model).size) if model != "fpc" else floored.force[:, None]
            assert np.all(np.isfinite(x))


def _example2():
    config = ROOT / "configs" / "example2_max_normal_force.yaml"
    job = load_job(config)
    problem = build_problem(job, str(config), config.parent)
    samples = start_samples(problem, 64, job.search.seed, initial_sample(job, problem.surface))
    return problem, samples


def test_a_zero_margin_plateau_stalls_fc_margin_but_not_the_floored_margin():
    # start 23 of 64 of Example 2: the plain fc_margin flow ends where two fingers squeeze the
    # ellipsoid and the third is idle: fc_margin = 0 on an open set, zero gradient
    problem, samples = _example2()
    settings = FlowSettings(100, 1e-9)
    stalled, error = plain_phase_one(problem, samples[23], settings)
    assert stalled.reason is StopReason.LINE_SEARCH and error
    contacts = problem.contacts(stalled.sample)
    plain = solve_margin(contacts)
    forces = np.sum(plain.force.reshape(3, 3) * contacts.inward, axis=1)
    assert abs(plain.value) < 1e-8 and min(forces) < 1e-8  # the idle contact
    grad = fc_margin.evaluate(contacts)
    assert np.linalg.norm(grad.grad_points) + np.linalg.norm(grad.grad_normals) < 1e-6
    floored = PhaseOneMargin(PHASE_ONE_FLOOR).evaluate(contacts)
    assert floored.value < -1e-4  # the idle contact must push: the plateau has a slope
    assert np.linalg.norm(floored.grad_points) + np.linalg.norm(floored.grad_normals) > 1e-3
    # the default phase one from the same start reaches the target, and hands over in force closure
    flow, error = phase_one(problem, samples[23], FlowSettings(100, 1e-9), record=False)
    assert not error and flow.reason is StopReason.TARGET
    assert solve_margin(problem.contacts(flow.sample)).value >= PHASE_ONE_TARGET


def test_every_example2_start_reaches_force_closure():
    problem, samples = _example2()
    settings = FlowSettings(500, 1e-9)
    failures = [i for i, s in enumerate(samples) if phase_one(problem, s, settings, record=False)[1]]
    assert failures == []


def test_shortest_vector_in_a_hull():
    assert np.allclose(shortest_in_hull(np.array([[1.0, 1.0], [-1.0, 1.0]])), [0.0, 1.0])
    assert np.allclose(shortest_in_hull(np.array([[2.0, 0.0], [0.0, 2.0]])), [1.0, 1.0])
    assert np.allclose(shortest_in_hull(np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])), [0.0, 0.0], atol=1e-7)
    assert np.allclose(shortest_in_hull(np.array([[3.0, 4.0]])), [3.0, 4.0])
    rng = np.random.default_rng(0)
    vectors = rng.normal(size=(6, 4)) + 2.0
    best = shortest_in_hull(vectors)
    # optimality: no vertex of the hull has a smaller inner product with the answer than |answer|^2
    assert np.all(vectors @ best >= best @ best - 1e-7)


class _Crease(QualityFunction):
    """``m(p) = -|p_z| - 0.1 p_x`` for one contact (maximise): a kink along the equator."""

    name = "crease"
    sense = Sense.MAXIMISE

    def evaluate(self, contacts, gradient=True, bounds=False):
        p = contacts.points[0]
        value = -abs(p[2]) - 0.1 * p[0]
        slope = np.array([[-0.1, 0.0, -1.0 if p[2] >= 0 else 1.0]])
        return Evaluation(value, slope, np.zeros((1, 3)))


def test_gradient_sampling_moves_along_a_kink():
    template = ContactTemplate((ContactModel.PCWF,), np.array([0.5]), np.array([0.0]), 1.0, (0,))
    problem = Problem(Sphere(1.0), _Crease(), template)
    start = problem.surface.at_coords(np.array([[0.0, np.pi / 2]]))  # on the crease p_z = 0
    plain = gradient_flow(problem, start, FlowSettings(50, 1e-9), target=0.05, record=False)
    assert plain.reason is StopReason.LINE_SEARCH and plain.iterations == 0
    sampled = gradient_flow(problem, start, FlowSettings(50, 1e-9, sampling=True), target=0.05, record=False)
    assert sampled.reason is StopReason.TARGET and sampled.evaluation.value >= 0.05
    assert abs(sampled.sample.points[0, 2]) < 1e-3  # it moved along the crease
    loss, gradient, _ = problem.loss(start)
    trial, new_loss, _, _ = sampled_descent(problem, start, gradient, loss, FlowSettings())
    assert new_loss < loss


def test_sampling_returns_none_at_a_nonsmooth_maximum():
    class _Peak(_Crease):
        def evaluate(self, contacts, gradient=True, bounds=False):
            p = contacts.points[0]
            value = -abs(p[2]) - abs(p[0])
            slope = np.array([[-1.0 if p[0] >= 0 else 1.0, 0.0, -1.0 if p[2] >= 0 else 1.0]])
            return Evaluation(value, slope, np.zeros((1, 3)))

    template = ContactTemplate((ContactModel.PCWF,), np.array([0.5]), np.array([0.0]), 1.0, (0,))
    problem = Problem(Sphere(1.0), _Peak(), template)
    start = problem.surface.at_coords(np.array([[0.0, np.pi / 2]]))  # (0, 1, 0): the maximum
    flow = gradient_flow(problem, start, FlowSettings(20, 1e-9, sampling=True), target=0.5, record=False)
    assert flow.reason is StopReason.LINE_SEARCH


@pytest.mark.slow
def test_gear_starts_reach_force_closure_where_plain_fc_margin_stalled():
    # the remeshed gear (22,856 triangles): with plain fc_margin 6 of these 12 starts stopped in
    # phase one (zero plateau, or a contact on a triangle edge); bench_phase_one.py has all 32
    config = ROOT / "configs" / "mesh_gearwheel.yaml"
    job = load_job(config)
    problem = build_problem(job, str(config), config.parent)
    problem = Problem(problem.surface, quality.get("max_normal_force"), problem.template)
    samples = start_samples(problem, 12, job.search.seed, initial_sample(job, problem.surface))
    settings = FlowSettings(300, 1e-9)
    before = [i for i, s in enumerate(samples) if plain_phase_one(problem, s, settings)[1]]
    assert before == [1, 2, 4, 7, 8, 9]
    for i in before:
        flow, error = phase_one(problem, samples[i], settings, record=False)
        assert not error and flow.reason is StopReason.TARGET
        assert solve_margin(problem.contacts(flow.sample)).value >= PHASE_ONE_TARGET


def test_a_flow_is_continued_when_its_end_point_recheck_finds_a_lower_worst_direction():
    """Example 2's flow ends where its searches missed a worst direction: the recheck's thorough
    search (run for the chosen grasps) finds it, the flow goes on from there, and the value it
    then reports agrees with the certified (bracketed) value of the reported grasp."""
    from graspplan.flow import FlowSettings, gradient_flow
    from graspplan.multistart import continued, rechecked, run_start
    from graspplan.problem import build_problem, initial_sample
    from graspplan.spec import load_job

    config = ROOT / "configs" / "example2_max_normal_force.yaml"
    job = load_job(config)
    problem = build_problem(job, str(config))
    start = initial_sample(job, problem.surface)
    settings = FlowSettings(max_iterations=job.search.max_iterations)
    plain = gradient_flow(problem, start, settings)
    contacts = problem.contacts(plain.sample)
    certified = problem.quality.evaluate(contacts, gradient=False, bounds=True).value
    assert certified > plain.evaluation.value * (1 + 1e-3)  # the flow's value was optimistic
    assert problem.quality.recheck(contacts, plain.evaluation)
    first = run_start(problem, 0, start, settings)
    assert first.flow.iterations == plain.iterations  # run_start itself does not recheck
    result = rechecked(problem, first, settings)
    assert result.flow.iterations > plain.iterations
    assert len(result.flow.history["value"]) == result.flow.iterations + 1
    final = problem.quality.evaluate(problem.contacts(result.flow.sample), gradient=False, bounds=True).value
    assert final == pytest.approx(result.flow.evaluation.value, rel=1e-5)
    assert final < certified  # a better grasp than the one the plain flow reported
    joined = continued(plain, plain)
    assert joined.iterations == 2 * plain.iterations
    assert len(joined.history["value"]) == 2 * plain.iterations + 1
