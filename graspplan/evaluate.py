"""``graspplan evaluate``: metrics and certificates of given contact sets, without optimisation.

The contacts file (CONTRACT.md) holds ``{"grasps": [{"contacts": [...]}, ...]}``; each contact is
given by ``point`` plus outward unit ``normal`` (object frame), or by surface ``coords``. A result
file is also a contacts file: its other keys (rank, quality, metrics, the contacts' model and
friction, ...) are read past, and the job's contact model, friction and torque scale are used.
Every value is checked, and a bad one is a :class:`~graspplan.errors.SpecError` naming the file
and the key path (``grasps[0].contacts[1].normal``).
"""

from __future__ import annotations

import json
import math
import multiprocessing
import signal
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import quality as quality_registry
from .analysis import analyse, applicable_metrics
from .checks import ValueCheckError, check_vector
from .errors import SpecError, SurfaceError
from .problem import ContactTemplate, build_problem
from .result import contact_records, job_and_frame, result_document
from .spec import Job
from .spec.suggest import unknown_name
from .surfaces.build import surface_deviation, tolerance_size
from .tolerances import DEFAULT, Tolerances
from .limits import MAX_CONTACTS

#: keys a contact entry may carry (those of a result file's contacts are read past)
_CONTACT_KEYS = {"point", "normal", "coords", "model", "mu", "torsion_mu", "role"}


def _numbers(value, count: int, file: str, key: str) -> np.ndarray:
    try:
        return check_vector(value, count, key)
    except ValueCheckError as error:
        detail = f" ({error.key[len(key):]}: {error.message})" if error.key != key else ""
        raise SpecError(file, key, f"must be a list of {count} numbers{detail}") from None


