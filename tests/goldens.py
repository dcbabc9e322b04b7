"""Golden result files: which configs they come from, and a tolerant comparison."""

from __future__ import annotations

import json
import math
from pathlib import Path

from graspplan.optimize import run_job
from graspplan.result import clean
from graspplan.spec import load_job

#: golden file name -> config (relative to the repository root)
GOLDEN_CONFIGS = {
    "example1_max_transfer": "configs/example1_max_transfer.yaml",
    "example2_max_normal_force": "configs/example2_max_normal_force.yaml",
    "example4_antipodal": "configs/example4_antipodal.yaml",
    "example5_symmetric": "configs/example5_symmetric.yaml",
    "example3_min_analytic_center": "configs/example3_min_analytic_center.yaml",
}

#: keys whose values change from run to run (wall-clock time)
VOLATILE = {("stats", "seconds")}


def golden_document(config: Path) -> dict:
    """The result document of a config, cleaned as it is written, volatile keys dropped."""
    run = run_job(load_job(config), str(config), config.parent)
    document = json.loads(json.dumps(clean(run.document)))
    for section, key in VOLATILE:
        document.get(section, {}).pop(key, None)
    return document


def differences(actual, expected, path="", rtol=1e-6, atol=1e-9):
    """Every place where two JSON documents differ beyond the tolerances (a list of strings)."""
    found = []
    if isinstance(expected, dict):
        if not isinstance(actual, dict) or list(actual) != list(expected):
            return [f"{path}: keys {list(actual) if isinstance(actual, dict) else type(actual).__name__} != {list(expected)}"]
        for key in expected:
            found += differences(actual[key], expected[key], f"{path}.{key}", rtol, atol)
    elif isinstance(expected, list):
        if not isinstance(actual, list) or len(actual) != len(expected):
            return [f"{path}: length differs"]
        for i, (a, e) in enumerate(zip(actual, expected)):
            found += differences(a, e, f"{path}[{i}]", rtol, atol)
    elif isinstance(expected, float) and isinstance(actual, (int, float)) and not isinstance(actual, bool):
        if not math.isclose(actual, expected, rel_tol=rtol, abs_tol=atol):
            found.append(f"{path}: {actual} != {expected}")
    elif actual != expected:
        found.append(f"{path}: {actual!r} != {expected!r}")
    return found
