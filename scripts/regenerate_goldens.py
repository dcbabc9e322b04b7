"""Regenerate the golden result files from the example configs (review the diff before committing).
From the repository root:

    python -m scripts.regenerate_goldens            # every golden file
    python -m scripts.regenerate_goldens example4   # those whose name contains "example4"
"""

from __future__ import annotations

import sys

from graspplan.result import to_json, write_atomic

from .goldens import GOLDEN_CONFIGS, GOLDEN_DIR, ROOT, golden_document


def main(wanted: list[str]) -> None:
    for name, config in GOLDEN_CONFIGS.items():
        if wanted and not any(w in name for w in wanted):
            continue
        path = GOLDEN_DIR / f"{name}.json"
        write_atomic(path, to_json(golden_document(ROOT / config)))
        print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main(sys.argv[1:])
