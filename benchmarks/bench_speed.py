"""Cost against mesh faces (1k-1M) and contacts (3-16), and the 64-start job, against a baseline.

    python benchmarks/bench_speed.py [--baseline main] [--faces 1280,5120,20480,81920,327680,1310720]
                                     [--contacts 3,4,6,8,12,16] [--repeat 2] [--starts-job]
                                     [--markdown docs/speed-table.md]

Every number comes from ``benchmarks/speed_probe.py`` run in a new process with ``PYTHONPATH`` set
to the tree under test: this checkout, and the baseline (``--baseline REF``, extracted once with
``git archive`` into the temporary folder; ``--baseline none`` skips it). The two run alternately,
``--repeat`` times each, and the table shows the fastest of each (the machine is shared: the load
average is printed beside). Columns:

- faces: the ellipsoid (1, 1, 3) as an icosphere of 1,280 to 1,310,720 triangles, a noisy
  ("scanned") copy of the 81,920 one, and the repository's remeshed gear wheel; ``load`` is read,
  clean and Taubin smoothing, ``surface`` the MeshSurface, ``projection`` its first global closest
  point query (three points; it builds the search structure: trimesh's R-tree before, the
  KD-trees of the centroids now);
- per job: one start of ``max_normal_force`` (3 PCWF contacts, mu 0.5 on meshes; K contacts,
  mu 1.0 on the exact ellipsoid for the contacts table): evaluations of the quality and their mean
  cost, flow iterations and cost per iteration (the starts' time over their iterations), the
  start (phase one and flow), and the whole job (``stats.seconds``: surface, start, recheck and
  certification) in a warmed process (imports and compiled kernels loaded before), and its CPU
  time (on a busy machine the better guide to an idle core's wall time: one process, one thread);
- ``--starts-job``: 64 starts of ``max_normal_force`` on the ellipsoid (Example 2's job with
  ``starts: 64``, ``keep: 5``), whole job on 2 worker processes, in a warmed parent (and, with
  ``--cold``, in a parent that has loaded no compiled kernel, as ``graspplan optimize`` runs it).

``--markdown FILE`` writes the tables (with the machine and its load) to FILE as well.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBE = ROOT / "benchmarks" / "speed_probe.py"
sys.path.insert(0, str(ROOT / "benchmarks"))
from speed_probe import cache_folder  # noqa: E402  (the probe's own folder for meshes)

SUBDIVISIONS = {1280: 3, 5120: 4, 20480: 5, 81920: 6, 327680: 7, 1310720: 8}


def baseline_tree(ref: str) -> Path:
    """The source tree of git ``ref``, extracted once into the temporary folder."""
    sha = subprocess.run(["git", "rev-parse", ref], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    tree = Path(tempfile.gettempdir()) / f"graspplan-baseline-{sha[:12]}"
    if not (tree / "graspplan" / "__init__.py").exists():
        tree.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "archive", sha], cwd=ROOT, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree


def trees_under_test(ref: str) -> dict:
    """``{"this": this checkout}``, and ``"baseline"``: :func:`baseline_tree` of ``ref`` unless
    it is ``none`` (the trees a side-by-side benchmark runs)."""
    trees = {"this": ROOT}
    if ref != "none":
        trees["baseline"] = baseline_tree(ref)
    return trees


def run_json(tree: Path, script: Path, *args) -> dict:
    """``python SCRIPT ARGS`` in a new process on ``tree`` (``PYTHONPATH``, and the working
    folder): the JSON of its last line of output (a benchmark's probe)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    done = subprocess.run([sys.executable, str(script), *map(str, args)], env=env, capture_output=True, text=True, cwd=tree)
    if done.returncode != 0:
        raise SystemExit(f"{Path(script).name} {args} on {tree} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_probe(tree: Path, script: Path, *args) -> dict:
    """:func:`run_json` of ``script --probe ARGS`` (a side-by-side benchmark's own probe mode), its
    keys that are integers back as ints (JSON writes them as strings)."""
    found = run_json(tree, script, "--probe", *args)
    return {int(key) if key.isdigit() else key: value for key, value in found.items()}


def probe(tree: Path, *args) -> dict:
    return run_json(tree, PROBE, *args)


def meshes(faces: list[int], extras: bool = True) -> list[tuple[str, Path]]:
    """The benchmark's meshes (generated once into the probe's folder)."""
    import numpy as np
    import trimesh

    folder = cache_folder()
    found = []
    for count in faces:
        path = folder / f"ellipsoid_{count}.stl"
        if not path.exists():
            mesh = trimesh.creation.icosphere(subdivisions=SUBDIVISIONS[count])
            mesh.vertices = mesh.vertices * np.array([1.0, 1.0, 3.0])
            mesh.export(str(path))
        found.append((f"ellipsoid {count:,}", path))
    if not extras:
        return found
    noisy = folder / "ellipsoid_81920_noisy.stl"
    if not noisy.exists():
        mesh = trimesh.creation.icosphere(subdivisions=6)
        mesh.vertices = mesh.vertices * np.array([1.0, 1.0, 3.0]) + 0.003 * np.random.default_rng(0).normal(size=mesh.vertices.shape)
        mesh.export(str(noisy))
    found.append(("noisy ellipsoid 81,920", noisy))
    found.append(("gear wheel (meshes/) 22,856", ROOT / "meshes" / "gearwheel_remeshed.stl"))
    return found


def best(trees: dict, repeat: int, *args, key: str = "seconds") -> dict:
    """The fastest of ``repeat`` alternating runs per tree (by ``key``: the whole job's seconds)."""
    runs = {name: [] for name in trees}
    for _ in range(repeat):
        for name, tree in trees.items():
            runs[name].append(probe(tree, *args))
    return {name: min(found, key=lambda r: r[key]) for name, found in runs.items()}


def _job_cells(r: dict) -> list[str]:
    per_evaluation = 1e3 * r["evaluation_seconds"] / max(r["evaluations"], 1)
    per_iteration = 1e3 * r["starts_seconds"] / max(r["iterations"], 1)
    return [f"{r['evaluations']}", f"{per_evaluation:.2f}", f"{r['iterations']}", f"{per_iteration:.1f}",
            f"{r['starts_seconds']:.2f}", f"{r['stats_seconds']:.2f}", f"{r['cpu']:.2f}"]  # fmt: skip


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def load() -> str:
    return " / ".join(f"{v:.1f}" for v in os.getloadavg())


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="main", help="git ref of the baseline, or 'none'")
    parser.add_argument("--faces", default="1280,5120,20480,81920,327680,1310720")
    parser.add_argument("--contacts", default="3,4,6,8,12,16")
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--starts-job", action="store_true", help="also the 64-start job on 2 processes")
    parser.add_argument("--cold", action="store_true", help="the 64-start job also from a cold process (as the command line runs it)")
    parser.add_argument("--skip-meshes", action="store_true")
    parser.add_argument("--no-extras", action="store_true", help="only the ellipsoids (no noisy copy, no gear wheel)")
    parser.add_argument("--skip-contacts", action="store_true")
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--jobs-on", choices=("both", "this", "none"), default="both",
                        help="run the jobs (not the mesh set-up stages) on both trees, this checkout only, or none")
    args = parser.parse_args(argv)
    trees = trees_under_test(args.baseline)
    began = time.perf_counter()
    out = [f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
           f"load average at the start {load()} (1 / 5 / 15 min). Fastest of {args.repeat} alternating runs per tree; "
           f"baseline: {args.baseline}."]  # fmt: skip
    if not args.skip_meshes:
        header = ["mesh", "tree", "load s", "load CPU s", "surface s", "surface CPU s", "projection ms", "evaluations",
                  "ms / evaluation", "iterations", "ms / iteration", "start s", "job s", "job CPU s"]  # fmt: skip
        rows = []
        for name, path in meshes([int(f) for f in args.faces.split(",")], not args.no_extras):
            found = {}
            for tree_name, tree in trees.items():
                mode = "job" if args.jobs_on == "both" or (args.jobs_on == "this" and tree_name == "this") else "stages"
                key = "seconds" if mode == "job" else "load_cpu"
                found.update(best({tree_name: tree}, args.repeat, "mesh", path, mode, key=key))
            for tree, r in found.items():
                job = _job_cells(r) if "evaluations" in r else ["-"] * 7
                rows.append([name, tree, f"{r['load_seconds']:.2f}", f"{r['load_cpu']:.2f}", f"{r['surface_seconds']:.2f}",
                             f"{r['surface_cpu']:.2f}", f"{1e3 * r['projection_seconds']:.1f}", *job])  # fmt: skip
            print("\n".join("| " + " | ".join(row) + " |" for row in rows[-len(found):]), f"(load {load()})", flush=True)
        out += ["", "One start of max_normal_force (3 PCWF contacts, mu 0.5) on meshes:", "", table(header, rows)]
    if not args.skip_contacts:
        header = ["contacts", "tree", "evaluations", "ms / evaluation", "iterations", "ms / iteration", "start s", "job s", "job CPU s"]
        rows = []
        folder = cache_folder()
        job_trees = trees if args.jobs_on == "both" else {"this": ROOT}
        for count in [int(c) for c in args.contacts.split(",")]:
            found = best(job_trees, args.repeat, "contacts", count, folder)
            for tree, r in found.items():
                rows.append([str(count), tree, *_job_cells(r)])
            print("\n".join("| " + " | ".join(row) + " |" for row in rows[-len(found):]), f"(load {load()})", flush=True)
        out += ["", "One start of max_normal_force (K PCWF contacts, mu 1.0) on the ellipsoid (1, 1, 3):", "", table(header, rows)]
    if args.starts_job:
        config = cache_folder() / "example2_64_starts.yaml"
        text = (ROOT / "configs" / "example2_max_normal_force.yaml").read_text()
        text = text.replace("starts: 1\n", "starts: 64\n").replace("keep: 1\n", "keep: 5\n").replace("history: true\n", "history: false\n")
        config.write_text(text)
        header = ["job", "tree", "starts s", "job s", "parent CPU s", "workers CPU s", "iterations", "best g2"]
        rows = []
        for start in ("warm", "cold") if args.cold else ("warm",):
            found = best(trees, args.repeat, "job", config, 2, start)
            for tree, r in found.items():
                rows.append([f"64 starts, 2 processes, {start} parent", tree, f"{r['starts_seconds']:.2f}", f"{r['stats_seconds']:.2f}",
                             f"{r['cpu']:.2f}", f"{r.get('workers_cpu', float('nan')):.2f}", str(r["iterations"]),
                             f"{r['value']:.6g}"])  # fmt: skip
        print("\n".join("| " + " | ".join(row) + " |" for row in rows), f"(load {load()})", flush=True)
        out += ["", "64 starts of max_normal_force on the ellipsoid (1, 1, 3), PCWF mu 1.5, keep 5:", "", table(header, rows)]
    out += ["", f"Load average at the end {load()}; the benchmark took {time.perf_counter() - began:.0f} s."]
    text = "\n".join(out) + "\n"
    print("\n" + text)
    if args.markdown:
        args.markdown.write_text(text)


if __name__ == "__main__":
    main()
