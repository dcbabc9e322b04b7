"""What the pictures cost beside the optimisation they draw.

    python benchmarks/bench_pictures.py [configs/example4_antipodal.yaml ...]

Prints a table: for each example job, the optimisation itself (run_job with histories kept, the
baseline) and, side by side in the same run, each figure of ``--plot`` and each output of
``render`` (time and ratio to the optimisation). The first figure pays matplotlib's import once;
it is measured after a warm-up so the rows compare drawing, not importing.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _time(function):
    began = time.perf_counter()
    value = function()
    return time.perf_counter() - began, value


def main(argv):
    from graspplan.optimize import run_job
    from graspplan.plots import traces_from_run
    from graspplan.plots.canvas import save_figure
    from graspplan.plots.flows import merit_figure, quality_figure
    from graspplan.plots.scene import best_view, grasp_scene, scene_glb, snapshot_png
    from graspplan.plots.trajectories import trajectory_figure
    from graspplan.spec import load_job

    configs = [Path(a) for a in argv] or sorted(ROOT.glob("configs/example*.yaml"))
    warm = new_warm_up()
    print(f"{'job':<26}{'part':<22}{'seconds':>10}{'x optimise':>12}")
    with tempfile.TemporaryDirectory() as folder:
        for config in configs:
            job = load_job(config)
            optimise, run = _time(lambda: run_job(job, str(config), config.parent, record=True))
            rows = [("optimise (baseline)", optimise)]
            data = traces_from_run(run)
            for name, make in (("quality figure", quality_figure), ("merit figure", merit_figure), ("trajectories figure", trajectory_figure)):
                seconds, figure = _time(lambda: make(data))
                if figure is None:
                    continue
                saved, _ = _time(lambda: save_figure(figure, Path(folder) / f"{name}.png"))
                rows.append((name, seconds + saved))
            best = data.grasps[0]
            models = [m.value for m in data.template.models]
            built, scene = _time(lambda: grasp_scene(data.surface, best.points, best.normals, models, data.template.mu))
            rows.append(("render: scene", built))
            rows.append(("render: GLB", _time(lambda: scene_glb(scene))[0]))
            rows.append(("render: PNG 800x600", _time(lambda: snapshot_png(scene, best_view(best.normals)))[0]))
            for part, seconds in rows:
                print(f"{job.name:<26}{part:<22}{seconds:>10.3f}{seconds / optimise:>11.2f}x")
    del warm


def new_warm_up():
    """Import matplotlib, mplot3d and trimesh and draw once, so no row pays the imports."""
    from graspplan.plots.canvas import figure_png, new_figure

    figure = new_figure(100, 100)
    figure.add_subplot(projection="3d")
    figure_png(figure)
    import trimesh  # noqa: F401

    return figure


if __name__ == "__main__":
    main(sys.argv[1:])
