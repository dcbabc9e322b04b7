"""The JSON Schemas (draft 2020-12) of graspplan's documents, built from the code (graspplan/schemas/).

``python -m scripts.make_schemas`` writes them; tests/test_schemas.py fails when a committed file
differs from what this module builds, and validates every document the tests write against them.

Where the parts come from:

- the job file: pydantic's schema of :class:`graspplan.spec.Job` (every section, key, type, range and
  choice, ``additionalProperties: false`` everywhere, as the job loader refuses unknown keys);
  cross-field rules (exactly one surface, friction per model, ...) are the loader's, not the schema's;
- metric and quality names: the registry (:func:`graspplan.quality.names`); certificate keys and
  sources: :mod:`graspplan.verify`, which checks them; batch summary fields:
  :data:`graspplan.batch.summary.FIELDS`;
- the rest of the result, servo and summary documents: written out below, closed
  (``additionalProperties: false``) wherever the document's keys are fixed. A key the code writes
  and this module does not know makes the tests fail.

A grasp record takes sections beside its own keys (``fixture`` for layouts; ``gripper``, reserved);
a new section is a new entry in :data:`GRASP_SECTIONS` (docs/schemas.md, "Extending").
"""

from __future__ import annotations

import copy
import json

from pydantic import TypeAdapter

from graspplan.batch.plan import BATCH_KEY
from graspplan.batch.summary import FIELDS as SUMMARY_FIELDS
from graspplan.quality import names as registry_names
from graspplan.result import SCHEMA as RESULT_SCHEMA
from graspplan.servo import SCHEMA as SERVO_SCHEMA
from graspplan.spec import Job
from graspplan.verify import SOURCES, _NEGATIVE_KEYS, _POSITIVE_KEYS

DRAFT = "https://json-schema.org/draft/2020-12/schema"

NUMBER = {"type": "number"}
NUMBER_OR_NULL = {"type": ["number", "null"]}
INTEGER = {"type": "integer"}
COUNT = {"type": "integer", "minimum": 0}
STRING = {"type": "string"}
BOOLEAN = {"type": "boolean"}


def vector(length: int | None = 3, item=NUMBER) -> dict:
    schema = {"type": "array", "items": item}
    if length is not None:
        schema.update(minItems=length, maxItems=length)
    return schema


def closed(properties: dict, required=(), **extra) -> dict:
    return {"type": "object", "properties": properties, "required": list(required), "additionalProperties": False, **extra}


def series(item=NUMBER) -> dict:
    return vector(None, item)


# -- the job -----------------------------------------------------------------------------------------
def job_schema() -> dict:
    """Pydantic's schema of the job (validation mode): ``$defs`` and the job object itself."""
    return TypeAdapter(Job).json_schema(mode="validation")


def _job_parts() -> tuple[dict, dict]:
    """(the job's ``$defs``, the job object without them), for embedding under ``$defs``."""
    schema = copy.deepcopy(job_schema())
    return schema.pop("$defs", {}), schema


# -- the result ---------------------------------------------------------------------------------------
def _names() -> list[str]:
    return registry_names()


UNITS = closed({"length": STRING, "force": {"const": "N"}, "moment": STRING}, ["length", "force", "moment"])

CONTACT = closed(
    {
        "point": vector(),
        "normal": vector(),
        "coords": vector(None),
        "model": {"enum": ["fpc", "pcwf", "sfce"]},
        "mu": NUMBER,
        "torsion_mu": NUMBER,
        "role": {"enum": ["locator", "clamp"]},
    },
    ["point", "normal", "model"],
)


