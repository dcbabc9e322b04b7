"""The job: YAML read with the one safe loader (:mod:`graspplan.job_yaml`) into frozen dataclasses,
validated strictly.

Every section is a frozen pydantic dataclass with ``extra="forbid"`` and strict types, so an
unknown key, a wrong type or an out-of-range value is a :class:`~graspplan.errors.SpecError`
naming the file and the dotted key path (``search.starts``). The shape is CONTRACT.md's.
"""

from __future__ import annotations

import math
from dataclasses import asdict, field, replace
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

import yaml
from pydantic import BeforeValidator, Field, TypeAdapter, ValidationError, model_validator
from pydantic.dataclasses import dataclass

from .. import job_yaml, limits
from ..errors import SpecError
from ..limits import MAX_DEPTH, MAX_JOB_BYTES, read_limited
from .fixture import FixtureSpec
from .fingers import FingersSpec
from .gripper import GripperSpec
from .task import TaskSpec
from .mesh import CsgSpec, MeshSpec
from .servo import ServoSpec
from .suggest import choices_at, did_you_mean, keys_at, unknown_key
from .types import CONFIG as _CONFIG
from .types import Bool, Float, Friction, Length, PositiveVector3


def _check_aspect(radii) -> None:
    if max(radii) > limits.MAX_ASPECT * min(radii):
        raise ValueError(f"the largest radius is more than {limits.MAX_ASPECT:g} times the smallest (got {list(radii)})")


def _torque_scale(value: Any):
    if value == "auto":
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError("must be a positive length or 'auto'")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"must be a positive length or 'auto' (got {value})")
    if not limits.MIN_LENGTH <= value <= limits.MAX_LENGTH:
        raise ValueError(f"must lie in [{limits.MIN_LENGTH:g}, {limits.MAX_LENGTH:g}] (got {value})")
    return float(value)


TorqueScale = Annotated[Union[float, str], BeforeValidator(_torque_scale)]


# -- object ------------------------------------------------------------------------------------
@dataclass(frozen=True, config=_CONFIG)
class SphereSpec:
    radius: Length


@dataclass(frozen=True, config=_CONFIG)
class EllipsoidSpec:
    radii: PositiveVector3

    @model_validator(mode="after")
    def _aspect(self):
        _check_aspect(self.radii)
        return self


@dataclass(frozen=True, config=_CONFIG)
class SuperquadricSpec:
    radii: PositiveVector3
    exponents: tuple[
        Annotated[float, Field(strict=True, ge=0.05, le=1.0)],
        Annotated[float, Field(strict=True, ge=0.05, le=1.0)],
    ]

    @model_validator(mode="after")
    def _aspect(self):
        _check_aspect(self.radii)
        return self


@dataclass(frozen=True, config=_CONFIG)
class ObjectSpec:
    """Exactly one surface."""

    sphere: Optional[SphereSpec] = None
    ellipsoid: Optional[EllipsoidSpec] = None
    superquadric: Optional[SuperquadricSpec] = None
    mesh: Optional[MeshSpec] = None
    csg: Optional[CsgSpec] = None

    @model_validator(mode="after")
    def _exactly_one(self):
        given = [name for name, value in asdict(self).items() if value is not None]
        if len(given) != 1:
            kinds = ", ".join(self.__dataclass_fields__)
            found = ", ".join(given) if given else "none"
            raise ValueError(f"exactly one surface is needed ({kinds}); found {found}")
        return self

    @property
    def kind(self) -> str:
        return next(name for name, value in asdict(self).items() if value is not None)


# -- contacts ----------------------------------------------------------------------------------
@dataclass(frozen=True, config=_CONFIG)
class ContactsSpec:
    count: Annotated[int, Field(strict=True, ge=1, le=limits.MAX_CONTACTS)]
    model: Literal["fpc", "pcwf", "sfce"]
    mu: Optional[Friction] = None
    torsion_mu: Optional[Friction] = None

    @model_validator(mode="after")
    def _friction(self):
        if self.model in ("pcwf", "sfce") and self.mu is None:
            raise ValueError(f"mu is required for {self.model} contacts")
        if self.model == "fpc" and self.mu is not None:
            raise ValueError("mu is not used by fpc (frictionless) contacts")
        if self.model == "sfce" and self.torsion_mu is None:
            raise ValueError("torsion_mu is required for sfce contacts")
        if self.model != "sfce" and self.torsion_mu is not None:
            raise ValueError(f"torsion_mu is only used by sfce contacts, not {self.model}")
        return self


