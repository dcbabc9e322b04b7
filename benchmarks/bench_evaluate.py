"""``graspplan evaluate`` at dataset scale: marginal cost per grasp against qhull-8, and the pool.

    python benchmarks/bench_evaluate.py [--small 10] [--large 60] [--workers 2] [--pool 400]

Side by side in the same run, on the same random 3-contact PCWF grasps on the ellipsoid 1 x 1 x 3
(mu 0.5, ``--metrics epsilon_l1``): the marginal cost per grasp of :func:`evaluate_job` (in this
process, so start-up and the job's setup cancel: ``(t(large) - t(small)) / (large - small)``) with
the brackets (the default) and with ``bounds=False`` (``--no-bounds``), against qhull-8 (the 8-edge
pyramid ConvexHull epsilon the field uses, ``pyramid_epsilon``) on the same contacts. Then the
pool: ``--pool`` grasps serial against ``--workers`` processes (wall time, start-up included).
Targets (issue 15): per grasp <= 0.5 x qhull-8 without bounds, <= 1.0 x with bounds.
Every grasp's evaluation includes its force-closure certificate and the on-surface check.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from graspplan.contacts import ContactSet
from graspplan.evaluate import evaluate_job
from graspplan.quality.epsilon.inscribed import pyramid_epsilon
from graspplan.spec import load_job
from graspplan.surfaces import Ellipsoid

JOB = {
    "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}},
    "contacts": {"count": 3, "model": "pcwf", "mu": 0.5},
    "quality": "max_normal_force",
    "torque_scale": 1.0,
}


def contacts_file(folder: Path, number: int, seed: int = 15) -> Path:
    rng = np.random.default_rng(seed)
    surface = Ellipsoid([1.0, 1.0, 3.0])
    grasps = []
    for _ in range(number):
        sample = surface.random(rng, 3)
        grasps.append({"contacts": [{"point": p.tolist(), "normal": n.tolist()} for p, n in zip(sample.points, sample.normals)]})
    path = folder / f"contacts_{number}.json"
    path.write_text(json.dumps({"grasps": grasps}))
    return path


def seconds(function):
    began = time.perf_counter()
    function()
    return time.perf_counter() - began


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--small", type=int, default=10)
    parser.add_argument("--large", type=int, default=60)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--pool", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp())
    (folder / "job.yaml").write_text(yaml.safe_dump(JOB))
    job = load_job(folder / "job.yaml")
    small, large = contacts_file(folder, args.small), contacts_file(folder, args.large)
    metrics = ["epsilon_l1"]
    evaluate_job(job, small, "job.yaml", folder, metrics)  # kernels loaded before timing
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; marginal ms per grasp, best of {args.repeats}")
    data = json.loads(large.read_text())["grasps"]
    surface = Ellipsoid([1.0, 1.0, 3.0])
    sets = []
    for grasp in data[args.small :]:
        points = np.array([c["point"] for c in grasp["contacts"]])
        normals = np.array([c["normal"] for c in grasp["contacts"]])
        sets.append(ContactSet.uniform(points - surface.center_of_mass, normals, "pcwf", mu=0.5, torque_scale=1.0))
    extra = args.large - args.small
    row = {}
    for label, bounds in (("bounds", True), ("no bounds", False)):
        cost = []
        for _ in range(args.repeats):
            t_small = seconds(lambda: evaluate_job(job, small, "job.yaml", folder, metrics, bounds=bounds))
            t_large = seconds(lambda: evaluate_job(job, large, "job.yaml", folder, metrics, bounds=bounds))
            cost.append((t_large - t_small) / extra)
        row[label] = min(cost)
    hull = min(seconds(lambda: [pyramid_epsilon(c, 8) for c in sets]) for _ in range(args.repeats)) / len(sets)
    print(f"{'qhull-8':>12}{'bounds':>12}{'no bounds':>12}{'bounds/q8':>12}{'bare/q8':>12}")
    print(f"{hull * 1e3:>12.3g}{row['bounds'] * 1e3:>12.3g}{row['no bounds'] * 1e3:>12.3g}{row['bounds'] / hull:>12.3g}{row['no bounds'] / hull:>12.3g}")
    if args.pool:
        pool = contacts_file(folder, args.pool, seed=16)
        serial = seconds(lambda: evaluate_job(job, pool, "job.yaml", folder, metrics, bounds=False))
        pooled = seconds(lambda: evaluate_job(job, pool, "job.yaml", folder, metrics, bounds=False, workers=args.workers))
        print(f"{args.pool} grasps, no bounds: serial {serial:.2f} s, {args.workers} workers {pooled:.2f} s (x{serial / pooled:.2f})")


if __name__ == "__main__":
    main()
