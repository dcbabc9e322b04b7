"""Fuzzing job files through the CLI's job loading (hypothesis): random mutations of the shipped
configs (wrong types, NaN, infinities, huge integers, unknown and missing keys, YAML 1.1 spellings,
duplicated lines, random bytes, deep nesting) must give exit code 0 or 2, and on 2 exactly one
stderr line naming the file; never a traceback.

Nothing is optimised: ``optimize``'s runner is replaced by the checks it makes before its search
(the problem is built for parametric objects, a mesh file is read, a servo section is checked), so
each input costs milliseconds. Examples are derandomised (the same inputs every run); run with
``--hypothesis-show-statistics`` to see how many were tried.
"""

from __future__ import annotations

import copy
import shutil
import tempfile
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import graspplan.jobs
from graspplan import job_yaml
from graspplan.cli.main import app

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {path.name: job_yaml.load(path.read_text()) for path in sorted((ROOT / "configs").glob("*.yaml"))}
BASE = Path(tempfile.mkdtemp(prefix="graspplan-fuzz-"))
FOLDER = BASE / "configs"  # the configs name their meshes ../meshes/...
FOLDER.mkdir()
(BASE / "meshes").symlink_to(ROOT / "meshes")
runner = CliRunner()

SETTINGS = {
    "deadline": None,
    "derandomize": True,
    "database": None,
    "suppress_health_check": [HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
}


def _checks_before_the_search(spec, file, base_dir, **options):
    """What the runners check before their first start, without the search."""
    from graspplan.problem import build_problem
    from graspplan.spec.servo import check_servo
    from graspplan.surfaces.mesh_loading import read_mesh

    kind = spec.object.kind
    if kind == "mesh":
        path = Path(spec.object.mesh.path)
        read_mesh(path if path.is_absolute() else Path(base_dir) / path)
    elif kind != "csg" and spec.contacts is not None:
        build_problem(spec, file, base_dir)
    if spec.servo is not None and spec.contacts is not None:
        check_servo(spec.servo, spec.contacts.count, file)
    return SimpleNamespace(document={"schema": "graspplan.result/1"})


@pytest.fixture(scope="module", autouse=True)
def _clean_up():
    yield
    shutil.rmtree(BASE, ignore_errors=True)


@pytest.fixture(autouse=True)
def _no_search(monkeypatch):
    for kind in ("optimize", "fixture"):
        monkeypatch.setitem(graspplan.jobs.RUNNERS, kind, _checks_before_the_search)


def _run(content: bytes, name: str = "fuzz.yaml") -> None:
    job = FOLDER / name
    job.write_bytes(content)
    result = runner.invoke(app, ["optimize", str(job)])
    assert "Traceback" not in result.stderr, result.stderr
    assert result.exit_code in (0, 2), (result.exit_code, result.stderr, content[:300])
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1, result.stderr
        assert lines[0].startswith(f"graspplan: {job}"), lines[0]


# -- values and mutations -------------------------------------------------------------------------
SPECIAL = st.sampled_from(
    ["auto", "1.0", "yes", "no", "on", "1:30", "1e-9", "5e-324", "", "~", "/dev/zero", "../../x.stl", "nan", ".inf",
     "pcwf", "sfce", "fpc", "max_transfer", "taubin", "locator", "clamp", "\x00", "é", "{", "[", "&a", "*a"]
)  # fmt: skip
SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-3, 20)
    | st.integers(-(2**70), 2**70)
    | st.sampled_from([0, -1, 10**9, 2**64, 10**400, -(10**400)])
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e300, 1e-7, float("nan"), float("inf"), -float("inf")])
    | st.text(max_size=12)
    | SPECIAL
)
VALUES = st.recursive(
    SCALARS,
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8) | SPECIAL, children, max_size=4),
    max_leaves=12,
)


def _places(data, prefix=()):
    """Every (container, key) in a document, in a stable order."""
    found = []
    if isinstance(data, dict):
        for key, value in data.items():
            found.append((data, key))
            found.extend(_places(value))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            found.append((data, index))
            found.extend(_places(value))
    return found


@st.composite
def mutated_jobs(draw) -> bytes:
    data = copy.deepcopy(CONFIGS[draw(st.sampled_from(sorted(CONFIGS)))])
    for _ in range(draw(st.integers(1, 3))):
        places = _places(data)
        operation = draw(st.sampled_from(["replace", "delete", "unknown", "wrap", "whole"]))
        if operation == "whole":
            data = draw(VALUES)
            continue
        if not places:
            continue
        container, key = draw(st.sampled_from(places))
        if operation == "replace":
            container[key] = draw(VALUES)
        elif operation == "delete":
            del container[key]
        elif operation == "wrap":
            container[key] = draw(st.sampled_from([[container[key]], {"x": container[key]}, [container[key]] * 3]))
        elif isinstance(container, dict):
            container[draw(st.text(min_size=1, max_size=10) | SPECIAL)] = draw(VALUES)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=draw(st.booleans())).encode()
    if draw(st.booleans()):  # text-level damage: duplicated lines (duplicate keys), bytes in, truncation
        lines = text.splitlines(keepends=True)
        edit = draw(st.sampled_from(["duplicate", "insert", "truncate", "swap"]))
        position = draw(st.integers(0, max(0, len(lines) - 1)))
        if edit == "duplicate" and lines:
            lines.insert(position, lines[position])
        elif edit == "insert":
            lines.insert(position, draw(st.binary(max_size=12)))
        elif edit == "truncate":
            lines = lines[:position]
        elif lines:
            lines[position] = lines[position].replace(b":", b"", 1)
        text = b"".join(lines)
    return text


@settings(max_examples=350, **SETTINGS)
@given(mutated_jobs())
def test_mutated_configs_exit_0_or_2_with_one_line(content):
    _run(content)


@settings(max_examples=150, **SETTINGS)
@given(st.binary(max_size=600) | st.text(max_size=300).map(str.encode))
def test_random_bytes_exit_2_with_one_line(content):
    _run(content)


@settings(max_examples=40, **SETTINGS)
@given(st.integers(1, 4000), st.sampled_from(["flow-list", "flow-map", "block-map", "block-list"]))
def test_deep_nesting_exits_2_with_one_line(depth, style):
    if style == "flow-list":
        text = "object: " + "[" * depth + "]" * depth
    elif style == "flow-map":
        text = "object: " + "{a: " * depth + "1" + "}" * depth
    elif style == "block-map":
        text = "".join("  " * i + f"k{i}:\n" for i in range(min(depth, 400))) + "  " * min(depth, 400) + "x: 1"
    else:
        text = "".join("  " * i + "-\n" for i in range(min(depth, 400))) + "  " * min(depth, 400) + "- 1"
    _run((text + "\n").encode())
