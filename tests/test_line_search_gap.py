"""How a flow of the epsilon family ends: the line search's gap test (graspplan.flow.GAP_TRIALS: a
rise of the trial losses that does not close as the step shrinks ends the search early, where
halving on would end it the same way), and the recheck of its end point."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import graspplan.flow as flow
from graspplan.flow import StopReason, _gap_stays_open, gradient_flow
from graspplan.problem import build_problem, initial_sample
from graspplan.spec import parse_job

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "rises, expected",
    [
        ([6.5e-7, 6.49e-7, 6.48e-7, 6.48e-7], True),  # a gap: the rise stays put as the step halves
        ([1e-3, 5e-4, 2.5e-4, 1.25e-4], False),  # a kink of a continuous loss: the rise halves with the step
        ([1e-3, 9.5e-4, 9e-4], False),  # too few trials
        ([6.5e-7, 6.5e-7, 6.5e-7, 6.5e-7], True),
        ([6.5e-7, 6.5e-7, 1.3e-6, 6.5e-7], False),  # outside the band (noise, not a gap)
        ([6.5e-7, 6.5e-7, float("nan"), 6.5e-7], False),  # NaN never counts as a gap
        ([6.5e-7, None, 6.5e-7, 6.5e-7], False),  # a failed trial neither
        ([1e-10, 1e-10, 1e-10, 1e-10], False),  # below the value tolerance: round-off
        ([-1e-6, -1e-6, -1e-6, -1e-6], False),
    ],
)
def test_the_gap_test(rises, expected):
    assert _gap_stays_open(rises, floor=1e-9) is expected


def _example2():
    file = ROOT / "configs" / "example2_max_normal_force.yaml"
    job = parse_job(yaml.safe_load(file.read_text()), str(file))
    problem = build_problem(job, str(file), file.parent)
    return problem, initial_sample(job, problem.surface)


def _counted_flow(monkeypatch, problem, start):
    calls = []
    original = flow._try_loss

    def counted(problem, sample):
        result = original(problem, sample)
        calls.append(result[0])
        return result

    monkeypatch.setattr(flow, "_try_loss", counted)
    result = gradient_flow(problem, start)
    monkeypatch.setattr(flow, "_try_loss", original)
    return result, calls


def test_example2_ends_at_the_same_grasp_in_fewer_evaluations(monkeypatch):
    """Example 2's flow ends at a kink of g2 where the last line search meets a gap: with the test
    it stops there after a few trials; halving down to rounding (the test off) ends at the very
    same contacts and value, many evaluations later."""
    problem, start = _example2()
    result, calls = _counted_flow(monkeypatch, problem, start)
    monkeypatch.setattr(flow, "GAP_TRIALS", 10**6)  # the former search: halve to rounding
    problem, start = _example2()
    former, former_calls = _counted_flow(monkeypatch, problem, start)
    assert result.reason is former.reason is StopReason.LINE_SEARCH
    assert result.iterations == former.iterations
    np.testing.assert_array_equal(result.sample.points, former.sample.points)
    assert result.evaluation.value == former.evaluation.value
    assert len(calls) + 10 < len(former_calls)
    # the trials the test skipped all stood above the final loss: none would have been accepted
    final = result.history["value"][-1]
    assert all(math.isfinite(c) and c > final for c in former_calls[len(calls):])


@pytest.mark.parametrize("name", ["epsilon_l1", "epsilon_l2"])
def test_a_recheck_runs_the_polytope_search_only_where_its_race_finds_nothing_lower(name, monkeypatch):
    """The recheck's wider race finds the worst direction below a too-good flow value on its own
    (then the polytope search, Qhull's cost, is not run: the continued flow's own recheck runs it);
    where the race confirms the value, the polytope search looks further."""
    import graspplan.quality.epsilon.functions as functions
    from epsilon_helpers import closed_grasp
    from graspplan.quality import get
    from graspplan.quality.base import Evaluation

    contacts = closed_grasp("pcwf", 3)
    quality = get(name)
    true = quality.evaluate(contacts, gradient=False).value
    calls = []
    original = functions.polytope_search
    monkeypatch.setattr(functions, "polytope_search", lambda support, worst: calls.append(1) or original(support, worst))
    assert quality.recheck(contacts, Evaluation(true * 1.05))  # the flow saw 5 % too much: the race finds it
    assert calls == []
    assert not quality.recheck(contacts, Evaluation(true))  # the value stands: the polytope search confirms it
    assert calls == [1]
