"""The worst-direction kernels built ahead of time: native extension modules that a process loads
without numba.

numba's on-disk cache spares a process the compile, not the start: the first cached kernel a
process calls imports numba (0.3-0.4 s), loads its lowering registries (0.2-0.35 s, with the
``scipy.linalg`` import its BLAS check makes) and links each kernel's object code (10-60 ms
each), 0.6-1.0 s of every fresh process that runs the kernels (docs/speed.md). So the compile
ahead (:func:`graspplan.quality.compiling.compile_group`) also builds each group's kernels into
an extension module with ``numba.pycc`` (from the same compiled code), and :func:`kernel` hands
out its functions: importing one takes under a millisecond and no numba.

Where a module is missing, stale, or cannot be built, :func:`kernel` hands out numba's
dispatcher, as before; the two give the same results to the bit (the same LLVM code, called
through another wrapper; the tests compare them), so a job's numbers never depend on which one
ran, and a job gives the same numbers on its first run and on every later one.

- **Stale.** A module's name carries a key of what it was built from: the kernels' source files,
  the versions of numba, numpy and Python, and the machine (:func:`key`). A changed source is a
  new name, so a stale module is never loaded (it stays on disk, as numba's stale cache files do).
- **Types.** numba.pycc's wrappers do not check their arguments' types (a Fortran-ordered array is
  read as C-ordered, an int32 array crashes the process). Each function is therefore called only
  on the exact argument types it was built for (:class:`Native`, from the module's manifest),
  and handed to numba's dispatcher otherwise, which compiles what it needs.
- **Where.** Beside numba's cache: ``$NUMBA_CACHE_DIR/graspplan-native`` when that is set, else the
  package's ``__pycache__/native`` where that can be written, else the per-user cache folder
  (``$XDG_CACHE_HOME/graspplan/native`` or ``~/.cache/graspplan/native``).
- **Off.** ``GRASPPLAN_NATIVE=0`` neither builds nor loads them; so does a numba without
  ``numba.pycc`` (deprecated there since 0.57, a replacement announced). A build that fails (no C
  compiler) leaves a marker with its error (``<module>.failed``), so later runs do not try again for
  the same key and run numba's cache; deleting the marker (after installing a compiler, say) lets
  the next compile ahead try again.

``numba.pycc`` compiles with the generic CPU of the machine's architecture unless told; the
modules are built for the host (``target_cpu``), as numba's JIT compiles, since they are built
where they run.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.machinery
import importlib.metadata
import importlib.util
import json
import os
import platform
import sys
import tempfile
from pathlib import Path

#: the kernels built ahead, per compile group of :data:`graspplan.quality.compiling.GROUPS` (the
#: servo loop stays on numba's cache: a servo job is not one a user waits for by the second)
ENTRY_POINTS = {
    "refine": (
        ("graspplan.quality.epsilon.kernels", "refine"),
        ("graspplan.quality.epsilon.cover_kernels", "certify"),
    ),
    "others": (
        ("graspplan.quality.epsilon.kernels", "polish"),
        ("graspplan.quality.epsilon.kernels", "support_values"),
        ("graspplan.quality.epsilon.l2_kernels", "l2_values"),
        ("graspplan.quality.epsilon.l2_kernels", "l2_search"),
        ("graspplan.quality.epsilon.l2_kernels", "l2_refine"),
        ("graspplan.quality.epsilon.polygon_kernels", "enumerate_facets"),
    ),
}
#: each kernel's module and group, by name (the names are unique)
_WHERE = {name: (module, group) for group, entries in ENTRY_POINTS.items() for module, name in entries}


def dispatcher(name: str):
    """numba's dispatcher of the kernel ``name`` (importing its module imports numba)."""
    return getattr(importlib.import_module(_WHERE[name][0]), name)

_PACKAGE = Path(__file__).resolve().parent
#: the files whose code the kernels are compiled from (the kernels, the conic solver they call,
#: the codes and constants they read as globals); their bytes key the modules
SOURCES = (
    "quality/epsilon/kernels.py",
    "quality/epsilon/l2_kernels.py",
    "quality/epsilon/cover_kernels.py",
    "quality/epsilon/polygon_kernels.py",
    "solvers/conic_kernels.py",
    "solvers/conic_form.py",
    "kernel_codes.py",
    "cone_codes.py",
    "contact_models.py",
    "native.py",
)
#: the environment variable that turns the modules off (``0``)
SWITCH = "GRASPPLAN_NATIVE"
#: a manifest's format (a new format is a new key)
FORMAT = 1


def enabled() -> bool:
    """Whether modules are built and loaded: not turned off, and numba has ``numba.pycc`` (looked
    up on disk: importing it would import numba)."""
    if os.environ.get(SWITCH, "1").strip() == "0":
        return False
    spec = importlib.util.find_spec("numba")
    if spec is None or spec.origin is None:
        return False
    return (Path(spec.origin).parent / "pycc" / "__init__.py").is_file()


