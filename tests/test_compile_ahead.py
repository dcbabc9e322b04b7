"""Compiling the kernels ahead, their groups in parallel processes: what the groups compile is
what the jobs run, a failure names its group, and the command line says so and goes on."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from graspplan.cli.main import app
from graspplan.jobs import compile_ahead
from graspplan.quality import compiling
from graspplan.spec import load_job

ROOT = Path(__file__).resolve().parents[1]

# In a new process (so that no other test's calls are loaded): the kernels' signatures after the
# two warm-up groups, then after Examples 1 and 2 (g1 on the L2 kernels, g2 on L1 ones; one start
# each, their records' brackets included), an L1 / LINF / L2 analysis of a soft-finger grasp and
# one of four point contacts (its L1 bracket on the sphere cover).
PROBE = """
import importlib, json, sys
import numpy as np
from graspplan.quality import compiling
from graspplan.optimize import run_job
from graspplan.spec import load_job
from graspplan.analysis import analyse
from graspplan.contacts import ContactSet

def signatures():
    return sorted(f"{module}.{name}{signature}" for module, names in (pair for group in compiling.GROUPS.values() for pair in group)
                  for name in names for signature in getattr(importlib.import_module(module), name).signatures)

for group in compiling.GROUPS:
    compiling.compile_group(group)
warm = signatures()
for config in sys.argv[1:]:
    run_job(load_job(config))
