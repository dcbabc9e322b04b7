"""The certified global search of ``epsilon_l1`` and ``max_normal_force`` (docs/global.md): the
slice supports' enclosures, the radius box bound against the exact solver and the closed form,
known answers, the result's ``global`` section and verify's re-check of the kept boxes."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspplan.cones import slice_support
from graspplan.contacts import ContactModel, grasp_map
from graspplan.flow import FlowSettings
from graspplan.global_check import check_global, check_pruned
from graspplan.global_search.domain import reduced_domain
from graspplan.global_search.intervals import cross3
from graspplan.global_search.radius import AXES, Objective, RadiusBounds, attained, norm_lower, slice_support_dual
from graspplan.global_search.search import run_global
from graspplan.optimize import run_job
from graspplan.problem import build_problem
from graspplan.result import to_json
from graspplan.spec import parse_job
from graspplan.verify import verify_result

ROOT = Path(__file__).resolve().parents[1]
SPHERE = {"sphere": {"radius": 1.0}}
ELLIPSOID = {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}}
SCALENE = {"ellipsoid": {"radii": [1.0, 2.0, 3.0]}}
SUPERQUADRIC = {"superquadric": {"radii": [1.0, 1.5, 2.0], "exponents": [0.5, 0.7]}}


def job_of(obj, count, model="sfce", quality="epsilon_l1", search=None, keep=1):
    contacts = {"count": count, "model": model}
    if model != "fpc":
        contacts["mu"] = 0.5
    if model == "sfce":
        contacts["torsion_mu"] = 0.1
    data = {"object": obj, "contacts": contacts, "quality": quality, "output": {"keep": keep}}
    if search is not None:
        data["search"] = search
    return parse_job(data, "job.yaml")


PROBLEMS = {}


def problem_of(obj, count, model, quality="epsilon_l1"):
    key = (json.dumps(obj), count, model, quality)
    if key not in PROBLEMS:
        PROBLEMS[key] = build_problem(job_of(obj, count, model, quality), "job.yaml")
    return PROBLEMS[key]


CASES = [
    (SPHERE, 3, "pcwf"),
    (SPHERE, 2, "sfce"),
    (ELLIPSOID, 3, "fpc"),
    (ELLIPSOID, 2, "sfce"),
    (SCALENE, 2, "pcwf"),
    (SUPERQUADRIC, 2, "sfce"),
    (SUPERQUADRIC, 3, "pcwf"),
]


def raw_duals(bounds: RadiusBounds, lo, hi, d):
    """Each contact's ``raw_i`` Dual over the boxes for one direction (the formula of
    RadiusBounds.upper, here for the enclosure tests)."""
    points, normals = bounds.domain.geometry(lo, hi)
    t = bounds.template
    inverse = 1.0 / t.torque_scale
    a = [np.full(len(lo), d[c]) for c in range(3)]
    b = [np.full(len(lo), d[3 + c]) for c in range(3)]
    out = []
    for i, (p, n) in enumerate(zip(points, normals)):
        nu = [-c for c in n]
        q = [x * inverse + a[c] for c, x in enumerate(cross3(b, p))]
        spin = (nu[0] * b[0] + nu[1] * b[1] + nu[2] * b[2]) * inverse
        out.append(slice_support_dual(*ContactModel(t.models[i]).behaviour.dual_slice_parts(q, nu, spin, float(t.mu[i]), float(t.torsion_mu[i]))))
    return out


def sigmas(bounds: RadiusBounds, samples, d):
    """(B, k) the closed form ``sigma_i(G_i^T d)`` at the samples (the cones' slice supports)."""
    rows = []
    for sample in samples:
        contacts = bounds.contacts(sample)
        rows.append(slice_support(contacts, grasp_map(contacts).T @ d)[0])
    return np.array(rows)


# -- the enclosures ------------------------------------------------------------------------------
@settings(max_examples=14, deadline=None, derandomize=True)
@given(st.sampled_from(range(len(CASES))), st.integers(0, 2**32 - 1), st.sampled_from([0.5, 0.05, 0.002]))
def test_slice_support_enclosures_hold_at_sampled_points_of_random_boxes(index, seed, width):
    obj, count, model = CASES[index]
    problem = problem_of(obj, count, model)
    domain = reduced_domain(problem.surface, count)
    bounds = RadiusBounds(problem.template, domain)
    rng = np.random.default_rng(seed)
    dim = domain.dimension
    lo = domain.lower + rng.random((1, dim)) * (domain.upper - domain.lower)
    hi = np.minimum(lo + width * rng.random((1, dim)), domain.upper)
    d = rng.normal(size=6)
    raw = raw_duals(bounds, lo, hi, d)
    inside = np.concatenate([lo + rng.random((16, dim)) * (hi - lo), np.where(rng.random((4, dim)) < 0.5, lo, hi)])
    values = sigmas(bounds, domain.samples(inside), d)
    for i, term in enumerate(raw):
        assert np.all(values[:, i] <= max(term.hi[0, 0], 0.0)), (i, values[:, i].max(), term.hi[0, 0])
        assert np.all(values[:, i] >= max(term.lo[0, 0], 0.0) - 1e-12)
    # and the whole bound: every sampled h_x(d) / |d| is at most U
    U, _ = bounds.upper(lo, hi, [d[None]])
    assert bounds.support(domain.samples(inside), d).max() <= U[0]


def test_slice_support_derivatives_match_central_differences():
    rng = np.random.default_rng(4)
    for obj, count, model in CASES:
        problem = problem_of(obj, count, model)
        domain = reduced_domain(problem.surface, count)
        bounds = RadiusBounds(problem.template, domain)
        dim = domain.dimension
        x = domain.lower + (0.1 + 0.8 * rng.random(dim)) * (domain.upper - domain.lower)
        d = rng.normal(size=6)
        raw = raw_duals(bounds, x[None], x[None], d)
        h = 1e-6
        for j in range(dim):
            step = np.zeros(dim)
            step[j] = h
            plus, minus = sigmas(bounds, domain.samples(np.stack([x + step, x - step])), d)
            for i, term in enumerate(raw):
                if min(plus[i], minus[i]) <= 0:  # max(0, .) clips: compare where raw_i > 0
                    continue
                numeric = (plus[i] - minus[i]) / (2 * h)
                middle = 0.5 * (term.lo[0, 1 + j] + term.hi[0, 1 + j])
                assert middle == pytest.approx(numeric, rel=1e-5, abs=1e-6), (obj, model, i, j)


def test_norm_lower_and_the_objectives_round_the_safe_way():
    D = np.array([[3.0, 4.0, 0, 0, 0, 0], [1e-3, 0, 0, 0, 0, 0]])
    assert np.all(norm_lower(D) <= np.linalg.norm(D, axis=1)) and norm_lower(D)[0] == pytest.approx(5.0, rel=1e-15)
    epsilon, g2 = Objective("epsilon_l1"), Objective("max_normal_force")
    assert epsilon.lower_of([0.25])[0] == -0.25 and epsilon.upper_of(0.2) == -0.2
    assert g2.lower_of([0.3])[0] <= 1 / 0.3 <= g2.upper_of(0.3)
    assert g2.lower_of([0.0])[0] == math.inf and g2.upper_of(0.0) == math.inf  # r = 0: g2 = 1 / 0
    with pytest.raises(ValueError):
        Objective("simplified_max_transfer")


# -- the box bound against the exact solver ----------------------------------------------------------
@pytest.mark.parametrize("index", [0, 3, 5])
def test_the_box_bound_is_above_the_exact_radius_and_shrinks_with_the_box(index):
    obj, count, model = CASES[index]
    problem = problem_of(obj, count, model)
    domain = reduced_domain(problem.surface, count)
    bounds = RadiusBounds(problem.template, domain)
    rng = np.random.default_rng(index)
    dim = domain.dimension
    centre = domain.lower + (0.2 + 0.6 * rng.random((3, dim))) * (domain.upper - domain.lower)
    worst = [problem.quality.solve(problem.contacts(s), bounds=False) for s in domain.samples(centre)]
    D = [w[2].direction[None] for w in worst]
    r_centre = np.array([w[0] for w in worst])
    excess = []
    for width in (0.2, 0.02, 0.002):
        lo, hi = centre - width / 2, centre + width / 2
        U, _ = bounds.upper(lo, hi, D)
        for b in range(3):
            inside = lo[b] + rng.random((4, dim)) * width
            exact = [problem.quality.solve(problem.contacts(s), bounds=False)[0] for s in domain.samples(inside)]
            assert max(exact) <= U[b]
        assert np.all(U >= r_centre)
        excess.append(U - r_centre)
    # first order in the width (the excess at the smallest box is near 1 % of the largest's)
    assert np.all(excess[1] <= excess[0]) and np.all(excess[2] <= excess[1])
    assert np.all(excess[2] <= 0.05 * excess[0] + 1e-12)
    # more directions never loosen the bound; the axes bound it too (any direction does)
    both = [np.concatenate([d, AXES]) for d in D]
    assert np.all(bounds.upper(lo, hi, both)[0] <= bounds.upper(lo, hi, D)[0])


# -- known answers -------------------------------------------------------------------------------------
@pytest.mark.parametrize("quality", ["epsilon_l1", "max_normal_force"])
def test_two_soft_fingers_on_the_sphere_end_antipodal_and_dense_sampling_never_beats_the_bound(quality):
    problem = problem_of(SPHERE, 2, "sfce", quality)
    # g2's gap is relative (1e-2 of g2 = 10, about as fine as epsilon's absolute 1e-3 of 0.1);
    # at 1e-3 it waits for a bracket that holds near the exactly antipodal grasp (docs/global.md)
    gap = 1e-3 if quality == "epsilon_l1" else 1e-2
    outcome = run_global(problem, math.inf, None, gap, 60.0, FlowSettings())
    assert outcome.proven and outcome.stopped == "gap"
    n = outcome.sample.normals
    # r(t) = 0.1 - 0.076 (pi - t)^2 near pi (sampled): a gap of 1e-3 allows |pi - t| <= 0.11
    assert n[0] @ n[1] <= -0.99
    record = outcome.record()
    # the reduced domain is the angle t between the normals: sample it densely with the exact solver
    domain = reduced_domain(problem.surface, 2)
    t = np.linspace(0.0, np.pi, 31)[:, None]
    r = np.array([problem.quality.solve(problem.contacts(s), bounds=False)[0] for s in domain.samples(t)])
    assert int(np.argmax(r)) == len(t) - 1  # the antipodal grasp (t = pi) is the best sampled one
    if quality == "epsilon_l1":
        assert r.max() <= record["upper"]
        assert 0.1 - 1e-3 <= record["lower"] <= r.max() == pytest.approx(0.1)  # mu_t / L, within the gap
    else:
        assert 1.0 / r.max() >= record["lower"]
        assert 10.0 / (1 + 1e-3) <= 1.0 / r.max() <= record["upper"] <= 10.0 / (1 - gap)
    assert record["upper"] - record["lower"] <= gap * max(1.0, abs(record["upper"]))


def test_a_box_budget_ends_unproven_with_valid_bounds_around_the_symmetric_grasp():
    # the flows' incumbent: three PCWF fingers 120 degrees apart on a great circle (epsilon ~ 0.2877)
    problem = problem_of(SPHERE, 3, "pcwf")
    a = 2 * np.pi / 3
    sample = problem.surface.project(np.array([[1.0, 0, 0], [np.cos(a), 0, np.sin(a)], [np.cos(2 * a), 0, np.sin(2 * a)]]))
    exact = problem.quality.solve(problem.contacts(sample), bounds=True)
    outcome = run_global(problem, -exact[0], sample, 1e-3, 30.0, FlowSettings(), polish=False, max_boxes=150)
    record = outcome.record()
    assert not outcome.proven and outcome.stopped == "nodes" and outcome.open_boxes > 0
    assert outcome.brackets == 1  # only the incumbent is bracketed: its value is the bracket's lower end
    assert record["lower"] == exact[3]["bounds"][0] <= exact[0] <= record["upper"]
    assert record["gap"] == pytest.approx(record["upper"] - record["lower"])


# -- the job, the result and verify ---------------------------------------------------------------------
def check_radius_document(document, quality):
    """The section's meaning, verify's acceptance, and its failure on every tampering."""
    section = document["global"]
    assert section["proven"] is True and section["lower"] <= section["upper"]
    best = attained(quality, document["grasps"])
    if quality == "epsilon_l1":  # maximised: the lower end is attained (a bracket's lower end)
        assert section["lower"] == pytest.approx(-best, rel=1e-12)
        assert section["lower"] <= document["grasps"][0]["quality"]["value"] <= section["upper"]
    else:  # minimised: the upper end is attained (1 / a bracket's lower end)
        assert section["upper"] == pytest.approx(best, rel=1e-12)
        assert section["lower"] <= document["grasps"][0]["quality"]["value"] <= section["upper"]
    assert 0 < len(section["pruned"]) <= 16 and all("directions" in box and "radius" in box for box in section["pruned"])
    report = verify_result(document)
    assert report.ok, report.failure
    # what rests on every box (not kept) is the end that is not attained, and verify names it
    unchecked = "global.upper" if quality == "epsilon_l1" else "global.lower"
    assert any(entry.startswith(unchecked + " ") for entry in report.not_checked), report.not_checked
    assert check_global(document) == "" and check_pruned(document) == ""
    key = "lower" if quality == "epsilon_l1" else "upper"
    tampered = json.loads(json.dumps(document))
    tampered["global"][key] = section[key] * (1 + 1e-5)
    tampered["global"]["gap"] = tampered["global"]["upper"] - tampered["global"]["lower"]
    assert "certified bracket end" in check_global(tampered)
    index = max(range(len(section["pruned"])), key=lambda i: section["pruned"][i]["radius"])
    box = section["pruned"][index]
    assert box["radius"] > 0
    for change, message in (
        ({"radius": box["radius"] * 0.5}, "above"),  # a bound the arithmetic (or the closed form) does not give
        ({"directions": [[0.0] * 6]}, "nonzero directions"),
        ({"directions": [[1.0, 0, 0, 0, 0, 0]]}, "bound arithmetic"),
        ({"lo": [-1.0]}, "not a box of the search domain"),
        ({"radius": section["upper"] * 2 if quality == "epsilon_l1" else 2.0 / section["lower"]},
         "global.upper" if quality == "epsilon_l1" else "global.lower"),
    ):
        tampered = json.loads(json.dumps(document))
        tampered["global"]["pruned"][index].update(change)
        failure = check_pruned(tampered)
        assert failure.startswith(f"global.pruned[{index}]") and message in failure, (change, failure)
    assert not verify_result(tampered).ok


def test_the_config_proves_its_gap_on_the_command_line_and_verify_rechecks_its_global_section(tmp_path):
    from typer.testing import CliRunner

    from graspplan.cli.main import app

    runner = CliRunner()
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["optimize", str(ROOT / "configs" / "global_epsilon.yaml"), "-o", str(out)])
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    assert document["global"]["proven"] is True and document["job"]["quality"] == "epsilon_l1"
    assert document["grasps"][0]["quality"]["value"] == pytest.approx(0.1, rel=1e-6)  # mu_t / L, antipodal
    assert runner.invoke(app, ["verify", str(out)]).exit_code == 0
    check_radius_document(document, "epsilon_l1")


def test_a_max_normal_force_job_writes_a_global_section_that_verify_accepts_and_tampering_fails():
    # gap 1e-2: the soft fingers' brackets at equally good (antipodal) grasps differ by up to 2 %
    # (the written grasps' best one is the section's attained end), docs/global.md
    job = job_of(SPHERE, 2, "sfce", "max_normal_force", {"method": "global", "starts": 2, "seed": 0, "gap": 1e-2, "time_limit": 30}, 2)
    check_radius_document(json.loads(to_json(run_job(job, "job.yaml").document)), "max_normal_force")