def load_contacts_file(path) -> list:
    """The raw grasps of a contacts (or result) file: a list of lists of contact dicts."""
    path = Path(path)
    file = str(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(file, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise SpecError(file, "", f"cannot read: {error}") from None
    except json.JSONDecodeError as error:
        raise SpecError(file, "", f"not valid JSON (line {error.lineno})") from None
    except RecursionError:
        raise SpecError(file, "", "nested too deeply to be a contacts file") from None
    if not isinstance(data, dict):
        raise SpecError(file, "", "a contacts file must be a JSON object with a list of grasps")
    grasps = data.get("grasps")
    if not isinstance(grasps, list) or not grasps:
        raise SpecError(file, "grasps", "a non-empty list of grasps is needed")
    out = []
    for g, grasp in enumerate(grasps):
        if not isinstance(grasp, dict) or "contacts" not in grasp:
            raise SpecError(file, f"grasps[{g}]", "a grasp needs its list of contacts")
        contacts = grasp["contacts"]
        if not isinstance(contacts, list) or not contacts:
            raise SpecError(file, f"grasps[{g}].contacts", "a non-empty list of contacts is needed")
        if len(contacts) > MAX_CONTACTS:
            raise SpecError(file, f"grasps[{g}].contacts", f"{len(contacts)} contacts, at most {MAX_CONTACTS} are accepted")
        for c, entry in enumerate(contacts):
            where = f"grasps[{g}].contacts[{c}]"
            if not isinstance(entry, dict):
                raise SpecError(file, where, "a contact must be an object with point and normal, or coords")
            unknown = sorted(set(entry) - _CONTACT_KEYS)
            if unknown:
                raise SpecError(file, f"{where}.{unknown[0]}", "unknown key")
        out.append(contacts)
    return out


def contact_sample(surface, entries: list, file: str, where: str, tolerances: Tolerances = DEFAULT):
    """Points and outward normals (object frame) of one grasp's contact entries.

    A contact given by ``point`` and ``normal`` must lie on the surface: within
    ``tolerances.surface_distance`` x the object's size (:func:`tolerance_size`) of it, its normal
    within ``tolerances.surface_normal_degrees`` of the surface's. A contact that also gives
    ``coords`` must agree with the point and normal there.
    """
    points, normals = [], []
    given = []  # (index, key) of the contacts given by point and normal: checked together below
    size = tolerance_size(surface)
    limit = tolerances.surface_distance * size
    for c, entry in enumerate(entries):
        key = f"{where}.contacts[{c}]"
        if "point" in entry or "normal" in entry:
            if "point" not in entry or "normal" not in entry:
                missing = "normal" if "point" in entry else "point"
                raise SpecError(file, f"{key}.{missing}", "required key is missing (point and normal go together)")
            point = _numbers(entry["point"], 3, file, f"{key}.point")
            normal = _numbers(entry["normal"], 3, file, f"{key}.normal")
            length = float(np.linalg.norm(normal))
            if abs(length - 1.0) > 1e-6:
                raise SpecError(file, f"{key}.normal", f"must be a unit vector (|n| = {length:.6g})")
            normal = normal / length
            if "coords" in entry:
                if not surface.has_coords:
                    raise SpecError(file, f"{key}.coords", "this surface has no coordinates: give point and normal")
                there = surface.at_coords(_numbers(entry["coords"], 2, file, f"{key}.coords")[None, :])
                gap = float(np.linalg.norm(there.points[0] - point))
                if not gap <= limit:
                    raise SpecError(file, f"{key}.coords", f"disagree with point: the surface point there is {gap:.6g} away (tolerance {limit:.3g})")
            given.append((len(points), key))
            points.append(point)
            normals.append(normal)
        elif "coords" in entry:
            if not surface.has_coords:
                raise SpecError(file, f"{key}.coords", "this surface has no coordinates: give point and normal")
            coords = _numbers(entry["coords"], 2, file, f"{key}.coords")
            sample = surface.at_coords(coords[None, :])
            if not np.all(np.isfinite(sample.points)) or not np.all(np.isfinite(sample.normals)):
                raise SpecError(file, f"{key}.coords", "give no point on the surface")
            points.append(sample.points[0])
            normals.append(sample.normals[0])
        else:
            raise SpecError(file, key, "a contact needs point and normal, or coords")
    points, normals = np.array(points), np.array(normals)
    if given:
        _check_on_surface(surface, points, normals, given, file, limit, size, tolerances)
    return points, normals


def _check_on_surface(surface, points, normals, given, file: str, limit: float, size: float, tolerances: Tolerances) -> None:
    """The contacts ``given`` (index, key) lie on the surface: one projection for all of them (a
    mesh's closest-point query costs the same for one point as for many), the first bad one named."""
    rows = [index for index, _ in given]
    try:
        distance, angle = surface_deviation(surface, points[rows], normals[rows])
    except SurfaceError:
        for index, key in given:  # name the contact that cannot be placed
            try:
                surface_deviation(surface, points[index][None, :], normals[index][None, :])
            except SurfaceError as error:
                raise SpecError(file, f"{key}.point", f"cannot be placed on the object ({error})") from None
        raise
    for (_, key), gap, turn in zip(given, distance, angle):
        if not gap <= limit:
            raise SpecError(
                file, f"{key}.point",
                f"is {gap:.6g} from the object's surface (tolerance {tolerances.surface_distance:g} x size {size:.6g};"
                " see --surface-tolerance)",
            )
        if not math.degrees(turn) <= tolerances.surface_normal_degrees:
            raise SpecError(
                file, f"{key}.normal",
                f"is {math.degrees(turn):.6g} degrees from the surface normal (tolerance "
                f"{tolerances.surface_normal_degrees:g} degrees; see --normal-tolerance)",
            )


#: ``reasons.bounds`` of a grasp evaluated without brackets (``graspplan evaluate --no-bounds``);
#: ``bounds`` is then null and ``verify`` lists the brackets as not checked
NOT_BRACKETED = "not bracketed (evaluate --no-bounds): the epsilon values are the search's, without a certified interval"

#: where a bad --metrics value comes from, for the one-line error
COMMAND_LINE = "command line"


def metric_names(names, models, file: str = COMMAND_LINE, task=None) -> list:
    """The metrics to compute: every applicable one, or the named ones (each checked); the task
    metrics apply with the job's ``task`` wrenches."""
    if names is None:
        return applicable_metrics(models, task)
    available = quality_registry.names()
    for name in names:
        if name not in available:
            raise SpecError(file, "--metrics", unknown_name("metric", name, available))
        reason = quality_registry.get(name, task=task).applicable(models)
        if reason:
            raise SpecError(file, "--metrics", reason)
    return list(names)


def evaluate_job(
    job: Job,
    contacts_path,
    file: str = "<job>",
    base_dir: Path | None = None,
    metrics=None,
    tolerances: Tolerances = DEFAULT,
    bounds: bool = True,
    workers: int = 1,
) -> dict:
    """The result document of ``graspplan evaluate`` (grasps in the contacts file's order).

    Parameters
    ----------
    job : Job
        Gives the object, the contact model and friction, the torque scale.
    contacts_path : path
        The contacts (or result) file.
    metrics : list of str, optional
        Metric names; every applicable metric by default.
    tolerances : Tolerances, optional
        ``surface_distance`` and ``surface_normal_degrees``: how far given contacts may be from
        the object (:func:`contact_sample`); the metrics and certificates are computed with them.
    bounds : bool, optional
        False skips the certified brackets (``--no-bounds``): each grasp's ``bounds`` is null with
        ``reasons.bounds`` saying the values are not bracketed.
    workers : int, optional
        Processes to evaluate on (:func:`_evaluate_on_pool`: chunks of grasps, the results in the
        contacts file's order, the document built whole in this process).
    """
    began = time.perf_counter()
    if job.contacts is None:
        raise SpecError(file, "fixture", "evaluate takes a grasp job (with a contacts section), not a fixture job")
    problem = build_problem(job, file, base_dir, tolerances)
    raw = load_contacts_file(contacts_path)
    settings = _Settings(str(contacts_path), metrics, tolerances, bounds)
    if workers > 1 and len(raw) > 1:
        grasps = _evaluate_on_pool(job, file, base_dir, raw, settings, workers)
    else:
        grasps = evaluate_grasps(problem, job, raw, 0, settings)
    job_record, frame = job_and_frame(job, problem)
    stats = {"grasps": len(grasps), "seconds": round(time.perf_counter() - began, 3)}
    return result_document(job_record, grasps, stats, frame)


@dataclass(frozen=True)
class _Settings:
    """What every grasp of one ``evaluate`` run shares (sent to the pool's workers)."""

    contacts_file: str
    metrics: list | None
    tolerances: Tolerances
    bounds: bool


def evaluate_grasps(problem, job: Job, raw: list, first: int, settings: _Settings) -> list:
    """The records of the grasps ``raw`` (contact entry lists), the first being
    ``grasps[first]`` of the contacts file (so an error names the file's own index)."""
    surface = problem.surface
    spec = job.contacts
    cfile = settings.contacts_file
    grasps = []
    for offset, entries in enumerate(raw):
        g = first + offset
        where = f"grasps[{g}]"
        points, normals = contact_sample(surface, entries, cfile, where, settings.tolerances)
        k = len(points)
        template = ContactTemplate(
            models=(problem.template.models[0],) * k,
            mu=np.full(k, spec.mu or 0.0),
            torsion_mu=np.full(k, spec.torsion_mu or 0.0),
            torque_scale=problem.template.torque_scale,
            groups=(0,) * k,
        )
        names = metric_names(settings.metrics, template.models, task=problem.task)
        contacts = template.contacts(points, normals, surface.center_of_mass)
        quality = problem.quality
        brackets = job.output.bounds if settings.bounds else "none"
        analysis = analyse(contacts, names, brackets, compiled=problem.compiled, tolerances=settings.tolerances, task=problem.task,
                           quality=quality.name)
        coords = surface.coords_of(points) if surface.has_coords else None
        record = {"rank": g + 1}
        if quality.name in analysis.metrics:
            value = analysis.metrics[quality.name]
            record["quality"] = {"name": quality.name, "value": value, "sense": quality.sense.value}
            if value is None:
                record["quality"]["reason"] = analysis.reasons.get(quality.name, "not finite")
        record.update(
            {
                "contacts": contact_records(points, normals, coords, template),
                "metrics": analysis.metrics,
                "bounds": analysis.bounds if settings.bounds else None,
                "force_closure": analysis.force_closure,
                "certificate": analysis.certificate,
            }
        )
        reasons = dict(analysis.reasons) if settings.bounds else {**analysis.reasons, "bounds": NOT_BRACKETED}
        if reasons:
            record["reasons"] = reasons
        grasps.append(record)
    return grasps


#: grasps per pool task: the chunks are small enough to balance the cores, large enough that a
#: task's pickling is a small part of its cost
CHUNKS_PER_WORKER = 4
_WORKER: dict = {}


def _worker_setup(job: Job, file: str, base_dir, tolerances: Tolerances) -> None:
    """A pool worker builds the job's problem (surface, quality) once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    _WORKER["problem"] = build_problem(job, file, base_dir, tolerances)
    _WORKER["job"] = job


def _worker_chunk(task) -> list:
    first, raw, settings = task
    return evaluate_grasps(_WORKER["problem"], _WORKER["job"], raw, first, settings)


def _evaluate_on_pool(job: Job, file: str, base_dir, raw: list, settings: _Settings, workers: int) -> list:
    """The grasps' records from ``workers`` processes, chunk by chunk, in the file's order. The
    first bad grasp (in the file's order) raises its own one-line error here; nothing is written
    by the workers."""
    workers = max(1, min(workers, len(raw)))
    size = max(1, math.ceil(len(raw) / (workers * CHUNKS_PER_WORKER)))
    tasks = [(first, raw[first : first + size], settings) for first in range(0, len(raw), size)]
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
    context = multiprocessing.get_context(method)
    grasps = []
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_worker_setup, initargs=(job, file, base_dir, settings.tolerances)) as pool:
        try:
            for records in pool.map(_worker_chunk, tasks):
                grasps.extend(records)
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return grasps


def parse_metric_list(text: str | None):
    """``"a,b"`` to ``["a", "b"]`` (None stays None: every applicable metric)."""
    if text is None:
        return None
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise SpecError(COMMAND_LINE, "--metrics", "give at least one metric name")
    return names

