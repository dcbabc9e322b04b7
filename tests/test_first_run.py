"""First run: which jobs compile kernels, the notice before a cold compile, and numba's cache
when the package folder cannot be written (a system-wide or read-only install)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from graspplan.cli.main import app
from graspplan.jobs import compile_notice
from graspplan.quality.compiling import uses_kernels
from graspplan.spec import load_job

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "graspplan"

PROBE = """
import json, sys
import numpy as np
from graspplan.quality import compiling as kernels
from graspplan.quality.epsilon import kernels as compiled
a = np.ascontiguousarray(np.eye(6)[:3])
M = np.zeros((3, 3, 6))
D = np.ascontiguousarray(np.eye(6))
cached = kernels._dispatcher_cached(compiled.support_values)
values = compiled.support_values(a, M, D, compiled.L1)
print(json.dumps({
    "values": values.tolist(),
    "hits": sum(compiled.support_values.stats.cache_hits.values()),
    "misses": sum(compiled.support_values.stats.cache_misses.values()),
    "where": kernels.cache_directory(compiled, "support_values"),
    "cached": cached,
}))
"""


@pytest.mark.parametrize(
    "quality, compiled",
    [("max_normal_force", True), ("epsilon_l1", True), ("max_transfer", True), ("simplified_analytic_center", False),
     ("min_analytic_center", False), ("fc_margin", False), ("distance", False)],
)
def test_only_epsilon_searches_run_the_kernels(quality, compiled):
    assert uses_kernels(quality) is compiled


def test_the_main_job_compiles_nothing_and_says_nothing():
    assert compile_notice(load_job(ROOT / "configs" / "example5_symmetric.yaml")) is None


def test_a_job_without_kernels_never_imports_numba():
    """The epsilon metrics of a reported grasp, bracket included, on the reference path (what a g3
    or fc_margin job computes) load no numba: its import and first use cost about a second of a
    fresh process (docs/speed.md); a compiled support function does load it where the kernels
    are not built ahead (``GRASPPLAN_NATIVE=0``; tests/test_native.py: where they are, it does not)."""
    code = (
        "import sys, numpy as np\n"
        "from graspplan.analysis import analyse\n"
        "from graspplan.contacts import ContactSet\n"
        "from graspplan.quality import base\n"
        "base.names()\n"
        "u = np.array([[1.0, 0, 0], [-0.5, 0.8660254, 0], [-0.5, -0.8660254, 0]])\n"
        "report = analyse(ContactSet.uniform(u, u, 'pcwf', 0.5), compiled=False)\n"
        "assert report.metrics['epsilon_l1'] > 0 and report.force_closure, report.metrics\n"
        "assert 'numba' not in sys.modules\n"
        "from graspplan.quality.epsilon.support_function import Budget, SupportFunction\n"
        "SupportFunction(ContactSet.uniform(u, u, 'pcwf', 0.5), Budget.L2).values(np.eye(6))\n"
        "assert 'numba' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, env=dict(os.environ, GRASPPLAN_NATIVE="0"))


def test_a_cold_cache_is_announced_once_on_stderr(tmp_path, monkeypatch):
    """A g2 job whose kernels are not cached says so in one line on stderr, before any work (the
    notice reads the cache's indexes; here they are made to look empty)."""
    monkeypatch.setattr("graspplan.quality.compiling.kernels_cached", lambda *args, **kwargs: False)
    job = ROOT / "configs" / "example2_max_normal_force.yaml"
    assert compile_notice(load_job(job)).startswith("compiling kernels, one time (about ")
    contacts = tmp_path / "contacts.json"
    contacts.write_text(json.dumps({"grasps": [{"contacts": [{"coords": [0.0, 0.0]}, {"coords": [0.0, 2.0944]}, {"coords": [0.0, -2.0944]}]}]}))
    result = CliRunner().invoke(app, ["evaluate", str(job), "--contacts", str(contacts), "-o", str(tmp_path / "out.json")])
    assert result.exit_code == 0, result.output
    lines = [line for line in result.stderr.splitlines() if "compiling kernels" in line]
    assert len(lines) == 1 and lines[0].startswith("graspplan: compiling kernels, one time")
    assert (tmp_path / "out.json").exists()


def _copy_package(folder: Path) -> Path:
    target = folder / "site" / "graspplan"
    shutil.copytree(PACKAGE, target, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    # numba's in-tree cache cannot be made here: a plain file where the __pycache__ folder would be
    # (file modes do not stop root, a file in the way does)
    for kernels in (target / "quality" / "epsilon", target / "solvers"):  # the folders of the numba kernels
        (kernels / "__pycache__").write_text("not a folder")
    return target.parent


def test_kernels_cache_in_the_user_cache_folder_when_the_package_is_not_writable(tmp_path):
    site = _copy_package(tmp_path)
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(tmp_path / "user-cache"), HOME=str(tmp_path))

    def probe():
        done = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, cwd=tmp_path, timeout=300)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    first = probe()
    assert first["where"].startswith(str(tmp_path / "user-cache" / "numba"))
    assert first["misses"] == 1 and first["hits"] == 0 and first["cached"] is False
    assert list((tmp_path / "user-cache" / "numba").rglob("*support_values*.nbi"))
    second = probe()  # a new process loads what the first compiled
    assert second["hits"] == 1 and second["misses"] == 0 and second["cached"] is True
    assert second["values"] == first["values"]


@pytest.mark.parametrize("quality, notices", [("epsilon_l1", 1), ("simplified_analytic_center", 0)])
def test_batch_announces_a_cold_compile_once_and_only_for_jobs_that_compile(tmp_path, monkeypatch, quality, notices):
    monkeypatch.setattr("graspplan.quality.compiling.kernels_cached", lambda *args, **kwargs: False)
    for name in ("a", "b"):
        (tmp_path / f"{name}.yaml").write_text(
            "object: {sphere: {radius: 1.0}}\n"
            "contacts: {count: 3, model: pcwf, mu: 0.5}\n"
            f"quality: {quality}\n"
            "search: {starts: 1, seed: 0, max_iterations: 2}\n"
        )
    result = CliRunner().invoke(app, ["batch", str(tmp_path / "a.yaml"), str(tmp_path / "b.yaml"), "-o", str(tmp_path / "out"), "--workers", "1"])
    assert result.exit_code == 0, result.stderr
    assert sum("compiling kernels, one time" in line for line in result.stderr.splitlines()) == notices
