"""The kernels built ahead of time (graspplan.native): the same results as numba's dispatchers to
the bit, calls only on the types they were built for, no numba in a process that runs them, and
numba's cache wherever a module is missing, stale, damaged, turned off or could not be built."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graspplan import native
from graspplan.contacts import ContactSet
from graspplan.quality import compiling
from graspplan.quality.epsilon.bracket import bracket
from graspplan.quality.epsilon.support_function import Budget, SupportFunction
from graspplan.quality.epsilon.worst_direction import worst_direction

ROOT = Path(__file__).resolve().parents[1]
NAMES = [name for entries in native.ENTRY_POINTS.values() for _, name in entries]


def _require_built():
    """tests/conftest.py's compile ahead built the modules; where the build failed (no C compiler)
    its marker says why, and the tests that need a module are skipped with that reason."""
    for group in native.ENTRY_POINTS:
        state = native.state(group)
        if state == "failed":
            pytest.skip(f"the {group} module could not be built: {native.paths(group)[2].read_text().strip()}")
        assert state == "built", f"the {group} module is {state}"


@pytest.fixture
def fresh(monkeypatch):
    """A clean slate of resolved kernels, restored afterwards."""
    monkeypatch.setattr(native, "_KERNELS", {})
    monkeypatch.setattr(native, "_LOADED", {})
    return native


#: regular arrangements of the contacts' unit normals (the contacts on the unit sphere), perturbed
#: for each grasp: force closure with mu 0.6, and no symmetry left to tie worst directions
_REGULAR = {
    3: [[1.0, 0.0, 0.0], [-0.5, 0.8660254, 0.0], [-0.5, -0.8660254, 0.0]],
    4: [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]],
    6: [[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0], [0, 0, 1.0], [0, 0, -1.0]],
}


def _grasps(rng, count, model, number):
    out = []
    for _ in range(number):
        normals = np.array(_REGULAR[count]) + 0.15 * rng.normal(size=(count, 3))
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        out.append(ContactSet.uniform(normals, normals, model, 0.6))
    return out


def _same(a, b, path="result"):
    """Equal to the bit, NaNs in the same places, through dataclasses, tuples and arrays."""
    if hasattr(a, "__dataclass_fields__"):
        for field in a.__dataclass_fields__:
            _same(getattr(a, field), getattr(b, field), f"{path}.{field}")
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{i}]")
    elif isinstance(a, (np.ndarray, float, np.floating)):
        assert np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True), path
    else:
        assert a == b, path


def test_every_kernel_is_loaded_from_its_module(fresh):
    _require_built()
    assert all(fresh.loaded(name) for name in NAMES)


def test_the_modules_give_numbas_results_to_the_bit(fresh, monkeypatch):
    """Worst directions and certified brackets (every kernel of both modules: the L1 refinement and
    polish, the batch values, the L2 search and polish, the facet enumeration of three contacts,
    the sphere cover of four or more) on the modules and on numba's dispatchers."""
    _require_built()
    called = set()
    call = native.Native.__call__

    def counted(self, *args):
        called.add(self.name)
        assert self.matches(args), f"{self.name} was called on types it was not built for"
        return call(self, *args)

    monkeypatch.setattr(native.Native, "__call__", counted)
    rng = np.random.default_rng(20261218)
    cases = [(contacts, budget) for count in (3, 4, 6) for contacts in _grasps(rng, count, "pcwf", 2)
             for budget in (Budget.L1, Budget.L2)]  # fmt: skip
    for contacts, budget in cases:
        results = []
        for numba_only in (False, True):
            support = SupportFunction(contacts, budget)
            if numba_only:
                with native.numba_only():
                    worst = worst_direction(support)
                    results.append((worst, bracket(support, worst)))
            else:
                worst = worst_direction(support)
                results.append((worst, bracket(support, worst)))
        _same(results[0], results[1])
        assert results[0][1].lower > 0
    assert called == set(NAMES)  # every kernel ran on its module, on the types it was built for