_KEYS: dict = {}


def key() -> str:
    """A hex digest of what a module is built from: the :data:`SOURCES`' bytes, the versions of
    numba and numpy, Python's, the machine and the manifest's format. Computed once per state of
    the sources (their sizes and time stamps: every look at a module's state asks for it)."""
    stamps = tuple((name, (stat := (_PACKAGE / name).stat()).st_size, stat.st_mtime_ns) for name in SOURCES)
    known = _KEYS.get((_PACKAGE, stamps))
    if known is None:
        known = _KEYS[(_PACKAGE, stamps)] = _digest()
    return known


def _digest() -> str:
    digest = hashlib.sha256()
    for name in SOURCES:
        digest.update(name.encode())
        digest.update((_PACKAGE / name).read_bytes())
    for distribution in ("numba", "numpy", "llvmlite"):
        try:
            version = importlib.metadata.version(distribution)
        except importlib.metadata.PackageNotFoundError:
            version = "none"
        digest.update(f"{distribution}={version}".encode())
    digest.update(f"{sys.version} {platform.machine()} {platform.system()} format {FORMAT}".encode())
    return digest.hexdigest()


def folder() -> Path:
    """Where the modules are kept (see the module docstring); not created here."""
    numba_cache = os.environ.get("NUMBA_CACHE_DIR")
    if numba_cache:
        return Path(numba_cache) / "graspplan-native"
    beside = _PACKAGE / "__pycache__"
    if (beside.is_dir() and os.access(beside, os.W_OK)) or (not beside.exists() and os.access(_PACKAGE, os.W_OK)):
        return beside / "native"
    user = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(user) / "graspplan" / "native"


def module_name(group: str, digest: str | None = None) -> str:
    """The extension module's name: its group and the first 16 digits of :func:`key`."""
    return f"_graspplan_{group}_{(digest or key())[:16]}"


def paths(group: str, digest: str | None = None) -> tuple[Path, Path, Path]:
    """``(module, manifest, failure marker)`` of ``group``'s module."""
    name = module_name(group, digest)
    where = folder()
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    return where / f"{name}{suffix}", where / f"{name}.json", where / f"{name}.failed"


def state(group: str) -> str:
    """``"built"`` (the module and its manifest are there for the current key), ``"failed"`` (its
    build failed before: the marker is there), ``"off"`` (:func:`enabled` says no) or
    ``"missing"``."""
    if not enabled():
        return "off"
    module, manifest, failed = paths(group)
    if module.is_file() and manifest.is_file():
        return "built"
    return "failed" if failed.is_file() else "missing"


# -- calling them --------------------------------------------------------------------------------
class Native:
    """A module's function, called only on the argument types it was built for; on any other it
    hands the call to numba's dispatcher (imported then), which compiles what it needs.

    ``specs``: per argument, ``["array", dtype, ndim, readonly]`` (C-contiguous, aligned; a
    readonly one also takes a writeable array) or ``["int64"]`` / ``["float64"]`` (exactly a
    Python or numpy scalar of that type, as numba would type it)."""

    def __init__(self, function, specs, name: str):
        self.function = function
        self.specs = [tuple(spec) for spec in specs]
        self.name = name
        np = importlib.import_module("numpy")
        self._ndarray, self._int64, self._float64 = np.ndarray, np.int64, np.float64
        # the dtype objects themselves: a dtype's ``name`` costs about 4.5 us per look (a call of
        # ``refine`` has 19 arguments), and it does not tell byte orders apart
        self._checks = [(spec[0], np.dtype(spec[1]), spec[2], spec[3]) if spec[0] == "array" else (spec[0], None, 0, False) for spec in self.specs]

    def matches(self, args) -> bool:
        """Whether ``args`` are exactly the types built for (about 0.25 us per argument)."""
        if len(args) != len(self._checks):
            return False
        ndarray, int64, float64 = self._ndarray, self._int64, self._float64
        for value, (kind, dtype, ndim, readonly) in zip(args, self._checks):
            if kind == "array":
                if type(value) is not ndarray or value.ndim != ndim or value.dtype != dtype:
                    return False
                flags = value.flags
                if not (flags.c_contiguous and flags.aligned and (readonly or flags.writeable)):
                    return False
            elif kind == "int64":
                if type(value) is not int and type(value) is not int64:
                    return False
            elif kind == "float64":
                if type(value) is not float and type(value) is not float64:
                    return False
            else:
                return False
        return True

    def __call__(self, *args):
        if self.matches(args):
            return self.function(*args)
        return dispatcher(self.name)(*args)


_KERNELS: dict = {}
_LOADED: dict = {}
_NUMBA_ONLY = []  # non-empty inside numba_only()


