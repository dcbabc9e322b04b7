"""Small copies of the example jobs for the picture tests (few starts, few iterations, histories kept)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]


def grasp_configs() -> list[Path]:
    """Every grasp job in configs/ (fixture and servo jobs draw their own pictures)."""
    configs = []
    for path in sorted((ROOT / "configs").glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        if not any(key in data for key in ("fixture", "servo")):
            configs.append(path)
    return configs


def example_configs() -> list[Path]:
    """The paper's examples (configs/example*.yaml): optimised and drawn end to end."""
    return [path for path in grasp_configs() if path.name.startswith("example")]


def object_configs() -> list[Path]:
    """The other grasp jobs (mesh and CSG objects): drawn from contacts placed on the object,
    since their optimisation is too slow for the picture tests."""
    return [path for path in grasp_configs() if not path.name.startswith("example")]


def small_copy(config: Path, folder: Path, starts: int = 2, iterations: int = 10, history: bool = True) -> Path:
    """A copy of ``config`` in ``folder`` with few starts and iterations (relative paths kept valid)."""
    data = yaml.safe_load(config.read_text())
    search = dict(data.get("search") or {})
    search.update(starts=starts, max_iterations=min(iterations, search.get("max_iterations", iterations)))
    data["search"] = search
    data["output"] = {**(data.get("output") or {}), "keep": 2, "history": history}
    _absolute_paths(data, config.parent)
    path = folder / config.name
    path.write_text(yaml.safe_dump(data))
    return path


def _absolute_paths(value, base: Path):
    if isinstance(value, dict):
        for key, item in value.items():
            if key == "path" and isinstance(item, str):
                value[key] = str((base / item).resolve())
            else:
                _absolute_paths(item, base)
    elif isinstance(value, list):
        for item in value:
            _absolute_paths(item, base)


def read_png(path: Path) -> np.ndarray:
    from matplotlib.image import imread

    return imread(str(path))


def assert_picture(path: Path, width: int, height: int) -> None:
    """A PNG of exactly width x height pixels that is not one flat colour."""
    image = read_png(path)
    assert image.shape[:2] == (height, width), (path, image.shape)
    flat = image.reshape(-1, image.shape[2])
    assert np.any(flat != flat[0]), f"{path} is one flat colour"


def load(path: Path) -> dict:
    return json.loads(path.read_text())