def certificate() -> dict:
    """A force-closure certificate (the keys :mod:`graspplan.verify` checks), or null."""
    positive = {key: NUMBER_OR_NULL for key in _POSITIVE_KEYS}
    positive.update(
        kind={"const": "force_closure"},
        internal_force=series(series()),  # per contact: its force coordinates (1 to 4 numbers)
        inscribed_radius=series(NUMBER_OR_NULL),
        epsilon_lower_bounds={"type": "object", "propertyNames": {"enum": _names()}, "additionalProperties": NUMBER_OR_NULL},
    )
    negative = {key: NUMBER_OR_NULL for key in _NEGATIVE_KEYS}
    negative.update(kind={"const": "not_force_closure"}, source={"enum": list(SOURCES)}, direction=vector(6),
                    polar_margin=series(NUMBER_OR_NULL))
    return {
        "oneOf": [
            closed(positive, list(_POSITIVE_KEYS)),
            closed(negative, list(_NEGATIVE_KEYS)),
            {"type": "null"},
        ]
    }


HINT = closed(
    {
        "stationarity": NUMBER_OR_NULL,
        "verdict": {"enum": ["nearly_stationary", "still_moving", "kink", "unknown"]},
        "reading": STRING,
    },
    ["stationarity", "verdict", "reading"],
)

SEARCH = closed(
    {
        "start": COUNT,
        "iterations": COUNT,
        "converged": BOOLEAN,
        "reason": {"enum": ["gradient_tolerance", "value_tolerance", "target_reached", "max_iterations",
                            "line_search_failed", "inner_solve_failed"]},
        "phase_one_iterations": COUNT,
        "flow_value": NUMBER_OR_NULL,
        "hint": HINT,
    },
    ["start", "iterations", "converged", "reason"],
)

#: a fixture layout's own section (docs/fixtures.md); its parts are keyed by the job's own names
#: (wrenches, key points), so below the first level they are open
FIXTURE = closed(
    {
        "admissible": series(BOOLEAN),  # per contact: inside its allowed regions
        "form_closure": {"type": "object"},
        "loading": {"type": "object"},
        "access": {"type": "array", "items": {"type": "object"}},
        "clamping": {"type": "object"},
        "positioning": {"type": "object"},
    },
)

#: sections a job kind adds to a grasp record, beside the record's own keys (docs/schemas.md)
_BOX = closed({"name": STRING, "box": closed({"extents": vector(), "transform": vector(4, vector(4))}, ["extents", "transform"])},
              ["name", "box"])

#: a gripper job's grasp: the gripper's pose, width, clearance and collision boxes (docs/grippers.md)
GRIPPER = closed(
    {
        "width": NUMBER, "approach": vector(), "closing": vector(),
        "pose": closed({"position": vector(), "quaternion_xyzw": vector(4), "matrix": vector(4, vector(4))},
                       ["position", "quaternion_xyzw", "matrix"]),
        "collision_free": BOOLEAN, "clearance": NUMBER_OR_NULL, "required_clearance": NUMBER,
        "free_approaches": COUNT, "approaches": COUNT, "geometry": vector(None, _BOX), "pads": vector(None, _BOX),
    },
    ["width", "approach", "closing", "pose", "collision_free", "clearance", "geometry"],
)

#: a grasp with fingertip access cylinders (``fingers:``, docs/jobs.md)
FINGERS = closed(
    {"access": vector(None, closed({"free": BOOLEAN, "obstruction_height": NUMBER_OR_NULL}, ["free"])),
     "least_spacing": NUMBER, "spacing": NUMBER},
    ["access"],
)

GRASP_SECTIONS = {
    "fixture": FIXTURE,
    "gripper": GRIPPER,
    "fingers": FINGERS,
}


def grasp() -> dict:
    names = _names()
    sense = {"enum": ["maximise", "minimise"]}
    return closed(
        {
            "rank": {"type": "integer", "minimum": 1},
            "tied_with": vector(None, {"type": "integer", "minimum": 1}),
            "rank_note": STRING,
            "quality": closed({"name": {"enum": names}, "value": NUMBER_OR_NULL, "sense": sense, "reason": STRING},
                              ["name", "value", "sense"]),
            "contacts": {"type": "array", "items": {"$ref": "#/$defs/contact"}},
            "metrics": {"type": "object", "propertyNames": {"enum": names}, "additionalProperties": NUMBER_OR_NULL},
            # null: evaluate --no-bounds (reasons.bounds says the values are not bracketed)
            "bounds": {"type": ["object", "null"], "propertyNames": {"enum": names}, "additionalProperties": vector(2, NUMBER_OR_NULL)},
            "force_closure": {"type": ["boolean", "null"]},
            "certificate": {"$ref": "#/$defs/certificate"},
            "search": SEARCH,
            "reasons": {"type": "object", "propertyNames": {"enum": [*names, "certificate", "force_closure", "bounds"]},
                        "additionalProperties": STRING},
            **GRASP_SECTIONS,
        },
        # quality: absent from evaluate's grasps when --metrics leaves the job's quality out
        ["rank", "contacts", "metrics", "bounds", "force_closure", "certificate"],
    )