@contextlib.contextmanager
def numba_only():
    """Inside, :func:`kernel` hands out numba's dispatchers whatever is built (the compile ahead's
    warm-up: it compiles them for the jobs' argument types, then builds the modules from them)."""
    _NUMBA_ONLY.append(True)
    try:
        yield
    finally:
        _NUMBA_ONLY.pop()


def _load(group: str):
    """``{name: Native}`` of ``group``'s module, or None where it is not built (or cannot be
    loaded: a damaged file is left to the next build, which replaces it)."""
    if group in _LOADED:
        return _LOADED[group]
    found = None
    if state(group) == "built":
        module_path, manifest_path, _ = paths(group)
        try:
            manifest = json.loads(manifest_path.read_text())
            name = manifest["module"]
            spec = importlib.util.spec_from_file_location(name, module_path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            found = {entry: Native(getattr(module, entry), specs, entry) for entry, specs in manifest["kernels"].items()}
            if set(found) != {name for _, name in ENTRY_POINTS[group]}:
                found = None
        except (OSError, ImportError, ValueError, KeyError, IndexError, TypeError, AttributeError):
            found = None  # a damaged module or manifest: numba's dispatchers
    _LOADED[group] = found
    return found


def kernel(name: str):
    """The kernel ``name`` (one of :data:`ENTRY_POINTS`): the built module's function where its
    group's module is built for the current sources, else numba's dispatcher (which imports
    numba). Resolved once per process."""
    if _NUMBA_ONLY:
        return dispatcher(name)
    found = _KERNELS.get(name)
    if found is None:
        built = _load(_WHERE[name][1])
        found = built[name] if built is not None else dispatcher(name)
        _KERNELS[name] = found
    return found


def loaded(name: str) -> bool:
    """Whether :func:`kernel` hands out the built module's function for ``name``."""
    return isinstance(kernel(name), Native)


# -- building them -------------------------------------------------------------------------------
def _spec(numba_type) -> list:
    from numba.core import types

    if isinstance(numba_type, types.Array) and numba_type.layout == "C" and numba_type.aligned:
        return ["array", numba_type.dtype.name, numba_type.ndim, not numba_type.mutable]
    if numba_type == types.int64:
        return ["int64"]
    if numba_type == types.float64:
        return ["float64"]
    raise TypeError(f"no native argument type for {numba_type}")


def build(group: str) -> Path | None:
    """Build ``group``'s module from the signatures its kernels have compiled in this process (the
    compile ahead's warm-up compiles those the jobs call: ``tests/test_compile_ahead.py``), into a
    private folder, then moved into place (manifest last: a module without its manifest is not
    loaded). Returns its path, or None where modules are off or the build failed (the failure
    marker then says why, and is returned in no other way: the kernels run on numba's cache)."""
    if not enabled():
        return None
    module_path, manifest_path, failed = paths(group)
    digest_name = module_name(group)
    where = module_path.parent
    try:
        where.mkdir(parents=True, exist_ok=True)
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numba.pycc's pending-deprecation warning: docs/speed.md
            from numba.pycc import CC

        kernels = {}
        cc = CC(digest_name)
        cc.verbose = False
        cc.target_cpu = "host"
        for _, name in ENTRY_POINTS[group]:
            compiled = dispatcher(name)
            if len(compiled.signatures) != 1:
                raise RuntimeError(f"{name} has {len(compiled.signatures)} compiled signatures, not the warm-up's one")
            arguments = compiled.signatures[0]
            signature = compiled.overloads[arguments].signature
            kernels[name] = [_spec(argument) for argument in arguments]
            # a wrapper that calls the dispatcher: the kernel compiles with its own options
            # (error_model="numpy"), which numba.pycc's export would not pass on
            names = ", ".join(f"a{i}" for i in range(len(arguments)))
            scope = {"kernel": compiled}
            exec(f"def {name}({names}):\n    return kernel({names})\n", scope)
            cc.export(name, signature.return_type(*arguments))(scope[name])
        with tempfile.TemporaryDirectory(dir=where, prefix=f".{digest_name}-") as private:
            cc.output_dir = private
            cc.compile()
            built = Path(private) / module_path.name
            os.replace(built, module_path)
            manifest = {"module": digest_name, "group": group, "format": FORMAT, "kernels": kernels}
            partial = Path(private) / manifest_path.name
            partial.write_text(json.dumps(manifest, indent=1))
            os.replace(partial, manifest_path)
    except Exception as error:  # no C compiler, a numba without this API: numba's cache runs them
        line = (str(error).strip().splitlines() or [type(error).__name__])[-1]
        try:
            failed.write_text(f"{type(error).__name__}: {line}\n")
        except OSError:
            pass
        return None
    _LOADED.pop(group, None)
    for _, name in ENTRY_POINTS[group]:
        _KERNELS.pop(name, None)
    return module_path