u = np.array([[1.0, 0, 0], [-0.5, 0.8660254, 0], [-0.5, -0.8660254, 0]])
analyse(ContactSet.uniform(u, u, "sfce", 0.5, 0.1), brackets="all")
t = np.array([[1.0, 0.2, 0.9], [0.9, -1.0, -1.0], [-1.0, 1.0, -0.8], [-1.0, -0.9, 1.0]])
t /= np.linalg.norm(t, axis=1)[:, None]
analyse(ContactSet.uniform(t, t, "pcwf", 0.6), brackets="all")  # four contacts: the sphere cover
print(json.dumps({"warm": warm, "after": signatures()}))
"""


def test_the_jobs_run_on_the_signatures_the_warm_up_compiles():
    """Each kernel of the groups is compiled (or loaded) by the warm-up for the argument types the
    jobs pass: the jobs add no signature of their own (one they added would compile on first use
    after a compile ahead, the time it was meant to save)."""
    configs = [str(ROOT / "configs" / name) for name in ("example1_max_transfer.yaml", "example2_max_normal_force.yaml")]
    # numba's dispatchers only (the modules built ahead are built from these signatures)
    env = dict(os.environ, GRASPPLAN_NATIVE="0")
    done = subprocess.run([sys.executable, "-c", PROBE, *configs], capture_output=True, text=True, timeout=600, cwd=ROOT, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    found = json.loads(done.stdout.strip().splitlines()[-1])
    assert found["warm"], "the warm-up loaded no kernel"
    assert any(".kernels.refine(" in s for s in found["warm"]) and sum(".l2_search(" in s for s in found["warm"]) == 1
    assert sum(".cover_kernels.certify(" in s for s in found["warm"]) == 1
    assert set(found["after"]) == set(found["warm"]), sorted(set(found["after"]) - set(found["warm"]))


def test_every_group_is_cached_after_the_suites_own_compile_ahead():
    """tests/conftest.py compiled the cold groups before the first test (or they were cached), so
    nothing is left to compile ahead and no process is started."""
    assert all(compiling.group_cached(group) for group in compiling.GROUPS)
    assert compiling.compile_kernels() == {}


def test_no_kernel_carries_numbas_slice_assignment_message():
    """An array assigned into an array slice makes numba compile its shape-mismatch message
    (string formatting: about 8 of the refinement kernel's 25 s of cold compile time), so the
    kernels copy element by element (``conic_kernels._stack``). The cached object code of every
    kernel the jobs call (tests/conftest.py compiled or loaded them) has none of that message."""
    import importlib
    import os

    files = []
    for entries in compiling.GROUPS.values():
        for module, names in entries:
            for name in names:
                cache_file = getattr(importlib.import_module(module), name)._cache._cache_file
                index = cache_file._load_index()
                assert index, f"{module}.{name} is not cached"
                files += [os.path.join(cache_file._cache_path, data_name) for data_name in index.values()]
    for path in files:
        with open(path, "rb") as handle:
            assert b"cannot assign slice" not in handle.read(), path
    assert len(files) >= sum(len(names) for entries in compiling.GROUPS.values() for _, names in entries)


def test_an_unknown_group_is_refused():
    with pytest.raises(ValueError, match="no kernel group 'nope'; the groups are refine, others"):
        compiling.compile_group("nope")


def test_a_group_whose_process_fails_is_named_with_its_last_error_line(monkeypatch):
    """The groups' processes are real ones: here they are asked for groups they do not know. Both
    are waited for, and both are named."""
    monkeypatch.setattr(compiling, "GROUPS", {"nope": (), "nada": ()})
    monkeypatch.setattr(compiling, "group_cached", lambda group: False)
    with pytest.raises(RuntimeError) as raised:
        compiling.compile_kernels(processes=2)
    assert str(raised.value) == (
        "compiling the kernel group 'nope' failed: ValueError: no kernel group 'nope'; the groups are refine, others; "
        "compiling the kernel group 'nada' failed: ValueError: no kernel group 'nada'; the groups are refine, others"
    )


def test_each_group_is_timed_until_its_own_process_ends(monkeypatch):
    """The groups' times are their own: a quick group waited for behind a slow one is not given the
    slow one's time (CI's log showed the same time for both groups before)."""
    import subprocess
    import time

    class Process:
        def __init__(self, command, **kwargs):
            self.delay = 0.6 if "'slow'" in command[-1] else 0.0
            self.returncode = 0

        def communicate(self):
            time.sleep(self.delay)
            return None, ""

    monkeypatch.setattr(compiling, "GROUPS", {"slow": (), "quick": ()})
    monkeypatch.setattr(compiling, "group_cached", lambda group: False)
    monkeypatch.setattr(subprocess, "Popen", Process)
    seconds = compiling.compile_kernels(processes=2)
    assert set(seconds) == {"slow", "quick"}
    assert seconds["quick"] < 0.3 <= seconds["slow"]


def test_only_kernel_jobs_compile_ahead_and_only_what_is_cold(monkeypatch):
    calls = []
    monkeypatch.setattr(compiling, "compile_kernels", lambda *args, **kwargs: calls.append(1) or {"refine": 1.0})
    monkeypatch.setattr(compiling, "kernels_cached", lambda *args, **kwargs: False)
    monkeypatch.setattr("graspplan.multistart.default_workers", lambda: 2)
    assert compile_ahead(load_job(ROOT / "configs" / "example2_max_normal_force.yaml")) == {"refine": 1.0}
    assert compile_ahead(load_job(ROOT / "configs" / "example5_symmetric.yaml")) == {}  # g3: no kernels
    assert compile_ahead(load_job(ROOT / "configs" / "servo_two_fingers.yaml")) == {}  # its own loop, 10 s
    monkeypatch.setattr("graspplan.multistart.default_workers", lambda: 1)
    # one core: the groups one after the other, no faster than the job's own compile, but the
    # modules that later processes load without numba are built (graspplan.native)
    assert compile_ahead(load_job(ROOT / "configs" / "example2_max_normal_force.yaml")) == {"refine": 1.0}
    monkeypatch.setattr("graspplan.multistart.default_workers", lambda: 2)
    monkeypatch.setattr(compiling, "kernels_cached", lambda *args, **kwargs: True)
    assert compile_ahead(load_job(ROOT / "configs" / "example2_max_normal_force.yaml")) == {}
    assert len(calls) == 2


def test_a_failed_compile_ahead_is_one_note_and_the_job_runs(tmp_path, monkeypatch):
    monkeypatch.setattr(compiling, "kernels_cached", lambda *args, **kwargs: False)

    def failing(job):
        raise RuntimeError("compiling the kernel group 'refine' failed: MemoryError")

    monkeypatch.setattr("graspplan.jobs.compile_ahead", failing)
    out = tmp_path / "out.json"
    result = CliRunner().invoke(app, ["optimize", str(ROOT / "configs" / "example2_max_normal_force.yaml"), "-o", str(out)])
    assert result.exit_code == 0, result.output
    notes = [line for line in result.stderr.splitlines() if "compiling ahead failed" in line]
    assert notes == ["graspplan: compiling ahead failed (compiling the kernel group 'refine' failed: MemoryError); the job compiles its kernels itself"]
    assert json.loads(out.read_text())["grasps"]


def test_batch_compiles_ahead_once_before_its_jobs_and_not_when_every_job_is_up_to_date(tmp_path, monkeypatch):
    monkeypatch.setattr(compiling, "kernels_cached", lambda *args, **kwargs: False)
    calls = []
    monkeypatch.setattr("graspplan.jobs.compile_ahead", lambda job: calls.append(job.name) or {})
    for name in ("a", "b"):
        (tmp_path / f"{name}.yaml").write_text(
            f"name: {name}\nobject: {{sphere: {{radius: 1.0}}}}\ncontacts: {{count: 3, model: pcwf, mu: 0.5}}\n"
            "quality: epsilon_l1\nsearch: {starts: 1, seed: 0, max_iterations: 2}\n"
        )
    command = ["batch", str(tmp_path / "a.yaml"), str(tmp_path / "b.yaml"), "-o", str(tmp_path / "out"), "--workers", "1"]
    result = CliRunner().invoke(app, command)
    assert result.exit_code == 0, result.stderr
    assert calls == ["a"]  # once, for the first job that compiles; both then load the kernels
    result = CliRunner().invoke(app, command)  # both results up to date: nothing runs
    assert result.exit_code == 0, result.stderr
    assert calls == ["a"]


def test_a_batch_on_a_scheduler_address_does_not_compile_here(monkeypatch):
    """Its workers are other processes, often other machines, with caches of their own: the
    notice is said, nothing is compiled here."""
    from graspplan.cli.batch import _announce_kernels

    monkeypatch.setattr(compiling, "kernels_cached", lambda *args, **kwargs: False)
    calls, notes = [], []
    monkeypatch.setattr("graspplan.jobs.compile_ahead", lambda job: calls.append(job.name) or {})

    class Notes:
        def note(self, text):
            notes.append(text)

    job = str(ROOT / "configs" / "example2_max_normal_force.yaml")
    _announce_kernels([job], Notes(), ahead=False)
    assert calls == [] and len(notes) == 1 and "compiling kernels, one time" in notes[0]
    _announce_kernels([job], Notes(), ahead=True)
    assert len(calls) == 1 and len(notes) == 2