FLOW = closed(
    {"iterations": COUNT, "reason": SEARCH["properties"]["reason"], "value": series(NUMBER_OR_NULL),
     "coords": series(series(vector(None))), "points": series(series(vector()))},
    ["iterations", "reason"],
)

RUN = closed({"start": COUNT, "ok": BOOLEAN, "error": STRING, "phase_one": FLOW, "flow": FLOW}, ["start", "ok"])


def _document(title: str, schema_name: str, properties: dict, required: list, defs: dict, description: str) -> dict:
    job_defs, job = _job_parts()
    return {
        "$schema": DRAFT,
        "title": title,
        "description": description,
        "type": "object",
        "properties": {"schema": {"const": schema_name}, "graspplan_version": STRING, "job": {"$ref": "#/$defs/Job"},
                       "units": {"$ref": "#/$defs/units"}, **properties},
        "required": ["schema", "graspplan_version", "job", "units", *required],
        "additionalProperties": False,
        "$defs": {**job_defs, "Job": job, "units": UNITS, **defs},
    }


#: what graspplan batch adds to each result (and servo result) it writes (docs/batch.md)
BATCH_BLOCK = closed({"content_hash": STRING, "kind": STRING, "best_quality": NUMBER_OR_NULL,
                      "force_closure": {"type": ["boolean", "null"]}}, ["content_hash", "kind"])


#: the certified global search's bounds (``search.method: global``, docs/global.md)
GLOBAL = closed(
    {
        # upper and gap are null (infinite) only for max_normal_force when no grasp is force closure
        "lower": NUMBER, "upper": NUMBER_OR_NULL, "gap": NUMBER_OR_NULL, "proven": BOOLEAN, "boxes": COUNT,
        "seconds": NUMBER, "target_gap": NUMBER, "stopped": {"enum": ["gap", "nodes", "time", "exhausted"]},
        "open_boxes": COUNT, "flows": COUNT, "symmetries": vector(None, STRING),
        # epsilon_l1 and max_normal_force: box centres solved, incumbents bracketed
        "solves": COUNT, "brackets": COUNT,
        # a box's bound: "lower" (the simplified functions) or "radius" with its "directions"
        # (epsilon_l1, max_normal_force: a bound of r over the box and the wrench directions giving it)
        "pruned": vector(None, closed({"lo": vector(None), "hi": vector(None), "lower": NUMBER, "radius": NUMBER,
                                       "directions": vector(None, vector(6))}, ["lo", "hi"])),
    },
    ["lower", "upper", "gap", "proven", "boxes", "seconds"],
)


def result_schema() -> dict:
    properties = {
        # mesh_repairs: what loading did to the mesh (a fold backed off, holes filled: docs/meshes.md)
        "frame": closed({"center_of_mass": vector(), "torque_scale": NUMBER, "size": NUMBER, "mesh_repairs": vector(None, STRING)},
                        ["center_of_mass", "torque_scale", "size"]),
        "global": GLOBAL,
        "grasps": {"type": "array", "items": {"$ref": "#/$defs/grasp"}},
        # counts and times; a job kind adds its own counts (fixture layouts: not_holding)
        "stats": {"type": "object", "additionalProperties": NUMBER},
        "runs": {"type": "array", "items": RUN},
        BATCH_KEY: BATCH_BLOCK,
    }
    defs = {"contact": CONTACT, "certificate": certificate(), "grasp": grasp()}
    return _document("graspplan result", RESULT_SCHEMA, properties, ["grasps", "stats"], defs,
                     "What graspplan optimize and graspplan evaluate write (docs/jobs.md, docs/schemas.md).")


