"""Fixture results through the other commands: verify and render take them, evaluate refuses the job."""

from __future__ import annotations

from pathlib import Path

import yaml
from typer.testing import CliRunner

from graspplan.cli.main import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def _small_block(tmp_path):
    data = yaml.safe_load((ROOT / "configs" / "fixture_block.yaml").read_text())
    data["search"] = {**data.get("search", {}), "starts": 2, "max_iterations": 15}
    data["output"] = {**data.get("output", {}), "keep": 1}
    job = tmp_path / "block.yaml"
    job.write_text(yaml.safe_dump(data, sort_keys=False))
    return job


def test_fixture_results_verify_and_render_and_evaluate_refuses_the_job(tmp_path):
    job = _small_block(tmp_path)
    result = tmp_path / "block.json"
    assert runner.invoke(app, ["optimize", str(job), "-o", str(result)]).exit_code == 0
    assert runner.invoke(app, ["verify", str(result)]).exit_code == 0
    glb, png = tmp_path / "block.glb", tmp_path / "block.png"
    rendered = runner.invoke(app, ["render", str(result), "-o", str(glb), "--png", str(png), "--job-dir", str(tmp_path)])
    assert rendered.exit_code == 0, rendered.output
    assert glb.stat().st_size > 0 and png.stat().st_size > 0
    refused = runner.invoke(app, ["evaluate", str(job), "--contacts", str(result)])
    assert refused.exit_code == 2 and "not a fixture job" in refused.stderr