# -- search and output -------------------------------------------------------------------------
@dataclass(frozen=True, config=_CONFIG)
class SearchSpec:
    starts: Annotated[int, Field(strict=True, ge=1, le=limits.MAX_STARTS)] = 16
    seed: Annotated[int, Field(strict=True, ge=0, le=limits.MAX_SEED)] = 0
    initial: Optional[tuple[Annotated[tuple[Float, ...], Field(max_length=3)], ...]] = None
    max_iterations: Annotated[int, Field(strict=True, ge=1, le=limits.MAX_ITERATIONS)] = 500
    tolerance: Annotated[float, Field(strict=True, ge=limits.MIN_TOLERANCE, le=limits.MAX_TOLERANCE, allow_inf_nan=False)] = 1e-9
    # docs/global.md: ``method: global`` adds a certified branch and bound after the flows; unset
    # keys stay out of the job record (so results of multi-start jobs do not change)
    method: Optional[Literal["multistart", "global"]] = None
    gap: Optional[Annotated[float, Field(strict=True, ge=limits.MIN_GLOBAL_GAP, le=limits.MAX_GLOBAL_GAP, allow_inf_nan=False)]] = None
    time_limit: Optional[Annotated[float, Field(strict=True, gt=0.0, le=limits.MAX_TIME_LIMIT, allow_inf_nan=False)]] = None

    @model_validator(mode="after")
    def _global_keys(self):
        if self.method != "global":
            given = [key for key in ("gap", "time_limit") if getattr(self, key) is not None]
            if given:
                raise ValueError(f"{' and '.join(given)} {'is' if len(given) == 1 else 'are'} only used with method: global")
        return self

    @property
    def global_gap(self) -> float:
        return limits.DEFAULT_GLOBAL_GAP if self.gap is None else self.gap

    @property
    def global_time_limit(self) -> float:
        return limits.DEFAULT_TIME_LIMIT if self.time_limit is None else self.time_limit


@dataclass(frozen=True, config=_CONFIG)
class OutputSpec:
    keep: Annotated[int, Field(strict=True, ge=1, le=limits.MAX_KEEP)] = 5
    history: Bool = False
    bounds: Literal["epsilon_l1", "all"] = "epsilon_l1"


@dataclass(frozen=True, config=_CONFIG)
class UnitsSpec:
    """The job's length unit, as a name (``mm``, ``m``, ``in``): written into the result's ``units``.
    Forces are in N, moments in N times this unit (docs/jobs.md, "Units"). graspplan converts
    nothing: the name says what the job's numbers mean."""

    length: Annotated[str, Field(strict=True, min_length=1, max_length=32, pattern=r"^[^\x00-\x1f\x7f]+$")]


# -- the job -----------------------------------------------------------------------------------
@dataclass(frozen=True, config=_CONFIG)
class Job:
    """A whole job, as understood (defaults filled in)."""

    object: ObjectSpec
    contacts: Optional[ContactsSpec] = field(default=None, kw_only=True)  # required unless fixture
    quality: str
    name: Optional[str] = None
    torque_scale: TorqueScale = "auto"
    search: SearchSpec = SearchSpec()
    output: OutputSpec = OutputSpec()
    servo: Optional[ServoSpec] = None
    fixture: Optional[FixtureSpec] = None  # docs/fixtures.md: the groups replace contacts
    units: Optional[UnitsSpec] = None  # docs/jobs.md, "Units"
    gripper: Optional[GripperSpec] = None  # docs/grippers.md: a parallel-jaw gripper holds the two contacts
    task: Optional[TaskSpec] = None  # docs/quality.md: wrenches the grasp must resist, and the task metrics
    fingers: Optional[FingersSpec] = None  # docs/jobs.md: fingertip access cylinders (3 or more contacts)

    @model_validator(mode="after")
    def _contacts_or_fixture(self):
        if (self.contacts is None) == (self.fixture is None):
            raise ValueError("give contacts (a grasp) or fixture (locators and clamps), exactly one of them")
        return self


def _check_gripper(job: Job, file) -> None:
    """A gripper holds the two contacts of a grasp with friction (a SpecError on ``gripper``);
    a task is a grasp's (fixtures state their own machining wrenches)."""
    if job.task is not None and (job.fixture is not None or job.servo is not None):
        raise SpecError(file, "task", "task wrenches belong to grasp jobs (a fixture states its own wrenches)")
    if job.fingers is not None:
        if job.contacts is None or job.contacts.count < 3 or job.gripper is not None:
            raise SpecError(file, "fingers", "fingertip access cylinders are for grasps of 3 or more contacts "
                                             "(a parallel-jaw gripper has its own boxes: gripper)")
    if job.gripper is None:
        return
    for section in ("fixture", "servo"):
        if getattr(job, section) is not None:
            raise SpecError(file, "gripper", f"a gripper job cannot have a {section} section")
    if job.contacts.count != 2 or job.contacts.model not in ("pcwf", "sfce"):
        raise SpecError(file, "gripper", "a parallel-jaw gripper needs contacts.count: 2 with model pcwf or sfce "
                                         f"(got {job.contacts.count} {job.contacts.model} contacts)")
    try:
        job.gripper.jaws
    except ValidationError as error:  # a preset scaled out of the limits
        raise SpecError(file, "gripper.scale", spec_error(file, error).message) from None


_JOB = TypeAdapter(Job)