def servo_schema() -> dict:
    per_contact = closed(
        {"object_coords": series(vector(2)), "finger_coords": series(vector(2)), "point": series(vector()),
         "rolling_velocity": series(vector(2)), "finger_velocity": series(vector(6)),  # twist: linear, angular
         "angle": series(), "force": series()},
        ["object_coords", "finger_coords", "angle", "rolling_velocity", "finger_velocity", "force", "point"],
    )
    residuals = closed({key: series() for key in ("distance", "normal", "frame")}, ["distance", "normal", "frame"])
    properties = {
        "series": closed(
            {"t": series(), "g3": series(), "object": closed({"position": series(vector()), "rotation": series(vector())},
                                                           ["position", "rotation"]),
             "contacts": {"type": "array", "items": per_contact}, "distance": series(), "perimeter": series(),
             "residuals": residuals},
            ["t", "g3", "object", "contacts", "residuals"],
        ),
        "final": closed(
            {"contacts": {"type": "array", "items": closed({"point": vector(), "normal": vector(), "coords": vector(None)},
                                                            ["point", "normal", "coords"])},
             "g3": NUMBER, "time": NUMBER,
             "max_residuals": closed({key: NUMBER for key in ("distance", "normal", "frame")}, ["distance", "normal", "frame"]),
             "engine": {"enum": ["compiled", "reference"]}},
            ["contacts", "g3", "time", "max_residuals", "engine"],
        ),
        BATCH_KEY: BATCH_BLOCK,
    }
    return _document("graspplan servo result", SERVO_SCHEMA, properties, ["series", "final"], {},
                     "What graspplan servo writes (docs/servo.md, docs/schemas.md).")


def batch_summary_schema() -> dict:
    from graspplan.batch.summary import DONE, FAILED, INTERRUPTED, SKIPPED, SCHEMA

    statuses = [DONE, SKIPPED, FAILED, INTERRUPTED]
    row_types = {
        "file": STRING, "name": STRING, "kind": STRING, "status": {"enum": statuses},
        "result": {"type": ["string", "null"]}, "best_quality": NUMBER_OR_NULL, "force_closure": {"type": ["boolean", "null"]},
        "seconds": NUMBER_OR_NULL, "error": STRING, "content_hash": STRING,
    }
    row = closed({field: row_types.get(field, {}) for field in SUMMARY_FIELDS}, list(SUMMARY_FIELDS))
    return {
        "$schema": DRAFT,
        "title": "graspplan batch summary",
        "description": "summary.json of graspplan batch (docs/batch.md, docs/schemas.md).",
        **closed(
            {
                "schema": {"const": SCHEMA},
                "graspplan_version": STRING,
                "graspplan": STRING,
                "engine": STRING,
                "interrupted": BOOLEAN,
                "seconds": NUMBER,
                "totals": closed({key: COUNT for key in ["jobs", *statuses]}, ["jobs", *statuses]),
                "jobs": {"type": "array", "items": row},
            },
            ["schema", "graspplan_version", "graspplan", "engine", "interrupted", "seconds", "totals", "jobs"],
        ),
    }


def job_file_schema() -> dict:
    schema = job_schema()
    return {"$schema": DRAFT, "title": "graspplan job file",
            "description": "A job file (YAML, read as JSON data): docs/jobs.md, docs/schemas.md. The loader also checks "
                           "rules between keys (exactly one surface, friction per contact model) that the schema does not.",
            **schema}


BUILDERS = {
    "job.schema.json": job_file_schema,
    "result.schema.json": result_schema,
    "servo.schema.json": servo_schema,
    "batch-summary.schema.json": batch_summary_schema,
}


def text(name: str) -> str:
    """The file's text: keys in the order built above, two-space indent."""
    return json.dumps(BUILDERS[name](), indent=2, ensure_ascii=False) + "\n"
