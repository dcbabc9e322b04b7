"""Paper Example 3 (g3 from the paper's start): phase one carries the grasp into force closure."""

from __future__ import annotations

import json
from pathlib import Path

from graspplan.multistart import PHASE_ONE_TARGET
from graspplan.verify import verify_result

ROOT = Path(__file__).resolve().parents[1]


def test_example3_golden_moves_from_outside_into_force_closure():
    document = json.loads((ROOT / "tests" / "golden" / "example3_min_analytic_center.json").read_text())
    run = document["runs"][0]
    margins, values = run["phase_one"]["value"], run["flow"]["value"]
    assert margins[0] < 0 < PHASE_ONE_TARGET <= margins[-1]  # phase one: not force closure -> force closure
    assert run["phase_one"]["reason"] == "target_reached"
    assert all(b <= a for a, b in zip(values, values[1:]))  # g3 decreases monotonically
    assert values[-1] < 0.2 * values[0]
    grasp = document["grasps"][0]
    assert grasp["force_closure"] and grasp["quality"]["value"] == values[-1]
    assert document["job"]["contacts"]["mu"] == 0.5
    assert verify_result(document).ok
