"""One measurement of benchmarks/bench_speed.py, run in its own process on one source tree.

    PYTHONPATH=TREE python benchmarks/speed_probe.py MODE ARGS... -> one JSON line on stdout

``bench_speed.py`` runs this file with ``PYTHONPATH`` set to the tree under test (this checkout,
or a baseline extracted with ``git archive``), so the same probe measures both side by side. It
uses only names both trees have. Modes:

- ``mesh PATH [stages]``: load (read, clean, Taubin smoothing), the surface, its first global
  projection (only these with ``stages``), then a one-start ``max_normal_force`` job on the file (3 PCWF contacts, mu 0.5), warmed once on
  a small mesh first (imports and compiled kernels loaded outside the timings);
- ``contacts K``: a one-start ``max_normal_force`` job with K PCWF contacts on the ellipsoid
  (1, 1, 3), mu 1.0, warmed the same way;
- ``job CONFIG WORKERS [cold]``: a whole job (a YAML file) after a warming run (``cold``: without it,
  as the command line runs a job: numba's first use inside the timing).

Every job reports ``stats.seconds`` (the whole job, certification included), the quality
evaluations and their time, the flows' iterations and the starts' time (the first call of
``run_starts``).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class Counter:
    """Wraps a quality function class's ``evaluate``: calls and seconds (this process only)."""

    def __init__(self, cls):
        self.calls, self.seconds, self.cls = 0, 0.0, cls
        original = cls.evaluate

        def evaluate(quality, *args, **kwargs):
            began = time.perf_counter()
            try:
                return original(quality, *args, **kwargs)
            finally:
                self.calls += 1
                self.seconds += time.perf_counter() - began

        cls.evaluate = evaluate


def _timed_starts():
    """Times the first ``run_starts`` of the pipeline (the starts' flows)."""
    import graspplan.pipeline as pipeline

    original, record = pipeline.run_starts, {}

    def run_starts(*args, **kwargs):
        began = time.perf_counter()
        results = original(*args, **kwargs)
        record.setdefault("starts_seconds", time.perf_counter() - began)
        return results

    pipeline.run_starts = run_starts
    return record


def _job(data, name: str, base: Path, workers: int = 1) -> dict:
    """``data``: a job's dict, or a loaded Job."""
    from graspplan import quality as registry
    from graspplan.optimize import run_job
    from graspplan.spec import parse_job

    job = parse_job(data, str(base / name)) if isinstance(data, dict) else data
    counter = Counter(type(registry.get(job.quality)))
    starts = _timed_starts()
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    began, cpu = time.perf_counter(), time.process_time()
    run = run_job(job, str(base / name), base, workers=workers)
    seconds = time.perf_counter() - began
    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # worker processes, reaped with their pool
    stats = run.document["stats"]
    grasps = run.document["grasps"]
    return {
        "seconds": seconds,
        "cpu": time.process_time() - cpu,
        "workers_cpu": (after.ru_utime - children.ru_utime) + (after.ru_stime - children.ru_stime),
        "stats_seconds": stats["seconds"],
        "iterations": stats["iterations"],
        "evaluations": counter.calls,
        "evaluation_seconds": counter.seconds,
        "starts_seconds": starts.get("starts_seconds", float("nan")),
        "value": grasps[0]["quality"]["value"] if grasps else None,
        "values": [g["quality"]["value"] for g in grasps],
    }


def mesh_job(path: str, contacts: int = 3, mu: float = 0.5) -> dict:
    return {
        "name": "speed-mesh",
        "object": {"mesh": {"path": str(path)}},
        "contacts": {"count": contacts, "model": "pcwf", "mu": mu},
        "quality": "max_normal_force",
        "search": {"starts": 1, "seed": 0, "max_iterations": 300},
        "output": {"keep": 1},
    }


def ellipsoid_job(contacts: int, mu: float = 1.0) -> dict:
    return {
        "name": f"speed-{contacts}-contacts",
        "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}},
        "contacts": {"count": contacts, "model": "pcwf", "mu": mu},
        "quality": "max_normal_force",
        "search": {"starts": 1, "seed": 0, "max_iterations": 300},
        "output": {"keep": 1},
    }


def cache_folder() -> Path:
    """Where the benchmark's generated meshes live (shared by both trees' probes)."""
    import tempfile

    folder = Path(tempfile.gettempdir()) / "graspplan-bench-meshes"
    folder.mkdir(exist_ok=True)
    return folder


def _warm(base: Path | None = None) -> None:
    """Imports and the compiled kernels loaded (a small job), outside every timing."""
    import trimesh

    base = cache_folder()
    small = base / "warm_sphere.stl"
    if not small.exists():
        trimesh.creation.icosphere(subdivisions=2).export(str(small))
    from graspplan.optimize import run_job
    from graspplan.spec import parse_job

    data = mesh_job(small)
    data["search"]["max_iterations"] = 2  # enough to load every kernel a job calls
    run_job(parse_job(data, str(base / "warm.yaml")), str(base / "warm.yaml"), base)


def probe_mesh(path: str, job: str = "job") -> dict:
    """The mesh's set-up stages, then (unless ``job`` is ``"stages"``) the one-start job."""
    import numpy as np

    from graspplan.surfaces.mesh import MeshSurface
    from graspplan.surfaces.mesh_loading import load_mesh

    import rtree  # noqa: F401  (trimesh's global query imports it on first use: an import, not a cost of the mesh)
    import scipy.spatial  # noqa: F401
    import trimesh  # noqa: F401

    path = Path(path)
    if job != "stages":
        _warm()
    out = {}
    began, cpu = time.perf_counter(), time.process_time()
    mesh = load_mesh(path)
    out["load_seconds"], out["load_cpu"] = time.perf_counter() - began, time.process_time() - cpu
    began, cpu = time.perf_counter(), time.process_time()
    surface = MeshSurface(mesh, str(path))
    out["surface_seconds"], out["surface_cpu"] = time.perf_counter() - began, time.process_time() - cpu
    out["faces"] = surface.face_count
    points = surface.random(np.random.default_rng(0), 3).points + 0.01 * surface.size
    began = time.perf_counter()
    surface.project(points)
    out["projection_seconds"] = time.perf_counter() - began
    del mesh, surface
    if job != "stages":
        out.update(_job(mesh_job(path), "mesh.yaml", path.parent))
    return out


def probe_contacts(count: int, base: str) -> dict:
    _warm()
    return _job(ellipsoid_job(int(count)), f"contacts{count}.yaml", Path(base))


def probe_job(config: str, workers: str, start: str = "warm") -> dict:
    """A whole job; ``start`` ``cold`` runs it as the command line does, in a process that has
    loaded no compiled kernel yet (the imports of graspplan's modules are done before the timing)."""
    from graspplan.spec import load_job

    config = Path(config).resolve()
    if start == "warm":
        _warm()
    else:
        import graspplan.optimize  # noqa: F401  (the modules, not the kernels)
        import graspplan.quality.epsilon.kernels  # noqa: F401
    return _job(load_job(config), config.name, config.parent, int(workers))


def main(argv: list[str]) -> None:
    import graspplan

    mode, *args = argv
    result = {"mesh": probe_mesh, "contacts": probe_contacts, "job": probe_job}[mode](*args)
    result["tree"] = str(Path(graspplan.__file__).resolve().parents[1])
    print(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
