"""Golden result files (tests/golden/): which configs they come from, and how a document is made.

Shared by the regenerator (``python -m scripts.regenerate_goldens``) and tests/test_golden.py,
which compares a fresh document against the committed file (tests/goldens.py: the tolerances).
"""

from __future__ import annotations

import json
from pathlib import Path

from graspplan.optimize import run_job
from graspplan.result import clean
from graspplan.spec import load_job

ROOT = Path(__file__).resolve().parents[1]
GOLDEN_DIR = ROOT / "tests" / "golden"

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
