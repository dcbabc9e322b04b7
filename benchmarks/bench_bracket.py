"""The certified L1 bracket against the former one and the field's 8-edge ConvexHull epsilon.

    python benchmarks/bench_bracket.py [--grasps 8] [--repeats 3] [--mu 0.6]

Side by side in the same run, on the same random force-closure grasps (ellipsoid 1 x 1.5 x 2,
PCWF, torque scale 1.5, friction ``--mu``), per grasp: the exact ``epsilon_l1`` (worst-direction
search, the reference cost), the bracket now (:func:`bracket`: focused inscribed polygons first,
the 32-edge pyramids only when the width is above 1e-3), the former bracket (32 uniform edges and
the search from its facets), and qhull-8 (``pyramid_epsilon``, no certificate of tightness).
Columns: median milliseconds (best of ``--repeats`` per grasp: the machine is shared), median and
worst relative width ``(upper - lower) / upper``, and the ratios new / old and new / qhull-8.
Targets (issue 15): 3 contacts <= 5 ms, 4-7 contacts <= 15 ms, width <= 1e-3.

With ``--hulls`` a table of the 3-contact inner polytope's hull: the facets enumerated
(:func:`~graspplan.quality.epsilon.bracket.inscribed_polytope`, numpy and compiled) beside Qhull on
the same points.

With ``--l2`` / ``--sfce`` a table of the support-point bracket (:func:`bracket` for the L2 budget,
and for L1 / LINF with soft fingers): the placed support points now (greedy placement near d*, then
the nearest facets) beside the former loop (``_former_bracket``: seed directions' support points, 12
rounds), same grasps, same run, and Example 1's reported grasp (g1 = epsilon_l2 squared).

With ``--examples`` a second table: the paper's Examples 1-3 from their starts, one start each,
whole (``stats.seconds``, certification included), and at the reported grasp the recheck now
(``polytope_search``) beside the former one (the full bracket's search), and the analysis of every
metric with its brackets. Target: each example under 1 s whole.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from graspplan.contacts import ContactSet
from graspplan.quality.epsilon.bracket import _former_bracket, _search_from_facets, _tangential_forces, bracket, polytope_search
from graspplan.quality.epsilon.inscribed import inradius, inscribed_polytope, pyramid_epsilon, pyramid_wrenches
from graspplan.quality.epsilon.support_function import SupportFunction
from graspplan.quality.epsilon.worst_direction import worst_direction
from graspplan.surfaces import Ellipsoid


def closed_grasps(count, number, rng, mu, model="pcwf", budget="l1"):
    surface = Ellipsoid([1.0, 1.5, 2.0])
    grasps = []
    while len(grasps) < number:
        sample = surface.random(rng, count)
        contacts = ContactSet.uniform(sample.points, sample.normals, model, mu=mu, torsion_mu=0.3, torque_scale=1.5)
        if worst_direction(SupportFunction(contacts, budget)).value > 0.02:
            grasps.append(contacts)
    return grasps


def former_bracket(support, worst):
    """The bracket as it was (main before issue 15): 32 uniform edges, then the facet search."""
    wrenches = pyramid_wrenches(support.contacts, 32)
    scale = float(np.max(np.linalg.norm(wrenches, axis=1)))
    radius, hull = inradius(wrenches)
    lower = max(0.0, radius - 1e-12 * scale)
    if hull is not None:
        worst = _search_from_facets(support, worst, hull)
    return min(lower, worst.value), worst.value


def best_of(repeats, function):
    times, value = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        value = function()
        times.append(time.perf_counter() - began)
    return min(times), value


def examples_table(repeats):
    from pathlib import Path

    from graspplan.analysis import analyse
    from graspplan.optimize import run_job
    from graspplan.problem import build_problem
    from graspplan.spec import load_job

    root = Path(__file__).resolve().parents[1]
    print(f"{'example':>34}{'whole s':>10}{'recheck s':>11}{'former s':>10}{'analysis s':>12}")
    for name in ("example1_max_transfer", "example2_max_normal_force", "example3_min_analytic_center"):
        path = root / "configs" / f"{name}.yaml"
        job = load_job(path)
        whole = min(run_job(job, str(path), path.parent).document["stats"]["seconds"] for _ in range(repeats))
        document = run_job(job, str(path), path.parent).document
        problem = build_problem(job, str(path), path.parent)
        grasp = document["grasps"][0]
        points = np.array([c["point"] for c in grasp["contacts"]])
        normals = np.array([c["normal"] for c in grasp["contacts"]])
        contacts = problem.template.contacts(points, normals, problem.surface.center_of_mass)
        epsilon = problem.quality if hasattr(problem.quality, "budget") else None
        recheck = former = float("nan")
        if epsilon is not None:
            support = SupportFunction(contacts, epsilon.budget)
            worst = worst_direction(support)
            recheck = best_of(repeats, lambda: polytope_search(support, worst))[0]
            if epsilon.budget.value == "l1":
                former = best_of(repeats, lambda: former_bracket(support, worst))[0]
            else:  # the former recheck ran the full 12-round support-point bracket
                former = best_of(repeats, lambda: bracket(support, worst))[0]
        analysis = best_of(repeats, lambda: analyse(contacts, None, job.output.bounds, compiled=problem.compiled))[0]
        print(f"{name:>34}{whole:>10.3f}{recheck:>11.3f}{former:>10.3f}{analysis:>12.3f}")


def hulls_table(grasps, repeats):
    """Three PCWF contacts: the inner polytope's facets enumerated (``inscribed_polytope``: numpy,
    and the compiled kernel that compiled support functions use) beside Qhull on the same points,
    for the bracket's polytopes (32 uniform edges; 5 edges focused 3 levels; 8 edges focused 4
    levels, a refinement's base), and the largest difference of the inradius from Qhull's."""
    print("\nthree contacts, the inner polytope's hull: enumerated facets beside Qhull (median ms, ratio; |radius difference|)")
    header = ["polytope", "numpy ms", "compiled ms", "qhull ms", "compiled/qhull", "max |dr|"]
    print("".join(f"{h:>16}" for h in header))
    for name, edges, levels, focused in (("32 uniform", 32, 12, False), ("5 + 3 focused", 5, 3, True), ("8 + 4 focused", 8, 4, True)):
        rows = []
        for contacts in grasps:
            support = SupportFunction(contacts, "l1")
            focus = _tangential_forces(support, worst_direction(support).force) if focused else None
            enumerated, (_, radius, _) = best_of(repeats, lambda: inscribed_polytope(contacts, edges, focus=focus, levels=levels))
            compiled, (_, compiled_radius, _) = best_of(repeats, lambda: inscribed_polytope(contacts, edges, focus=focus, levels=levels, compiled=True))
            qhull, (reference, _) = best_of(repeats, lambda: inradius(pyramid_wrenches(contacts, edges, focus=focus, levels=levels)))
            rows.append((enumerated, compiled, qhull, max(abs(radius - reference), abs(compiled_radius - reference))))
        a = np.array(rows)
        print(f"{name:>16}{np.median(a[:, 0]) * 1e3:>16.3g}{np.median(a[:, 1]) * 1e3:>16.3g}{np.median(a[:, 2]) * 1e3:>16.3g}"
              f"{np.median(a[:, 1] / a[:, 2]):>16.3g}{a[:, 3].max():>16.2e}")  # fmt: skip


def example1_contacts():
    """Example 1's reported grasp (tests/golden/example1_max_transfer.json) as a contact set."""
    import json
    from pathlib import Path

    from graspplan.problem import build_problem
    from graspplan.spec import load_job

    root = Path(__file__).resolve().parents[1]
    path = root / "configs" / "example1_max_transfer.yaml"
    problem = build_problem(load_job(path), str(path), path.parent)
    grasp = json.loads((root / "tests" / "golden" / "example1_max_transfer.json").read_text())["grasps"][0]
    points = np.array([c["point"] for c in grasp["contacts"]])
    normals = np.array([c["normal"] for c in grasp["contacts"]])
    return problem.template.contacts(points, normals, problem.surface.center_of_mass)


