"""Tiny job files for the batch tests (a few starts, a few iterations: each runs in well under a second)."""

from __future__ import annotations

import json
from pathlib import Path

import yaml


def job_data(name=None, seed=0, radii=(1.0, 1.5, 2.0), starts=2, iterations=20, quality="simplified_analytic_center"):
    data = {
        "object": {"ellipsoid": {"radii": list(radii)}},
        "contacts": {"count": 3, "model": "pcwf", "mu": 0.5},
        "quality": quality,
        "search": {"starts": starts, "seed": seed, "max_iterations": iterations},
        "output": {"keep": 2},
    }
    if name is not None:
        data["name"] = name
    return data


def write_job(path: Path, **options) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(job_data(**options), sort_keys=False))
    return path


def write_jobs(folder: Path, count: int, **options) -> list[Path]:
    return [write_job(folder / f"job{index:02d}.yaml", name=f"job-{index:02d}", seed=index, **options) for index in range(count)]


def load_summary(outdir: Path) -> dict:
    return json.loads((outdir / "summary.json").read_text())


def statuses(outdir: Path) -> dict:
    return {row["name"]: row["status"] for row in load_summary(outdir)["jobs"]}


def results_without_time(outdir: Path) -> dict:
    """Every result document in ``outdir`` by file name, ``stats.seconds`` removed."""
    documents = {}
    for path in sorted(outdir.glob("*.json")):
        if path.name == "summary.json":
            continue
        document = json.loads(path.read_text())
        document["stats"].pop("seconds")
        documents[path.name] = document
    return documents
