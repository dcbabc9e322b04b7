"""The certified global search (docs/global.md): interval enclosures, box bounds, symmetry cuts,
known optima, the result's ``global`` section and its checks."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graspplan.errors import SpecError
from graspplan.flow import FlowSettings
from graspplan.global_check import check_global, check_pruned
from graspplan.global_search.bounds import BoxBounds
from graspplan.global_search.domain import reduced_domain
from graspplan.global_search.intervals import Dual, Interval, cos_interval, sin_interval, signed_power_interval
from graspplan.global_search.search import run_global
from graspplan.optimize import run_job
from graspplan.problem import build_problem
from graspplan.result import to_json
from graspplan.spec import parse_job
from graspplan.verify import verify_result

SPHERE = {"sphere": {"radius": 100.0}}
ELLIPSOID = {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}}
SCALENE = {"ellipsoid": {"radii": [1.0, 2.0, 3.0]}}
SUPERQUADRIC = {"superquadric": {"radii": [1.0, 1.5, 2.0], "exponents": [0.5, 0.7]}}


def job_of(obj, count, model="pcwf", quality="simplified_analytic_center", search=None):
    contacts = {"count": count, "model": model}
    if model != "fpc":
        contacts["mu"] = 0.5
    if model == "sfce":
        contacts["torsion_mu"] = 0.1
    data = {"object": obj, "contacts": contacts, "quality": quality, "output": {"keep": 1}}
    if search is not None:
        data["search"] = search
    return parse_job(data, "job.yaml")


def problem_of(*args, **kwargs):
    return build_problem(job_of(*args, **kwargs), "job.yaml")


# -- interval arithmetic -----------------------------------------------------------------------
finite = st.floats(-50, 50, allow_nan=False)


def interval_and_points(draw_lo, draw_width, fractions):
    lo = np.array([draw_lo])
    hi = lo + draw_width
    return Interval(lo, hi), lo + np.asarray(fractions) * draw_width


@settings(max_examples=120, deadline=None, derandomize=True)
@given(finite, st.floats(0, 10), finite, st.floats(0, 10), st.lists(st.floats(0, 1), min_size=5, max_size=5))
def test_interval_operations_contain_every_value(a, wa, b, wb, fractions):
    x, xs = interval_and_points(a, wa, fractions)
    y, ys = interval_and_points(b, wb, fractions[::-1])
    for result, values in (
        (x + y, xs + ys),
        (x - y, xs - ys),
        (x * y, xs * ys),
        (x.square(), xs * xs),
        (cos_interval(x), np.cos(xs)),
        (sin_interval(x), np.sin(xs)),
        (signed_power_interval(x, 0.37), np.sign(xs) * np.abs(xs) ** 0.37),
    ):
        assert np.all(result.lo <= values) and np.all(values <= result.hi)
    if x.lo[0] > 1e-300 or x.hi[0] < -1e-300:
        assert np.all(x.reciprocal().lo <= 1 / xs) and np.all(1 / xs <= x.reciprocal().hi)
    if x.lo[0] >= 0:
        assert np.all(x.sqrt().lo <= np.sqrt(xs)) and np.all(np.sqrt(xs) <= x.sqrt().hi)
    if x.lo[0] <= 0 <= x.hi[0]:
        assert x.reciprocal().lo[0] == -np.inf and x.reciprocal().hi[0] == np.inf


def composite(x):
    """A function of the kinds the bounds use: trig, signed powers, products, a root, a quotient."""
    u, v = x
    c = np.sign(np.cos(u)) * np.abs(np.cos(u)) ** 1.4
    return (c * np.sin(v) + 2.0) ** 2 / np.sqrt(1.5 + np.cos(v) * np.sin(u))


def composite_dual(u, v):
    c = u.cos().signed_power(1.4)
    return (c * v.sin() + 2.0).square() / (v.cos() * u.sin() + 1.5).sqrt()


def test_dual_gradient_matches_central_differences_and_encloses_values_over_boxes():
    rng = np.random.default_rng(3)
    for _ in range(40):
        c = rng.uniform(-1.2, 1.2, 2)
        point = composite_dual(Dual.variable(c[:1], c[:1], 0, 2), Dual.variable(c[1:], c[1:], 1, 2))
        h = 1e-6
        numeric = [(composite(c + h * e) - composite(c - h * e)) / (2 * h) for e in np.eye(2)]
        middle = 0.5 * (point.lo[0, 1:] + point.hi[0, 1:])
        assert middle == pytest.approx(numeric, rel=1e-6, abs=1e-8)
        assert point.lo[0, 0] <= composite(c) <= point.hi[0, 0]
        width = rng.uniform(0, 0.3, 2)
        box = composite_dual(Dual.variable(c[:1], c[:1] + width[0], 0, 2), Dual.variable(c[1:], c[1:] + width[1], 1, 2))
        inside = c + rng.random((50, 2)) * width
        values = np.array([composite(x) for x in inside])
        assert np.all(box.lo[0, 0] <= values) and np.all(values <= box.hi[0, 0])
        grads = np.array([[(composite(x + h * e) - composite(x - h * e)) / (2 * h) for e in np.eye(2)] for x in inside])
        assert np.all(box.lo[0, 1:] - 1e-6 <= grads) and np.all(grads <= box.hi[0, 1:] + 1e-6)


# -- box bounds ----------------------------------------------------------------------------------
CASES = [
    (SPHERE, 3, "pcwf", "simplified_analytic_center"),
    (SPHERE, 3, "fpc", "simplified_max_transfer"),
    (ELLIPSOID, 2, "sfce", "simplified_analytic_center"),
    (ELLIPSOID, 3, "pcwf", "simplified_max_transfer"),
    (SCALENE, 2, "sfce", "simplified_max_transfer"),
    (SUPERQUADRIC, 3, "pcwf", "simplified_analytic_center"),
    (SUPERQUADRIC, 2, "pcwf", "simplified_max_transfer"),
]
BOUNDS = {}


def bounds_of(case):
    key = CASES.index(case)
    if key not in BOUNDS:
        problem = problem_of(case[0], case[1], case[2], case[3])
        BOUNDS[key] = BoxBounds(problem, reduced_domain(problem.surface, case[1]))
    return BOUNDS[key]


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.sampled_from(range(len(CASES))), st.integers(0, 2**32 - 1), st.sampled_from([1.0, 0.1, 0.003]))
def test_box_bounds_hold_at_every_sampled_point(index, seed, width):
    bounds = bounds_of(CASES[index])
    domain = bounds.domain
    rng = np.random.default_rng(seed)
    d = domain.dimension
    lo = domain.lower + rng.random((4, d)) * (domain.upper - domain.lower)
    hi = np.minimum(lo + width * rng.random((4, d)), domain.upper)
    lower = bounds.lower(lo, hi, domain.samples(0.5 * (lo + hi)))
    for b in range(4):
        inside = lo[b] + rng.random((24, d)) * (hi[b] - lo[b])
        corners = np.where(rng.random((8, d)) < 0.5, lo[b], hi[b])
        values = bounds.values(domain.samples(np.concatenate([inside, corners])))
        assert values.min() >= lower[b]


@pytest.mark.parametrize("index", range(len(CASES)))
def test_bounds_on_tiny_boxes_approach_brute_force(index):
    bounds = bounds_of(CASES[index])
    domain = bounds.domain
    rng = np.random.default_rng(index)
    d = domain.dimension
    lo = domain.lower + 0.1 + rng.random((6, d)) * (domain.upper - domain.lower - 0.2)
    for width in (1e-3, 1e-4):
        hi = lo + width
        lower = bounds.lower(lo, hi, domain.samples(0.5 * (lo + hi)))
        for b in range(6):
            grid = lo[b] + rng.random((200, d)) * width
            brute = bounds.values(domain.samples(grid)).min()
            assert lower[b] <= brute
            scale = max(1.0, abs(brute))
            assert brute - lower[b] <= 200 * width * scale  # first order in the width, small constant


def test_mean_value_bound_is_second_order_at_the_optimum():
    # Example 4 reduced: contact 1 at (R, 0, 0), contact 2 at angle t; f = |n1 + n2|^2 = 2 + 2 cos t,
    # least (0) at t = pi. A box [pi - w, pi] has the exact minimum 0; its bound's deficit is O(w^2).
    problem = problem_of(SPHERE, 2, "sfce")
    domain = reduced_domain(problem.surface, 2)
    bounds = BoxBounds(problem, domain)
    for w in (1e-1, 1e-2, 1e-3):
        lo, hi = np.array([[np.pi - w]]), np.array([[np.pi]])
        value_at_centre = 2 + 2 * np.cos(np.pi - w / 2)
        assert bounds.values(domain.samples(0.5 * (lo + hi)))[0] == pytest.approx(value_at_centre, rel=1e-9, abs=1e-15)
        lower = bounds.lower(lo, hi, domain.samples(0.5 * (lo + hi)))[0]
        assert 0.0 <= lower <= 1e-15 + 0.0  # the exact minimum over the box is 0
        # and a box away from pi by w: exact minimum 2 + 2 cos(pi - w) ~ w^2, bound within O(w^3)
        lo2, hi2 = np.array([[np.pi - 2 * w]]), np.array([[np.pi - w]])
        exact = 2 + 2 * np.cos(np.pi - w)
        lower2 = bounds.lower(lo2, hi2, domain.samples(0.5 * (lo2 + hi2)))[0]
        assert exact - 2 * w**2 <= lower2 <= exact + 1e-15  # exact itself is rounded (cancellation)


# -- symmetry cuts ---------------------------------------------------------------------------
def test_every_sphere_grasp_has_a_representative_of_the_same_value_in_the_reduced_domain():
    problem = problem_of(SPHERE, 3, "pcwf", "simplified_max_transfer")
    domain = reduced_domain(problem.surface, 3)
    bounds = BoxBounds(problem, domain)
    rng = np.random.default_rng(5)
    R = problem.surface.radius
    for _ in range(30):
        normals = rng.normal(size=(3, 3))
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        z = normals[1] - (normals[1] @ normals[0]) * normals[0]
        z /= np.linalg.norm(z)
        rotation = np.stack([normals[0], np.cross(z, normals[0]), z])
        turned = normals @ rotation.T
        if turned[2, 1] < 0:
            turned[:, 1] *= -1
        t = math.atan2(turned[1, 2], turned[1, 0])
        u3, v3 = problem.surface.coords_of(R * turned[2:])[0]
        x = np.array([t, u3, v3])
        assert np.all(domain.lower - 1e-12 <= x) and np.all(x <= domain.upper + 1e-12)
        original = bounds.values([problem.surface.project(R * normals)])[0]
        assert bounds.values(domain.samples(x[None]))[0] == pytest.approx(original, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("obj", [SCALENE, SUPERQUADRIC, ELLIPSOID])
def test_every_grasp_on_a_symmetric_body_has_a_representative_in_the_reduced_domain(obj):
    problem = problem_of(obj, 3, "pcwf", "simplified_max_transfer")
    surface = problem.surface
    domain = reduced_domain(surface, 3)
    bounds = BoxBounds(problem, domain)
    rng = np.random.default_rng(6)
    revolution = obj is ELLIPSOID
    for _ in range(30):
        coords = np.stack([rng.uniform(-1.5, 1.5, 3), rng.uniform(-np.pi, np.pi, 3)], axis=1)
        original = bounds.values([surface.at_coords(coords)])[0]
        coords = coords[np.argsort(coords[:, 0])]
        if coords[0, 0] + coords[-1, 0] > 0:  # z -> -z
            coords[:, 0] *= -1
            coords = coords[::-1].copy()
        if revolution:  # rotate about z, then y -> -y
            coords[:, 1] -= coords[0, 1]
            if math.sin(coords[1, 1]) < 0:
                coords[:, 1] *= -1
        else:
            if coords[0, 1] < 0:  # y -> -y
                coords[:, 1] *= -1
            if coords[0, 1] > np.pi / 2:  # x -> -x
                coords[:, 1] = np.pi - coords[:, 1]
        coords[:, 1] = np.angle(np.exp(1j * coords[:, 1]))
        if revolution:
            x = np.array([coords[0, 0], coords[1, 0], coords[1, 1], coords[2, 0], coords[2, 1]])
        else:
            x = coords.ravel()
        assert np.all(domain.lower - 1e-12 <= x) and np.all(x <= domain.upper + 1e-12)
        assert domain.admissible(x[None], x[None])[0]
        assert bounds.values(domain.samples(x[None]))[0] == pytest.approx(original, rel=1e-9, abs=1e-12)


# -- known optima ----------------------------------------------------------------------------
def test_example5_from_no_incumbent_ends_in_the_symmetric_grasp():
    problem = problem_of(SPHERE, 3, "pcwf")
    outcome = run_global(problem, math.inf, None, 1e-3, 60.0, FlowSettings())
    assert outcome.proven and outcome.stopped == "gap"
    assert 0.0 <= outcome.lower <= outcome.upper <= 1e-3
    points = outcome.sample.points
    perimeter = sum(np.linalg.norm(points[i] - points[(i + 1) % 3]) for i in range(3))
    # |sum n|^2 <= 1e-3 allows the normals to sit about 0.03 rad from 120 degrees apart
    assert perimeter == pytest.approx(3 * math.sqrt(3) * 100.0, rel=2e-3)


def test_example4_from_no_incumbent_ends_antipodal():
    problem = problem_of(SPHERE, 2, "sfce")
    outcome = run_global(problem, math.inf, None, 1e-6, 60.0, FlowSettings())
    assert outcome.proven and outcome.upper <= 1e-6
    n = outcome.sample.normals
    assert n[0] @ n[1] == pytest.approx(-1.0, abs=1e-6)


def test_a_time_limit_ends_unproven_with_valid_bounds():
    problem = problem_of(SUPERQUADRIC, 3, "pcwf", "simplified_max_transfer")
    outcome = run_global(problem, math.inf, None, 1e-6, 0.0, FlowSettings(), polish=False)
    assert not outcome.proven and outcome.stopped == "time"
    assert outcome.lower <= outcome.upper and outcome.open_boxes > 0
    assert outcome.record()["proven"] is False


# -- the job, the result and verify ----------------------------------------------------------------
def global_run(obj=SPHERE, count=3, quality="simplified_analytic_center", model="pcwf", **search):
    job = job_of(obj, count, model, quality, {"method": "global", "starts": 2, "seed": 0, "gap": 1e-3, "time_limit": 30, **search})
    return run_job(job, "job.yaml")


def test_a_global_job_writes_a_global_section_that_verify_accepts():
    run = global_run(SPHERE, 3, "simplified_analytic_center")
    document = json.loads(to_json(run.document))
    section = document["global"]
    assert section["proven"] is True and section["gap"] <= 1e-3
    assert section["upper"] == pytest.approx(document["grasps"][0]["quality"]["value"], abs=1e-9)
    assert {"lower", "upper", "gap", "proven", "boxes", "seconds"} <= set(section)
    assert document["job"]["search"]["method"] == "global"
    report = verify_result(document)
    assert report.ok, report.failure
    assert any("global.lower" in item for item in report.not_checked)
    assert check_global(document) == "" and check_pruned(document) == ""
    # the section's own numbers
    for key, value in (("proven", "yes"), ("gap", 0.5), ("upper", section["upper"] + 0.1), ("lower", section["upper"] + 1)):
        tampered = json.loads(json.dumps(document))
        tampered["global"][key] = value
        assert check_global(tampered), key
    unproven = json.loads(json.dumps(document))
    unproven["global"].update(lower=-1.0, gap=unproven["global"]["upper"] + 1.0, proven=True)
    assert "exceeds the target" in check_global(unproven)
    unproven["global"]["proven"] = False
    assert check_global(unproven) == ""
    # the kept pruned boxes: re-derived bounds and sampled values
    assert 0 < len(section["pruned"]) <= 16
    for index, change in ((0, {"lower": section["pruned"][0]["lower"] + 5.0}), (1, {"lower": section["lower"] - 1.0}),
                          (2, {"lo": [-9.0] * len(section["pruned"][2]["lo"])}), (3, {"hi": section["pruned"][3]["hi"][:-1]})):
        tampered = json.loads(json.dumps(document))
        tampered["global"]["pruned"][index].update(change)
        assert f"global.pruned[{index}]" in check_pruned(tampered)
    # verify runs both checks
    tampered["global"]["gap"] = 0.5
    report = verify_result(tampered)
    assert not report.ok and "global.gap" in report.failure


def test_a_better_point_found_by_the_boxes_becomes_a_ranked_grasp():
    # one start from a poor initial grasp, flowing 1 iteration: the branch and bound beats it and
    # a flow from its incumbent joins the ranked grasps as one more start
    job = job_of(SPHERE, 3, "fpc", search={"method": "global", "starts": 1, "max_iterations": 1,
                                            "initial": [[0.0, 0.0], [0.0, 0.5], [0.0, 1.0]], "gap": 1e-4})
    run = run_job(job, "job.yaml")
    best = run.document["grasps"][0]
    assert best["search"]["start"] == 1 and best["quality"]["value"] <= 1e-4
    assert run.document["global"]["proven"] and run.document["global"]["flows"] >= 1
    assert run.document["global"]["upper"] == pytest.approx(best["quality"]["value"], abs=1e-12)
    assert verify_result(json.loads(to_json(run.document))).ok


@pytest.mark.parametrize(
    "obj, count, quality, search, key, message",
    [
        (SPHERE, 3, "simplified_analytic_center", {"gap": 1e-3}, "search", "only used with method: global"),
        (SPHERE, 3, "simplified_analytic_center", {"method": "global", "gap": 0.0}, "search.gap", "greater than or equal"),
        (SPHERE, 3, "simplified_analytic_center", {"method": "global", "time_limit": math.inf}, "search.time_limit", ""),
        (SPHERE, 3, "simplified_analytic_center", {"method": "exhaustive"}, "search.method", ""),
        (SPHERE, 4, "simplified_analytic_center", {"method": "global"}, "search.method", "at most 3 contacts"),
        (SPHERE, 3, "epsilon_l2", {"method": "global"}, "search.method", "certified box bounds"),
    ],
)
def test_jobs_the_global_search_cannot_take_are_refused_naming_the_key(obj, count, quality, search, key, message):
    with pytest.raises(SpecError) as caught:
        run_job(job_of(obj, count, "pcwf", quality, search), "job.yaml")
    assert f"job.yaml: {key}" in str(caught.value) and message in str(caught.value)


def test_a_fixture_job_with_the_global_method_is_refused():
    from dataclasses import replace
    from pathlib import Path

    from graspplan.fixture.run import run_fixture_job
    from graspplan.spec import load_job

    path = Path(__file__).resolve().parents[1] / "configs" / "fixture_block.yaml"
    job = load_job(path)
    job = replace(job, search=replace(job.search, method="global"))
    with pytest.raises(SpecError, match="search.method: the global search takes grasp jobs only"):
        run_fixture_job(job, str(path), path.parent)


def test_the_command_line_runs_a_global_job_and_refuses_a_bad_one_in_one_line(tmp_path):
    import yaml
    from typer.testing import CliRunner

    from graspplan.cli.main import app

    runner = CliRunner()
    data = {"object": SPHERE, "contacts": {"count": 2, "model": "fpc"}, "quality": "simplified_analytic_center",
            "search": {"method": "global", "starts": 1, "gap": 1e-3, "time_limit": 10}, "output": {"keep": 1}}
    job = tmp_path / "job.yaml"
    job.write_text(yaml.safe_dump(data))
    out = tmp_path / "out.json"
    result = runner.invoke(app, ["optimize", str(job), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())["global"]["proven"] is True
    assert runner.invoke(app, ["verify", str(out)]).exit_code == 0
    data["object"] = {"mesh": {"path": "nothing.stl"}}
    data["search"]["time_limit"] = -1
    job.write_text(yaml.safe_dump(data))
    bad = tmp_path / "bad.json"
    result = runner.invoke(app, ["optimize", str(job), "-o", str(bad)])
    assert result.exit_code == 2 and not bad.exists()
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) <= 2 and "search.time_limit" in lines[0]


@pytest.mark.parametrize("obj", [SPHERE, ELLIPSOID, SCALENE])
def test_one_contact_has_the_closed_form_minimum_one(obj):
    # f = |n|^2 + |p x n|^2 / L^2 >= 1, with equality where p is parallel to n (the axes' ends)
    problem = problem_of(obj, 1, "pcwf")
    outcome = run_global(problem, math.inf, None, 1e-4, 30.0, FlowSettings(), polish=False)
    assert outcome.proven and outcome.lower <= 1.0 <= outcome.upper <= 1.0 + 1e-4
    point, normal = outcome.sample.points[0], outcome.sample.normals[0]
    assert np.linalg.norm(np.cross(point, normal)) <= 1e-2 * np.linalg.norm(point)