def support_point_table(cases, number, repeats, mu):
    """The support-point bracket now beside the former loop: median ms (best of ``repeats``),
    median and worst relative width, the median time ratio; and Example 1's reported grasp."""
    print("\nsupport-point brackets (L2; L1 / LINF with soft fingers): now beside the former loop")
    header = ["model", "budget", "contacts", "exact ms", "new ms", "new width", "new worst", "old ms", "old width", "old worst", "new/old"]
    print("".join(f"{h:>11}" for h in header))
    rng = np.random.default_rng(151)
    for model, budget in cases:
        for count in (3, 4, 5, 7):
            rows = []
            for contacts in closed_grasps(count, number, rng, mu, model, budget):
                support = SupportFunction(contacts, budget)
                exact, worst = best_of(1, lambda: worst_direction(support))
                new, interval = best_of(repeats, lambda: bracket(support, worst))
                old, former = best_of(repeats, lambda: _former_bracket(support, worst, 1e-6, 12, 8))
                rows.append((exact, new, 1 - interval.lower / interval.upper, old, 1 - former.lower / former.upper))
            a = np.array(rows)
            m = np.median(a, axis=0)
            cells = [m[0] * 1e3, m[1] * 1e3, m[2], a[:, 2].max(), m[3] * 1e3, m[4], a[:, 4].max(), np.median(a[:, 1] / a[:, 3])]
            print(f"{model:>11}{budget:>11}{count:>11}" + "".join(f"{c:>11.3g}" for c in cells), flush=True)
    support = SupportFunction(example1_contacts(), "l2")
    worst = worst_direction(support)
    new, interval = best_of(repeats, lambda: bracket(support, worst))
    old, former = best_of(repeats, lambda: _former_bracket(support, worst, 1e-6, 12, 8))
    for name, seconds, b in (("now", new, interval), ("former", old, former)):
        print(f"Example 1's reported grasp, {name}: epsilon_l2 in [{b.lower:.6f}, {b.upper:.6f}] (width {1 - b.lower / b.upper:.3g}), "
              f"g1 width {1 - (b.lower / b.upper) ** 2:.3g}, {b.points} points, {seconds * 1e3:.0f} ms")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--grasps", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--mu", type=float, default=0.6)
    parser.add_argument("--l2", action="store_true", help="the support-point bracket of the L2 budget (PCWF, SFCE), now beside the former")
    parser.add_argument("--sfce", action="store_true", help="the support-point bracket of L1 / LINF with soft fingers, now beside the former")
    parser.add_argument("--only", action="store_true", help="skip the L1 table (with --l2 / --sfce)")
    parser.add_argument("--examples", action="store_true", help="also the paper's Examples 1-3, whole and in parts")
    parser.add_argument("--hulls", action="store_true", help="also the 3-contact inner polytope: enumerated facets beside Qhull")
    args = parser.parse_args()
    rng = np.random.default_rng(15)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; mu = {args.mu}; {args.grasps} grasps per row")
    header = ["contacts", "exact ms", "new ms", "new width", "new worst", "old ms", "old width", "qhull8 ms", "new/old", "new/qhull8"]
    if not args.only:
        print("".join(f"{h:>12}" for h in header))
    for count in () if args.only else (3, 4, 5, 7):
        rows = []
        for contacts in closed_grasps(count, args.grasps, rng, args.mu):
            support = SupportFunction(contacts, "l1")
            exact, worst = best_of(args.repeats, lambda: worst_direction(support))
            new, interval = best_of(args.repeats, lambda: bracket(support, worst))
            old, (lower, upper) = best_of(args.repeats, lambda: former_bracket(support, worst))
            hull8, _ = best_of(args.repeats, lambda: pyramid_epsilon(contacts, 8))
            width = (interval.upper - interval.lower) / interval.upper
            rows.append((exact, new, width, old, (upper - lower) / upper, hull8))
        a = np.array(rows)
        median = np.median(a, axis=0)
        cells = [count, median[0] * 1e3, median[1] * 1e3, median[2], a[:, 2].max(), median[3] * 1e3, median[4], median[5] * 1e3,
                 np.median(a[:, 1] / a[:, 3]), np.median(a[:, 1] / a[:, 5])]  # fmt: skip
        print(f"{cells[0]:>12}" + "".join(f"{c:>12.3g}" for c in cells[1:]))
    cases = ([("pcwf", "l2"), ("sfce", "l2")] if args.l2 else []) + ([("sfce", "l1"), ("sfce", "linf")] if args.sfce else [])
    if cases:
        support_point_table(cases, args.grasps, args.repeats, args.mu)
    if args.hulls:
        hulls_table(closed_grasps(3, args.grasps, np.random.default_rng(16), args.mu), args.repeats)
    if args.examples:
        examples_table(args.repeats)


if __name__ == "__main__":
    main()
