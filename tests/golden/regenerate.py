"""Regenerate the golden result files from the example configs (review the diff before committing).

    python tests/golden/regenerate.py            # every golden file
    python tests/golden/regenerate.py example4   # those whose name contains "example4"
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE.parent))

from goldens import GOLDEN_CONFIGS, golden_document  # noqa: E402

from graspplan.result import to_json, write_atomic  # noqa: E402

if __name__ == "__main__":
    wanted = sys.argv[1:]
    for name, config in GOLDEN_CONFIGS.items():
        if wanted and not any(w in name for w in wanted):
            continue
        write_atomic(HERE / f"{name}.json", to_json(golden_document(ROOT / config)))
        print(f"wrote tests/golden/{name}.json")
