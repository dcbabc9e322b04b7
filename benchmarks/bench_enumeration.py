"""The compiled facet enumeration of three polygons' hull (the L1 bracket's inner polytope for three
PCWF contacts) at growing polygon sizes, against a baseline tree in the same run.

    python benchmarks/bench_enumeration.py [--baseline main] [--grasps 6] [--repeat 5]

Per size, ``--grasps`` random three-contact grasps (the ellipsoid 1 x 1.5 x 2, mu 0.6), the polytope
of ``inscribed_polytope(contacts, edges, compiled=True)`` for 12, 20, 32, 40 and 56 uniform edges
(36, 60, 96, 120 and 168 vertices: the first stage's size, and the refinements' and the last
resort's), best of ``--repeat`` each after one untimed call (the kernel loaded). Each tree runs in
its own process (``PYTHONPATH``: this checkout, and ``--baseline REF`` extracted as
``bench_speed.py`` does), the trees alternating, ``--rounds`` times (each size's best median kept:
this machine's load moves between runs). Columns: median milliseconds per polytope, the ratio this / baseline, the
facets, and whether both trees gave the same facets to the bit. Not part of the test command.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from bench_speed import run_probe, trees_under_test  # (this script's folder is on sys.path)

SCRIPT = Path(__file__).resolve()
EDGES = (12, 20, 32, 40, 56)


def _probe(grasps: int, repeat: int) -> dict:
    import hashlib
    import time

    import numpy as np

    from graspplan.contacts import ContactSet
    from graspplan.quality.epsilon.inscribed import inscribed_polytope
    from graspplan.surfaces import Ellipsoid

    rng = np.random.default_rng(5)
    surface = Ellipsoid([1.0, 1.5, 2.0])
    sets = []
    for _ in range(grasps):
        sample = surface.random(rng, 3)
        sets.append(ContactSet.uniform(sample.points, sample.normals, "pcwf", mu=0.6, torsion_mu=0.3, torque_scale=1.5))
    out = {}
    for edges in EDGES:
        times, facets, digest = [], 0, hashlib.sha256()
        for contacts in sets:
            inscribed_polytope(contacts, edges, compiled=True)
            best = float("inf")
            for _ in range(repeat):
                began = time.perf_counter()
                points, radius, hull = inscribed_polytope(contacts, edges, compiled=True)
                best = min(best, time.perf_counter() - began)
            times.append(best)
            if hull is not None:
                facets += len(hull.equations)
                digest.update(np.ascontiguousarray(hull.equations).tobytes())
        out[edges] = {"ms": 1e3 * float(np.median(times)), "facets": facets, "digest": digest.hexdigest(), "points": len(points)}
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="main", help="git ref of the baseline, or 'none'")
    parser.add_argument("--grasps", type=int, default=6)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--probe", nargs=2, type=int, metavar=("GRASPS", "REPEAT"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.probe:
        print(json.dumps(_probe(*args.probe)))
        return
    trees = trees_under_test(args.baseline)
    load = os.getloadavg()[0]
    found = {name: [] for name in trees}
    for _ in range(args.rounds):  # alternating; each tree's best median per size
        for name, tree in trees.items():
            found[name].append(run_probe(tree, SCRIPT, args.grasps, args.repeat))
    best = {name: {edges: min(run[edges]["ms"] for run in runs) for edges in EDGES} for name, runs in found.items()}
    print(f"\nMachine: {os.cpu_count()} cores; load {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end; "
          f"{args.grasps} grasps, best of {args.repeat}, {args.rounds} alternating runs per tree; baseline: {args.baseline}.\n")  # fmt: skip
    print("| edges | vertices | this ms | baseline ms | this / baseline | facets | same facets |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    for edges in EDGES:
        this = found["this"][0][edges]
        base = found["baseline"][0][edges] if "baseline" in found else None
        ratio = f"{best['this'][edges] / best['baseline'][edges]:.2f}" if base else ""
        same = ("yes" if base["digest"] == this["digest"] else "no") if base else ""
        base_ms = f"{best['baseline'][edges]:.2f}" if base else ""
        print(f"| {edges} | {this['points']} | {best['this'][edges]:.2f} | {base_ms} | {ratio} | {this['facets']} | {same} |")


if __name__ == "__main__":
    main()