def test_a_call_on_other_types_goes_to_numbas_dispatcher(fresh):
    """numba.pycc's wrappers do not check types (a Fortran-ordered array is read as C-ordered, an
    int32 array crashes the process): such calls go to the dispatcher, with its answer."""
    _require_built()
    function = fresh.kernel("support_values")
    assert isinstance(function, native.Native)
    a = np.ascontiguousarray(np.eye(6)[:3])
    M = np.zeros((3, 3, 6))
    M[:, 0, :3] = np.eye(3) * 0.5
    D = np.ascontiguousarray(np.random.default_rng(1).normal(size=(5, 6)))
    exact = function(a, M, D, 1)
    assert function.matches((a, M, D, 1)) and function.matches((a, M, D, np.int64(1)))
    readonly = D.copy()
    readonly.flags.writeable = False
    others = [
        (a, M, np.asfortranarray(D), 1),  # Fortran order
        (a, M, D.astype(np.float32), 1),  # another dtype
        (a, M, D.astype(">f8"), 1),  # another byte order (its dtype's name is float64 too)
        (a, M, D[:, :6:1][::2], 1),  # a strided view
        (a, M, D, 1.0),  # a float for an int
        (a, M, D, True),  # a bool for an int
        (a, M, D, np.int32(1)),  # a narrower int
        (a, M, D[0], 1),  # another rank
        (a, M, D),  # too few
    ]
    for args in others:
        assert not function.matches(args)
    from numba.core.errors import TypingError

    with pytest.raises(TypingError, match="Unsupported array dtype: >f8"):  # numba's own answer, not a misread
        function(*others[2])
    for args in others[:2] + others[3:4] + [(a, M, readonly, 1)]:
        got = function(*args)  # the dispatcher compiles what it needs
        expected = exact if args[2].shape == D.shape else exact[::2]
        assert np.allclose(got, expected, rtol=1e-6, atol=0)
    spec_readonly = function.specs[2][3]
    assert function.matches((a, M, readonly, 1)) is spec_readonly  # written into: only if built readonly


PROBE = """
import json, sys
from pathlib import Path
from graspplan.jobs import compile_notice, kind_of, runner_for
from graspplan.result import to_json
from graspplan.spec import load_job
out = {}
for config in sys.argv[1:]:
    job = load_job(config)
    notice = compile_notice(job)
    document = runner_for(kind_of(job), config)(job, config, Path(config).parent).document
    document["stats"].pop("seconds")
    out[config] = {"notice": notice, "document": to_json(document)}
out["numba"] = "numba" in sys.modules
print(json.dumps(out))
"""


def test_the_paper_examples_run_without_numba_and_match_numbas_results():
    """Examples 1 and 2 (g1 on the L2 kernels, g2 on L1 ones, brackets included) in a new process:
    with the modules no numba is imported at all (the compile notice's check included), and
    their results are those of a process on numba's dispatchers, to the bit."""
    _require_built()
    configs = [str(ROOT / "configs" / name) for name in ("example1_max_transfer.yaml", "example2_max_normal_force.yaml")]
    runs = {}
    for switch in ("1", "0"):
        env = dict(os.environ, GRASPPLAN_NATIVE=switch)
        done = subprocess.run([sys.executable, "-c", PROBE, *configs], capture_output=True, text=True, timeout=600, cwd=ROOT, env=env)
        assert done.returncode == 0, done.stderr[-2000:]
        runs[switch] = json.loads(done.stdout.strip().splitlines()[-1])
    assert runs["1"]["numba"] is False and runs["0"]["numba"] is True
    for config in configs:
        assert runs["1"][config]["notice"] is None
        assert runs["1"][config]["document"] == runs["0"][config]["document"]


def test_off_means_numbas_dispatchers_and_nothing_built(fresh, monkeypatch, tmp_path):
    monkeypatch.setenv(native.SWITCH, "0")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # where a build would go
    assert not native.enabled() and native.state("others") == "off"
    assert not fresh.loaded("support_values")
    assert native.build("others") is None and not (tmp_path / "graspplan-native").exists()


