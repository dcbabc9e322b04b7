"""Timing helpers the benchmark scripts share (each runs as ``python benchmarks/bench_x.py``, so this
folder is on ``sys.path``)."""

from __future__ import annotations

import statistics
import time


def median_times(function, repeat: int) -> tuple[float, float]:
    """``(wall, cpu)`` seconds of ``function()``: the medians of ``repeat`` calls."""
    walls, cpus = [], []
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        function()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)