def job_to_dict(job: Job) -> dict:
    """The job as plain data: name first, then keys in declaration order, unset options dropped."""
    data = _drop_none(asdict(job))
    return {"name": data.pop("name", None), **data}


def _drop_none(value):
    if isinstance(value, dict):
        return {k: _drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_drop_none(v) for v in value]
    return value


def key_path(loc) -> str:
    """Dotted key path from a pydantic error location: ``search.initial[1]``."""
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        elif isinstance(part, str) and (part.startswith("function-") or "[" in part):
            continue  # a validator or union branch, not a key
        else:
            path += ("." if path else "") + part
    return path


def spec_error(file, error: ValidationError) -> SpecError:
    """The first pydantic error as a one-line SpecError naming the key path (an unknown key first:
    a misspelt key also makes the key it stands for missing, and the misspelling is the news)."""
    errors = error.errors()
    unknown = [e for e in errors if e["type"] in ("unexpected_keyword_argument", "extra_forbidden")]
    first = (unknown or errors)[0]
    path = key_path(first["loc"])
    kind = first["type"]
    if kind in ("unexpected_keyword_argument", "extra_forbidden"):
        # the unknown key is the location's last part, whatever it holds (a key "[" is not a branch)
        prefix, key = key_path(first["loc"][:-1]), str(first["loc"][-1])
        return SpecError(file, f"{prefix}.{key}" if prefix else key, _unknown_key_message(first["loc"]))
    if kind == "missing_argument" or kind == "missing":
        return SpecError(file, path, "required key is missing")
    message = first["msg"]
    if message.startswith("Value error, "):
        message = message[len("Value error, ") :]
    given = first.get("input")
    if kind not in ("value_error",) and not isinstance(given, (dict, list, tuple)):
        shown = repr(given) if not isinstance(given, int) or abs(given) < 10**30 else f"an integer of {len(str(abs(given)))} digits"
        hint = did_you_mean(given, choices_at(Job, _keys_only(first["loc"]))) if kind == "literal_error" else ""
        message += f" (got {shown[:80]}{'...' if len(shown) > 80 else ''}{'; ' + hint[2:-1] if hint else ''})"
    if kind == "bool_type" and isinstance(given, str) and given.lower() in _YAML11_BOOLEANS:
        message += "; booleans are true and false"
    return SpecError(file, path, message)


def _keys_only(loc) -> tuple:
    """A pydantic location without its validator and union-branch parts (as :func:`key_path`)."""
    return tuple(p for p in loc if isinstance(p, int) or not (isinstance(p, str) and (p.startswith("function-") or "[" in p)))


def _unknown_key_message(loc) -> str:
    """"unknown key (did you mean 'starts'?)"; under ``object`` the key names a surface, and the
    known surfaces are listed (docs/jobs.md)."""
    path = _keys_only(loc[:-1]) + (str(loc[-1]),)
    allowed = keys_at(Job, path[:-1])
    if path[:-1] == ("object",):
        return unknown_key(path[-1], allowed, "surface", listed=True)
    return unknown_key(path[-1], allowed)


#: YAML 1.1 spellings of booleans that the job loader reads as strings (docs/jobs.md)
_YAML11_BOOLEANS = ("yes", "no", "on", "off", "y", "n")


def parse_job(data: Any, file: str = "<job>") -> Job:
    """Validate a job given as plain data (what :func:`graspplan.job_yaml.load` returns)."""
    if not isinstance(data, dict):
        raise SpecError(file, "", "a job must be a mapping of keys to values")
    limits.check_plain_sizes(data, file)
    try:
        job = _JOB.validate_python(data)
    except ValidationError as error:
        raise spec_error(file, error) from None
    _check_gripper(job, file)
    if job.name is None:
        job = replace(job, name=Path(file).stem)
    return job


def read_text(path, limit: int = MAX_JOB_BYTES, what: str = "job file") -> str:
    """A file's UTF-8 text; a missing, unreadable, non-regular, oversized or non-UTF-8 file is a
    SpecError naming it (nothing is opened before its ``stat`` says it is a regular file)."""
    path = Path(path)
    data = read_limited(path, limit, str(path), "", what)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise SpecError(path, "", f"not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start})") from None


def load_yaml(path) -> Any:
    """Read a job file with :class:`graspplan.job_yaml.JobLoader`; any problem is a one-line SpecError."""
    path = Path(path)
    text = read_text(path)
    try:
        return job_yaml.load(text)
    except job_yaml.DuplicateKeyError as error:
        line = error.problem_mark.line + 1
        raise SpecError(path, error.key, f"duplicate key at line {line} ({error.problem.split('(', 1)[1]}") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None)
        raise SpecError(path, "", f"not valid YAML{where}" + (f": {problem}" if problem else "")) from None
    except RecursionError:
        raise SpecError(path, "", f"not valid YAML: nested deeper than {MAX_DEPTH} levels") from None


def load_job(path) -> Job:
    """Load and validate a job file."""
    return parse_job(load_yaml(path), str(path))