def test_a_missing_or_damaged_module_falls_back_to_numba(fresh, monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert native.folder() == tmp_path / "graspplan-native"
    assert native.state("others") == "missing" and not compiling.group_cached("others")
    assert not fresh.loaded("l2_values")
    module, manifest, _ = native.paths("others")
    module.parent.mkdir(parents=True)
    module.write_bytes(b"not an extension module")
    names = [name for _, name in native.ENTRY_POINTS["others"]]
    manifest.write_text(json.dumps({"module": native.module_name("others"), "kernels": {name: [] for name in names}}))
    assert native.state("others") == "built"
    monkeypatch.setattr(native, "_KERNELS", {})
    monkeypatch.setattr(native, "_LOADED", {})
    assert not native.loaded("l2_values")  # the damaged file is not loaded: numba's dispatcher


def test_a_manifest_with_garbage_types_is_not_loaded(fresh, monkeypatch, tmp_path):
    """The package's own module, copied, with a manifest whose argument types are garbage: numba's
    dispatchers (no crash); with its true manifest the same copy loads."""
    _require_built()
    module, real_manifest, _ = native.paths("others")
    monkeypatch.setattr(native, "folder", lambda: tmp_path)
    copy, manifest, _ = native.paths("others")
    shutil.copy(module, copy)
    names = [name for _, name in native.ENTRY_POINTS["others"]]
    manifest.write_text(json.dumps({"module": native.module_name("others"), "kernels": {name: [[]] for name in names}}))
    assert native.state("others") == "built"
    assert not fresh.loaded("l2_values")
    shutil.copy(real_manifest, manifest)
    monkeypatch.setattr(native, "_KERNELS", {})
    monkeypatch.setattr(native, "_LOADED", {})
    assert native.loaded("l2_values")


def test_a_changed_source_is_a_new_module_name(monkeypatch, tmp_path):
    """The key covers every source the kernels are compiled from (a stale module is never loaded)."""
    package = tmp_path / "graspplan"
    for name in native.SOURCES:
        (package / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(Path(native.__file__).parent / name, package / name)
    monkeypatch.setattr(native, "_PACKAGE", package)
    before = native.key()
    assert before == native.key()
    for name in native.SOURCES:
        original = (package / name).read_bytes()
        (package / name).write_bytes(original + b"\n")
        assert native.key() != before, name
        (package / name).write_bytes(original)
    assert native.key() == before
    assert native.module_name("refine", before) != native.module_name("others", before)


FAILING_BUILD = """
import sys, warnings
from pathlib import Path
from graspplan import native
from graspplan.quality import compiling
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from numba.pycc import CC

def no_compiler(self):
    raise RuntimeError("command 'gcc' failed: No such file or directory")

CC.compile = no_compiler
native.folder = lambda: Path(sys.argv[1])
compiling.compile_group("others")  # the warm-up on numba's cache, then the build, which fails
print(native.state("others"))
"""


def test_a_failed_build_leaves_its_reason_and_numbas_cache_runs(fresh, monkeypatch, tmp_path):
    """No C compiler (here: the compile step raises), in a compile ahead's own process: the group
    still compiles on numba's cache, the marker keeps the reason, nothing half-built is left, later
    runs do not try again for the same key, and the group counts as cached on numba's cache."""
    done = subprocess.run([sys.executable, "-c", FAILING_BUILD, str(tmp_path)], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["failed"]
    monkeypatch.setattr(native, "folder", lambda: tmp_path)
    marker = native.paths("others")[2]
    assert marker.read_text() == "RuntimeError: command 'gcc' failed: No such file or directory\n"
    assert native.state("others") == "failed" and compiling.group_cached("others")
    assert not fresh.loaded("polish")
    assert sorted(path.name for path in tmp_path.iterdir()) == [marker.name]  # nothing half-built left


def test_the_modules_go_to_the_user_cache_when_the_package_is_not_writable(monkeypatch, tmp_path):
    package = tmp_path / "site" / "graspplan"
    package.mkdir(parents=True)
    (package / "__pycache__").write_text("not a folder")  # a file in the way stops root too
    monkeypatch.setattr(native, "_PACKAGE", package)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "user-cache"))
    assert native.folder() == tmp_path / "user-cache" / "graspplan" / "native"
    (package / "__pycache__").unlink()
    assert native.folder() == package / "__pycache__" / "native"
