"""Reading a job file just under the size limit: the C loader against the pure-Python one.

    python benchmarks/bench_job_reading.py [--repeat 5]

The job carries a comment filling the size limit and a list of ``limits.MAX_LIST`` coordinate
pairs under an unknown key, so `graspplan optimize` refuses it after reading it whole. Prints the
median wall and CPU time of ``job_yaml.load`` with both loaders (the pure one is the baseline of
the same run) and of the whole refusal through the CLI. Target (issue 13): under a second with the
C loader.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import yaml
from typer.testing import CliRunner

from graspplan import job_yaml, limits
from graspplan.cli.main import app
from timing import median_times

GOOD = {
    "name": "large",
    "object": {"sphere": {"radius": 1.0}},
    "contacts": {"count": 3, "model": "pcwf", "mu": 0.5},
    "quality": "simplified_analytic_center",
}


def large_job() -> str:
    points = ", ".join("[0.125, 0.5]" for _ in range(limits.MAX_LIST))
    text = yaml.safe_dump(GOOD) + "# " + "x" * (limits.MAX_JOB_BYTES - len(points) - 400) + "\nextra: [" + points + "]\n"
    assert len(text) < limits.MAX_JOB_BYTES
    return text


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat
    text = large_job()
    rows = [
        ("load, C loader", lambda: job_yaml.load(text, job_yaml.JobLoader)),
        ("load, pure loader (baseline)", lambda: job_yaml.load(text, job_yaml.PureJobLoader)),
    ]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "large.yaml"
        path.write_text(text)
        runner = CliRunner()
        rows.append(("graspplan optimize (refused whole)", lambda: runner.invoke(app, ["optimize", str(path)])))
        print(f"job of {len(text):,} bytes, {limits.MAX_LIST:,} list entries; C loader available: {job_yaml.FAST}")
        print("| what | wall s | cpu s |\n|---|---|---|")
        for name, function in rows:
            wall, cpu = median_times(function, repeat)
            print(f"| {name} | {wall:.3f} | {cpu:.3f} |")


if __name__ == "__main__":
    main()
