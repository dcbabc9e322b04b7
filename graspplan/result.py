"""The result document (schema ``graspplan.result/1``) and atomic JSON output.

One ``to_json`` with a schema version, no NaN (non-finite values become ``null`` with the reason
beside them), stable key order, floats written with 12 significant digits so golden files do not
change with the last bits of floating point, and files written whole or not at all.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .spec import job_to_dict

SCHEMA = "graspplan.result/1"
DIGITS = 12


def clean(value):
    """Plain JSON data: numpy to Python, floats to 12 significant digits, non-finite to None."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return clean(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if not math.isfinite(value):
            return None
        return float(f"{value:.{DIGITS}g}")
    return value


def to_json(document: dict) -> str:
    """Serialise a document: cleaned, two-space indented, lists of numbers on one line."""
    return _dump(clean(document), 0) + "\n"


def _scalar(value) -> bool:
    return value is None or isinstance(value, (bool, int, float, str))


def _dump(value, level: int) -> str:
    pad, inner = "  " * level, "  " * (level + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_dump(v, level + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if all(_scalar(v) for v in value):
            return json.dumps(value, allow_nan=False)
        items = [inner + _dump(v, level + 1) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(value, allow_nan=False)


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` (with the usual
    file mode, not mkstemp's 0600), on any error it is removed: the file is whole or absent."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=directory)
    os.close(handle)
    try:
        yield temporary
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except FileNotFoundError:
            pass
        raise


def write_atomic(path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (temporary file in the same folder, then rename)."""
    with atomic_path(path) as temporary:
        with open(temporary, "w") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def contact_records(sample_points, normals, coords, template, roles=None) -> list[dict]:
    """CONTRACT.md contact records: point, outward normal, coords (when the surface has them), model."""
    records = []
    for i in range(len(sample_points)):
        record = {"point": sample_points[i], "normal": normals[i]}
        if coords is not None:
            record["coords"] = coords[i]
        model = template.models[i]
        record["model"] = model.value
        if model.value != "fpc":
            record["mu"] = template.mu[i]
        if model.value == "sfce":
            record["torsion_mu"] = template.torsion_mu[i]
        if roles is not None:
            record["role"] = roles[i]
        records.append(record)
    return records


def grasp_record(rank: int, quality, value: float, reason: str, contacts: list, analysis, search: dict) -> dict:
    """One ranked grasp in the result's shape."""
    record = {
        "rank": rank,
        "quality": {"name": quality.name, "value": value, "sense": quality.sense.value},
        "contacts": contacts,
        "metrics": analysis.metrics,
        "bounds": analysis.bounds,
        "force_closure": analysis.force_closure,
        "certificate": analysis.certificate,
        "search": search,
    }
    if reason or not math.isfinite(value):
        record["quality"]["reason"] = reason or "not finite"
    if analysis.reasons:
        record["reasons"] = analysis.reasons
    return record


def job_and_frame(job, problem) -> tuple:
    """The result's ``job`` (the job as understood, with the torque scale used) and ``frame``
    (centre of mass, torque scale, size) for a job run on ``problem``."""
    record = job_to_dict(job)
    record["torque_scale"] = problem.template.torque_scale
    frame = {
        "center_of_mass": problem.surface.center_of_mass,
        "torque_scale": problem.template.torque_scale,
        "size": problem.surface.size,
    }
    return record, frame


def result_document(job: dict, grasps: list, stats: dict, frame: dict | None = None, runs: list | None = None) -> dict:
    """The whole result: schema, job as understood, ranked grasps, stats (and runs when kept)."""
    document = {"schema": SCHEMA, "job": job}
    if frame is not None:
        document["frame"] = frame
    document["grasps"] = grasps
    document["stats"] = stats
    if runs is not None:
        document["runs"] = runs
    return document
