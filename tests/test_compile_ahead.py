"""Compiling the kernels ahead, their groups in parallel processes: what the groups compile is
what the jobs run, and a failure names its group."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from graspplan.quality import compiling

ROOT = Path(__file__).resolve().parents[1]

# In a new process (so that no other test's calls are loaded): the kernels' signatures after the
# two warm-up groups, then after Examples 1 and 2 (g1 on the L2 kernels, g2 on L1 ones; one start
# each, their records' brackets included) and an L1 / LINF / L2 analysis of a soft-finger grasp.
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
print(json.dumps({"warm": warm, "after": signatures()}))
"""


def test_the_jobs_run_on_the_signatures_the_warm_up_compiles():
    """Each kernel of the groups is compiled (or loaded) by the warm-up for the argument types the
    jobs pass: the jobs add no signature of their own (one they added would compile on first use
    after a compile ahead, the time it was meant to save)."""
    configs = [str(ROOT / "configs" / name) for name in ("example1_max_transfer.yaml", "example2_max_normal_force.yaml")]
    done = subprocess.run([sys.executable, "-c", PROBE, *configs], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    found = json.loads(done.stdout.strip().splitlines()[-1])
    assert found["warm"], "the warm-up loaded no kernel"
    assert any(".kernels.refine(" in s for s in found["warm"]) and sum(".l2_search(" in s for s in found["warm"]) == 1
    assert set(found["after"]) == set(found["warm"]), sorted(set(found["after"]) - set(found["warm"]))


def test_every_group_is_cached_after_the_suites_own_compile_ahead():
    """tests/conftest.py compiled the cold groups before the first test (or they were cached), so
    nothing is left to compile ahead and no process is started."""
    assert all(compiling.group_cached(group) for group in compiling.GROUPS)
    assert compiling.compile_kernels() == {}


def test_an_unknown_group_is_refused():
    with pytest.raises(ValueError, match="no kernel group 'nope'; the groups are refine, others"):
        compiling.compile_group("nope")


def test_a_group_whose_process_fails_is_named_with_its_last_error_line(monkeypatch):
    """The group's process is a real one: here it is asked for a group it does not know."""
    monkeypatch.setattr(compiling, "GROUPS", {"nope": ()})
    monkeypatch.setattr(compiling, "group_cached", lambda group: False)
    with pytest.raises(RuntimeError, match=r"compiling the kernel group 'nope' failed: ValueError: no kernel group 'nope'"):
        compiling.compile_kernels(processes=2)
